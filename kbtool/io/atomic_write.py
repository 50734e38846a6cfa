"""Atomic file writes: a temporary file in the target's folder, then a rename.

A reader sees the old file or the new one, never a half-written one; a crash
at any point loses nothing.  Optionally the previous version is kept as a
backup next to the file.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from kbtool.errors import WriteError


def write_bytes_atomic(path: Path, data: bytes, *, backup_suffix: str | None = None) -> None:
    """Replace ``path`` with ``data`` atomically.

    Args:
        path: the file to write.
        data: its new content.
        backup_suffix: if given and ``path`` exists, its previous content is
            kept at ``path`` + suffix (itself written atomically) first.

    Raises:
        WriteError: the folder cannot be created or written; ``path`` is unchanged.
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if backup_suffix and path.exists():
            backup = path.with_name(path.name + backup_suffix)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{backup.name}.", suffix=".tmp")
            os.close(fd)
            try:
                shutil.copyfile(path, tmp)
                os.replace(tmp, backup)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as e:
        raise WriteError(
            f"cannot write file: {e.strerror}",
            path=path,
            hint="check that the folder exists and is writable",
        ) from e


def write_text_atomic(path: Path, text: str, *, backup_suffix: str | None = None) -> None:
    """Replace ``path`` with UTF-8 ``text`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"), backup_suffix=backup_suffix)
