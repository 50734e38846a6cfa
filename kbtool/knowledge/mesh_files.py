"""Reading mesh files (STL, PLY, OBJ, GLB) with caps checked from the header first.

Before trimesh parses anything, the face and vertex counts are read from the
file itself (the STL facet count or binary header, the PLY header, OBJ ``v``
and ``f`` lines, GLB accessors) and refused over
:attr:`~kbtool.io.limits.Limits.max_mesh_faces` /
:attr:`~kbtool.io.limits.Limits.max_mesh_vertices`, so a small file declaring
millions of degenerate faces is refused in milliseconds.  After loading, every
vertex must be finite (trimesh would silently drop NaN vertices) and the mesh
must hold at least one triangle.  One counting function per format, merged in
:data:`HEADER_COUNTS`.
"""

from __future__ import annotations

import io
import json
import re
import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.bounded_read import read_bytes_bounded
from kbtool.io.limits import DEFAULT_LIMITS, Limits

#: (faces, vertices) a file declares, or None where the format does not say.
Counts = tuple[int | None, int | None]


def _stl_counts(data: bytes) -> Counts:
    if data[:5].lower() == b"solid" and b"facet" in data[:1024]:
        return data.count(b"facet"), None  # ASCII: "facet normal" ... "endfacet"
    if len(data) < 84:
        raise ValueError("binary STL shorter than its 84-byte header")
    (n,) = struct.unpack_from("<I", data, 80)
    if 84 + 50 * n != len(data):
        raise ValueError(f"binary STL header declares {n} faces, but the file size disagrees")
    return n, 3 * n


_PLY_ELEMENT = re.compile(rb"^element\s+(\w+)\s+(\d+)\s*$", re.M)


def _ply_counts(data: bytes) -> Counts:
    end = data.find(b"end_header", 0, 65536)
    if not data.startswith(b"ply") or end < 0:
        raise ValueError("PLY file has no 'ply' ... 'end_header' header in its first 64 KiB")
    found = {m.group(1): int(m.group(2)) for m in _PLY_ELEMENT.finditer(data[:end])}
    return found.get(b"face", 0), found.get(b"vertex", 0)


def _obj_counts(data: bytes) -> Counts:
    def lines(tag: bytes) -> int:
        return (
            data.count(b"\n" + tag + b" ")
            + data.count(b"\n" + tag + b"\t")
            + int(data.startswith(tag + b" "))
        )

    return lines(b"f"), lines(b"v")


def _glb_counts(data: bytes) -> Counts:
    if len(data) < 20 or data[:4] != b"glTF":
        raise ValueError("not a binary glTF (GLB) file")
    (length,) = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20 : 20 + length])
    accessors = doc.get("accessors", [])
    faces = verts = 0
    for mesh in doc.get("meshes", []):
        for prim in mesh.get("primitives", []):
            pos = prim.get("attributes", {}).get("POSITION")
            n = int(accessors[pos]["count"]) if isinstance(pos, int) else 0
            verts += n
            idx = prim.get("indices")
            faces += int(accessors[idx]["count"]) // 3 if isinstance(idx, int) else n // 3
    return faces, verts


#: Mesh file ending -> (trimesh's file type, header counting function).
HEADER_COUNTS: dict[str, tuple[str, Callable[[bytes], Counts]]] = {
    ".stl": ("stl", _stl_counts),
    ".ply": ("ply", _ply_counts),
    ".obj": ("obj", _obj_counts),
    ".glb": ("glb", _glb_counts),
}


def mesh_counts(path: Path, data: bytes) -> Counts:
    """The (faces, vertices) a mesh file declares, from its header or lines.

    Raises:
        InputFileError: unsupported format, or a header that cannot be read.
    """
    entry = HEADER_COUNTS.get(path.suffix.lower())
    if entry is None:
        raise InputFileError(
            f"unsupported mesh format '{path.suffix}'",
            path=path,
            code="mesh-load",
            hint=f"use one of {', '.join(sorted(HEADER_COUNTS))}",
        )
    try:
        return entry[1](data)
    except (ValueError, KeyError, IndexError, TypeError, struct.error) as e:
        raise InputFileError(
            f"mesh header cannot be read: {e}",
            path=path,
            code="mesh-load",
            hint="re-export the mesh from your modelling tool",
        ) from e


def _check_counts(path: Path, counts: Counts, limits: Limits) -> None:
    for what, n, cap in (
        ("faces", counts[0], limits.max_mesh_faces),
        ("vertices", counts[1], limits.max_mesh_vertices),
    ):
        if n is not None and n > cap:
            raise FileTooLargeError(
                f"mesh declares {n} {what}, over the cap of {cap}",
                path=path,
                code="too-large",
                hint="decimate the mesh (e.g. to a few hundred thousand faces)",
            )


def load_mesh_file(path: Path, limits: Limits = DEFAULT_LIMITS) -> trimesh.Trimesh:
    """Load one mesh file as a single triangle mesh.

    Args:
        path: the file (``.stl``, ``.ply``, ``.obj``, ``.glb``).
        limits: byte, face and vertex caps.

    Returns:
        The mesh, processed (duplicate vertices merged) as trimesh does.

    Raises:
        InputFileError: missing, not a regular file, of an unsupported format,
            unreadable, with non-finite vertices (``not-finite``) or no
            triangles (``mesh-empty``).
        FileTooLargeError: over the byte cap, or declaring too many faces or
            vertices (checked before parsing).
    """
    if path.suffix.lower() not in HEADER_COUNTS:
        mesh_counts(path, b"")
    data = read_bytes_bounded(path, limits.max_mesh_bytes, what="mesh")
    _check_counts(path, mesh_counts(path, data), limits)
    fmt = HEADER_COUNTS[path.suffix.lower()][0]
    try:
        loaded = trimesh.load(io.BytesIO(data), file_type=fmt, force="mesh", process=False)
    except Exception as e:  # trimesh raises many types for bad files
        raise InputFileError(
            f"mesh cannot be loaded: {type(e).__name__}: {e}",
            path=path,
            code="mesh-load",
            hint="re-export the mesh from your modelling tool",
        ) from e
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise InputFileError(
            "mesh file holds no triangles",
            path=path,
            code="mesh-empty",
            hint="check that the file holds geometry (not only points or lines)",
        )
    _check_counts(path, (len(loaded.faces), len(loaded.vertices)), limits)
    if not np.isfinite(loaded.vertices).all():
        bad = int(np.count_nonzero(~np.isfinite(loaded.vertices).all(axis=1)))
        raise InputFileError(
            f"mesh has {bad} vertices with NaN or infinite coordinates",
            path=path,
            code="not-finite",
            hint="repair or re-export the mesh",
        )
    loaded.process()
    return loaded
