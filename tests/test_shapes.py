"""kbtool.knowledge.shapes: shape knowledge to trimesh geometry."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.limits import Limits
from kbtool.knowledge.schema.shape import BoxShape, CylinderShape, MeshShape, SphereShape, UrdfShape
from kbtool.knowledge.shapes import (
    load_mesh_file,
    mesh_shape,
    primitive_mesh,
    urdf_geometry,
)
from kbtool.knowledge.urdf import parse_urdf

from .conftest import KITCHEN


def test_primitives_are_placed_by_origin():
    cyl = primitive_mesh(
        CylinderShape(type="cylinder", radius=0.04, length=0.1, origin={"xyz": [0, 0, 0.05]})
    )
    np.testing.assert_allclose(cyl.bounds, [[-0.04, -0.04, 0.0], [0.04, 0.04, 0.1]], atol=1e-9)
    assert cyl.is_watertight
    box = primitive_mesh(BoxShape(type="box", size=[1, 2, 3]))
    np.testing.assert_allclose(box.extents, [1, 2, 3])
    sph = primitive_mesh(SphereShape(type="sphere", radius=0.5))
    assert abs(sph.volume - 4 / 3 * np.pi * 0.125) < 0.01


def test_mesh_scale_and_origin(tmp_path):
    p = tmp_path / "b.stl"
    trimesh.creation.box(extents=[1, 1, 1]).export(p)
    m = mesh_shape(
        MeshShape(type="mesh", file="b.stl", scale=[0.1, 0.2, 0.3], origin={"xyz": [0, 0, 1]}), p
    )
    np.testing.assert_allclose(m.extents, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(m.bounds[0, 2], 1 - 0.15)


@pytest.mark.parametrize("name", ["kitchen_counter.stl", "tea_bottle.obj", "kettle.ply"])
def test_bundled_meshes_load_watertight(name):
    m = load_mesh_file(KITCHEN / "meshes" / name)
    assert m.is_watertight and m.volume > 0


def test_mesh_errors(tmp_path):
    bad = tmp_path / "x.3ds"
    bad.write_text("")
    with pytest.raises(InputFileError, match="unsupported mesh format"):
        load_mesh_file(bad)
    p = tmp_path / "b.stl"
    trimesh.creation.box().export(p)
    with pytest.raises(FileTooLargeError):
        load_mesh_file(p, Limits(max_mesh_bytes=10))
    garbage = tmp_path / "g.ply"
    garbage.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n"
    )
    with pytest.raises(InputFileError, match="cannot be loaded"):
        load_mesh_file(garbage)
    with pytest.raises(InputFileError, match="header"):
        load_mesh_file(_write(tmp_path / "z.stl", b"\x00" * 10))


def _write(path, data):
    path.write_bytes(data)
    return path


def test_urdf_geometry_follows_configuration():
    info = parse_urdf(KITCHEN / "urdf" / "water_outlet.urdf")
    shape = UrdfShape(type="urdf", file="water_outlet.urdf")
    closed = urdf_geometry(shape, info, lambda f: KITCHEN / "urdf" / f)
    opened = urdf_geometry(shape, info, lambda f: KITCHEN / "urdf" / f, {"lever_joint": 0.7})
    assert set(closed.links) == set(info.links)
    assert opened.bounds()[1, 2] > closed.bounds()[1, 2] + 0.03  # the lever tip rises


def test_glb_meshes_load(tmp_path):
    p = tmp_path / "box.glb"
    p.write_bytes(
        trimesh.Scene(trimesh.creation.box(extents=[0.1, 0.2, 0.3])).export(file_type="glb")
    )
    m = load_mesh_file(p)
    np.testing.assert_allclose(sorted(m.extents), [0.1, 0.2, 0.3], atol=1e-6)
