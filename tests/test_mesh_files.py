"""kbtool.knowledge.mesh_files: header counts before parsing, finite vertices, triangles."""

from __future__ import annotations

import struct

import numpy as np
import pytest
import trimesh

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.limits import Limits
from kbtool.knowledge.mesh_files import load_mesh_file, mesh_counts

from .conftest import KITCHEN


def _box(tmp_path, ext):
    p = tmp_path / f"box.{ext}"
    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    if ext == "glb":
        p.write_bytes(trimesh.Scene(box).export(file_type="glb"))
    else:
        box.export(p)
    return p


@pytest.mark.parametrize("ext", ["stl", "ply", "obj", "glb"])
def test_header_counts_match_trimesh(tmp_path, ext):
    """The header counts against trimesh's own load (the slow reference)."""
    p = _box(tmp_path, ext)
    faces, verts = mesh_counts(p, p.read_bytes())
    ref = trimesh.load(p, force="mesh", process=False)
    assert faces == len(ref.faces)
    if verts is not None and ext != "stl":
        assert verts == len(ref.vertices)


@pytest.mark.parametrize("name", ["kitchen_counter.stl", "tea_bottle.obj", "kettle.ply"])
def test_bundled_meshes_header_counts(name):
    p = KITCHEN / "meshes" / name
    faces, _ = mesh_counts(p, p.read_bytes())
    assert faces == len(trimesh.load(p, force="mesh", process=False).faces)


def test_mesh_17m_degenerate_faces_refused_from_header(tmp_path):
    """Item 4: a mesh under the 128 MiB cap with 17 M degenerate faces took 4.8 GB and 34 s.

    A binary PLY whose header declares 17 M faces is refused from the header
    alone; an OBJ of degenerate faces over the face cap likewise, before trimesh parses it.
    """
    ply = tmp_path / "deg.ply"
    header = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
        "property float x\nproperty float y\nproperty float z\n"
        "element face 17000000\nproperty list uchar int vertex_indices\nend_header\n"
    )
    ply.write_bytes(header.encode() + struct.pack("<9f", *range(9)) + b"\x03" + b"\0" * 12)
    with pytest.raises(FileTooLargeError, match="17000000 faces") as e:
        load_mesh_file(ply)
    assert e.value.code == "too-large"
    obj = tmp_path / "deg.obj"
    obj.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 1 1\n" * 5000)
    with pytest.raises(FileTooLargeError, match="5000 faces"):
        load_mesh_file(obj, Limits(max_mesh_faces=4000))
    stl = tmp_path / "deg.stl"
    stl.write_bytes(b"\0" * 80 + struct.pack("<I", 10**6) + b"\0" * 50)
    with pytest.raises(InputFileError, match="size disagrees"):
        load_mesh_file(stl)


def test_stl_nan_vertices_refused(tmp_path):
    """Item 10: NaN STL vertices were accepted (recognize, plan and render ran on them)."""
    p = tmp_path / "nan.stl"
    p.write_text(
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
        "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n"
    )
    with pytest.raises(InputFileError, match="NaN or infinite") as e:
        load_mesh_file(p)
    assert e.value.code == "not-finite"


def test_mesh_without_triangles_refused(tmp_path):
    p = tmp_path / "points.ply"
    p.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    )
    with pytest.raises(InputFileError, match="no triangles") as e:
        load_mesh_file(p)
    assert e.value.code == "mesh-empty"


def test_fifo_mesh_is_named(tmp_path):
    import os

    p = tmp_path / "pipe.stl"
    os.mkfifo(p)
    with pytest.raises(InputFileError, match="FIFO"):
        load_mesh_file(p)


def test_loaded_mesh_is_processed_like_before(tmp_path):
    p = _box(tmp_path, "stl")
    m = load_mesh_file(p)
    assert len(m.vertices) == 8 and m.is_watertight
    np.testing.assert_allclose(sorted(m.extents), [0.1, 0.2, 0.3])
