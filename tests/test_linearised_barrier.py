"""kbtool.planning.linearised_barrier: the collision barrier measured once, moved to first order."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.barriers.collision_barrier import MAX_PAIRS, MIN_DISTANCE, CollisionBarrier
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.linearised_barrier import REMEASURE, LinearisedBarrier
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import plan
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.trajectory import reduced_configuration


@pytest.fixture(scope="module")
def setup(kitchen_kb, humanoid):
    import pink

    rm = load_robot_model(humanoid)
    barrier = CollisionBarrier(rm, CollisionChecker(rm, kitchen_kb, set()))
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", target="cup"))
    near = next(k for k in p.keys if k.label == "reach:pregrasp")  # the hand by the bottle
    q = reduced_configuration(rm, near.q)
    return rm, barrier, pink.Configuration(rm.model, rm.model.createData(), q.copy())


def test_at_its_start_it_is_the_barrier(setup):
    rm, barrier, config = setup
    lin = LinearisedBarrier(barrier, config, rm.model)
    np.testing.assert_array_equal(lin.compute_barrier(config), barrier.compute_barrier(config))
    np.testing.assert_array_equal(lin.compute_jacobian(config), barrier.compute_jacobian(config))
    assert barrier.watched > 0  # the bottle is near: the test has pairs


def test_a_small_step_is_first_order_and_a_large_one_measures_again(setup):
    import pink
    import pinocchio as pin

    rm, barrier, config = setup
    lin = LinearisedBarrier(barrier, config, rm.model)
    rng = np.random.default_rng(2)
    v = np.zeros(rm.model.nv)
    v[6:] = rng.uniform(-1, 1, rm.model.nv - 6)
    # the barrier's slots are its pairs closest first: the gripper's two fingers are
    # within 0.1 mm of the bottle's hull and swap places within 0.3 mrad, so each
    # linearised slot is compared with the true distance of the pair it was measured on
    slots = [(ia, ib) for _, ia, ib, _, _ in barrier.closest_pairs(config.q, MAX_PAIRS)]
    slots = slots[:MAX_PAIRS]
    assert slots
    for size in (1e-3, 3e-3):  # within REMEASURE: the linear model, close to the truth
        q = pin.integrate(rm.model, config.q, v * size)
        moved = pink.Configuration(rm.model, rm.model.createData(), q)
        h_lin = lin.compute_barrier(moved)
        true = {(ia, ib): d - MIN_DISTANCE for d, ia, ib, _, _ in barrier.closest_pairs(q)}
        errors = np.array([abs(h_lin[k] - true[pair]) for k, pair in enumerate(slots)])
        assert np.max(errors) < 0.2 * size + 1e-6, size
        np.testing.assert_array_equal(h_lin[len(slots) :], 1.0)  # the padded slots
    far = pink.Configuration(
        rm.model, rm.model.createData(), pin.integrate(rm.model, config.q, v * 3 * REMEASURE)
    )
    h = lin.compute_barrier(far)
    np.testing.assert_array_equal(h, barrier.compute_barrier(far))
    np.testing.assert_array_equal(lin.q0, far.q)
