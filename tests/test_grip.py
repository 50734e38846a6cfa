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


def test_a_rigid_grip_is_the_handle_frame(kitchen_kb):
    entry = kitchen_kb.instance("water_outlet")
    lever = entry.knowledge.handles[0]
    g = grip(kitchen_kb, "water_outlet", lever, entry.T_world_object, np.zeros(3))
    geom = kitchen_kb.geometry("water_outlet")
    expect = entry.T_world_object @ geom.link_poses[lever.link] @ lever.pose.matrix()
    np.testing.assert_allclose(g.T_grasp, expect, atol=1e-12)
    assert g.free_axis is None
    # at another lever angle the grasp follows the lever's link
    moved = grip(kitchen_kb, "water_outlet", lever, entry.T_world_object, np.zeros(3),
                 {"lever_joint": 0.5})
    assert np.linalg.norm(moved.T_grasp[:3, 3] - g.T_grasp[:3, 3]) > 0.04
