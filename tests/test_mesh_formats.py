"""Mesh formats: Collada (.dae) read through pycollada, like STL and OBJ."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.knowledge.mesh_formats import MESH_FORMATS, missing_format_extra
from kbtool.knowledge.shapes import load_mesh_file

from .conftest import erd_available


def test_collada_is_a_known_format_and_its_package_is_installed():
    assert MESH_FORMATS[".dae"] == "dae"
    assert missing_format_extra(".dae") == ""
    assert missing_format_extra(".stl") == ""


def test_a_collada_box_written_by_trimesh_loads_with_its_size(tmp_path):
    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    path = tmp_path / "box.dae"
    path.write_bytes(trimesh.exchange.dae.export_collada(box))
    mesh = load_mesh_file(path)
    np.testing.assert_allclose(mesh.extents, [0.1, 0.2, 0.3], atol=1e-6)


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_a_real_robot_collada_mesh_loads():
    from kbtool.knowledge.robot_files import example_robot_data_root

    path = example_robot_data_root() / "robots/romeo_description/meshes/V1/collision/HeadRoll.dae"
    mesh = load_mesh_file(path)
    assert len(mesh.faces) > 100 and 0.1 < max(mesh.extents) < 0.5  # a head, in metres
