"""kbtool.evaluation.bop_recall: MSSD / MSPD and their recall, as BOP defines them."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.evaluation.bop_recall import (
    Candidate,
    mspd,
    mssd,
    mssd_reference,
    recall,
    symmetry_transforms,
)
from kbtool.evaluation.metrics import symmetry_about
from kbtool.geometry.transforms import make_transform, rpy_to_matrix

K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])


def _pts(rng, n=60):
    return rng.uniform(-0.05, 0.05, (n, 3))


def test_symmetry_set_sizes():
    assert symmetry_transforms(np.zeros((0, 4, 4)), []).shape == (1, 4, 4)
    flip = symmetry_about(np.array([1.0, 0, 0]), np.zeros(3), np.pi)[None]
    assert symmetry_transforms(flip, []).shape == (2, 4, 4)
    cont = [(np.array([0, 0, 1.0]), np.zeros(3))]
    n = int(np.ceil(np.pi / 0.01))
    S = symmetry_transforms(flip, cont)
    assert S.shape == (2 * n, 4, 4)
    np.testing.assert_allclose(S[0], np.eye(4), atol=1e-12)


def test_mssd_matches_the_plain_loop():
    rng = np.random.default_rng(0)
    pts = _pts(rng)
    syms = symmetry_transforms(np.zeros((0, 4, 4)), [(np.array([0, 0, 1.0]), np.zeros(3))], 0.3)
    for _ in range(5):
        T_gt = make_transform(
            rpy_to_matrix(rng.uniform(-3, 3, 3)), rng.uniform(-0.2, 0.2, 3) + [0, 0, 1]
        )
        T_est = T_gt @ make_transform(rpy_to_matrix(rng.normal(0, 0.1, 3)), rng.normal(0, 0.01, 3))
        assert mssd(T_est, T_gt, pts, syms) == pytest.approx(mssd_reference(T_est, T_gt, pts, syms))


def test_symmetric_turn_costs_nothing():
    rng = np.random.default_rng(1)
    pts = _pts(rng)
    syms = symmetry_transforms(np.zeros((0, 4, 4)), [(np.array([0, 0, 1.0]), np.zeros(3))])
    T_gt = make_transform(rpy_to_matrix([0.3, -0.2, 0.1]), [0.05, 0.0, 0.8])
    n = int(np.ceil(np.pi / 0.01))
    T_est = T_gt @ symmetry_about(np.array([0, 0, 1.0]), np.zeros(3), 2 * np.pi * 17 / n)
    assert mssd(T_est, T_gt, pts, syms) < 1e-12
    assert mspd(T_est, T_gt, pts, syms, K) < 1e-9
    no_sym = symmetry_transforms(np.zeros((0, 4, 4)), [])
    assert mssd(T_est, T_gt, pts, no_sym) > 0.01


def test_recall_counts_thresholds_and_matching():
    n_gt = {(1, 0, 5): 2}
    dia = {5: 0.1}
    # errors 0.012 m (correct from the 0.15 * D threshold on) and 0.3 px
    good = Candidate((1, 0, 5), 0.9, np.array([0.012, 0.5]), np.array([0.3, 80.0]))
    r = recall([good], n_gt, dia, 640)
    # one of two instances matched at 8 of 10 MSSD thresholds, at every MSPD threshold
    assert r["AR_MSSD"] == pytest.approx(0.5 * 8 / 10)
    assert r["AR_MSPD"] == pytest.approx(0.5)
    # a second estimate of the same instance does not count twice; only n_gt best count
    dup = Candidate((1, 0, 5), 0.8, np.array([0.011, 0.6]), np.array([0.2, 90.0]))
    worse = Candidate((1, 0, 5), 0.1, np.array([0.5, 0.001]), np.array([99.0, 0.1]))
    r2 = recall([good, dup, worse], n_gt, dia, 640)
    assert r2["AR_MSSD"] == pytest.approx(r["AR_MSSD"])
    assert recall([], n_gt, dia, 640)["AR"] == 0.0
