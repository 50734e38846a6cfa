"""Keeping reads inside a root folder: resolve every link, re-check, open without following.

:func:`confine` resolves a path (all symbolic links, ``..``) and refuses it
unless the result lies inside the resolved root.  :func:`read_confined` then
opens the *resolved* path with ``O_NOFOLLOW``, so a link swapped in between the
check and the open is refused instead of followed.  Symlink loops, names too
long for the file system and NUL bytes become located errors, not tracebacks.
"""

from __future__ import annotations

import os
from pathlib import Path

from kbtool.errors import InputFileError, PathEscapeError
from kbtool.io.bounded_read import os_error, read_bytes_bounded


def confine(path: Path, root: Path, *, what: str = "file") -> Path:
    """``path`` with every symlink resolved, checked to lie inside ``root``.

    Args:
        path: the path (absolute, or relative to the working directory).
        root: the folder it must stay in (itself resolved first).
        what: what the file is, for messages.

    Returns:
        The resolved absolute path (it need not exist).

    Raises:
        PathEscapeError: it resolves outside ``root`` (``path-escape``); the
            error names ``path`` as given, never the outside target's content.
        InputFileError: a symlink loop (``symlink``), a name too long or a NUL
            byte in it (``bad-path``).
    """
    try:
        real_root = Path(os.path.realpath(root, strict=False))
        target = Path(os.path.realpath(path, strict=False))
    except (OSError, ValueError) as e:
        raise os_error(e, Path(path), what) from e
    # realpath(strict=False) stops at a loop without saying so: stat tells
    try:
        os.stat(target)
    except FileNotFoundError:
        pass
    except (OSError, ValueError) as e:
        raise os_error(e, Path(path), what) from e
    if not target.is_relative_to(real_root):
        raise PathEscapeError(
            f"{what} '{Path(path).name}' resolves outside {root}",
            path=path,
            code="path-escape",
            hint="keep the file inside the folder (a symbolic link may not leave it)",
        )
    return target


def read_confined(path: Path, root: Path, max_bytes: int, *, what: str = "file") -> bytes:
    """The bytes of a regular file that resolves inside ``root``, size-capped.

    Raises:
        PathEscapeError: it resolves outside ``root``.
        InputFileError: missing, not a regular file, a link swapped in after
            the check, unreadable.
        FileTooLargeError: over ``max_bytes``.
    """
    target = confine(path, root, what=what)
    try:
        return read_bytes_bounded(target, max_bytes, follow_symlinks=False, what=what)
    except InputFileError as e:
        e.path = Path(path)  # report the path as the user wrote it (str(e) follows)
        raise


__all__ = ["confine", "read_confined"]
