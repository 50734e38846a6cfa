"""Resolving the files a knowledge file refers to, inside the knowledge root.

A reference is a path relative to the file that names it.  It must resolve
(after following symbolic links) inside the knowledge root; absolute paths
and ``..`` escapes are refused unless the caller explicitly allows them.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath, PureWindowsPath

from kbtool.errors import PathEscapeError
from kbtool.io.confine import confine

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
        InputFileError: a symbolic-link loop, a name too long or a NUL byte
            (``code`` says which); nothing outside the root is read or echoed.
    """
    if ref.startswith(("package://", "file://", "http://", "https://")):
        raise PathEscapeError(
            f"'{ref}' is a URL, not a relative path",
            hint="write a path relative to this file, e.g. meshes/cup.stl",
        )
    absolute = PurePosixPath(ref).is_absolute() or PureWindowsPath(ref).is_absolute()
    if absolute and not allow_outside:
        raise PathEscapeError(
            f"absolute path '{ref}' is not allowed",
            hint="write a path relative to this file, or pass --allow-outside",
        )
    try:
        return confine(referrer.parent / ref, Path("/") if allow_outside else root)
    except PathEscapeError:
        raise PathEscapeError(
            f"'{ref}' resolves outside the knowledge root {root}",
            hint="keep referenced files inside the knowledge folder, or pass --allow-outside",
        ) from None
