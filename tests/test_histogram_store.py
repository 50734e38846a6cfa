"""kbtool.knowledge.histogram_store: sidecar histograms, one-line object edits, under a lock."""

from __future__ import annotations

import subprocess
import sys

import yaml

_WRITER = """
import sys, time
from pathlib import Path
import numpy as np
from kbtool.knowledge.histogram_store import store_condition
from kbtool.knowledge.schema.state import Provenance
from kbtool.knowledge.schema.visual import HistogramBins, HistogramLayout, Achromatic
obj, tag, go = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
layout = HistogramLayout(bins=HistogramBins(h=16, s=4, v=1),
                         achromatic=Achromatic(enabled=True, s_min=40, v_min=20))
values = np.full(layout.size(), 1.0 / layout.size())
while not go.exists():
    time.sleep(0.005)
for i in range(4):
    store_condition(obj, f"{tag}{i}", layout, values, Provenance(date="2026-01-01T00:00:00Z"),
                    0.9, obj.parent.parent)
"""


def test_issue12_item5_concurrent_histogram_writes_keep_every_condition(kitchen_copy):
    """Two processes add conditions to the same object file at once: both keep theirs."""
    cup = kitchen_copy / "objects" / "cup.yaml"
    go = kitchen_copy / "go"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _WRITER, str(cup), tag, str(go)],
            stderr=subprocess.PIPE,
            text=True,
        )
        for tag in ("a", "b")
    ]
    go.touch()
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    names = {c["name"] for c in yaml.safe_load(cup.read_text())["visual"]["color"]["conditions"]}
    assert names == {"normal", "dim_warm"} | {f"{t}{i}" for t in "ab" for i in range(4)}
    for t in "ab":
        for i in range(4):
            assert (kitchen_copy / "histograms" / f"cup.{t}{i}.yaml").is_file()


def test_issue12_item9_odd_condition_names_are_refused_before_any_write(kitchen_copy):
    import numpy as np
    import pytest

    from kbtool.errors import UsageError
    from kbtool.knowledge.histogram_store import store_condition
    from kbtool.knowledge.schema.state import Provenance
    from kbtool.knowledge.schema.visual import HistogramLayout

    cup = kitchen_copy / "objects" / "cup.yaml"
    before = sorted(p.name for p in kitchen_copy.rglob("*"))
    for bad in ("../../evil", "", "a b", "x" * 65, "nul\x00", "-lead"):
        with pytest.raises(UsageError) as e:
            store_condition(
                cup,
                bad,
                HistogramLayout(),
                np.ones(10) / 10,
                Provenance(date="2026-01-01T00:00:00Z"),
                None,
                kitchen_copy,
            )
        assert e.value.code == "bad-name" and e.value.path == cup
    assert sorted(p.name for p in kitchen_copy.rglob("*")) == before


def test_lock_refuses_symlinked_object_lock(kitchen_copy, tmp_path):
    """objects/.cup.yaml.lock linking outside the root: refused, nothing created there."""
    import numpy as np
    import pytest

    from kbtool.errors import WriteError
    from kbtool.knowledge.histogram_store import store_condition
    from kbtool.knowledge.schema.state import Provenance
    from kbtool.knowledge.schema.visual import HistogramLayout

    cup = kitchen_copy / "objects" / "cup.yaml"
    before = cup.read_bytes()
    (kitchen_copy / "objects" / ".cup.yaml.lock").symlink_to(tmp_path / "planted")
    with pytest.raises(WriteError) as e:
        store_condition(
            cup,
            "evening",
            HistogramLayout(),
            np.ones(HistogramLayout().size()) / HistogramLayout().size(),
            Provenance(date="2026-01-01T00:00:00Z"),
            0.9,
            kitchen_copy,
            lock_root=kitchen_copy,
        )
    assert e.value.code == "lock-symlink" and e.value.path.name == ".cup.yaml.lock"
    assert not (tmp_path / "planted").exists() and cup.read_bytes() == before
