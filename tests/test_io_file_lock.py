"""kbtool.io.file_lock: exclusive, re-entrant, released on exit, times out cleanly."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from kbtool.errors import WriteError
from kbtool.io.file_lock import file_lock, lock_path


def test_lock_file_sits_next_to_the_target(tmp_path):
    with file_lock(tmp_path / "sub" / "state.yaml") as lock:
        assert lock == lock_path(tmp_path / "sub" / "state.yaml").absolute()
        assert lock.name == ".state.yaml.lock" and lock.exists()


def test_reentrant_in_one_process(tmp_path):
    target = tmp_path / "f"
    with file_lock(target):
        with file_lock(target, timeout=0.1):
            pass
    with file_lock(target, timeout=0.1):  # released after the outer block
        pass


def test_another_process_waits_and_times_out(tmp_path):
    target = tmp_path / "f"
    code = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        from kbtool.io.file_lock import file_lock
        try:
            with file_lock(Path({str(target)!r}), timeout=0.2):
                print("got")
        except Exception as e:
            print(type(e).__name__, e.code)
        """
    )
    with file_lock(target):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "WriteError locked", out.stderr
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "got"


def test_unwritable_folder_is_a_write_error(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        import os

        if os.access(ro, os.W_OK):
            pytest.skip("running as root: permissions are not enforced")
        with pytest.raises(WriteError) as e:
            with file_lock(ro / "f"):
                pass
        assert e.value.code == "lock-failed"
    finally:
        ro.chmod(0o700)


def test_lock_refuses_symlinked_lock_file_outside_root(tmp_path):
    # a knowledge folder (a git checkout can hold links) whose lock file links outside
    # the root made `recognize --update` create the file wherever it pointed
    root, outside = tmp_path / "kb", tmp_path / "outside"
    (root / "state").mkdir(parents=True)
    outside.mkdir()
    lock = lock_path(root / "state" / "world_state.yaml")
    lock.symlink_to(outside / "nologin")
    with pytest.raises(WriteError) as e:
        with file_lock(root / "state" / "world_state.yaml", root=root):
            pass
    assert e.value.code == "lock-symlink" and e.value.path == lock.absolute()
    assert "symbolic link" in str(e.value) and not (outside / "nologin").exists()
    # without a root (the target's own folder) the link is refused just the same
    with pytest.raises(WriteError, match="symbolic link"):
        with file_lock(root / "state" / "world_state.yaml"):
            pass
    assert list(outside.iterdir()) == []


def test_lock_refuses_a_folder_that_leaves_the_root(tmp_path):
    from kbtool.errors import PathEscapeError

    root, outside = tmp_path / "kb", tmp_path / "outside"
    root.mkdir()
    outside.mkdir()
    (root / "objects").symlink_to(outside, target_is_directory=True)
    with pytest.raises(PathEscapeError) as e:
        with file_lock(root / "objects" / "cup.yaml", root=root):
            pass
    assert e.value.path is not None and list(outside.iterdir()) == []


def test_lock_creates_missing_folders_inside_the_root(tmp_path):
    root = tmp_path / "kb"
    root.mkdir()
    with file_lock(root / "state" / "deep" / "w.yaml", root=root) as lock:
        assert lock.is_file() and not lock.is_symlink()


def test_lock_refuses_a_fifo_as_lock_file(tmp_path):
    import os

    os.mkfifo(lock_path(tmp_path / "w.yaml"))
    with pytest.raises(WriteError, match="not a regular file"):
        with file_lock(tmp_path / "w.yaml", root=tmp_path, timeout=0.1):
            pass
