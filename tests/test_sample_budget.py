"""kbtool.planning.sample_budget: one sample's joint changes stay within their budget."""

from __future__ import annotations

import numpy as np

from kbtool.planning.ik import IkSettings, grasp_frames
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.sample_budget import SampleBudget
from kbtool.planning.stance import foot_poses
from kbtool.planning.tracker import Tracker


class _At:
    """The one attribute of a pink Configuration the limit reads."""

    def __init__(self, q):
        self.q = q


def test_the_inequalities_bound_what_is_left_of_the_budget(humanoid):
    import pinocchio as pin

    rm = load_robot_model(humanoid)
    model, nv = rm.model, rm.model.nv
    budget = np.full(nv, np.inf)
    budget[6:] = 0.1
    limit = SampleBudget(model)
    limit.set(rm.q_ref, budget)
    G, h = limit.compute_qp_inequalities(_At(rm.q_ref), 0.05)
    assert G.shape == (2 * (nv - 6), nv) and np.all(G[:, :6] == 0)  # the free flyer is free
    np.testing.assert_allclose(h, 0.1)
    moved = np.zeros(nv)
    moved[6], moved[7] = 0.04, 0.15  # one joint part-way, one past its budget
    G, h = limit.compute_qp_inequalities(_At(pin.integrate(model, rm.q_ref, moved)), 0.05)
    m = nv - 6
    assert h[0] == np.float64(0.1 - 0.04) and h[m] == np.float64(0.1 + 0.04)
    assert h[1] == 0.0 and h[m + 1] > 0.2  # past it: it may only come back


def test_a_far_target_is_followed_within_the_budget(humanoid):
    """A hand target 15 cm away: with a budget the sample stops short, every joint
    within it (what keeps a caught-up hand within the joints' speed limits)."""
    import pinocchio as pin

    rm = load_robot_model(humanoid)
    feet = foot_poses(rm, rm.q_ref)
    tracker = Tracker(rm, IkSettings(), feet)
    T = grasp_frames(rm, rm.q_ref)["right"].copy()
    T[:3, 3] += [0.15, 0.0, 0.05]
    free = tracker.follow(rm.q_ref, {"right": T}, rm.q_ref, None)
    budget = np.full(rm.model.nv, np.inf)
    budget[6:] = 0.02
    q = tracker.follow(rm.q_ref, {"right": T}, rm.q_ref, None, budget)
    unbounded = np.abs(pin.difference(rm.model, rm.q_ref, free)[6:]).max()
    moved = np.abs(pin.difference(rm.model, rm.q_ref, q)[6:])
    assert unbounded > 0.05  # without the budget the sample goes much farther
    # the feet's Newton steps after the IK steps may add their small correction
    assert moved.max() <= 0.02 + 1e-4 and moved.max() > 0.015
    for A, B in zip(foot_poses(rm, q), feet, strict=True):
        assert np.linalg.norm(A[:3, 3] - B[:3, 3]) <= 1e-4
