"""kbtool.planning.grip: handles turned into grasp targets."""

from __future__ import annotations

import numpy as np

from kbtool.planning.grip import grip


def test_a_free_axis_grip_approaches_from_the_shoulder_side(kitchen_kb):
    entry = kitchen_kb.instance("cup")
    body = next(h for h in entry.knowledge.handles if h.name == "body")
    T = entry.T_world_object
    for shoulder in (T[:3, 3] + [-0.5, 0.3, 0.3], T[:3, 3] + [0.2, -0.5, 0.3]):
        g = grip(kitchen_kb, "cup", body, T, shoulder)
        want = g.T_grasp[:3, 3] - shoulder
        cos = g.approach[:2] @ want[:2] / np.linalg.norm(g.approach[:2]) / np.linalg.norm(want[:2])
        assert cos > 0.99  # within the 5 deg search step
        np.testing.assert_allclose(g.T_grasp[:3, 3], (T @ body.pose.matrix())[:3, 3], atol=1e-12)
        np.testing.assert_allclose(g.free_axis, [0, 0, 1])


def test_a_held_object_is_gripped_on_its_far_side_from_what_comes(kitchen_kb):
    """The cup held for a pour: the hand on the side away from the bottle, not between."""
    entry = kitchen_kb.instance("cup")
    body = next(h for h in entry.knowledge.handles if h.name == "body")
    T = entry.T_world_object
    shoulder = T[:3, 3] + [-0.4, -0.1, 0.3]  # the right shoulder, in front and to the right
    for side in ([0.0, 0.2, 0.0], [0.1, 0.2, 0.0], [0.3, -0.1, 0.0]):
        bottle = T[:3, 3] + side
        g = grip(kitchen_kb, "cup", body, T, shoulder, far_from=bottle)
        toward = bottle - g.T_grasp[:3, 3]
        cos = g.approach[:2] @ toward[:2] / np.linalg.norm(toward[:2])
        away = g.approach[:2] @ (g.T_grasp[:3, 3] - shoulder)[:2]
        assert away >= 0.0 and cos > 0.99  # from the robot's side, towards the bottle
    # behind the robot's side of the cup: as near the far side as the robot's side allows
    g = grip(kitchen_kb, "cup", body, T, shoulder, far_from=T[:3, 3] + [-0.3, -0.075, 0.0])
    away = g.approach[:2] @ (g.T_grasp[:3, 3] - shoulder)[:2]
    assert 0.0 <= away < 0.1 * np.linalg.norm(g.T_grasp[:2, 3] - shoulder[:2])
    # the bottle beside it: approached from the side, where it was approached from the front
    bottle = T[:3, 3] + [0.0, 0.2, 0.0]
    plain = grip(kitchen_kb, "cup", body, T, shoulder)
    far = grip(kitchen_kb, "cup", body, T, shoulder, far_from=bottle)
    assert plain.approach[0] > 0.9 and far.approach[1] > 0.99


def test_a_rigid_grip_is_the_handle_frame(kitchen_kb):
    entry = kitchen_kb.instance("water_outlet")
    lever = entry.knowledge.handles[0]
    g = grip(kitchen_kb, "water_outlet", lever, entry.T_world_object, np.zeros(3))
    geom = kitchen_kb.geometry("water_outlet")
    expect = entry.T_world_object @ geom.link_poses[lever.link] @ lever.pose.matrix()
    np.testing.assert_allclose(g.T_grasp, expect, atol=1e-12)
    assert g.free_axis is None
    # at another lever angle the grasp follows the lever's link
    moved = grip(
        kitchen_kb, "water_outlet", lever, entry.T_world_object, np.zeros(3), {"lever_joint": 0.5}
    )
    assert np.linalg.norm(moved.T_grasp[:3, 3] - g.T_grasp[:3, 3]) > 0.04


def test_twist_angle_of_a_turn_about_the_axis_and_a_swing():
    from kbtool.geometry.transforms import axis_rotation
    from kbtool.planning.grip import twist_angle

    axis = np.array([0.0, 0.0, 1.0])
    for angle in (-2.0, -0.3, 0.0, 0.7, 3.0):
        R = axis_rotation(axis, angle)
        assert abs(twist_angle(R, axis) - angle) < 1e-9
        swing = axis_rotation([1.0, 0.0, 0.0], 0.4)  # tilts the axis: no twist about it
        assert abs(twist_angle(swing @ R, axis) - angle) < 0.1


def test_turned_grip_is_rigid_and_turns_the_approach(kitchen_kb):
    from kbtool.geometry.transforms import axis_rotation
    from kbtool.planning.grip import reached_angle, turned_grip

    entry = kitchen_kb.instance("cup")
    body = next(h for h in entry.knowledge.handles if h.name == "body")
    g = grip(kitchen_kb, "cup", body, entry.T_world_object, np.array([0.0, 0.5, 1.2]))
    t = turned_grip(g, 0.5)
    assert t.free_axis is None
    np.testing.assert_allclose(t.T_grasp[:3, 3], g.T_grasp[:3, 3])
    turn = axis_rotation(g.free_axis, 0.5)
    np.testing.assert_allclose(t.T_grasp[:3, :3], g.T_grasp[:3, :3] @ turn)
    np.testing.assert_allclose(
        t.T_grasp[:3, :3].T @ t.approach, g.T_grasp[:3, :3].T @ g.approach, atol=1e-12
    )
    assert abs(reached_angle(g, t.T_grasp) - 0.5) < 1e-9
    assert turned_grip(t, 1.0) is t  # a rigid grip stays as it is


def test_hold_angles_keep_the_approach_away_from_the_shoulder(kitchen_kb):
    from kbtool.geometry.transforms import axis_rotation, make_transform
    from kbtool.planning.grip import ANGLE_STEP, hold_angles

    entry = kitchen_kb.instance("cup")
    body = next(h for h in entry.knowledge.handles if h.name == "body")
    T0 = entry.T_world_object
    shoulder = T0[:3, 3] + np.array([-0.5, 0.0, 0.3])
    g = grip(kitchen_kb, "cup", body, T0, shoulder)
    # not moved: the grip's own angle (the approach already points away) is best
    assert abs(hold_angles(g, T0, [T0], shoulder)[0]) < 1e-9
    # the object turned 90 deg about its axis later: the best angle splits the difference
    turned = T0 @ make_transform(axis_rotation([0, 0, 1], np.pi / 2), np.zeros(3))
    ranked = hold_angles(g, T0, [T0, turned], shoulder)
    assert abs(abs(ranked[0]) - np.pi / 4) < np.radians(5.1)
    gaps = [abs(np.angle(np.exp(1j * (a - b)))) for a in ranked for b in ranked if a != b]
    assert min(gaps) >= ANGLE_STEP - 1e-9


def test_a_free_axis_handle_turned_over_keeps_its_approach_and_reverses_its_axis(kitchen_kb):
    from kbtool.planning.grip import turned_over

    body = next(h for h in kitchen_kb.instance("tea_bottle").knowledge.handles if h.name == "body")
    turned = turned_over(body)
    assert turned is not None and turned.name == body.name
    T0, T1 = body.pose.matrix(), turned.pose.matrix()
    np.testing.assert_allclose(T1[:3, 3], T0[:3, 3], atol=1e-12)  # the same place
    a = np.asarray(body.approach.direction)
    axis = np.asarray(body.constraint.axis)
    np.testing.assert_allclose(T1[:3, :3] @ a, T0[:3, :3] @ a, atol=1e-9)  # the same approach
    np.testing.assert_allclose(T1[:3, :3] @ axis, -(T0[:3, :3] @ axis), atol=1e-9)  # reversed
    again = turned_over(turned)
    assert again is not None
    np.testing.assert_allclose(again.pose.matrix(), T0, atol=1e-9)  # twice is the handle again


def test_only_a_free_axis_square_to_its_approach_is_turned_over(kitchen_kb):
    from kbtool.planning.grip import turned_over

    outlet = kitchen_kb.instance("water_outlet").knowledge.handles
    for h in outlet:
        if h.constraint.type != "free_axis":
            assert turned_over(h) is None
    body = next(h for h in kitchen_kb.instance("tea_bottle").knowledge.handles if h.name == "body")
    slanted = body.model_copy(
        update={"approach": body.approach.model_copy(update={"direction": [0.6, 0.0, 0.8]})}
    )
    assert turned_over(slanted) is None
