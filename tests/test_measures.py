"""kbtool.simulation.measures: the support margin against a plain reference, tilts, pose changes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.simulation.measures import hull_margin, pose_change, quat_xyzw_tilt, rotation_angle


def _margin_reference(points: np.ndarray, p: np.ndarray) -> float:
    """Signed distance to the convex hull by brute force over every directed hull edge."""
    best_out, best_in, inside = np.inf, np.inf, True
    n = len(points)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            a, b = points[i], points[j]
            e = b - a
            if np.linalg.norm(e) < 1e-9:
                continue
            cross = e[0] * (points[:, 1] - a[1]) - e[1] * (points[:, 0] - a[0])
            if np.all(cross >= -1e-9):  # a hull edge, counter-clockwise
                normal = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward
                d = float(np.dot(p - a, normal))
                if d > 0:
                    inside = False
                    u = np.clip(np.dot(p - a, e) / np.dot(e, e), 0.0, 1.0)
                    best_out = min(best_out, float(np.linalg.norm(p - (a + u * e))))
                best_in = min(best_in, -d)
    return best_in if inside else -best_out


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000))
def test_hull_margin_matches_the_reference(seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.2, 0.2, size=(int(rng.integers(3, 12)), 2))
    p = rng.uniform(-0.3, 0.3, size=2)
    got, want = hull_margin(pts, p), _margin_reference(pts, p)
    if want >= 0:  # inside, the distance to the nearest edge
        assert got == pytest.approx(want, abs=1e-5)  # points rounded to 1 um
    else:  # outside, the support-function distance is a lower bound of the true one
        assert got < 0 and -got <= -want + 1e-5


def test_hull_margin_of_a_square():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert hull_margin(sq, np.array([0.5, 0.5])) == pytest.approx(0.5)
    assert hull_margin(sq, np.array([1.5, 0.5])) == pytest.approx(-0.5)
    assert hull_margin(np.zeros((0, 2)), np.zeros(2)) == -np.inf
    assert hull_margin(sq[:2], np.array([0.5, 1.0])) == pytest.approx(-1.0)  # a segment


@given(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
def test_tilt_of_a_quaternion_is_its_z_axis_from_the_vertical(roll, pitch):
    cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    q = np.array([sr * cp, cr * sp, -sr * sp, cr * cp])  # xyzw of Rx(roll) Ry(pitch)
    Rx = np.array([[1, 0, 0], [0, np.cos(roll), -np.sin(roll)], [0, np.sin(roll), np.cos(roll)]])
    c, s = np.cos(pitch), np.sin(pitch)
    Ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    z = (Rx @ Ry)[:, 2]
    assert quat_xyzw_tilt(q) == pytest.approx(np.arccos(np.clip(z[2], -1, 1)), abs=1e-6)


def test_pose_change():
    T0, T1 = np.eye(4), np.eye(4)
    T1[:3, 3] = [0.03, 0.04, 0.0]
    c, s = np.cos(0.3), np.sin(0.3)
    T1[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    assert pose_change(T0, T1) == pytest.approx((0.05, 0.3))
    assert rotation_angle(np.eye(3)) == 0.0
