"""kbtool.knowledge.robot_files: finding model files, with and without the robots extra."""

from __future__ import annotations

from pathlib import Path

import pytest

from kbtool.errors import InputFileError, MissingExtraError
from kbtool.knowledge.robot_files import RobotFiles, example_robot_data_root, robot_files
from kbtool.knowledge.schema import RobotProfile

from .conftest import ROBOTS, erd_available


def profile(**kw):
    base = {
        "kind": "robot",
        "name": "r",
        "base_link": "base",
        "hands": [{"name": "left", "frame": "h"}],
        "feet": [{"name": "left", "frame": "f", "size": [0.2, 0.1]}],
    }
    base.update(kw)
    return RobotProfile.model_validate(base)


def test_own_urdf():
    files = robot_files(
        profile(urdf="kbhumanoid/kbhumanoid.urdf"), ROBOTS / "kbhumanoid.yaml", ROBOTS
    )
    assert files.urdf == (ROBOTS / "kbhumanoid" / "kbhumanoid.urdf").resolve()
    with pytest.raises(InputFileError):
        robot_files(profile(urdf="nope.urdf"), ROBOTS / "x.yaml", ROBOTS)


def test_missing_extra_names_the_extra(monkeypatch):
    monkeypatch.setattr("sys.path", [])
    with pytest.raises(MissingExtraError) as e:
        example_robot_data_root()
    assert "kbtool[robots]" in e.value.hint and e.value.exit_code == 3


@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_example_robot_data_lookup():
    p = profile(example_robot_data={"name": "talos", "urdf": "talos_data/robots/nope.urdf"})
    with pytest.raises(InputFileError, match="has no"):
        robot_files(p, ROBOTS / "x.yaml", ROBOTS)


def test_package_uri(tmp_path):
    files = RobotFiles(urdf=tmp_path / "r.urdf", packages={"pkg": tmp_path / "share"})
    assert (
        files.resolve_uri("package://pkg/meshes/a.stl") == tmp_path / "share" / "meshes" / "a.stl"
    )
    assert files.resolve_uri("meshes/b.stl") == tmp_path / "meshes" / "b.stl"
    with pytest.raises(InputFileError, match="unknown ROS package"):
        files.resolve_uri("package://other/x.stl")


def test_relative_urdf_mesh_paths_resolve_against_the_urdf_from_any_folder(tmp_path, monkeypatch):
    """A profile's own URDF in urdf/ naming ../meshes/x.stl: validate, the collision
    model and the pictures' meshes all find it, wherever kbtool runs from."""
    import shutil

    import trimesh
    import yaml

    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.knowledge.validate import validate
    from kbtool.planning.robot_model import load_robot_model
    from kbtool.reports.snapshots import robot_meshes

    robots = Path(__file__).resolve().parents[1] / "robots"
    (tmp_path / "urdf").mkdir()
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=[0.16, 0.26, 0.14]).export(tmp_path / "meshes" / "pelvis.stl")
    urdf = (robots / "kbhumanoid" / "kbhumanoid.urdf").read_text()
    urdf = urdf.replace(
        '<box size="0.16 0.26 0.14"/>', '<mesh filename="../meshes/pelvis.stl"/>', 1
    )
    (tmp_path / "urdf" / "robot.urdf").write_text(urdf)
    shutil.copytree(robots / "kbhumanoid" / "cameras", tmp_path / "cameras")
    prof = yaml.safe_load((robots / "kbhumanoid.yaml").read_text())
    prof["urdf"] = "urdf/robot.urdf"
    for c in prof["cameras"]:
        c["calibration"] = c["calibration"].replace("kbhumanoid/", "")
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(prof))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert not validate(tmp_path / "robot.yaml").diagnostics
    rm = load_robot_model(load_robot(tmp_path / "robot.yaml"))
    names = [g.name for g in rm.collision_model.geom.geometryObjects]
    assert any(n.startswith("base_link") for n in names)
    assert len(robot_meshes(rm)["base_link"].faces) == 12  # the STL box
