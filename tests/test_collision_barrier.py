"""kbtool.planning.barriers.collision_barrier: watched pairs and Jacobians, against plain ways."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.barriers.collision_barrier import (
    WATCH_DISTANCE,
    CollisionBarrier,
    box_gaps,
    pair_distances,
)
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.planner import stand_configuration
from kbtool.planning.robot_model import load_robot_model


@pytest.fixture(scope="module")
def setup(kitchen_kb, humanoid):
    import pinocchio as pin

    rm = load_robot_model(humanoid)
    checker = CollisionChecker(rm, kitchen_kb, ignore={"cup"})
    rng = np.random.default_rng(4)
    q0 = stand_configuration(rm, kitchen_kb.spot("bar_counter/front"))
    qs = [
        pin.integrate(rm.model, q0, np.r_[np.zeros(6), rng.normal(0, 0.4, rm.model.nv - 6)])
        for _ in range(6)
    ]
    return rm, checker, qs


def test_box_gaps_bound_the_distance():
    c_a, h_a = np.array([[0.0, 0, 0]]), np.array([[0.1, 0.1, 0.1]])
    assert box_gaps(c_a, h_a, np.array([[0.5, 0, 0]]), h_a)[0] == pytest.approx(0.3)
    assert box_gaps(c_a, h_a, np.array([[0.15, 0, 0]]), h_a)[0] == 0.0
    assert box_gaps(c_a, h_a, np.array([[0.5, 0.5, 0]]), h_a)[0] == pytest.approx(
        np.hypot(0.3, 0.3)
    )


def test_watched_pairs_hold_every_close_pair(setup):
    """Every pair closer than the watch distance is watched, at its exact distance."""
    rm, checker, qs = setup
    barrier = CollisionBarrier(rm, checker)
    for q in qs:
        watched = sorted(d for d, *_ in barrier.closest_pairs(q))
        close = sorted(
            d for d in pair_distances(checker, rm.full_configuration(q)) if d < WATCH_DISTANCE
        )
        assert len(watched) >= len(close)
        assert np.allclose(watched[: len(close)], close, atol=1e-6)


def test_jacobian_matches_finite_differences(setup):
    import pinocchio as pin

    rm, checker, qs = setup
    barrier = CollisionBarrier(rm, checker)
    rng = np.random.default_rng(5)
    checked = 0
    for q in qs:
        pairs = barrier.closest_pairs(q)
        h, J = barrier._evaluate(q)
        for k, (d, a, b, _, _) in enumerate(pairs[: len(h)]):
            if d < 0.01:  # nearest points jump near contact: only clear pairs
                continue
            dq = rng.normal(0, 1e-4, rm.model.nv)
            after = {
                (a2, b2): d2
                for d2, a2, b2, _, _ in barrier.closest_pairs(pin.integrate(rm.model, q, dq))
            }
            if (a, b) in after:
                assert after[(a, b)] - d == pytest.approx(J[k] @ dq, abs=2e-6, rel=0.05)
                checked += 1
    assert checked >= 5


def test_unused_slots_are_inactive(setup):
    rm, checker, _ = setup
    barrier = CollisionBarrier(rm, checker)
    q = stand_configuration(rm, (-3.0, 0.0, 0.0))  # far from every obstacle
    h, J = barrier._evaluate(q)
    n = len(barrier.closest_pairs(q))
    assert np.all(h[n:] == 1.0) and np.all(J[n:] == 0.0)


def test_a_limit_keeps_the_closest_pairs(setup):
    """With a limit the box broad phase stops early; the closest pairs are the same."""
    rm, checker, qs = setup
    barrier = CollisionBarrier(rm, checker)
    for q in qs:
        every = barrier.closest_pairs(q)
        for limit in (1, 3, 8):
            few = barrier.closest_pairs(q, limit)
            n = min(limit, len(every))
            assert [round(f[0], 9) for f in few[:n]] == [round(f[0], 9) for f in every[:n]]
            assert len(few) <= len(every)
