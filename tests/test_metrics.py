"""kbtool.evaluation.metrics: hand-computed errors, symmetries, ADD and ADD-S."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kbtool.evaluation.metrics import (
    add,
    adds,
    adds_reference,
    best_symmetry,
    diameter,
    model_points,
    pose_errors,
)
from kbtool.geometry.transforms import axis_rotation, make_transform, rpy_to_matrix
from kbtool.knowledge.schema.visual import Symmetry

NONE = Symmetry()
CUP = Symmetry(type="continuous", axis=[0, 0, 1])


def T(rpy=(0, 0, 0), t=(0, 0, 0)):
    return make_transform(rpy_to_matrix(np.asarray(rpy, float)), np.asarray(t, float))


def test_hand_computed_offsets():
    gt = T((0.1, 0.2, 0.3), (0.1, 0.0, 0.8))
    est = gt @ T((0, 0, np.radians(7)), (0.03, 0.04, 0))  # 5 cm, 7 degrees about model z
    te, re = pose_errors(est, gt, NONE)
    assert te == pytest.approx(0.05)
    assert np.degrees(re) == pytest.approx(7)


def test_symmetric_cup_rotated_about_its_axis_has_zero_rotation_error():
    gt = T((0.3, -0.1, 0.2), (0.0, 0.1, 0.6))
    for angle in (0.37, 1.9, -2.8, np.pi):
        est = gt @ T((0, 0, angle))
        te, re = pose_errors(est, gt, CUP)
        assert te == pytest.approx(0, abs=1e-12)
        assert re == pytest.approx(0, abs=1e-7)
        assert np.degrees(pose_errors(est, gt, NONE)[1]) == pytest.approx(np.degrees(abs(angle)))


def test_symmetry_leaves_tilt_errors():
    gt = T(t=(0, 0, 1))
    est = gt @ T((np.radians(12), 0, 1.0))  # tilt about x after spinning about z
    _, re = pose_errors(est, gt, CUP)
    assert np.degrees(re) == pytest.approx(12, abs=1e-6)


def test_offset_axis_moves_the_origin():
    sym = Symmetry(type="continuous", axis=[0, 0, 1], offset=[0.1, 0, 0])
    S = best_symmetry(T((0, 0, 0.5)), T(), sym)
    np.testing.assert_allclose(S[:3, :3], axis_rotation([0, 0, 1], 0.5), atol=1e-12)
    np.testing.assert_allclose(S[:3, :3] @ [0.1, 0, 0] + S[:3, 3], [0.1, 0, 0], atol=1e-12)


def test_discrete_symmetry():
    box = Symmetry(type="discrete", axis=[0, 0, 1], order=4)
    gt = T(t=(0, 0, 1))
    est = gt @ T((0, 0, np.pi / 2 + 0.05))
    _, re = pose_errors(est, gt, box)
    assert re == pytest.approx(0.05)


def test_add_and_adds():
    pts = model_points(trimesh.creation.box(extents=[0.1, 0.2, 0.3]), 300, seed=1)
    gt = T((0.1, 0, 0), (0, 0, 1))
    est = gt @ T(t=(0.01, 0, 0))
    assert add(pts, est, gt) == pytest.approx(0.01)
    assert adds(pts, est, gt) <= add(pts, est, gt)
    assert adds(pts, est, gt) == pytest.approx(adds_reference(pts, est, gt), rel=1e-12)
    rot = gt @ T((0, 0, np.pi))
    assert adds(pts, rot, gt) < 0.2 * add(pts, rot, gt)


def test_model_points_and_diameter():
    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    pts = model_points(box, 500, seed=0)
    assert pts.shape == (500, 3)
    np.testing.assert_array_equal(pts, model_points(box, 500, seed=0))
    assert np.all(np.abs(pts) <= [0.05 + 1e-12, 0.1 + 1e-12, 0.15 + 1e-12])
    assert diameter(box) == pytest.approx(np.sqrt(0.01 + 0.04 + 0.09))
