"""Reading ``.npz`` archives with caps taken from the ``.npy`` headers, before decompressing.

A compressed member of a few megabytes can declare an array of gigabytes
(zeros compress about 1000:1), and ``np.load`` allocates what the header
declares.  :func:`read_npz_bounded` therefore opens each member, reads only
its ``.npy`` header (shape, dtype; at most 10,000 bytes), adds up the bytes
the arrays would take, and refuses the archive with a located
:class:`~kbtool.errors.FileTooLargeError` when the sum exceeds the cap, or
when the archive has too many members, an object dtype (pickles are never
loaded), a member compressed otherwise than numpy writes, or one that is not
an ``.npy`` array.  Only then are the arrays
read.  This module reads; callers check shapes and values.
"""

from __future__ import annotations

import io
import math
import zipfile
import zlib
from pathlib import Path

import numpy as np

from kbtool.errors import FileTooLargeError, InputFileError

#: Members an archive may hold.
MAX_NPZ_MEMBERS = 10_000

#: Compression methods numpy writes (stored, deflated); others are refused unread.
_METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)

#: What zipfile and numpy raise on a damaged archive or header.
_BROKEN = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    OSError,
    ValueError,
    EOFError,
    KeyError,
    TypeError,
    SyntaxError,
    RuntimeError,
    NotImplementedError,
)


def _size(n: int) -> str:
    return f"{n / 1e6:,.0f} MB" if n >= 1_000_000 else f"{n:,} bytes"


def _header(fp: object) -> tuple[tuple[int, ...], np.dtype]:
    fmt = np.lib.format
    version = fmt.read_magic(fp)  # type: ignore[arg-type]
    if version == (1, 0):
        shape, _, dtype = fmt.read_array_header_1_0(fp)  # type: ignore[arg-type]
    elif version in ((2, 0), (3, 0)):
        shape, _, dtype = fmt.read_array_header_2_0(fp)  # type: ignore[arg-type]
    else:
        raise ValueError(f"unsupported .npy version {version}")
    return tuple(int(n) for n in shape), np.dtype(dtype)


def npz_headers(
    data: bytes, path: Path, *, what: str = "archive"
) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """``name -> (shape, dtype)`` of every array in an archive, from the headers only.

    Args:
        data: the archive's bytes.
        path: the file, for messages.
        what: what the archive is, for messages ("particle dump").

    Raises:
        InputFileError: not a zip archive, a member that is not an ``.npy``
            array, an object dtype, or more than :data:`MAX_NPZ_MEMBERS` members.
    """
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            infos = z.infolist()
            if len(infos) > MAX_NPZ_MEMBERS:
                raise InputFileError(
                    f"{len(infos)} arrays in one archive (at most {MAX_NPZ_MEMBERS})", path=path
                )
            out = {}
            for info in infos:
                name = info.filename.removesuffix(".npy")
                if info.compress_type not in _METHODS or info.flag_bits & 0x1:
                    raise InputFileError(
                        "a member compressed or encrypted otherwise than numpy writes",
                        path=path,
                        key=name,
                        hint="numpy writes stored or deflated members (np.savez_compressed)",
                    )
                with z.open(info) as fp:
                    shape, dtype = _header(fp)
                if dtype.hasobject:
                    raise InputFileError(
                        "an array of Python objects (kbtool never loads pickles)",
                        path=path,
                        key=name,
                    )
                out[name] = (shape, dtype)
    except _BROKEN as e:
        raise InputFileError(f"cannot read the {what}: not a .npz archive ({e})", path=path) from e
    return out


def read_npz_bounded(
    data: bytes, path: Path, max_bytes: int, *, what: str = "archive"
) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` archive, refused first if they would take over ``max_bytes``.

    Args:
        data: the archive's bytes (read with a cap on the file size).
        path: the file, for messages.
        max_bytes: the most the decoded arrays may take together [bytes].
        what: what the archive is, for messages ("particle dump").

    Returns:
        name -> array, in archive order.

    Raises:
        FileTooLargeError: the headers declare more than ``max_bytes``.
        InputFileError: unreadable (see :func:`npz_headers`), or a member
            shorter than its header says.
    """
    headers = npz_headers(data, path, what=what)
    total = sum(math.prod(shape) * dtype.itemsize for shape, dtype in headers.values())
    if total > max_bytes:
        big = max(headers, key=lambda k: math.prod(headers[k][0]) * headers[k][1].itemsize)
        shape, dtype = headers[big]
        raise FileTooLargeError(
            f"{what} '{path.name}' declares {_size(total)} of arrays "
            f"('{big}' is {shape} {dtype}); at most {_size(max_bytes)} are read",
            path=path,
            key=big,
            hint="it was not written by kbtool, or with far more particles than it can show",
        )
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            out = {}
            for info in z.infolist():
                with z.open(info) as fp:
                    out[info.filename.removesuffix(".npy")] = np.lib.format.read_array(
                        fp, allow_pickle=False
                    )
    except _BROKEN as e:
        raise InputFileError(f"cannot read the {what}: {e}", path=path) from e
    return out


__all__ = ["MAX_NPZ_MEMBERS", "npz_headers", "read_npz_bounded"]
