"""kbtool.vision.stereo_match on the real Middlebury pair scikit-image ships."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.vision.stereo_match import StereoParams, match_integer_reference, match_points

skimage_data = pytest.importorskip("skimage.data")


@pytest.fixture(scope="module")
def motorcycle():
    import cv2

    left, right, disp = skimage_data.stereo_motorcycle()
    gl = cv2.cvtColor(left, cv2.COLOR_RGB2GRAY)
    gr = cv2.cvtColor(right, cv2.COLOR_RGB2GRAY)
    corners = cv2.goodFeaturesToTrack(gl, 2000, 0.01, 5, blockSize=5).reshape(-1, 2)
    return gl, gr, disp, corners


def _accuracy(disp, corners, estimate):
    xi = np.rint(corners[:, 0]).astype(int)
    yi = np.rint(corners[:, 1]).astype(int)
    gt = disp[yi, xi]
    ok = np.isfinite(estimate) & np.isfinite(gt)
    return int(ok.sum()), float(np.mean(np.abs(estimate[ok] - gt[ok]) <= 1.0))


def test_real_stereo_points_are_accurate(motorcycle):
    gl, gr, disp, corners = motorcycle
    d, score = match_points(gl, gr, corners, StereoParams(d_max=100))
    kept, within = _accuracy(disp, corners, d)
    assert kept >= 500, kept
    assert within >= 0.90, within
    ref_kept, ref_within = _accuracy(
        disp, corners, match_integer_reference(gl, gr, corners, StereoParams(d_max=100))
    )
    assert ref_within < within - 0.05  # the plain integer search is clearly worse


def test_rejections_give_nan(motorcycle):
    gl, gr, _, _ = motorcycle
    flat = np.full_like(gl, 128)
    d, s = match_points(flat, flat, np.array([[100.0, 100.0], [2.0, 2.0]]))
    assert np.isnan(d).all() and np.isnan(s).all()


def test_synthetic_shift_is_recovered_to_subpixel():
    rng = np.random.default_rng(0)
    import cv2

    base = cv2.GaussianBlur((rng.random((120, 400)) * 255).astype(np.float32), (0, 0), 1.5)
    shift = 17.3
    M = np.float32([[1, 0, -shift], [0, 1, 0]])
    right = cv2.warpAffine(base, M, (400, 120), flags=cv2.INTER_CUBIC)
    left8, right8 = base.astype(np.uint8), np.clip(right, 0, 255).astype(np.uint8)
    pts = np.array([[x, 60.0] for x in range(80, 360, 20)])
    d, _ = match_points(left8, right8, pts, StereoParams(d_max=40, min_score=0.5))
    assert np.nanmedian(np.abs(d - shift)) < 0.2
