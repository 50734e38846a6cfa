"""kbtool.vision.dense_stereo: the checks against slow references, and on a real Middlebury pair."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.vision.dense_stereo import (
    DenseStereoParams,
    _sgbm,
    dense_disparity,
    depth_noise_coefficient,
    estimate_noise,
    estimate_noise_reference,
    lr_consistent,
    lr_consistent_reference,
    texture_mask,
    texture_mask_reference,
)


def test_lr_consistent_matches_the_pixel_loop():
    rng = np.random.default_rng(3)
    H, W = 12, 30
    d_left = rng.uniform(-1, 8, (H, W)).astype(np.float32)
    # a right map that agrees with the left one where it can, plus noise and holes
    d_right = np.zeros((H, W), np.float32)
    for y in range(H):
        for x in range(W):
            if d_left[y, x] > 0 and 0 <= round(x - d_left[y, x]) < W:
                d_right[y, int(np.rint(x - d_left[y, x]))] = d_left[y, x]
    d_right += rng.normal(0, 1.0, (H, W)).astype(np.float32) * (rng.random((H, W)) < 0.3)
    d_right[rng.random((H, W)) < 0.1] = 0
    fast = lr_consistent(d_left, d_right, 1.0)
    np.testing.assert_array_equal(fast, lr_consistent_reference(d_left, d_right, 1.0))
    assert 0 < fast.sum() < (d_left > 0).sum()  # some kept, some rejected


def test_lr_consistent_rejects_a_disagreeing_right_map():
    d_left = np.full((4, 20), 3.0, np.float32)
    assert lr_consistent(d_left, np.full((4, 20), 3.5, np.float32), 1.0)[:, 3:].all()
    assert not lr_consistent(d_left, np.full((4, 20), 6.0, np.float32), 1.0).any()
    assert not lr_consistent(d_left, np.zeros((4, 20), np.float32), 1.0).any()
    assert not lr_consistent(d_left, d_left, 1.0)[:, :3].any()  # the match leaves the image


def test_texture_mask_matches_the_window_loop():
    rng = np.random.default_rng(4)
    g = np.clip(rng.normal(100, 3, (16, 21)), 0, 255).astype(np.uint8)
    g[:, 10:] = 100  # a flat half
    for thr in (0.5, 2.0, 4.0):
        fast = texture_mask(g, 5, thr)
        ref = texture_mask_reference(g, 5, thr)
        # float32 box filters against float64 windows: equal but at the threshold
        assert np.mean(fast == ref) > 0.98
    m = texture_mask(g, 5, 2.0)
    assert m[:, :7].mean() > 0.9 and not m[:, 13:].any()


def test_noise_estimate_matches_the_loop_and_finds_added_noise():
    rng = np.random.default_rng(5)
    ramp = np.tile(np.linspace(40, 200, 120), (90, 1))  # a ramp: no noise of its own
    for sigma in (1.0, 3.0, 6.0):
        g = ramp + rng.normal(0, sigma, ramp.shape)
        est = estimate_noise(g)
        assert est == pytest.approx(estimate_noise_reference(g), rel=1e-4)
        assert est == pytest.approx(sigma, rel=0.1)


def test_depth_noise_coefficient_is_the_derivative_of_f_b_over_d():
    f, b, sd = 500.0, 0.06, 0.5
    k = depth_noise_coefficient(f, b, sd)
    z = 0.8
    d = f * b / z
    assert k * z * z == pytest.approx(f * b / (d - sd / 2) - f * b / (d + sd / 2), rel=1e-3)


skimage_data = pytest.importorskip("skimage.data")


def test_checked_disparity_is_more_often_right_on_a_real_pair():
    """Middlebury's motorcycle (scikit-image): the checks remove more wrong than right pixels.

    Measured: 6.1 % of raw SGBM's pixels are off by more than 2 px, 5.6 % after
    the checks (a textured scene: the texture check removes little).
    """
    import cv2

    left, right, gt = skimage_data.stereo_motorcycle()
    gl = cv2.cvtColor(left, cv2.COLOR_RGB2GRAY)
    gr = cv2.cvtColor(right, cv2.COLOR_RGB2GRAY)
    params = DenseStereoParams()
    raw = _sgbm(gl, gr, 128, params)
    checked = dense_disparity(gl, gr, 128, params)
    known = np.isfinite(gt) & (gt > 0)

    def bad_rate(d):
        ok = known & (d > 0.5)
        return float(np.mean(np.abs(d[ok] - gt[ok]) > 2.0)), int(ok.sum())

    raw_bad, raw_n = bad_rate(raw)
    bad, n = bad_rate(checked)
    assert n > 0.3 * raw_n  # most of a textured scene survives
    assert bad < 0.95 * raw_bad, (bad, raw_bad)
    assert np.all(checked[checked > 0] == raw[checked > 0])  # kept pixels are unchanged


@pytest.mark.parametrize("shape", [(3, 3), (1, 100000), (100000, 1), (5, 60)])
def test_tiny_stereo_pair_with_dense_depth_is_an_empty_result_not_an_opencv_assert(shape, caplog):
    from kbtool.vision.dense_stereo import DenseStereoParams, dense_disparity

    rng = np.random.default_rng(0)
    left = rng.integers(0, 255, shape, dtype=np.uint8)
    d = dense_disparity(left, left.copy(), 64, DenseStereoParams())
    assert d.shape == shape and d.dtype == np.float32 and not d.any()
    assert "too small for dense matching" in caplog.text


def _calibration(w, h, tx):
    def mat(rows, cols, data):
        return f"  rows: {rows}\n  cols: {cols}\n  data: {data}\n"

    return (
        f"image_width: {w}\nimage_height: {h}\ncamera_matrix:\n"
        + mat(3, 3, [450.0, 0, w / 2, 0, 450.0, h / 2, 0, 0, 1])
        + "distortion_model: plumb_bob\ndistortion_coefficients:\n"
        + mat(1, 5, [0.0] * 5)
        + "rectification_matrix:\n"
        + mat(3, 3, [1.0, 0, 0, 0, 1, 0, 0, 0, 1])
        + "projection_matrix:\n"
        + mat(3, 4, [450.0, 0, w / 2, tx, 0, 450.0, h / 2, 0, 0, 0, 1, 0])
    )


def write_noise_stereo_set(folder, h, w):
    """A one-frame stereo folder of random images (h, w) with a 7 cm-baseline calibration."""
    from PIL import Image

    rng = np.random.default_rng(1)
    for side, tx in (("left", 0.0), ("right", -31.5)):
        (folder / f"{side}.yaml").write_text(_calibration(w, h, tx))
        (folder / side).mkdir()
        img = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
        Image.fromarray(img).save(folder / side / "000000.png")


@pytest.mark.parametrize("shape", [(3, 3), (1, 100000)])
def test_tiny_stereo_images_through_recognize_dense_end_cleanly(tmp_path, shape):
    from typer.testing import CliRunner

    from kbtool.cli.app import app

    h, w = shape
    write_noise_stereo_set(tmp_path, h, w)
    r = CliRunner().invoke(app, ["recognize", str(tmp_path), "--stereo-depth", "dense"])
    assert r.exit_code in (0, 1), r.output
    assert "internal error" not in r.output and "Traceback" not in r.output
