"""kbtool.sensors.tf_tree: static and interpolated transforms up a frame tree."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.sensors.tf_tree import TfTree


def _T(x: float, yaw: float) -> np.ndarray:
    return make_transform(rpy_to_matrix([0, 0, yaw]), [x, 0, 0])


def test_chain_and_interpolation():
    tf = TfTree(tolerance=0.05)
    tf.add("world", "base", 0.0, _T(0.0, 0.0), static=False)
    tf.add("world", "base", 1.0, _T(1.0, 0.4), static=False)
    tf.add("base", "cam", 0.0, _T(0.1, 0.0), static=True)
    T = tf.lookup("world", "cam", 0.5)
    np.testing.assert_allclose(T, _T(0.5, 0.2) @ _T(0.1, 0.0), atol=1e-12)
    assert tf.lookup("world", "cam", 1.2) is None  # beyond the samples by more than 50 ms
    assert tf.lookup("map", "cam", 0.5) is None  # world frame not in the tree
    np.testing.assert_array_equal(tf.lookup("cam", "cam", 3.0), np.eye(4))
    assert tf.frames() == {"world", "base", "cam"}


@settings(max_examples=50, deadline=None)
@given(st.floats(0, 1), st.floats(-3, 3), st.floats(-3, 3))
def test_interpolation_matches_the_plain_formula(a, y0, y1):
    tf = TfTree()
    tf.add("w", "c", 0.0, _T(0.0, y0), static=False)
    tf.add("w", "c", 1.0, _T(2.0, y1), static=False)
    T = tf.lookup("w", "c", a)
    assert T is not None
    np.testing.assert_allclose(T[0, 3], 2.0 * a, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)
    # rotation about z only: the angle goes along the shorter arc
    d = (y1 - y0 + np.pi) % (2 * np.pi) - np.pi
    want = rpy_to_matrix([0, 0, y0 + a * d])
    np.testing.assert_allclose(T[:3, :3], want, atol=1e-6)
