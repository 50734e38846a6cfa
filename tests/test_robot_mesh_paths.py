"""Robot files as users have them: relative mesh paths and package:// in an own URDF."""

from __future__ import annotations

import shutil

import pytest
import trimesh

from kbtool.errors import KbError
from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.robot_model import load_robot_model

from .conftest import ROBOTS

BOX = '<geometry><box size="0.04 0.08 0.03"/></geometry></collision>'


def _robot(tmp_path, collision_uri: str, package_dirs: str = "") -> object:
    """kbhumanoid with its left palm's collision box a mesh at ``collision_uri``."""
    shutil.copytree(ROBOTS / "kbhumanoid" / "cameras", tmp_path / "cameras")
    for folder in (tmp_path / "meshes", tmp_path / "pkgs" / "my_robot" / "meshes"):
        folder.mkdir(parents=True)
        trimesh.creation.box(extents=[0.04, 0.08, 0.03]).export(folder / "palm.stl")
    urdf = (ROBOTS / "kbhumanoid" / "kbhumanoid.urdf").read_text()
    assert BOX in urdf
    mesh = f'<geometry><mesh filename="{collision_uri}"/></geometry></collision>'
    (tmp_path / "robot.urdf").write_text(urdf.replace(BOX, mesh, 1))
    profile = (ROBOTS / "kbhumanoid.yaml").read_text()
    profile = profile.replace("urdf: kbhumanoid/kbhumanoid.urdf", "urdf: robot.urdf" + package_dirs)
    (tmp_path / "robot.yaml").write_text(profile.replace("kbhumanoid/cameras", "cameras"))
    return load_robot(tmp_path / "robot.yaml", allow_outside=True)


@pytest.mark.parametrize(
    ("uri", "dirs"),
    [("meshes/palm.stl", ""), ("package://my_robot/meshes/palm.stl", "\npackage_dirs: [pkgs]")],
)
def test_relative_and_package_meshes_are_found(tmp_path, uri, dirs):
    rm = load_robot_model(_robot(tmp_path, uri, dirs))
    geom = rm.collision_model.geom
    meshes = [o for o in geom.geometryObjects if o.meshPath.endswith("palm.stl")]
    assert len(meshes) == 1 and meshes[0].meshPath.startswith(str(tmp_path))


def test_an_unknown_package_is_a_clear_error_not_a_crash(tmp_path):
    with pytest.raises(KbError) as e:
        _robot(tmp_path, "package://nowhere/meshes/palm.stl")
    assert "unknown ROS package 'nowhere'" in e.value.format()


def test_an_mjcf_robot_is_refused_with_the_conversion_route(tmp_path):
    shutil.copytree(ROBOTS / "kbhumanoid" / "cameras", tmp_path / "cameras")
    (tmp_path / "robot.xml").write_text(
        '<mujoco model="h"><worldbody><body name="b"><geom size="0.1"/></body></worldbody></mujoco>'
    )
    profile = (ROBOTS / "kbhumanoid.yaml").read_text()
    profile = profile.replace("urdf: kbhumanoid/kbhumanoid.urdf", "urdf: robot.xml")
    (tmp_path / "robot.yaml").write_text(profile.replace("kbhumanoid/cameras", "cameras"))
    with pytest.raises(KbError) as e:
        load_robot(tmp_path / "robot.yaml", allow_outside=True)
    assert "MJCF (MuJoCo) model, not a URDF" in e.value.format()
    assert "convert it to a URDF" in e.value.format()
