"""Collision hints that name the profile fix: the limb's joints, nearest the trunk first."""

from __future__ import annotations

from kbtool.planning.collision_hints import limb_joints, profile_fix_hint
from kbtool.planning.robot_model import load_robot_model


def test_a_hand_part_names_the_shoulder_joints_first(humanoid):
    rm = load_robot_model(humanoid)
    joints = limb_joints(rm, "r_hand_link_0")
    assert joints[0].startswith("r_shoulder") and "chest_yaw" not in joints
    hint = profile_fix_hint(rm, "r_hand_link_0")
    assert "kbhumanoid.yaml" in hint and "reference_posture.joints" in hint
    assert "posture_weights" in hint and joints[0] in hint


def test_a_self_collision_names_the_part_on_the_arm(humanoid):
    rm = load_robot_model(humanoid)
    hint = profile_fix_hint(rm, "chest_pitch_link_0", self_collision=True, other="l_elbow_link_0")
    assert "l_elbow_link" in hint and "l_shoulder" in hint and "away from the body" in hint


def test_an_unknown_part_still_points_at_the_reference_posture(humanoid):
    rm = load_robot_model(humanoid)
    assert limb_joints(rm, "nothing_0") == []
    assert "reference posture" in profile_fix_hint(rm, "nothing_0")
