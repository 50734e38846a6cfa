"""kbtool.geometry.so3: quaternion products, exp/log and averages."""

from __future__ import annotations

import numpy as np

from kbtool.geometry.so3 import (
    perturb,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_mean,
    quat_multiply,
)
from kbtool.geometry.transforms import quat_to_matrix


def test_exp_log_round_trip_and_product():
    rng = np.random.default_rng(0)
    w = rng.normal(0, 1, (50, 3))
    w = w / np.linalg.norm(w, axis=1, keepdims=True) * rng.uniform(0, 3, (50, 1))
    np.testing.assert_allclose(quat_log(quat_exp(w)), w, atol=1e-9)
    a, b = quat_exp(w[:25]), quat_exp(w[25:])
    np.testing.assert_allclose(
        quat_to_matrix(quat_multiply(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-12
    )
    ident = quat_multiply(a, quat_conjugate(a))
    np.testing.assert_allclose(ident, np.tile([0, 0, 0, 1.0], (25, 1)), atol=1e-12)


def test_mean_is_not_an_euler_average():
    # rotations about z by +-170 degrees: the mean is 180, not 0
    q = quat_exp(np.array([[0, 0, np.radians(170)], [0, 0, -np.radians(170)]]))
    m = quat_mean(q)
    assert abs(abs(quat_log(m)[2]) - np.pi) < 1e-9


def test_perturb_spread():
    rng = np.random.default_rng(1)
    q = np.tile([0, 0, 0, 1.0], (4000, 1))
    p = perturb(q, 0.1, rng)
    np.testing.assert_allclose(np.std(quat_log(p), axis=0), 0.1, rtol=0.05)
