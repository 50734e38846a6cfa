"""kbtool.vision.depth_evidence: the depth under an estimate; dense stereo where sparse is thin."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform
from kbtool.knowledge.viewpoints import look_at
from kbtool.vision.depth_evidence import (
    MIN_DEPTH_POINTS,
    MIN_SPARSE_POINTS,
    depth_support,
    missing_depth,
    scoring_features,
    wants_dense,
)
from kbtool.vision.features import FeatureParams, FrameFeatures
from kbtool.vision.recognition_types import EXPLAINED
from tests.test_self_localization import _plane_ctx


def _features(points: np.ndarray, corners: np.ndarray, dense: bool = False) -> FrameFeatures:
    return FrameFeatures(
        points,
        corners,
        np.zeros((1, 1, 3), np.uint8),
        np.zeros((1, 1), np.uint8),
        np.zeros((0, 4)),
        dense=dense,
    )


def _scoring_reference(points, corners, occ, width, height):
    """The plain way: one point at a time against the occluder depth at its pixel."""
    keep = []
    for p, c in zip(points, corners, strict=True):
        u = min(max(round(float(c[0])), 0), width - 1)
        v = min(max(round(float(c[1])), 0), height - 1)
        known = occ[v, u]
        keep.append(not (known > 0 and abs(p[2] - known) < EXPLAINED))
    return np.asarray(keep, dtype=bool)


def test_points_on_known_objects_are_dropped_as_the_plain_loop_drops_them():
    rng = np.random.default_rng(3)
    ctx = _plane_ctx(np.eye(4))
    cam = ctx.camera
    occ = np.zeros((cam.height, cam.width))
    occ[60:180, 100:220] = 0.8  # a known box 0.8 m away
    corners = rng.uniform([-5, -5], [cam.width + 5, cam.height + 5], (400, 2))
    z = rng.choice([0.8, 0.805, 1.2], 400)  # on it, just on it, behind it
    points = np.column_stack([rng.normal(size=(400, 2)), z])
    out = scoring_features(_features(points, corners), occ, cam, 0.0)
    keep = _scoring_reference(points, corners, occ, cam.width, cam.height)
    np.testing.assert_array_equal(out.points, points[keep])
    np.testing.assert_array_equal(out.corners, corners[keep])
    assert 0 < keep.sum() < 400
    # no occluders and sparse points: every point is kept
    same = scoring_features(_features(points, corners), None, cam, 0.005)
    np.testing.assert_array_equal(same.points, points)


def test_dense_points_are_thinned_to_one_per_voxel():
    ctx = _plane_ctx(np.eye(4))
    points = np.repeat(np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]]), 50, axis=0)
    points = points + np.random.default_rng(0).uniform(0, 0.001, points.shape)
    f = _features(points, np.zeros((100, 2)), dense=True)
    out = scoring_features(f, None, ctx.camera, 0.01)
    assert len(out.points) == 2


def test_the_depth_under_a_pose_is_the_shape_cues_count(kitchen_kb):
    from kbtool.vision.cue_models import build_models

    models = build_models(kitchen_kb, "cup")  # a cylinder 4 cm in radius, 10 cm tall
    T_cup = make_transform(np.eye(3), [0.9, 0.7, 0.9])
    T_world_cam = look_at(np.array([0.3, 0.7, 1.3]), np.array([0.9, 0.7, 0.95]))
    ctx = _plane_ctx(T_world_cam)
    # 30 points on the side facing the camera, 20 on the table 30 cm away
    a = np.linspace(-0.8, 0.8, 30) + np.pi
    side = np.column_stack([0.9 + 0.04 * np.cos(a), 0.7 + 0.04 * np.sin(a), np.full(30, 0.95)])
    far = np.column_stack([np.full(20, 1.2), np.linspace(0.6, 0.8, 20), np.full(20, 0.9)])
    pts = np.vstack([side, far])
    assert depth_support(T_cup, models, ctx, pts) == 30
    assert depth_support(T_cup, models, ctx, far) == 0
    assert depth_support(T_cup, models, ctx, np.zeros((0, 3))) == 0
    # the far side faces away: its points are no observation of the cup
    back = side.copy()
    back[:, 0] = 1.8 - back[:, 0]
    assert depth_support(T_cup, models, ctx, back) == 0


def test_dense_depth_is_wanted_only_for_sparse_stereo_with_too_few_points():
    stereo = SimpleNamespace(right_bgr=np.zeros((2, 2, 3)), stereo=object())
    rgbd = SimpleNamespace(right_bgr=None, stereo=None)
    sparse = _features(np.zeros((0, 3)), np.zeros((0, 2)))
    dense = _features(np.zeros((0, 3)), np.zeros((0, 2)), dense=True)
    auto = FeatureParams(stereo_dense_fallback=True)
    few = MIN_SPARSE_POINTS - 1
    assert wants_dense(stereo, sparse, auto, few)  # type: ignore[arg-type]
    assert not wants_dense(stereo, sparse, auto, MIN_SPARSE_POINTS)  # type: ignore[arg-type]
    assert not wants_dense(stereo, dense, auto, 0)  # type: ignore[arg-type]
    assert not wants_dense(rgbd, sparse, auto, 0)  # type: ignore[arg-type]
    assert not wants_dense(stereo, sparse, FeatureParams(), 0)  # type: ignore[arg-type]


@pytest.mark.parametrize("count", [0, 1, MIN_DEPTH_POINTS - 1])
def test_an_estimate_without_depth_under_it_has_a_missing_shape_cue(count):
    why = missing_depth(count)
    assert why is not None and why.startswith(f"only {count} measured point")
    assert "colour alone does not make it confident" in why
    assert missing_depth(MIN_DEPTH_POINTS) is None


def test_recognize_takes_stereo_depth_auto_and_names_the_choices(tmp_path):
    from typer.testing import CliRunner

    from kbtool.cli.app import app
    from tests.test_dense_stereo import write_noise_stereo_set

    h, w = 24, 32
    write_noise_stereo_set(tmp_path, h, w)
    r = CliRunner().invoke(app, ["recognize", str(tmp_path), "--stereo-depth", "auto"])
    assert r.exit_code in (0, 1), r.output
    assert "internal error" not in r.output and "Traceback" not in r.output
    bad = CliRunner().invoke(app, ["recognize", str(tmp_path), "--stereo-depth", "both"])
    assert bad.exit_code == 2
    assert "--stereo-depth must be auto, sparse or dense, not 'both'" in bad.output
