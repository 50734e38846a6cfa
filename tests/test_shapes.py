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
    open_cylinder,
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


def test_open_cylinder_is_the_vessel_material():
    R, L, wall, bottom = 0.04, 0.1, 0.004, 0.006
    cup = open_cylinder(R, L, wall, bottom, sections=96)
    assert cup.is_watertight and cup.is_winding_consistent
    # a 96-gon's area is 0.07 % short of the circle's
    material = np.pi * (R**2 * L - (R - wall) ** 2 * (L - bottom))
    assert cup.volume == pytest.approx(material, rel=2e-3)
    np.testing.assert_allclose(cup.bounds, [[-R, -R, -L / 2], [R, R, L / 2]], atol=1e-12)
    # the inside faces point into the opening: the inner bottom up, the inner wall at the axis
    c, n = cup.triangles_center, cup.face_normals
    r = np.hypot(c[:, 0], c[:, 1])
    floor = np.isclose(c[:, 2], bottom - L / 2) & (r < R - wall)
    assert floor.any() and np.allclose(n[floor], [0, 0, 1])
    inner = (r < R - wall + 1e-4) & (r > R - 2 * wall) & (np.abs(c[:, 2]) < L / 2 - bottom)
    assert inner.any() and np.all(np.einsum("ij,ij->i", n[inner, :2], c[inner, :2]) < 0)
    # a ray down the axis meets the inner bottom, not a lid
    hit, _, _ = cup.ray.intersects_location([[0, 0, 1.0]], [[0, 0, -1.0]])
    assert hit[:, 2].max() == pytest.approx(bottom - L / 2)


def test_open_cylinder_shape_is_placed_and_checked():
    shape = CylinderShape(
        type="cylinder", radius=0.04, length=0.1, wall=0.004, origin={"xyz": [0, 0, 0.05]}
    )
    assert shape.bottom_thickness == 0.004  # the wall's, unless given
    cup = primitive_mesh(shape)
    np.testing.assert_allclose(cup.bounds, [[-0.04, -0.04, 0.0], [0.04, 0.04, 0.1]], atol=1e-9)
    assert cup.is_watertight
    base = {"type": "cylinder", "radius": 0.04, "length": 0.1}
    with pytest.raises(ValueError, match="thinner than the radius"):
        CylinderShape(**base, wall=0.04)
    with pytest.raises(ValueError, match="thinner than the length"):
        CylinderShape(**base, wall=0.004, bottom=0.1)
    with pytest.raises(ValueError, match="only for an open vessel"):
        CylinderShape(**base, bottom=0.01)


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
