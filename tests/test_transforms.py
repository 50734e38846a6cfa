"""kbtool.geometry.transforms: rotations and transforms, checked against each other."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.geometry.transforms import (
    invert_transform,
    make_transform,
    matrix_to_quat,
    matrix_to_rpy,
    quat_to_matrix,
    rotation_angle,
    rpy_to_matrix,
)

angles = st.floats(-np.pi, np.pi, allow_nan=False)


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@given(angles, angles, angles)
@settings(max_examples=200)
def test_rpy_matches_urdf_convention(r, p, y):
    np.testing.assert_allclose(rpy_to_matrix([r, p, y]), _rz(y) @ _ry(p) @ _rx(r), atol=1e-12)


@given(angles, st.floats(-1.5, 1.5), angles)
@settings(max_examples=200)
def test_rpy_round_trip(r, p, y):
    R = rpy_to_matrix([r, p, y])
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(R)), R, atol=1e-9)


@given(angles, angles, angles)
@settings(max_examples=200)
def test_quaternion_round_trip(r, p, y):
    R = rpy_to_matrix([r, p, y])
    q = matrix_to_quat(R)
    assert abs(np.linalg.norm(q) - 1) < 1e-12 and q[3] >= 0
    np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-9)


def test_vectorised_over_leading_axes():
    rng = np.random.default_rng(0)
    rpy = rng.uniform(-3, 3, size=(5, 7, 3))
    R = rpy_to_matrix(rpy)
    assert R.shape == (5, 7, 3, 3)
    np.testing.assert_allclose(R[2, 3], rpy_to_matrix(rpy[2, 3]))
    q = matrix_to_quat(R)
    assert q.shape == (5, 7, 4)
    np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-9)


def test_known_quaternion():
    # 90 degrees about z
    np.testing.assert_allclose(
        quat_to_matrix([0, 0, np.sqrt(0.5), np.sqrt(0.5)]), _rz(np.pi / 2), atol=1e-12
    )


def test_invert_transform():
    T = make_transform(rpy_to_matrix([0.3, -0.2, 1.0]), [1.0, 2.0, 3.0])
    np.testing.assert_allclose(invert_transform(T) @ T, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(invert_transform(T), np.linalg.inv(T), atol=1e-12)


def test_rotation_angle():
    assert np.isclose(rotation_angle(_rz(0.7)), 0.7)
    assert np.isclose(rotation_angle(np.eye(3)), 0.0)


def test_non_rotations_matches_the_one_at_a_time_reference():
    from kbtool.geometry.transforms import _non_rotations_reference, non_rotations

    rng = np.random.default_rng(3)
    R = np.stack([rpy_to_matrix(rng.uniform(-3, 3, 3)) for _ in range(40)])
    R[3] *= 2.0
    R[7] = np.diag([1.0, 1.0, -1.0])
    R[11, 0, 0] = np.nan
    R[13] = 1e308
    R[17] = 0.0
    R[19] += 1e-6  # within the tolerance
    fast, slow = non_rotations(R), _non_rotations_reference(R)
    np.testing.assert_array_equal(fast, slow)
    assert fast.tolist() == [3, 7, 11, 13, 17]
    assert non_rotations(np.zeros((0, 3, 3))).tolist() == []
