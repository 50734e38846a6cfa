"""kbtool.planning.ik: whole-body IK for kbhumanoid with pink, checked by forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.planning.ik import HandTarget, IkSettings, grasp_frames, solve
from kbtool.planning.robot_model import load_robot_model


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _sole_poses(rm, q):
    import pinocchio as pin

    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, q)
    return [data.oMf[rm.model.getFrameId(f.frame)].homogeneous for f in rm.robot.profile.feet]


def test_reachable_targets_within_1mm_and_1deg(rm):
    targets = [
        HandTarget("right", make_transform(None, [0.33, -0.15, 0.95]), np.array([0, 0, 1.0])),
        HandTarget("left", make_transform(rpy_to_matrix([0, 0, 0.3]), [0.30, 0.2, 0.9])),
    ]
    r = solve(rm, rm.q_ref, targets)
    assert r.converged
    assert max(r.position_errors.values()) < 1e-3
    assert np.degrees(max(r.rotation_errors.values())) < 1.0
    assert r.com_margin >= 0.01
    for a, b in zip(_sole_poses(rm, rm.q_ref), _sole_poses(rm, r.q), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-4)  # the feet did not move
    lo, hi = rm.model.lowerPositionLimit[7:], rm.model.upperPositionLimit[7:]
    assert np.all(r.q[7:] >= lo - 1e-9) and np.all(r.q[7:] <= hi + 1e-9)
    frames = grasp_frames(rm, r.q)
    np.testing.assert_allclose(frames["right"][:3, 3], [0.33, -0.15, 0.95], atol=1e-3)


def test_free_axis_is_exempt(rm):
    T = make_transform(rpy_to_matrix([0, 0, 0.8]), [0.32, -0.12, 0.92])
    r = solve(rm, rm.q_ref, [HandTarget("right", T, np.array([0, 0, 1.0]))])
    assert r.converged
    g = grasp_frames(rm, r.q)["right"]
    np.testing.assert_allclose(g[:3, 2], T[:3, 2], atol=0.02)  # the axis is matched ...


def test_a_free_axis_askew_in_the_grasp_frame_is_held(rm):
    """The IK frees only an axis of the grasp frame: a free axis 40 deg off z (a grasp
    pitched off the object's axis) is held at the target's angle, not freed about z."""
    from kbtool.geometry.transforms import rotation_angle

    T = make_transform(rpy_to_matrix([0, 0, 0.8]), [0.32, -0.12, 0.92])
    a = np.radians(40.0)
    r = solve(rm, rm.q_ref, [HandTarget("right", T, np.array([-np.sin(a), 0.0, np.cos(a)]))])
    assert r.converged
    g = grasp_frames(rm, r.q)["right"]
    assert np.degrees(rotation_angle(T[:3, :3].T @ g[:3, :3])) < 1.0  # the whole rotation


def test_unreachable_target_does_not_converge(rm):
    r = solve(rm, rm.q_ref, [HandTarget("right", make_transform(None, [2.0, -0.2, 1.0]))])
    assert not r.converged and r.position_errors["right"] > 0.5
    assert r.com_margin >= 0.01 - 1e-3  # balance is kept even when the hand cannot reach


def test_conflicting_com_margin_is_reported_infeasible(rm):
    """A margin the stance cannot keep leaves pink's QP without a solution; no exception."""
    target = HandTarget("right", make_transform(None, [0.45, -0.15, 0.95]))
    r = solve(rm, rm.q_ref, [target], IkSettings(com_margin=0.3))
    assert r.infeasible and not r.converged
    assert not solve(rm, rm.q_ref, [target]).infeasible
