"""The hands' paths between two key postures: straight lines, the joint path, the lift."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.planning.hand_paths import hand_targets, lifted_point, moves
from kbtool.planning.ik import grasp_frames
from kbtool.planning.robot_model import grasp_frame, load_robot_model
from kbtool.planning.trajectory import interpolate_pose

points = st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3).map(np.array)


def _lifted_reference(a, b, u, rise):
    """The lift path as two eased legs through the point over ``a`` at the top."""
    top = np.array([a[0], a[1], max(a[2], b[2]) + rise])
    if u <= 0.5:
        s = 2 * u
        return a + (3 * s**2 - 2 * s**3) * (top - a)
    s = 2 * u - 1
    return top + (3 * s**2 - 2 * s**3) * (b - top)


@settings(max_examples=200, deadline=None)
@given(points, points, st.floats(0.0, 1.0), st.floats(0.0, 0.3))
def test_lift_goes_up_then_across_and_matches_its_reference(a, b, u, rise):
    p = lifted_point(a, b, u, rise)
    np.testing.assert_allclose(p, _lifted_reference(a, b, u, rise), atol=1e-12)
    top = max(a[2], b[2]) + rise
    assert p[2] <= top + 1e-12
    if u <= 0.5:  # straight up over the start
        np.testing.assert_allclose(p[:2], a[:2])
        assert p[2] >= a[2] - 1e-12
    else:  # across and down, never under the end
        assert p[2] >= b[2] - 1e-12


def test_lift_ends_and_middle():
    a, b = np.array([0.6, -1.2, 0.7]), np.array([0.95, -1.07, 0.92])
    np.testing.assert_allclose(lifted_point(a, b, 0.0, 0.08), a)
    np.testing.assert_allclose(lifted_point(a, b, 0.5, 0.08), [0.6, -1.2, 1.0])
    np.testing.assert_allclose(lifted_point(a, b, 1.0, 0.08), b)


def test_the_joint_path_follows_the_joints_and_keeps_a_still_hand_still(humanoid):
    rm = load_robot_model(humanoid)
    qa = rm.q_ref.copy()
    qb = qa.copy()
    hands = [h.name for h in rm.robot.profile.hands]
    moving = hands[0]
    frame = rm.model.frames[rm.model.getFrameId(grasp_frame(moving))]
    chain = [j for j in rm.model.supports[frame.parentJoint] if j > 1]  # no universe, free flyer
    Fa = grasp_frames(rm, qa)
    for j in chain[-3:]:  # the wrist's end of the arm turns
        qb[rm.model.joints[j].idx_q] += 0.3
    Fb = grasp_frames(rm, qb)
    still = [h for h in hands if not moves(Fa[h], Fb[h])]
    assert moves(Fa[moving], Fb[moving])
    for u in (0.0, 0.3, 1.0):
        q_u = qa + u * (qb - qa)
        along = grasp_frames(rm, q_u)
        line = hand_targets(rm, (Fa, Fb), q_u, u, "line", 0.0)
        joints = hand_targets(rm, (Fa, Fb), q_u, u, "joints", 0.0)
        lift = hand_targets(rm, (Fa, Fb), q_u, u, "lift", 0.1)
        np.testing.assert_allclose(line[moving], interpolate_pose(Fa[moving], Fb[moving], u))
        np.testing.assert_allclose(joints[moving], along[moving], atol=1e-12)
        np.testing.assert_allclose(lift[moving][:3, :3], along[moving][:3, :3], atol=1e-12)
        np.testing.assert_allclose(
            lift[moving][:3, 3],
            lifted_point(Fa[moving][:3, 3], Fb[moving][:3, 3], u, 0.1),
            atol=1e-12,
        )
        for h in still:
            np.testing.assert_allclose(joints[h], Fa[h], atol=1e-9)
            np.testing.assert_allclose(lift[h], Fa[h], atol=1e-9)
