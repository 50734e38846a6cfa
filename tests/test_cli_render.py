"""kbtool.cli.render through CliRunner: a set is written, bad options exit 2."""

from __future__ import annotations

import json
import subprocess
import sys

from typer.testing import CliRunner

from kbtool.cli.app import app

from .conftest import KITCHEN, REPO, ROBOTS

runner = CliRunner()
BASE = ["render", "--kb", str(KITCHEN), "--robot", str(ROBOTS / "kbhumanoid.yaml")]


def test_render_mono_set_json_report(tmp_path):
    out = tmp_path / "set"
    r = runner.invoke(
        app,
        [
            *BASE,
            "--out",
            str(out),
            "--layout",
            "mono",
            "--frames",
            "1",
            "--pose",
            "cup=0.95,0.66,0.9",
            "--light-color",
            "1,0.8,0.55",
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert data["frames"] == 1 and (out / "images" / "000000.png").is_file()
    gt = json.loads((out / "scene_gt.json").read_text())
    cup = next(g for g in gt["0"] if g["instance"] == "cup")
    assert cup["obj_id"] == 1


def test_bad_options_exit_2(tmp_path):
    for extra in (
        ["--layout", "holo"],
        ["--light-dir", "1,2"],
        ["--pose", "cup=1,2"],
        ["--image-format", "gif"],
    ):
        r = runner.invoke(app, [*BASE, "--out", str(tmp_path / "x"), *extra])
        assert r.exit_code == 2, (extra, r.output)
        assert "kbtool: error:" in r.stderr and "Traceback" not in r.output
    assert not (tmp_path / "x").exists()


def test_unknown_instance_exits_1(tmp_path):
    r = runner.invoke(app, [*BASE, "--out", str(tmp_path / "x"), "--look-at", "cupp"])
    assert r.exit_code == 1 and "no instance 'cupp'" in r.stderr
    assert "did you mean 'cup'" in r.stderr


#: Runs ``kbtool render`` and reports on stderr, in order with kbtool's own lines,
#: when the renderer's heavy modules are first imported.
_SPY = """
import sys

class Spy:
    def find_spec(self, name, path=None, target=None):
        if name in ("numpy", "trimesh", "kbtool.tasks.render_set"):
            sys.stderr.write(f"IMPORT {name}\\n")
            sys.stderr.flush()
        return None

sys.meta_path.insert(0, Spy())
from kbtool.cli.app import main

sys.argv = ["kbtool", *sys.argv[1:]]
main()
"""


def test_render_says_what_it_does_before_its_slow_imports(tmp_path):
    """Piped, the first line comes before numpy, trimesh and the renderer are imported."""
    args = ["render", "--out", str(tmp_path / "set"), "--kb", str(tmp_path / "none")]
    r = subprocess.run(
        [sys.executable, "-c", _SPY, *args], capture_output=True, text=True, cwd=REPO
    )
    lines = r.stderr.splitlines()
    assert r.returncode == 2, r.stderr  # the missing knowledge, after the imports
    first = next(i for i, ln in enumerate(lines) if ln.startswith("IMPORT"))
    assert first > 0 and lines[0].startswith("kbtool: loading the renderer: 0/1"), lines
