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


def _perturbed(rm, seed):
    """The reference posture with the legs and free flyer moved by a few hundredths."""
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    dq = np.zeros(rm.model.nv)
    dq[:12] = rng.normal(0.0, 0.02, 12)  # the free flyer and the first leg joints
    return pin.integrate(rm.model, rm.q_ref, dq)


def test_the_feet_newton_step_is_the_least_norm_step_of_the_reference(humanoid):
    """One QP step on the feet alone (no limit binds near the reference posture) equals
    the plain pseudo-inverse step, and it zeroes the feet's linearised error."""
    import pinocchio as pin

    from kbtool.planning.tracker import feet_newton_step_reference

    rm = load_robot_model(humanoid)
    feet = foot_poses(rm, rm.q_ref)
    tracker = Tracker(rm, IkSettings(), feet)
    q = _perturbed(rm, 3)
    assert tracker.feet_error(q) > 1e-3
    ref = feet_newton_step_reference(rm, q, feet)
    fast = pin.difference(rm.model, q, tracker.hold_feet(q, steps=1))
    np.testing.assert_allclose(fast, ref, atol=1e-8)


def test_holding_the_feet_brings_soles_centimetres_off_back_within_the_tolerance(humanoid):
    """Soles ~2 cm off (what one large IK step near a singular arm left on G1) come
    back within 0.1 mm by FK, joint limits kept."""
    from kbtool.planning.tracker import SAMPLE_FOOT_TOLERANCE

    rm = load_robot_model(humanoid)
    feet = foot_poses(rm, rm.q_ref)
    tracker = Tracker(rm, IkSettings(), feet)
    for seed in range(3):
        q0 = _perturbed(rm, seed)
        now = foot_poses(rm, q0)
        off = max(np.linalg.norm(A[:3, 3] - B[:3, 3]) for A, B in zip(now, feet, strict=True))
        assert off > 5e-3
        q = tracker.hold_feet(q0)
        for A, B in zip(foot_poses(rm, q), feet, strict=True):
            assert np.linalg.norm(A[:3, 3] - B[:3, 3]) <= SAMPLE_FOOT_TOLERANCE
        lo, hi = rm.model.lowerPositionLimit[7:], rm.model.upperPositionLimit[7:]
        assert np.all(q[7:] >= lo - 1e-9) and np.all(q[7:] <= hi + 1e-9)
    on = tracker.hold_feet(rm.q_ref)  # already on them: unchanged
    np.testing.assert_array_equal(on, rm.q_ref)
