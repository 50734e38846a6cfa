"""kbtool.planning.support_polygon: foot rectangles, the polygon and the CoM margin."""

from __future__ import annotations

import numpy as np

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon


def test_two_feet_polygon_and_margin():
    left = foot_corners(make_transform(None, [0, 0.09, 0]), (0.2, 0.1))
    right = foot_corners(make_transform(None, [0, -0.09, 0]), (0.2, 0.1))
    planes = support_polygon(np.concatenate([left, right]))
    assert (
        com_margin(planes, np.array([0.0, 0.0])) == np.float64(0.1)
        or abs(com_margin(planes, np.array([0.0, 0.0])) - 0.1) < 1e-12
    )
    assert abs(com_margin(planes, np.array([0.05, 0.0])) - 0.05) < 1e-12
    assert com_margin(planes, np.array([0.2, 0.0])) < 0


def test_rotated_foot_corners():
    c = foot_corners(make_transform(rpy_to_matrix([0, 0, np.pi / 2]), [1, 0, 0]), (0.2, 0.1))
    np.testing.assert_allclose(sorted(c[:, 0]), [0.95, 0.95, 1.05, 1.05], atol=1e-12)
    np.testing.assert_allclose(sorted(c[:, 1]), [-0.1, -0.1, 0.1, 0.1], atol=1e-12)
