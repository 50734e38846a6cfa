"""tests/between_checks.py: the rows of a plan played as ``kbtool simulate`` plays them
(PCHIP), or in straight lines between them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from .between_checks import LAST_GAP, PLAYED_RATE, played, played_times
from .dynamics_checks import RobotDynamics, check_dynamics


def _played_reference(times, qs, rate):
    """One instant at a time: the two rows around it, blended by hand."""
    grid = played_times(times, rate)
    out = []
    for t in grid:
        k = min(max(int(np.searchsorted(times, t, side="right")) - 1, 0), len(times) - 2)
        u = (t - times[k]) / (times[k + 1] - times[k])
        a, b = qs[k].copy(), qs[k + 1].copy()
        if a[3:7] @ b[3:7] < 0:  # the row's quaternion as it was made continuous
            b[3:7] = -b[3:7]
        row = (1 - u) * a + u * b
        row[3:7] /= np.linalg.norm(row[3:7])
        out.append(row)
    return grid, np.asarray(out)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(0.003, 0.4), min_size=1, max_size=12),
    st.integers(0, 2**31 - 1),
)
def test_played_rows_match_a_row_by_row_blend(gaps, seed):
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.5], 0.5 + np.cumsum(gaps)])
    qs = rng.normal(size=(len(times), 10))
    qs[:, 3:7] /= np.linalg.norm(qs[:, 3:7], axis=1, keepdims=True)
    # keep quaternions on one hemisphere of their neighbour so no blend passes through zero
    for i in range(1, len(qs)):
        if qs[i, 3:7] @ qs[i - 1, 3:7] < 0:
            qs[i, 3:7] *= -1
    grid, rows = played(times, qs, linear=True)
    ref_grid, ref = _played_reference(times, qs, PLAYED_RATE)
    np.testing.assert_allclose(grid, ref_grid)
    np.testing.assert_allclose(rows, ref, atol=1e-12)
    assert grid[0] == times[0] and grid[-1] == times[-1]
    assert np.all(np.diff(grid) > 0) and np.all(np.diff(grid) <= 1 / PLAYED_RATE + LAST_GAP + 1e-9)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(0.003, 0.4), min_size=2, max_size=12),
    st.integers(0, 2**31 - 1),
)
def test_the_cubic_never_leaves_the_two_rows_around_an_instant(gaps, seed):
    """As the simulator plays them (PCHIP): each joint between two rows stays between
    their values, whatever the spacing (a spline through uneven rows would ring)."""
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    qs = np.zeros((len(times), 10))
    qs[:, 6] = 1.0
    qs[:, 7:] = rng.normal(size=(len(times), 3))
    grid, rows = played(times, qs)
    k = np.clip(np.searchsorted(times, grid, side="right") - 1, 0, len(times) - 2)
    lo = np.minimum(qs[k, 7:], qs[k + 1, 7:])
    hi = np.maximum(qs[k, 7:], qs[k + 1, 7:])
    assert np.all(rows[:, 7:] >= lo - 1e-9) and np.all(rows[:, 7:] <= hi + 1e-9)
    np.testing.assert_allclose(rows[-1], qs[-1])


@pytest.mark.parametrize("linear", [False, True])
def test_rows_on_the_grid_are_played_as_they_are(linear):
    times = np.arange(31) / PLAYED_RATE
    qs = np.zeros((31, 8))
    qs[:, 6] = 1.0
    qs[:, 7] = np.sin(times)
    grid, rows = played(times, qs, linear=linear)
    np.testing.assert_allclose(grid, times)
    np.testing.assert_allclose(rows, qs, atol=1e-12)


@pytest.fixture(scope="module")
def robot(humanoid):
    return RobotDynamics(humanoid.path)


def test_a_velocity_jump_at_a_sparse_row_is_seen_as_played(robot):
    """Rows 0.2 s apart whose velocity changes by 0.4 rad/s at the middle one: on the rows
    the central difference is 2 rad/s^2, played at 100 Hz the jump happens within 10 ms
    (40 rad/s^2)."""
    import pinocchio as pin

    q0 = pin.neutral(robot.model)
    j = robot.names.index(next(n for n in robot.names if "shoulder" in n or "elbow" in n))
    times = np.array([0.0, 0.2, 0.4, 0.6, 0.8])
    qs = np.tile(q0, (5, 1))
    qs[:, 7 + j] += [0.0, 0.0, 0.0, 0.08, 0.16]  # at rest, then 0.4 rad/s from t = 0.4 s
    rows = check_dynamics(robot, times, qs)
    grid, dense = played(times, qs, linear=True)
    as_played = check_dynamics(robot, grid, dense)
    assert rows.peak_acceleration == pytest.approx(2.0, rel=1e-6)
    assert as_played.peak_acceleration == pytest.approx(40.0, rel=1e-6)
    assert as_played.samples == 81
