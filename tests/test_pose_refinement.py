"""kbtool.vision.pose_refinement: robust weights, associations, and the MAP Gauss-Newton."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.vision.pose_information import apparent_twist, twist_matrix
from kbtool.vision.pose_refinement import Rows, refine, surface_matches

from .test_self_localization import _kb


def test_tukey_weights_drop_outliers_on_each_measurement_kinds_own_scale():
    rng = np.random.default_rng(0)
    depth = np.concatenate([rng.normal(0, 0.1, 200), [3.0, -2.5]])  # two points off the surface
    edges = rng.normal(0, 0.5, 50)  # edges on a wider scale: all kept
    rows = Rows(np.zeros((252, 6)), np.concatenate([depth, edges]), 202)
    w = rows.weights()
    assert w[200] == 0.0 and w[201] == 0.0
    assert np.mean(w[:200]) > 0.85 and np.all(w[202:] > 0.3)


def _linear_rows(axes_measured, truth, T_known, c, rng):
    """300 noisy measurements per measured twist axis, 1 cm each (100 per metre)."""
    A = np.zeros((300 * len(axes_measured), 6))
    for k, ax in enumerate(axes_measured):
        A[300 * k : 300 * (k + 1), ax] = 100.0
    noise = rng.normal(0.0, 0.1, len(A))

    def rows(T: np.ndarray, gate: float) -> Rows:
        return Rows(A, A @ (apparent_twist(T_known, T, c) - truth) + noise, len(A))

    return rows


def test_refine_keeps_the_prior_where_nothing_is_measured():
    """Measurements of z, roll and pitch only: those reach the truth, x, y and yaw stay put."""
    c = np.array([-0.8, 0.0, 1.3])
    T_known = np.eye(4)
    truth = np.array([0.03, -0.02, 0.01, 0.02, -0.015, 0.01])
    rows = _linear_rows([2, 3, 4], truth, T_known, c, np.random.default_rng(2))
    start = twist_matrix(np.array([0.2, 0.1, 0.0, 0.0, 0.0, 0.05]), c)  # slid 22 cm, turned
    info = np.full(6, 0.05**-2)
    T, _ = refine(
        start, rows, lambda T: apparent_twist(T_known, T, c), info, list(range(6)), c, (30.0, 6.0)
    )
    d = apparent_twist(T_known, T, c)
    np.testing.assert_allclose(d[[2, 3, 4]], truth[[2, 3, 4]], atol=5e-4)
    np.testing.assert_allclose(d[[0, 1, 5]], 0.0, atol=1e-6)


def test_refine_of_a_floor_state_moves_only_x_y_and_yaw():
    c = np.array([0.0, -1.0, 1.2])
    truth = np.array([0.02, -0.01, 0.03, 0.01, 0.01, 0.02])  # z, roll, pitch cannot be followed
    rows = _linear_rows(range(6), truth, np.eye(4), c, np.random.default_rng(3))
    T, _ = refine(
        np.eye(4),
        rows,
        lambda T: apparent_twist(np.eye(4), T, c),
        np.full(6, 400.0),
        [0, 1, 5],
        c,
        (6.0, 6.0),
    )
    d = apparent_twist(np.eye(4), T, c)
    np.testing.assert_allclose(d[[0, 1, 5]], truth[[0, 1, 5]], atol=5e-4)
    np.testing.assert_allclose(d[[2, 3, 4]], 0.0, atol=1e-9)


def test_surface_matches_are_signed_and_face_the_camera(tmp_path):
    from kbtool.vision.cue_models import build_models

    kb = _kb(tmp_path, (0.5, 0.4, 0.4))
    models = build_models(kb, "block")
    mesh = kb.geometry("block").mesh
    T = kb.instance("block").T_world_object
    rng = np.random.default_rng(1)
    top = np.column_stack([rng.uniform(-0.2, 0.2, (50, 2)), np.full(50, 0.402)])  # 2 mm above
    back = np.column_stack(
        [np.full(20, 0.26), rng.uniform(-0.1, 0.1, 20), rng.uniform(0.1, 0.3, 20)]
    )
    far = np.array([[0.0, 0.0, 0.6]])  # 20 cm above: beyond the gate
    q, n, r = surface_matches(
        models, mesh, T, np.concatenate([top, back, far]), np.array([-1.0, 0.0, 1.2])
    )
    assert len(r) == 50  # the back face looks away from the camera; the far point is gated out
    np.testing.assert_allclose(r, 0.002, atol=1e-9)
    np.testing.assert_allclose(n, np.tile([0.0, 0.0, 1.0], (50, 1)), atol=1e-9)
    assert q[:, 2] == pytest.approx(np.full(50, 0.4))


def test_steps_stay_within_one_prior_spread_and_the_gate_narrows_once_settled():
    """A start slid 22 cm: 5 cm (one prior spread) at a time, and the gate waits for it."""
    c = np.array([-0.8, 0.0, 1.3])
    truth = np.zeros(6)
    inner = _linear_rows(range(6), truth, np.eye(4), c, np.random.default_rng(4))
    visited: list[tuple[np.ndarray, float]] = []

    def rows(T: np.ndarray, gate: float) -> Rows:
        visited.append((T.copy(), gate))
        return inner(T, gate)

    info = np.full(6, 0.05**-2)
    start = twist_matrix(np.array([0.2, 0.1, 0.0, 0.0, 0.0, 0.05]), c)
    T, _ = refine(
        start, rows, lambda T: apparent_twist(np.eye(4), T, c), info, list(range(6)), c, (30.0, 6.0)
    )
    np.testing.assert_allclose(apparent_twist(np.eye(4), T, c), truth, atol=1e-3)
    poses = [v[0] for v in visited[:-1]]  # the last call re-measures the end pose
    for a, b in zip(poses[:-1], poses[1:], strict=True):
        d = apparent_twist(a, b, c)
        assert np.sqrt(np.sum(info * d * d)) <= 1.0 + 1e-9
    gates = [v[1] for v in visited]
    assert gates[:3] == [30.0, 30.0, 30.0]  # still far off: the first width holds
    assert all(g0 >= g1 for g0, g1 in zip(gates[:-1], gates[1:], strict=True))
    assert gates[-1] == 6.0


def _tukey_weights_reference(r: np.ndarray, n_depth: int, floor: float) -> np.ndarray:
    """Tukey's biweight one residual at a time, each kind on its own MAD scale."""
    from kbtool.vision.pose_refinement import MIN_SCALE, TUKEY

    w = np.zeros(len(r))
    for lo, hi in ((0, n_depth), (n_depth, len(r))):
        part = list(r[lo:hi])
        if not part:
            continue
        med = sorted(part)[len(part) // 2] if len(part) % 2 else float(np.median(part))
        mad = float(np.median([abs(x - med) for x in part]))
        scale = min(max(1.4826 * mad, max(floor, MIN_SCALE)), 1.0)
        for i in range(lo, hi):
            u = r[i] / (TUKEY * scale)
            w[i] = (1 - u * u) ** 2 if abs(u) < 1 else 0.0
    return w


def test_tukey_weights_match_the_plain_loop():
    rng = np.random.default_rng(12)
    for floor in (0.0, 0.3, 1.0):
        r = np.concatenate([rng.normal(0, 0.4, 50), rng.normal(0, 3, 5), rng.normal(0, 0.2, 31)])
        m = Rows(np.zeros((len(r), 6)), r, 55)
        np.testing.assert_allclose(m.weights(floor), _tukey_weights_reference(r, 55, floor))
