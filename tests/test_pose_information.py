"""kbtool.vision.pose_information: measurement information about a twist, and weak directions."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.vision.pose_information import (
    depth_rows,
    depth_rows_reference,
    edge_rows,
    edge_rows_reference,
    observability,
    twist_move,
)


def depth_information(pts, normals, centre, sigma):
    J = depth_rows(pts, normals, centre)
    return J.T @ J / sigma**2


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_depth_information_matches_numerical_differences():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(40, 3))
    normals = _unit(rng.normal(size=(40, 3)))
    centre = np.array([0.2, -0.5, 1.1])
    fast = depth_rows(pts, normals, centre)
    slow = depth_rows_reference(pts, normals, centre)
    np.testing.assert_allclose(fast, slow, rtol=1e-5, atol=1e-7)


def test_edge_information_matches_numerical_differences():
    rng = np.random.default_rng(4)
    K = np.array([[500.0, 1.5, 320.0], [0.0, 510.0, 240.0], [0.0, 0.0, 1.0]])  # with skew
    T_cw = np.eye(4)
    T_cw[:3, 3] = [0.1, -0.2, 0.3]
    ends = np.column_stack([rng.uniform(-0.4, 0.4, (30, 2)), rng.uniform(0.6, 1.5, 30)])
    m = _unit(rng.normal(size=(30, 2)))
    centre = np.array([0.0, 0.1, -0.2])
    fast = edge_rows(ends, m, T_cw, K, centre)
    slow = edge_rows_reference(ends, m, T_cw, K, centre)
    np.testing.assert_allclose(fast, slow, rtol=1e-5, atol=1e-4)


def test_twist_move_turns_about_the_centre():
    c = np.array([1.0, 2.0, 3.0])
    moved = twist_move(c[None], np.array([0.0, 0.0, 0.0, 0.3, -0.2, 0.1]), c)
    np.testing.assert_allclose(moved[0], c)  # the centre stays put under a pure rotation


def test_a_plane_alone_leaves_the_slide_and_the_turn_about_its_normal_open():
    """Depth of a table top: height, roll and pitch are measured; x, y and yaw are not."""
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(-0.5, 0.5, (500, 2)), np.full(500, 0.75)])
    normals = np.tile([0.0, 0.0, 1.0], (500, 1))
    H = depth_information(pts, normals, np.array([-0.8, 0.0, 1.3]), 0.01)
    assert np.linalg.matrix_rank(H, tol=1e-6 * np.abs(H).max()) == 3
    obs = observability(H, list(range(6)), (0.05, 0.05), (0.02, 0.02))
    assert obs.weak_translation_std == pytest.approx(0.05, rel=1e-3)  # the prior's
    assert abs(obs.weak_translation[2]) < 1e-6  # the weak direction lies in the plane
    assert obs.std[2] < 0.003  # height is known (to a few mm)
    assert len(obs.reasons) == 2 and "slide" in obs.reasons[0]


def test_two_crossing_planes_and_an_end_pin_everything():
    """Top, front face and a side face (a table corner): no weak direction."""
    rng = np.random.default_rng(6)
    top = np.column_stack([rng.uniform(-0.5, 0.5, (300, 2)), np.full(300, 0.75)])
    front = np.column_stack(
        [np.full(300, -0.5), rng.uniform(-0.35, 0.35, 300), rng.uniform(0.0, 0.75, 300)]
    )
    side = np.column_stack(
        [rng.uniform(-0.5, 0.5, 300), np.full(300, -0.35), rng.uniform(0.0, 0.75, 300)]
    )
    pts = np.concatenate([top, front, side])
    normals = np.concatenate(
        [
            np.tile([0, 0, 1.0], (300, 1)),
            np.tile([-1.0, 0, 0], (300, 1)),
            np.tile([0, -1.0, 0], (300, 1)),
        ]
    )
    H = depth_information(pts, normals, np.array([-1.2, -0.8, 1.4]), 0.01)
    obs = observability(H, list(range(6)), (0.05, 0.05), (0.02, 0.02))
    assert obs.reasons == []
    assert obs.weak_translation_std < 0.005 and obs.weak_rotation_std < 0.005


def test_a_floor_state_space_reports_only_its_axes():
    H = np.diag([1e6, 1.0, 1e6, 1e6, 1e6, 1e6])  # y unmeasured
    axes = [0, 1, 5]
    obs = observability(H[np.ix_(axes, axes)], axes, (0.05, 0.05), (0.02, 0.02))
    np.testing.assert_allclose(np.abs(obs.weak_translation), [0, 1, 0], atol=1e-9)
    assert obs.std[2] == 0.0 and obs.std[3] == 0.0  # fixed axes
    assert len(obs.reasons) == 1 and "[0.0, 1.0, 0.0]" in obs.reasons[0]
