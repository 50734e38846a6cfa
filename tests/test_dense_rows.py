"""The rows a controller plays: retimed samples resampled densely on a spline."""

from __future__ import annotations

import numpy as np

from kbtool.planning.dense_rows import (
    MIN_GAP,
    ROW_RATE,
    dense_rows,
    near_samples,
    row_times,
    row_zmp_margins,
)
from kbtool.planning.zmp import GRAVITY, SampleSupport, finite_accelerations, polygon_margins


def _samples(rng, T=9, J=3):
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.26, T - 1))])
    q = np.zeros((T, 7 + J))
    q[:, 6] = 1.0
    q[:, :3] = np.cumsum(rng.normal(0, 0.01, (T, 3)), axis=0)
    q[:, 7:] = np.cumsum(rng.normal(0, 0.05, (T, J)), axis=0)
    return times, q


def test_the_rows_are_an_even_grid_through_the_samples():
    rng = np.random.default_rng(0)
    times, q = _samples(rng)
    rows = dense_rows(times, q)
    assert rows.times[0] == times[0] and rows.times[-1] == times[-1]
    assert np.array_equal(rows.q[[0, -1]], q[[0, -1]])
    h = np.diff(rows.times)
    assert np.allclose(h[:-1], 1 / ROW_RATE) and MIN_GAP <= h[-1] <= 1 / ROW_RATE + MIN_GAP
    inside = np.abs(rows.times[:, None] - times[None, 1:-1]) < 1e-12  # a grid row on a sample
    r, k = np.nonzero(inside)
    assert np.allclose(rows.q[r], q[1:-1][k])  # the spline passes through the samples
    assert np.allclose(np.linalg.norm(rows.q[:, 3:7], axis=1), 1.0)
    assert np.all((rows.interval >= 0) & (rows.interval < len(times) - 1))


def test_the_rows_start_and_end_at_rest():
    rng = np.random.default_rng(1)
    times, q = _samples(rng)
    rows = dense_rows(times, q, rate=1000.0)
    v0 = (rows.q[1, 7:] - rows.q[0, 7:]) / np.diff(rows.times)[0]
    v1 = (rows.q[-1, 7:] - rows.q[-2, 7:]) / np.diff(rows.times)[-1]
    assert np.max(np.abs(v0)) < 0.05 and np.max(np.abs(v1)) < 0.05


def test_the_spline_zmp_is_the_finite_difference_zmp_of_the_dense_rows():
    rng = np.random.default_rng(2)
    times, _ = _samples(rng)
    T = len(times)
    com = np.column_stack([np.cumsum(rng.normal(0, 0.01, T)), np.zeros(T), np.full(T, 0.6)])
    square = np.array([[1.0, 0, -0.1], [-1.0, 0, -0.1], [0, 1.0, -0.1], [0, -1.0, -0.1]])
    support = SampleSupport([square] * T, np.zeros(T), com)
    margins, interval = row_zmp_margins(times, support, rate=2000.0)
    rows = row_times(times, 2000.0)
    from scipy.interpolate import CubicSpline

    c = CubicSpline(times, com, bc_type="clamped", axis=0)(rows)  # the reference: rows' FD
    ddc = finite_accelerations(rows, np.diff(c, axis=0))
    zmp = c[:, :2] - (c[:, 2] / (GRAVITY + ddc[:, 2]))[:, None] * ddc[:, :2]
    ref = polygon_margins([square] * len(rows), zmp)
    inner = slice(5, -5)  # the ends' rest is the reference's own assumption
    diff = np.abs(margins[inner] - ref[inner])  # uneven FD next to samples: first order
    assert np.percentile(diff, 95) < 1e-6 and np.max(diff) < 0.02
    near = near_samples(margins, interval, T)
    assert near.shape == (T,) and np.all(near <= 0.1)
