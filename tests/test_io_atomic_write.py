"""kbtool.io.atomic_write: replace files atomically, keep modes, clean orphans."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from kbtool.errors import WriteError
from kbtool.io.atomic_write import clean_orphans, new_file_mode, write_text_atomic


def _mode(p):
    return stat.S_IMODE(p.stat().st_mode)


def test_write_and_backup(tmp_path):
    p = tmp_path / "sub" / "f.txt"
    write_text_atomic(p, "one")
    write_text_atomic(p, "two", backup_suffix=".bak")
    assert p.read_text() == "two"
    assert (tmp_path / "sub" / "f.txt.bak").read_text() == "one"
    assert sorted(x.name for x in p.parent.iterdir()) == ["f.txt", "f.txt.bak"]


def test_issue12_item6_modes_are_kept_and_new_files_follow_the_umask(tmp_path):
    p = tmp_path / "cup.yaml"
    p.write_text("a: 1\n")
    p.chmod(0o644)
    write_text_atomic(p, "a: 2\n", backup_suffix=".bak")
    assert _mode(p) == 0o644 and _mode(tmp_path / "cup.yaml.bak") == 0o644
    p.chmod(0o640)
    write_text_atomic(p, "a: 3\n")
    assert _mode(p) == 0o640
    old = os.umask(0o027)
    try:
        assert new_file_mode() == 0o640
        write_text_atomic(tmp_path / "new.yaml", "x")
        assert _mode(tmp_path / "new.yaml") == 0o640
    finally:
        os.umask(old)
    write_text_atomic(tmp_path / "new2.yaml", "x")
    assert _mode(tmp_path / "new2.yaml") == 0o666 & ~old


def test_issue12_item6_orphans_of_dead_processes_are_cleaned(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    orphan = tmp_path / f".state.yaml.{dead}.abc123.tmp"
    orphan.write_text("half")
    mine = tmp_path / f".state.yaml.{os.getpid()}.def456.tmp"
    mine.write_text("in progress")
    other = tmp_path / ".hidden.tmp"
    other.write_text("not ours")
    assert clean_orphans(tmp_path) == [orphan]
    assert mine.exists() and other.exists()
    sub = tmp_path / "fresh"
    sub.mkdir()
    (sub / f".x.yaml.{dead}.zz.tmp").write_text("half")
    write_text_atomic(sub / "x.yaml", "ok")  # the next run cleans the folder it writes to
    assert sorted(x.name for x in sub.iterdir()) == ["x.yaml"]


def test_unwritable_folder_leaves_nothing(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "f.txt").write_text("old")
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as root: permissions are not enforced")
        with pytest.raises(WriteError) as e:
            write_text_atomic(ro / "f.txt", "new")
        assert e.value.code == "write-failed"
        assert (ro / "f.txt").read_text() == "old" and len(list(ro.iterdir())) == 1
    finally:
        ro.chmod(0o700)
