"""Atomic file writes: a temporary file in the target's folder, then a rename.

A reader sees the old file or the new one, never a half-written one; a crash
at any point loses nothing.  Optionally the previous version is kept as a
backup next to the file.

Modes: a replaced file keeps its mode (a hand-written 0644 object file stays
0644); a new file gets the mode ``open()`` would give it (0666 less the
umask).  Temporary files are named ``.<name>.<pid>.<random>.tmp``; one left by
a process that died (SIGKILL, power loss) is removed by the next write into
that folder (:func:`clean_orphans`).
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
import threading
from pathlib import Path

from kbtool.errors import WriteError

TMP_SUFFIX = ".tmp"

_cleaned: set[Path] = set()
_cleaned_guard = threading.Lock()


def current_umask() -> int:
    """The process's umask (read from /proc where possible, without changing it)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # no way to read it without setting it
    os.umask(mask)
    return mask


def new_file_mode() -> int:
    """The mode ``open(path, "w")`` would give a new file: 0666 less the umask."""
    return 0o666 & ~current_umask()


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_orphans(folder: Path) -> list[Path]:
    """Remove temporary files and folders left in ``folder`` by kbtool processes that died.

    Only entries named ``.<name>.<pid>.<random>.tmp`` whose process no longer
    exists are removed (a folder with everything in it).

    Returns:
        The files removed.
    """
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        name = entry.name
        if not (name.startswith(".") and name.endswith(TMP_SUFFIX)):
            continue
        parts = name[: -len(TMP_SUFFIX)].rsplit(".", 2)
        if len(parts) != 3 or not parts[1].isdigit():
            continue
        if int(parts[1]) == os.getpid() or _pid_alive(int(parts[1])):
            continue
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def _clean_once(folder: Path) -> None:
    key = folder.absolute()
    with _cleaned_guard:
        if key in _cleaned:
            return
        _cleaned.add(key)
    clean_orphans(folder)


def _mkstemp(path: Path) -> tuple[int, str]:
    return tempfile.mkstemp(dir=path.parent, prefix=temp_prefix(path), suffix=TMP_SUFFIX)


def temp_prefix(path: Path) -> str:
    """The name prefix of this process's temporary files for ``path``: ``.<name>.<pid>.``."""
    return f".{path.name}.{os.getpid()}."


def make_temp_dir(path: Path) -> Path:
    """A new, empty hidden folder next to ``path`` that :func:`clean_orphans` recognises.

    Orphans of dead processes in that folder are removed first.  The folder
    gets the mode ``mkdir`` would give it (0777 less the umask), so that a
    set renamed into place from it is not private by accident.

    Raises:
        OSError: the parent folder cannot be created or written.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_orphans(path.parent)
    tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(path), suffix=TMP_SUFFIX, dir=path.parent))
    os.chmod(tmp, 0o777 & ~current_umask())  # mkdtemp makes 0700; a folder is made 0777 - umask
    return tmp


def _target_mode(path: Path) -> int:
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return new_file_mode()


def write_bytes_atomic(path: Path, data: bytes, *, backup_suffix: str | None = None) -> None:
    """Replace ``path`` with ``data`` atomically, keeping its mode.

    Args:
        path: the file to write.
        data: its new content.
        backup_suffix: if given and ``path`` exists, its previous content is
            kept at ``path`` + suffix (itself written atomically) first.

    Raises:
        WriteError: the folder cannot be created or written (read-only, full
            disk, ...); ``path`` is unchanged and no temporary file is left.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _clean_once(path.parent)
        mode = _target_mode(path)
        if backup_suffix and path.exists():
            backup = path.with_name(path.name + backup_suffix)
            fd, tmp = _mkstemp(backup)
            os.close(fd)
            try:
                shutil.copyfile(path, tmp)
                os.chmod(tmp, mode)
                os.replace(tmp, backup)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
        fd, tmp = _mkstemp(path)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, mode)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as e:
        raise WriteError(
            f"cannot write '{path.name}': {e.strerror or e}",
            path=path,
            code="write-failed",
            hint="check that the folder exists, is writable and the disk is not full",
        ) from e


def write_text_atomic(path: Path, text: str, *, backup_suffix: str | None = None) -> None:
    """Replace ``path`` with UTF-8 ``text`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"), backup_suffix=backup_suffix)


__all__ = [
    "clean_orphans",
    "current_umask",
    "make_temp_dir",
    "new_file_mode",
    "write_bytes_atomic",
    "write_text_atomic",
]
