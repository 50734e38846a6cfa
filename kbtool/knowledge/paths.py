"""Resolving the files a knowledge file refers to, inside the knowledge root.

A reference is a path relative to the file that names it.  It must resolve
(after following symbolic links) inside the knowledge root; absolute paths
and ``..`` escapes are refused unless the caller explicitly allows them.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path, PurePosixPath, PureWindowsPath

from kbtool.errors import FileTooLargeError, InputFileError, PathEscapeError

#: The longest file or folder name most file systems accept, in bytes.
MAX_NAME_BYTES = 255

#: Files whose presence marks a knowledge root when validating a single file.
ROOT_MARKERS = ("environment.yaml",)


def find_root(path: Path) -> Path:
    """The knowledge root for ``path``.

    A directory is its own root.  For a file, the nearest ancestor directory
    holding an ``environment.yaml`` is the root; failing that, the file's own
    directory.
    """
    path = path.resolve()
    if path.is_dir():
        return path
    for parent in path.parents:
        if any((parent / m).is_file() for m in ROOT_MARKERS):
            return parent
        if parent == parent.parent:
            break
    return path.parent


def resolve_reference(
    ref: str,
    referrer: Path,
    root: Path,
    *,
    allow_outside: bool = False,
) -> Path:
    """Resolve ``ref``, written in ``referrer``, to a path inside ``root``.

    Args:
        ref: the path as written (POSIX separators).
        referrer: the knowledge file that names it.
        root: the knowledge root.
        allow_outside: accept absolute paths and paths outside ``root``.

    Returns:
        The resolved absolute path (it may not exist).

    Raises:
        PathEscapeError: ``ref`` is absolute, or resolves outside ``root``.
    """
    if ref.startswith(("package://", "file://", "http://", "https://")):
        raise PathEscapeError(
            f"'{ref}' is a URL, not a relative path",
            hint="write a path relative to this file, e.g. meshes/cup.stl",
        )
    check_reference_text(ref)
    absolute = PurePosixPath(ref).is_absolute() or PureWindowsPath(ref).is_absolute()
    if absolute and not allow_outside:
        raise PathEscapeError(
            f"absolute path '{ref}' is not allowed",
            hint="write a path relative to this file, or pass --allow-outside",
        )
    target = safe_resolve(referrer.parent / ref, shown=ref)
    if not allow_outside and not is_inside(target, root):
        raise PathEscapeError(
            f"'{ref}' resolves outside the knowledge root {root}",
            hint="keep referenced files inside the knowledge folder, or pass --allow-outside",
        )
    return target


def check_reference_text(ref: str) -> None:
    """Refuse a written path that no file system can hold.

    Raises:
        PathEscapeError: ``ref`` holds a NUL byte or a name longer than 255 bytes.
    """
    if "\0" in ref:
        raise PathEscapeError(
            "the path holds a NUL byte", hint="remove the \\0 character from the path"
        )
    for part in PurePosixPath(ref).parts:
        if len(part.encode("utf-8", "surrogateescape")) > MAX_NAME_BYTES:
            raise PathEscapeError(
                f"a name in the path is {len(part)} characters long, over {MAX_NAME_BYTES} bytes",
                hint="shorten the file or folder name",
            )


def safe_resolve(path: Path, shown: str = "") -> Path:
    """``path.resolve()``, with symbolic-link loops and bad names as :class:`PathEscapeError`."""
    try:
        return path.resolve()
    except (RuntimeError, OSError, ValueError) as e:
        what = "a symbolic link loop" if isinstance(e, RuntimeError) or (
            isinstance(e, OSError) and e.errno == errno.ELOOP
        ) else "an invalid path"
        raise PathEscapeError(
            f"'{shown or path.name}' is {what}", hint="fix or remove the symbolic link"
        ) from e


def is_inside(path: Path, root: Path) -> bool:
    """Whether the resolved ``path`` lies in the resolved ``root``."""
    try:
        path.relative_to(root.resolve())
    except ValueError:
        return False
    return True


def not_a_file(path: Path, what: str, shown: str) -> str | None:
    """Why ``path`` cannot be read as a regular file, or None if it can.

    A FIFO, a device or a folder is named as such instead of "does not exist".
    """
    try:
        st = path.stat()
    except FileNotFoundError:
        return f"{what} '{shown}' does not exist"
    except OSError as e:
        return f"{what} '{shown}' cannot be opened: {e.strerror}"
    if stat.S_ISREG(st.st_mode):
        return None
    return f"{what} '{shown}' is {_file_type(st.st_mode)}, not a regular file"


def _file_type(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


def read_bounded(path: Path, cap: int, what: str) -> bytes:
    """The bytes of a regular file of at most ``cap`` bytes.

    The file is opened without following a final symbolic link and without
    blocking, its type and size are checked on the open descriptor (so a FIFO,
    a device or a file over the cap is refused before anything is read), and
    at most ``cap + 1`` bytes are read (a file growing meanwhile is refused too).

    Raises:
        InputFileError: missing, not a regular file, or unreadable.
        FileTooLargeError: larger than ``cap``.
    """
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    real = safe_resolve(path)
    try:
        fd = os.open(real, flags)
    except FileNotFoundError as e:
        raise InputFileError(f"{what} '{path.name}' does not exist", path=path) from e
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise PathEscapeError(
                f"{what} '{path.name}' is a symbolic link; give the file it points to",
                path=path,
            ) from e
        problem = not_a_file(path, what, path.name) or f"cannot read {what}: {e.strerror}"
        raise InputFileError(problem, path=path) from e
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise InputFileError(
                f"{what} '{path.name}' is {_file_type(st.st_mode)}, not a regular file",
                path=path,
                hint="give a regular file",
            )
        _refuse_size(path, st.st_size, cap, what)
        try:
            data = fh.read(cap + 1)
        except OSError as e:
            raise InputFileError(f"cannot read {what}: {e.strerror}", path=path) from e
    _refuse_size(path, len(data), cap, what)
    return data


def _refuse_size(path: Path, size: int, cap: int, what: str) -> None:
    if size > cap:
        raise FileTooLargeError(
            f"{what} is {size} bytes, over the {cap}-byte cap",
            path=path,
            hint="simplify or split it, or raise the cap in Limits",
        )


def check_size(path: Path, cap: int, what: str) -> int:
    """The size of ``path`` in bytes, refusing files over ``cap``.

    Raises:
        InputFileError: the file is missing or unreadable.
        FileTooLargeError: it is larger than ``cap``.
    """
    try:
        size = path.stat().st_size
    except FileNotFoundError as e:
        raise InputFileError(f"{what} '{path.name}' does not exist", path=path) from e
    except OSError as e:
        raise InputFileError(f"cannot read {what}: {e.strerror}", path=path) from e
    if size > cap:
        raise FileTooLargeError(
            f"{what} is {size} bytes, over the {cap}-byte cap",
            path=path,
            hint="simplify or decimate it, or raise the cap in Limits",
        )
    return size
