"""kbtool.io.staged_output: all outputs or none, also on SIGTERM, full disks and SIGKILL."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys

import pytest

from kbtool.errors import WriteError
from kbtool.io.staged_output import StagedOutput


def _hidden(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_merge_into_an_existing_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with StagedOutput(out) as s:
        s.path("overlays").mkdir()
        (s.path("overlays") / "a.png").write_text("x")
        (s.path("results.json")).write_text("{}")
        assert not (out / "results.json").exists()
    assert sorted(p.name for p in out.rglob("*")) == [
        "a.png",
        "keep.txt",
        "overlays",
        "results.json",
    ]
    assert _hidden(tmp_path) == []


def test_replace_a_folder_keeps_the_umask_mode(tmp_path):
    out = tmp_path / "set"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with StagedOutput(out, replace=True) as s:
        (s.tmp / "new.txt").write_text("new")
    assert [p.name for p in out.iterdir()] == ["new.txt"]
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~_umask()
    assert _hidden(tmp_path) == []


def _umask():
    m = os.umask(0o022)
    os.umask(m)
    return m


def test_an_error_or_full_disk_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError):
        with StagedOutput(out) as s:
            (s.tmp / "half.png").write_text("x")
            raise RuntimeError("boom")
    assert not out.exists() and _hidden(tmp_path) == []
    with pytest.raises(WriteError) as e:
        with StagedOutput(out) as s:
            raise OSError(28, "No space left on device")
    assert e.value.code == "write-failed" and "No space left" in e.value.problem
    assert not out.exists() and _hidden(tmp_path) == []


_CHILD = """
import sys, time
from pathlib import Path
from kbtool.io.staged_output import StagedOutput
with StagedOutput(Path(sys.argv[1]), replace=True) as s:
    (s.tmp / "frame.png").write_text("half")
    print("ready", flush=True)
    time.sleep(60)
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_a_signal_removes_the_temporary_folder(tmp_path, sig):
    out = tmp_path / "set"
    p = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline().strip() == "ready"
    assert len(_hidden(tmp_path)) == 1
    p.send_signal(sig)
    p.communicate(timeout=30)
    assert p.returncode != 0
    assert not out.exists() and _hidden(tmp_path) == []


def test_sigkill_leftovers_are_removed_by_the_next_run(tmp_path):
    out = tmp_path / "set"
    p = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(out)], stdout=subprocess.PIPE, text=True
    )
    assert p.stdout.readline().strip() == "ready"
    p.kill()
    p.wait(timeout=30)
    assert len(_hidden(tmp_path)) == 1  # SIGKILL cannot be caught
    with StagedOutput(tmp_path / "other") as s:
        (s.tmp / "x").write_text("x")
    assert _hidden(tmp_path) == []
