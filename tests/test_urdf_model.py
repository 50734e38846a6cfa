"""The URDF model types and their forward kinematics (kbtool/knowledge/urdf_model.py).

Whole-file FK is compared with yourdfpy in tests/test_urdf.py; here each joint
type's motion and the mimic rule are checked against hand-computed poses.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kbtool.knowledge.urdf_model import UrdfInfo, UrdfJoint, joint_motion


def _origin(t: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = t
    return T


@pytest.mark.parametrize("q", [0.0, 0.3, -1.2, np.pi])
def test_revolute_joint_rotates_about_its_axis_after_the_origin(q: float) -> None:
    j = UrdfJoint(
        "j", "revolute", "a", "b", 1, origin=_origin((1, 0, 0)), axis=np.array([0, 0, 2.0])
    )
    T = joint_motion(j, q)
    np.testing.assert_allclose(T[:3, 3], [1, 0, 0])
    np.testing.assert_allclose(T[:3, :3] @ [1, 0, 0], [np.cos(q), np.sin(q), 0], atol=1e-12)


def test_prismatic_joint_slides_along_its_axis_in_the_joint_frame() -> None:
    origin = _origin((0, 0, 1))
    origin[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 deg about z
    j = UrdfJoint("j", "prismatic", "a", "b", 1, origin=origin, axis=np.array([1.0, 0, 0]))
    np.testing.assert_allclose(joint_motion(j, 0.25)[:3, 3], [0, 0.25, 1], atol=1e-12)


def test_fixed_joint_ignores_the_position() -> None:
    j = UrdfJoint("j", "fixed", "a", "b", 1, origin=_origin((0, 2, 0)))
    np.testing.assert_array_equal(joint_motion(j, 5.0), _origin((0, 2, 0)))


def test_mimic_joint_follows_multiplier_and_offset() -> None:
    x = np.array([1.0, 0, 0])
    info = UrdfInfo(Path("robot.urdf"), "r", links={"a": 1, "b": 2, "c": 3}, root_link="a")
    info.joints["j1"] = UrdfJoint("j1", "prismatic", "a", "b", 4, axis=x)
    info.joints["j2"] = UrdfJoint("j2", "prismatic", "b", "c", 5, axis=x, mimic=("j1", 2.0, 0.1))
    T = info.link_transforms({"j1": 0.2})
    np.testing.assert_allclose(T["b"][:3, 3], [0.2, 0, 0])
    np.testing.assert_allclose(T["c"][:3, 3], [0.2 + 2.0 * 0.2 + 0.1, 0, 0])
    # a configuration value given for the mimic joint itself is ignored
    np.testing.assert_allclose(info.link_transforms({"j1": 0.2, "j2": 9.0})["c"], T["c"])
