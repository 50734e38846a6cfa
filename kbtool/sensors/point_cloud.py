"""Reading range scans stored as PLY point clouds (vertices only; faces are ignored).

A scan is a list of 3D points (and, when the file has them, normals) in the
scanner's frame.  The header is parsed first and the declared vertex count
checked against :attr:`~kbtool.io.limits.Limits.max_mesh_vertices` before any
data is read; the file itself goes through
:func:`~kbtool.io.bounded_read.read_bytes_bounded` under
:attr:`~kbtool.io.limits.Limits.max_mesh_bytes`.  ASCII and binary
(little- and big-endian) files are read; in a binary file the vertex element
must come first (the usual layout), since the size of a list element before
it is unknown.  Coordinates are multiplied by ``scale`` (``0.001`` for
scans in millimetres) so the result is in metres.  This module reads; it
does not recognise (see :mod:`kbtool.vision.cloud_recognition`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.errors import InputFileError, UsageError
from kbtool.io.bounded_read import read_bytes_bounded, too_large
from kbtool.io.limits import DEFAULT_LIMITS, Limits

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_END = re.compile(rb"end_header[ \t]*\r?\n")
#: The header is looked for in the first this many bytes.
MAX_HEADER = 65_536


@dataclass
class PointCloud:
    """A range scan.

    Attributes:
        points: (N, 3) float64 points, scanner frame [m].
        normals: (N, 3) float64 normals as stored (not necessarily unit), or None.
    """

    points: np.ndarray
    normals: np.ndarray | None


def _bad(path: Path, problem: str, line: int | None = None, hint: str = "") -> InputFileError:
    return InputFileError(problem, path=path, line=line, code="bad-ply", hint=hint)


def _header(path: Path, data: bytes) -> tuple[str, int, list[tuple[str, str]], bool, int]:
    """Format, vertex count, vertex properties, vertex-first flag and data offset."""
    m = _END.search(data, 0, MAX_HEADER)
    if not data.startswith(b"ply") or m is None:
        raise _bad(path, "not a PLY file (no 'ply' ... 'end_header' header)")
    try:
        lines = data[: m.start()].decode("ascii").splitlines()
    except UnicodeDecodeError as e:
        raise _bad(path, "the PLY header is not ASCII") from e
    fmt, count, props, first, current = "", -1, [], True, None
    for i, raw in enumerate(lines[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) >= 2:
            if words[1] not in _FORMATS:
                raise _bad(path, f"unknown PLY format '{words[1]}'", i)
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            current = words[1]
            if current == "vertex":
                if not words[2].isdigit():
                    raise _bad(path, f"vertex count '{words[2]}' is not a count", i)
                count = int(words[2])
            elif count < 0:
                first = False
        elif words[0] == "property" and current == "vertex":
            if len(words) != 3 or words[1] not in _TYPES:
                raise _bad(path, f"vertex property '{raw.strip()}' is not a scalar", i)
            props.append((words[2], _TYPES[words[1]]))
        elif words[0] not in ("property",):
            raise _bad(path, f"unexpected PLY header line '{raw.strip()[:40]}'", i)
    if not fmt:
        raise _bad(path, "the PLY header has no format line")
    names = [n for n, _ in props]
    if count < 0 or not all(a in names for a in "xyz"):
        raise _bad(path, "the PLY file has no vertex element with x, y, z")
    if len(set(names)) != len(names):
        raise _bad(path, "a vertex property is declared twice")
    return fmt, count, props, first, m.end()


def read_point_cloud(path: Path, scale: float = 1.0, limits: Limits = DEFAULT_LIMITS) -> PointCloud:
    """Read a PLY scan's vertices.

    Args:
        path: the ``.ply`` file.
        scale: factor to metres (0.001 for millimetres).
        limits: byte and vertex caps.

    Raises:
        InputFileError: not a readable PLY point cloud, truncated, or with
            non-finite coordinates (``not-finite``).
        FileTooLargeError: over the byte cap or declaring too many vertices.
        UsageError: ``scale`` is not a positive finite number.
    """
    if not (np.isfinite(scale) and scale > 0):
        raise UsageError(f"scale must be a positive number, not {scale}", key="scale")
    data = read_bytes_bounded(path, limits.max_mesh_bytes, what="point cloud")
    fmt, count, props, first, start = _header(path, data)
    if count > limits.max_mesh_vertices:
        raise too_large(path, count, limits.max_mesh_vertices, "point cloud (vertices)")
    if count == 0:
        raise _bad(path, "the PLY file declares no vertices")
    names = [n for n, _ in props]
    if fmt == "ascii":
        rows = data[start:].split(b"\n", count)[:count]
        try:
            table = np.array([r.split()[: len(props)] for r in rows], dtype=np.float64)
        except ValueError as e:
            raise _bad(path, f"vertex data is not {len(props)} numbers per line") from e
        if table.shape != (count, len(props)):
            raise _bad(path, f"the file holds fewer than {count} complete vertex lines")
        cols = {n: table[:, i] for i, n in enumerate(names)}
    else:
        if not first:
            raise _bad(path, "in a binary PLY the vertex element must come first")
        dtype = np.dtype([(n, _FORMATS[fmt] + t) for n, t in props])
        if len(data) - start < count * dtype.itemsize:
            raise _bad(path, f"the file is too short for {count} vertices (truncated?)")
        rec = np.frombuffer(data, dtype=dtype, count=count, offset=start)
        cols = {n: rec[n].astype(np.float64) for n in names}
    pts = np.column_stack([cols["x"], cols["y"], cols["z"]]) * scale
    if not np.isfinite(pts).all():
        bad = int(np.count_nonzero(~np.isfinite(pts).all(axis=1)))
        raise InputFileError(
            f"{bad} points have NaN or infinite coordinates", path=path, code="not-finite"
        )
    normals = None
    if all(n in cols for n in ("nx", "ny", "nz")):
        normals = np.column_stack([cols["nx"], cols["ny"], cols["nz"]])
    return PointCloud(pts, normals)


__all__ = ["PointCloud", "read_point_cloud"]
