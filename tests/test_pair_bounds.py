"""kbtool.planning.pair_bounds: the measured pairs' lower bounds, against the plain ways."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.barriers.collision_barrier import MAX_PAIRS, CollisionBarrier
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.pair_bounds import MeasuredPairs, rotation_shift
from kbtool.planning.planner import stand_configuration
from kbtool.planning.robot_model import load_robot_model


def _rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    import pinocchio as pin

    return np.array([pin.exp3(rng.normal(0, 1.0, 3)) for _ in range(n)])


def test_rotation_shift_is_the_spectral_norm():
    rng = np.random.default_rng(0)
    A, B = _rotations(rng, 20), _rotations(rng, 20)
    plain = [np.linalg.norm(a @ b.T - np.eye(3), 2) for a, b in zip(A, B, strict=True)]
    np.testing.assert_allclose(rotation_shift(A, B), plain, atol=1e-7)
    np.testing.assert_allclose(rotation_shift(A, A), 0.0, atol=1e-7)


def test_no_point_of_a_sphere_moves_farther_than_the_bound():
    """Sampled points of a shape's bounding sphere, moved rigidly, stay within its move."""
    rng = np.random.default_rng(1)
    pairs = MeasuredPairs(1, np.array([0.3]))
    R0, R1 = _rotations(rng, 2)
    c_local, t0, t1 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    centre = lambda R, t: (R @ c_local + t)[None]  # noqa: E731 - world box centre
    pairs.record(0, 1.0, 0, -1, centre(R0, t0), R0[None])
    bound = pairs.bounds(np.array([0]), np.array([0]), np.array([-1]), centre(R1, t1), R1[None])
    v = rng.normal(size=(500, 3))
    v = c_local + 0.3 * v / np.linalg.norm(v, axis=1, keepdims=True)  # on the sphere
    moved = np.linalg.norm((v @ R1.T + t1) - (v @ R0.T + t0), axis=1).max()
    assert moved <= 1.0 - bound[0]
    assert 1.0 - bound[0] <= moved + 0.3 * 2 + 1e-3  # and not wildly loose


def test_never_measured_has_no_bound():
    pairs = MeasuredPairs(3, np.ones(2))
    c, R = np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1))
    b = pairs.bounds(np.array([0, 2]), np.array([0, 1]), np.array([1, -1]), c, R)
    assert np.all(b == -np.inf)


@pytest.fixture(scope="module")
def walk(kitchen_kb, humanoid):
    """A robot by the counter and a random walk of small joint steps."""
    import pinocchio as pin

    rm = load_robot_model(humanoid)
    checker = CollisionChecker(rm, kitchen_kb, ignore=set())
    rng = np.random.default_rng(7)
    q = stand_configuration(rm, kitchen_kb.spot("bar_counter/front"))
    qs = []
    for _ in range(40):
        step = np.r_[np.zeros(6), rng.normal(0, 0.03, rm.model.nv - 6)]
        q = pin.integrate(rm.model, q, step)
        qs.append(q)
    return rm, checker, qs


def test_remembered_pairs_give_the_same_closest_pairs(walk):
    """A barrier that remembers what it measured equals one that starts afresh each time.

    The fresh barrier bounds the pairs by their boxes alone (the plain way): the
    closest ``limit`` distances, their pairs and nearest points are the same,
    and the remembering barrier measures fewer pairs.
    """
    rm, checker, qs = walk
    remembering = CollisionBarrier(rm, checker)
    fewer = 0
    for q in qs:
        for limit in (1, MAX_PAIRS):
            fresh = CollisionBarrier(rm, checker)
            plain = fresh.closest_pairs(q, limit)
            fast = remembering.closest_pairs(q, limit)
            n = min(limit, len(plain))
            assert len(fast) >= n
            for (d0, a0, b0, p0, _), (d1, a1, b1, p1, _) in zip(plain[:n], fast[:n], strict=True):
                assert d1 == d0 and (a1, b1) == (a0, b0)
                np.testing.assert_array_equal(np.asarray(p1), np.asarray(p0))
            fewer += remembering.watched < fresh.watched
            if limit == MAX_PAIRS:  # and the barrier's rows are the same
                h0, J0 = fresh._evaluate(q)
                remembering._cache = None
                h1, J1 = remembering._evaluate(q)
                np.testing.assert_array_equal(h1, h0)
                np.testing.assert_array_equal(J1, J0)
    assert fewer > len(qs) // 2  # the walk stays near the counter: memory pays


def _slot_distance(barrier: CollisionBarrier, slot: int) -> tuple[float, int, int]:
    """The plain way: slot's exact hull distance where ``barrier`` placed the shapes last."""
    import coal

    M = barrier._gdata.oMg
    n_pairs, n_shapes = len(barrier._pairs), len(barrier._shapes)

    def tf(i):
        return coal.Transform3s(M[i].rotation, M[i].translation)

    res, req = coal.DistanceResult(), coal.DistanceRequest()
    if slot < n_pairs:
        a, b = (int(x) for x in barrier._pairs[slot])
        return coal.distance(barrier._shapes[a], tf(a), barrier._shapes[b], tf(b), req, res), a, b
    k, a = divmod(slot - n_pairs, n_shapes)
    bvh = barrier._obstacles[k][0]
    return coal.distance(barrier._shapes[a], tf(a), bvh, coal.Transform3s(), req, res), a, -1 - k


def test_bounds_are_below_the_distances(walk):
    """Every remembered pair's bound is at most its true distance at the next posture."""
    import copy

    rm, checker, qs = walk
    barrier = CollisionBarrier(rm, checker)
    checked = 0
    for q_then, q_now in zip(qs, qs[1:], strict=False):
        barrier.closest_pairs(q_then)  # every watched pair measured and remembered
        seen = copy.deepcopy(barrier.seen)
        barrier.closest_pairs(q_now)  # the shapes placed at q_now
        c, _, R = barrier._world_boxes()
        for slot in np.flatnonzero(np.isfinite(seen.distance)):
            d, a, b = _slot_distance(barrier, int(slot))
            bound = seen.bounds(np.array([slot]), np.array([a]), np.array([b]), c, R)[0]
            assert bound <= d
            checked += 1
    assert checked > 100
