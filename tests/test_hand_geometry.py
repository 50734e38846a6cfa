"""kbtool.knowledge.hand_geometry and validate's grasp-frame check: where a hand's pads are."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from kbtool.knowledge.hand_geometry import (
    derived_grasp_offset,
    grasp_frame_problem,
    gripper_joints,
    hand_links,
    hand_pads,
)
from kbtool.knowledge.robot_loading import load_robot
from kbtool.knowledge.urdf import parse_urdf
from kbtool.knowledge.validate import validate

from .conftest import ROBOTS, erd_available


@pytest.fixture(scope="module")
def kb_hand():
    """kbhumanoid's right hand (a parallel jaw: two fingers sliding along the hand's y)."""
    robot = load_robot(ROBOTS / "kbhumanoid.yaml")
    info = parse_urdf(robot.files.urdf)
    hand = next(h for h in robot.profile.hands if h.name == "right")
    return hand, hand_pads(hand, info, robot.files, robot.reference_joints()), info


def test_the_pads_split_into_the_two_jaws_along_the_closing_axis(kb_hand):
    hand, pads, info = kb_hand
    assert set(pads.pads) == {"r_finger_link", "r_finger2_link"}
    assert sorted(pads.sides.values()) == [-1, 1]
    assert abs(pads.axis[1]) == pytest.approx(1.0, abs=1e-6)  # the hand frame's y
    # the side that closes along +axis starts on the -axis side
    a, b = pads.side_points(-1), pads.side_points(1)
    assert (a @ pads.axis).mean() < (b @ pads.axis).mean() and not pads.swapped()
    # the palm: the hand's other links, from the wrist's rigid body down
    assert "r_hand_link" in hand_links(info, hand.frame) and len(pads.palm)


def test_the_derived_grasp_frame_is_the_profile_s(kb_hand):
    hand, pads, _ = kb_hand
    T = derived_grasp_offset(pads)
    declared = hand.grasp_offset.matrix()
    # the same approach (+x) and closing (+-y) axes, the origin between the jaws, at the palm
    assert T[:3, 0] @ declared[:3, 0] == pytest.approx(1.0, abs=1e-6)
    assert abs(T[:3, 1] @ declared[:3, 1]) == pytest.approx(1.0, abs=1e-6)
    assert np.linalg.norm(T[:3, 3] - declared[:3, 3]) < 0.045
    assert grasp_frame_problem(pads, T) is None and grasp_frame_problem(pads, declared) is None


def test_a_grasp_frame_off_the_pads_is_a_problem(kb_hand):
    _, pads, _ = kb_hand
    T = derived_grasp_offset(pads)
    turned = T.copy()
    turned[:3, :3] = T[:3, :3] @ np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # 90 deg about x
    assert "from the fingers' closing axis" in grasp_frame_problem(pads, turned)
    aside = T.copy()
    aside[:3, 3] += 0.2 * T[:3, 1]  # 20 cm along the closing axis: both jaws on one side
    assert "not between the fingers" in grasp_frame_problem(pads, aside)
    beyond = T.copy()
    beyond[:3, 3] += 0.3 * T[:3, 0]  # 30 cm out along the approach
    assert "beyond the fingertips" in grasp_frame_problem(pads, beyond)


def test_gripper_followers_move_linearly(kb_hand):
    hand, _, info = kb_hand
    g = hand.gripper.model_copy(update={"follow": {"r_elbow": (0.0, 1.0)}})
    joints = gripper_joints(hand.model_copy(update={"gripper": g}), info, g.closed)
    assert joints == {g.joint: g.closed, "r_elbow": pytest.approx(1.0)}
    half = 0.5 * (g.open + g.closed)
    assert gripper_joints(hand.model_copy(update={"gripper": g}), info, half)[
        "r_elbow"
    ] == pytest.approx(0.5)


def test_the_planner_moves_the_followers_with_the_gripper(humanoid):
    from dataclasses import replace

    from kbtool.planning.robot_model import load_robot_model

    hands = []
    for h in humanoid.profile.hands:
        follow = {f"{h.name[0]}_wrist_roll": (0.0, -0.4)}
        hands.append(
            h.model_copy(update={"gripper": h.gripper.model_copy(update={"follow": follow})})
        )
    rm = load_robot_model(
        replace(humanoid, profile=humanoid.profile.model_copy(update={"hands": hands}))
    )
    g = hands[1].gripper
    q = rm.full_configuration(rm.q_ref, {g.joint: g.closed})
    j = rm.full.getJointId("r_wrist_roll")
    assert q[rm.full.joints[j].idx_q] == pytest.approx(-0.4)


def _profile_copy(tmp_path, old: str, new: str):
    shutil.copytree(ROBOTS / "kbhumanoid", tmp_path / "kbhumanoid")
    text = (ROBOTS / "kbhumanoid.yaml").read_text()
    assert old in text
    path = tmp_path / "kbhumanoid.yaml"
    path.write_text(text.replace(old, new, 1))
    return path, text.replace(old, new, 1)


def test_validate_names_a_grasp_frame_in_the_palm_with_the_derived_one(tmp_path):
    old = "grasp_offset: {xyz: [0.0, 0.0, -0.062], rpy: [0.0, 1.5707963267948966, 0.0]}"
    path, text = _profile_copy(tmp_path, old, "grasp_offset: {xyz: [0.0, 0.0, -0.062]}")
    report = validate(path, root=tmp_path)
    [d] = [d for d in report.diagnostics if d.code == "grasp-frame"]
    assert d.line == text[: text.index("grasp_offset: {xyz: [0.0, 0.0, -0.062]}")].count("\n") + 1
    assert "out of the palm towards the pads" in d.problem and "hand 'left'" in d.problem
    assert "grasp_offset: {xyz: [" in d.hint


def test_validate_names_swapped_open_and_closed(tmp_path):
    old = "gripper: {joint: r_gripper, open: 0.05, closed: -0.004}"
    path, _ = _profile_copy(
        tmp_path, old, "gripper: {joint: r_gripper, open: -0.004, closed: 0.05}"
    )
    [d] = [d for d in validate(path, root=tmp_path).diagnostics if d.code == "grasp-frame"]
    assert "hand 'right'" in d.problem and "look swapped" in d.problem


def test_validate_warns_of_a_hand_without_a_gripper(tmp_path):
    old = "    gripper: {joint: l_gripper, open: 0.05, closed: -0.004}\n"
    path, _ = _profile_copy(tmp_path, old, "")
    report = validate(path, root=tmp_path)
    [d] = [d for d in report.diagnostics if d.code == "no-gripper"]
    assert "hand 'left' has no gripper" in d.problem and report.ok


def test_validate_checks_the_follow_joints_names(tmp_path):
    old = "gripper: {joint: r_gripper, open: 0.05, closed: -0.004}"
    new = "gripper: {joint: r_gripper, open: 0.05, closed: -0.004, follow: {r_gripperr: [0, 1]}}"
    path, _ = _profile_copy(tmp_path, old, new)
    [d] = [d for d in validate(path, root=tmp_path).diagnostics if d.code == "unknown-joint"]
    assert "r_gripperr" in d.problem


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.parametrize("profile", ["romeo.yaml", "g1.yaml"])
def test_the_other_humanoids_grasp_frames_lie_between_their_fingers(profile):
    robot = load_robot(ROBOTS / profile)
    info = parse_urdf(robot.files.urdf)
    for hand in robot.profile.hands:
        pads = hand_pads(hand, info, robot.files, robot.reference_joints())
        assert {-1, 1} <= set(pads.sides.values()), hand.name  # thumb against fingers
        assert grasp_frame_problem(pads, hand.grasp_offset.matrix()) is None
