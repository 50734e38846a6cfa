"""Reading files safely: only regular files, size checked before reading, bounded reads.

Every input file goes through :func:`open_regular` (or the helpers built on it):

- the file is opened with ``O_NONBLOCK`` (a FIFO never hangs the open) and,
  when asked, ``O_NOFOLLOW`` (a symlink as the last component is refused);
- ``fstat`` on the open descriptor decides: a folder, FIFO, socket or device
  is refused with a message that says what it is (never "does not exist");
- the size is compared with the cap *before* reading, and at most cap + 1
  bytes are read, so a file that grows while read is refused too;
- OS errors (missing, permission, a symlink loop, a name too long, a NUL
  byte in the path) become :class:`~kbtool.errors.InputFileError` with a code.

This module reads; it does not parse.  Root confinement is in
:mod:`kbtool.io.confine`.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import BinaryIO

from kbtool.errors import FileTooLargeError, InputFileError

_KINDS = (
    (stat.S_ISDIR, "a folder", "not-a-file"),
    (stat.S_ISFIFO, "a FIFO (named pipe)", "not-a-regular-file"),
    (stat.S_ISCHR, "a character device", "not-a-regular-file"),
    (stat.S_ISBLK, "a block device", "not-a-regular-file"),
    (stat.S_ISSOCK, "a socket", "not-a-regular-file"),
)


def _kind_error(path: Path, mode: int, what: str) -> InputFileError | None:
    for test, kind, code in _KINDS:
        if test(mode):
            return InputFileError(
                f"{what} '{path.name}' is {kind}, not a regular file",
                path=path,
                code=code,
                hint=f"give the path of the {what} itself",
            )
    if not stat.S_ISREG(mode):
        return InputFileError(
            f"{what} '{path.name}' is not a regular file",
            path=path,
            code="not-a-regular-file",
            hint=f"give the path of the {what} itself",
        )
    return None


def os_error(e: OSError | ValueError, path: Path, what: str = "file") -> InputFileError:
    """The located :class:`InputFileError` for an OS error met while opening or reading.

    Args:
        e: the error (``ValueError`` for a NUL byte in the path).
        path: the file concerned.
        what: what the file is, for the message ("calibration file").

    Returns:
        The error to raise (``raise os_error(e, path) from e``).
    """
    name = path.name or str(path)
    if isinstance(e, ValueError):
        return InputFileError(
            f"{what} path contains a NUL byte", path=path, code="bad-path", hint="fix the path"
        )
    table = {
        errno.ENOENT: (f"{what} '{name}' does not exist", "missing-file", "check the path"),
        errno.ENOTDIR: (
            f"a component of the path to {what} '{name}' is not a folder",
            "missing-file",
            "check the path",
        ),
        errno.EACCES: (f"no permission to read {what} '{name}'", "permission", "check its mode"),
        errno.EPERM: (f"no permission to read {what} '{name}'", "permission", "check its mode"),
        errno.ELOOP: (
            f"{what} '{name}' is a symbolic link that is refused or loops",
            "symlink",
            "point at the real file, or remove the link loop",
        ),
        errno.ENAMETOOLONG: (
            f"the path of {what} '{name[:40]}...' is too long for the file system",
            "bad-path",
            "shorten the file or folder names",
        ),
        errno.EISDIR: (f"{what} '{name}' is a folder, not a file", "not-a-file", "give a file"),
    }
    problem, code, hint = table.get(
        (e.errno or -1) if isinstance(e, OSError) else -1,
        (f"cannot read {what} '{name}': {getattr(e, 'strerror', e)}", "unreadable", ""),
    )
    return InputFileError(problem, path=path, code=code, hint=hint)


def check_regular_file(path: Path, what: str = "file") -> os.stat_result:
    """Stat ``path`` (following symlinks) and refuse anything but a regular file.

    Args:
        path: the file.
        what: what it is, for messages.

    Returns:
        Its ``stat`` result.

    Raises:
        InputFileError: missing (``missing-file``), a folder (``not-a-file``),
            a FIFO, socket or device (``not-a-regular-file``), or unreadable.
    """
    try:
        st = os.stat(path)
    except (OSError, ValueError) as e:
        raise os_error(e, path, what) from e
    err = _kind_error(path, st.st_mode, what)
    if err is not None:
        raise err
    return st


def open_regular(
    path: Path, *, max_bytes: int | None = None, follow_symlinks: bool = True, what: str = "file"
) -> BinaryIO:
    """Open a regular file for binary reading, after checking its kind and size.

    Args:
        path: the file.
        max_bytes: refuse a file larger than this (checked on the open
            descriptor, before anything is read); ``None`` for no cap.
        follow_symlinks: ``False`` opens with ``O_NOFOLLOW``: a symlink as the
            last path component is refused (``symlink``).
        what: what the file is, for messages.

    Returns:
        An open binary file positioned at the start (the caller closes it).

    Raises:
        InputFileError: missing, not a regular file, a refused symlink, unreadable.
        FileTooLargeError: larger than ``max_bytes`` (``too-large``).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if not follow_symlinks:
        flags |= os.O_NOFOLLOW
    try:
        fd = os.open(path, flags)
    except (OSError, ValueError) as e:
        raise os_error(e, path, what) from e
    try:
        st = os.fstat(fd)
        err = _kind_error(path, st.st_mode, what)
        if err is not None:
            raise err
        if max_bytes is not None and st.st_size > max_bytes:
            raise too_large(path, st.st_size, max_bytes, what)
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def too_large(path: Path, size: int, cap: int, what: str = "file") -> FileTooLargeError:
    """The error for a file over its size cap."""
    return FileTooLargeError(
        f"{what} '{path.name}' is {size} bytes, over the {cap}-byte cap",
        path=path,
        code="too-large",
        expected=f"<= {cap} bytes",
        hint="is it the right file? the caps are in kbtool.io.limits.Limits",
    )


def read_bytes_bounded(
    path: Path, max_bytes: int, *, follow_symlinks: bool = True, what: str = "file"
) -> bytes:
    """The content of a regular file of at most ``max_bytes`` bytes.

    The size is checked before reading and at most ``max_bytes + 1`` bytes are
    read, so neither a large file nor one that grows meanwhile is loaded.

    Raises:
        InputFileError: as :func:`open_regular`.
        FileTooLargeError: over ``max_bytes``.
    """
    with open_regular(path, max_bytes=max_bytes, follow_symlinks=follow_symlinks, what=what) as fh:
        try:
            # ask for the file's size (+1 to see growth), not the cap: read(n)
            # allocates n bytes up front, 256 MB for a 14 MB file under a 256 MB cap
            limit = max_bytes + 1
            first = min(os.fstat(fh.fileno()).st_size + 1, limit)
            data = fh.read(first)
            if len(data) == first < limit:  # it grew while read: the rest, up to the cap
                data += fh.read(limit - first)
        except OSError as e:
            raise os_error(e, path, what) from e
    if len(data) > max_bytes:
        raise too_large(path, len(data), max_bytes, what)
    return data


def decode_utf8(data: bytes, path: Path, what: str = "file") -> str:
    """Decode UTF-8, locating a bad byte by line and column.

    Raises:
        InputFileError: not UTF-8 (``encoding``), with the line and column of
            the first bad byte.
    """
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        head = data[: e.start]
        line = head.count(b"\n") + 1
        column = e.start - (head.rfind(b"\n") + 1) + 1
        raise InputFileError(
            f"{what} is not UTF-8 text (byte 0x{data[e.start]:02x})",
            path=path,
            line=line,
            column=column,
            code="encoding",
            hint="save the file as UTF-8",
        ) from e


def read_text_bounded(
    path: Path, max_bytes: int, *, follow_symlinks: bool = True, what: str = "file"
) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes`` bytes.

    A leading byte-order mark is dropped.

    Raises:
        InputFileError: as :func:`open_regular`, or not UTF-8 (located).
        FileTooLargeError: over ``max_bytes``.
    """
    data = read_bytes_bounded(path, max_bytes, follow_symlinks=follow_symlinks, what=what)
    text = decode_utf8(data, path, what)
    return text[1:] if text.startswith("\ufeff") else text


__all__ = [
    "check_regular_file",
    "decode_utf8",
    "open_regular",
    "os_error",
    "read_bytes_bounded",
    "read_text_bounded",
    "too_large",
]
