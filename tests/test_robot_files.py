"""kbtool.knowledge.robot_files: finding model files, with and without the robots extra."""

from __future__ import annotations

import pytest

from kbtool.errors import InputFileError, MissingExtraError
from kbtool.knowledge.robot_files import RobotFiles, example_robot_data_root, robot_files
from kbtool.knowledge.schema import RobotProfile

from .conftest import ROBOTS, erd_available


def profile(**kw):
    base = {"kind": "robot", "name": "r", "base_link": "base",
            "hands": [{"name": "left", "frame": "h"}],
            "feet": [{"name": "left", "frame": "f", "size": [0.2, 0.1]}]}
    base.update(kw)
    return RobotProfile.model_validate(base)


def test_own_urdf():
    files = robot_files(profile(urdf="kbhumanoid/kbhumanoid.urdf"), ROBOTS / "kbhumanoid.yaml", ROBOTS)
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
    assert files.resolve_uri("package://pkg/meshes/a.stl") == tmp_path / "share" / "meshes" / "a.stl"
    assert files.resolve_uri("meshes/b.stl") == tmp_path / "meshes" / "b.stl"
    with pytest.raises(InputFileError, match="unknown ROS package"):
        files.resolve_uri("package://other/x.stl")
