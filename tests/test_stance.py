"""kbtool.planning.stance: a frozen stance, moved by a walk rather than rewritten."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.stance import foot_poses, stance_at
from kbtool.planning.transport import walk_transform


def test_the_stance_is_read_only_and_a_walk_makes_a_new_one(humanoid):
    rm = load_robot_model(humanoid)
    s = stance_at(rm, "a", (1.0, 2.0, 0.5), idle_hands=("left",))
    with pytest.raises(ValueError):
        s.q[0] = 0.0
    with pytest.raises(ValueError):
        s.feet[0][0, 3] = 0.0
    mid = np.mean([T[:2, 3] for T in s.feet], axis=0)
    np.testing.assert_allclose(mid, [1.0, 2.0], atol=1e-9)  # the feet's midpoint on the spot
    M = walk_transform((1.0, 2.0, 0.5), (0.0, 0.0, 0.0))
    t = s.moved(M, "b")
    assert t.spot == "b" and s.spot == "a"
    for A, B in zip(t.feet, foot_poses(rm, t.q), strict=True):
        np.testing.assert_allclose(A, B, atol=1e-9)
    np.testing.assert_allclose(t.idle[0].T_world_grasp, M @ s.idle[0].T_world_grasp)


def test_stepping_in_keeps_the_reference_posture_clear_of_the_furniture(humanoid, kitchen_kb):
    from kbtool.planning.collision import CollisionChecker
    from kbtool.planning.stance import STEP_IN_KEEP, stand_configuration, step_in

    rm = load_robot_model(humanoid)
    checker = CollisionChecker(rm, kitchen_kb, {"cup", "tea_bottle"})
    before = checker.clearance(
        rm.full_configuration(stand_configuration(rm, kitchen_kb.spot("bar_counter/back")))
    )
    nearer = step_in(rm, kitchen_kb, checker, "bar_counter/back")
    assert nearer is not None and nearer.startswith("bar_counter/back+")
    after = checker.clearance(
        rm.full_configuration(stand_configuration(rm, kitchen_kb.spot(nearer)))
    )
    assert STEP_IN_KEEP - 1e-3 <= after.distance < before.distance
    x0, _, _ = kitchen_kb.spot("bar_counter/back")
    assert kitchen_kb.spot(nearer)[0] > x0  # forward, towards the counter
