"""kbtool.planning.tracker: a sample follows its hand targets with the feet held (by FK)."""

from __future__ import annotations

import numpy as np

from kbtool.planning.ik import IkSettings, grasp_frames
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.stance import foot_poses
from kbtool.planning.tracker import SAMPLE_POSITION_TOLERANCE, Tracker


def test_a_sample_reaches_a_nearby_target_and_keeps_the_feet(humanoid):
    rm = load_robot_model(humanoid)
    feet = foot_poses(rm, rm.q_ref)
    tracker = Tracker(rm, IkSettings(), feet)
    T = grasp_frames(rm, rm.q_ref)["right"].copy()
    T[:3, 3] += [0.02, 0.0, 0.02]  # 2.8 cm: one sample's step at most
    q = tracker.follow(rm.q_ref, {"right": T}, rm.q_ref, None)
    reached = grasp_frames(rm, q)["right"]
    assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) <= SAMPLE_POSITION_TOLERANCE
    for A, B in zip(foot_poses(rm, q), feet, strict=True):
        assert np.linalg.norm(A[:3, 3] - B[:3, 3]) <= 1e-4
    assert tracker.margin(q) > 0.0


def test_a_sample_already_on_its_targets_is_left_as_it_is(humanoid):
    rm = load_robot_model(humanoid)
    tracker = Tracker(rm, IkSettings(), foot_poses(rm, rm.q_ref))
    T = grasp_frames(rm, rm.q_ref)["left"]
    q = tracker.follow(rm.q_ref, {"left": T}, rm.q_ref, None)
    np.testing.assert_array_equal(q, rm.q_ref)
