"""kbtool.planning.path_constraints: the TOPP-RA rows of joint speed, acceleration and the ZMP."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.path_constraints import (
    GridConstraint,
    acceleration_rows,
    fastest_time_law,
    speed_bound,
    zmp_rows,
)
from kbtool.planning.support_polygon import support_polygon
from kbtool.planning.zmp import GRAVITY


def _square(half=0.1):
    return support_polygon(np.array([[half, half], [-half, half], [-half, -half], [half, -half]]))


def test_a_constraint_refuses_another_grid():
    grid = np.linspace(0, 1, 5)
    c = GridConstraint(grid, None, np.tile([0.0, 1.0], (5, 1)))
    with pytest.raises(ValueError, match="another grid"):
        c.compute_constraint_params(None, np.linspace(0, 1, 6))


def test_zmp_rows_hold_exactly_when_the_zmp_is_inside_by_the_margin():
    """Random CoM accelerations: the rows' verdict is the cart-table ZMP's, point by point."""
    rng = np.random.default_rng(5)
    planes = _square()
    for _ in range(200):
        com = np.array([*rng.uniform(-0.05, 0.05, 2), 0.6])
        slope, second = rng.normal(size=(1, 3)), rng.normal(size=(2, 3))
        margin = rng.uniform(0.0, 0.03)
        a, _, b, F, g = zmp_rows(
            np.array([com, com]), slope, second, np.zeros(2), [planes, planes], np.full(2, margin)
        )
        u, x = rng.normal(), rng.uniform(0, 1)
        ddc = a[0] * u + b[0] * x
        if GRAVITY + ddc[2] <= 0.5 * GRAVITY:
            continue  # the rows also refuse a CoM falling faster than g / 2
        zmp = com[:2] - com[2] / (GRAVITY + ddc[2]) * ddc[:2]
        inside = -np.max(planes[:, :2] @ zmp + planes[:, 2]) >= margin
        assert bool(np.all(F[0] @ ddc <= g[0] + 1e-12)) == inside


def test_speed_and_acceleration_rows_bound_the_joints():
    slopes = np.array([[2.0, -1.0], [0.5, 0.5]])  # (N=2, n=2)
    bound = speed_bound(slopes, np.array([1.0, 1.0]))
    # over both intervals around a point, the steepest slope 2 at speed 1 needs sd <= 0.5
    np.testing.assert_allclose(bound[:, 1], [0.25, 0.25, 1.0])
    a, a_back, b, F, g = acceleration_rows(slopes, np.zeros((3, 2)), np.full((3, 2), 4.0))
    np.testing.assert_array_equal(a[:2], slopes)
    np.testing.assert_array_equal(a_back[1:], slopes)
    assert F.shape == (3, 4, 2) and np.all(g == 4.0)


def test_a_straight_path_is_timed_within_its_acceleration():
    """One joint along a line: the fastest law accelerates at the limit, never over speed 1."""
    ss = np.linspace(0.0, 1.0, 51)
    slopes = np.ones((50, 1))  # 1 rad over the path
    second = np.zeros((51, 1))
    second[0], second[-1] = 1 / 0.02, -1 / 0.02  # from rest, to rest
    amax = np.full((51, 1), 2.0)
    sd = fastest_time_law(
        ss,
        [
            GridConstraint(ss, None, speed_bound(slopes, np.array([1.0]))),
            GridConstraint(ss, acceleration_rows(slopes, second, amax)),
        ],
    )
    assert sd is not None and sd[0] == 0 and sd[-1] == 0
    assert np.all(sd <= 1.0 + 1e-9)
    # from rest at 2 rad/s^2, sd^2 = 2 a s: the first points follow it
    np.testing.assert_allclose(sd[5] ** 2, 2 * 2.0 * ss[5], rtol=0.05)
