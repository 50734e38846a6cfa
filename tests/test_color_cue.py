"""kbtool.vision.color_cue: bins, Bhattacharyya, and integral histograms against cv2.calcHist."""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.schema.visual import ColorCue
from kbtool.vision.color_cue import (
    ColorModel,
    IntegralHistogram,
    bhattacharyya,
    bin_image,
    color_log_likelihood,
    color_log_likelihood_reference,
    histogram,
    projected_boxes,
)


def hsv_image(rng):
    hsv = np.zeros((120, 160, 3), np.uint8)
    hsv[..., 0] = rng.integers(0, 180, hsv.shape[:2])
    hsv[..., 1] = rng.integers(0, 256, hsv.shape[:2])
    hsv[..., 2] = rng.integers(0, 256, hsv.shape[:2])
    return hsv


def test_achromatic_bins():
    cue = ColorCue(bins={"h": 4, "s": 2, "v": 2})
    hsv = np.array([[[10, 200, 200], [10, 10, 200], [10, 200, 10]]], np.uint8)
    b = bin_image(hsv, cue)
    assert b[0, 0] < 16 and b[0, 1] == 16 and b[0, 2] == 17  # chromatic, white, black


def test_bhattacharyya():
    h = np.array([0.5, 0.5, 0.0])
    assert bhattacharyya(h, h) == 0.0
    assert bhattacharyya(h, np.array([0.0, 0.0, 1.0])) == 1.0


def test_integral_matches_calchist_per_box():
    rng = np.random.default_rng(0)
    cue = ColorCue(bins={"h": 8, "s": 2, "v": 2})
    bins = bin_image(hsv_image(rng), cue)
    refs = np.stack([histogram(bins[:40, :40], cue.size()), histogram(bins[60:, 80:], cue.size())])
    model = ColorModel(cue, refs, ["a", "b"], 0.2)
    integral = IntegralHistogram.build(bins, model.used_bins, stride=2)
    x0 = rng.integers(0, 140, 300)
    y0 = rng.integers(0, 100, 300)
    boxes = np.c_[x0, y0, x0 + rng.integers(4, 60, 300), y0 + rng.integers(4, 60, 300)]
    boxes = (boxes // 2) * 2
    fast, best = color_log_likelihood(boxes, model, integral, min_pixels=10)
    ref = color_log_likelihood_reference(boxes, model, bins, stride=2, min_pixels=10)
    np.testing.assert_allclose(fast, ref, rtol=1e-6, atol=1e-9)
    assert set(best) <= {0, 1}


def test_masked_pixels_do_not_count():
    bins = np.zeros((10, 10), np.int32)
    mask = np.ones((10, 10), bool)
    mask[:, 5:] = False
    ih = IntegralHistogram.build(bins, np.array([0]), stride=1, mask=mask)
    counts, total = ih.counts(np.array([[0, 0, 10, 10]]))
    assert counts[0, 0] == 50 and total[0] == 50


def test_projected_boxes_shrink_and_clip():
    uv = np.array([[[10, 10], [30, 50]], [[-20, -20], [700, 700]]], float)
    boxes = projected_boxes(uv, np.ones((2, 2)), 640, 480, scale=0.5)
    np.testing.assert_allclose(boxes[0], [15.25, 20.25, 25.75, 40.75])
    np.testing.assert_allclose(boxes[1], [160.25, 160.25, 520.75, 480.0])
    assert np.all(projected_boxes(uv, -np.ones((2, 2)), 640, 480) == 0)


def _cup_samples():
    import trimesh

    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1)
    pts, face = trimesh.sample.sample_surface_even(mesh, 200, seed=0)
    return np.asarray(pts), np.asarray(mesh.face_normals)[face]


def test_silhouette_bins_match_the_one_at_a_time_reference():
    from kbtool.geometry.transforms import make_transform, rpy_to_matrix
    from kbtool.vision.color_cue import silhouette_bins, silhouette_bins_reference

    rng = np.random.default_rng(3)
    pts, nrm = _cup_samples()
    K = np.array([[150.0, 0, 80], [0, 150, 60], [0, 0, 1]])
    bins = rng.integers(0, 10, (120, 160)).astype(np.int32)
    occ = np.zeros((120, 160))
    occ[:, :40] = 0.3  # a known object in front of the left quarter
    T = np.stack([make_transform(rpy_to_matrix(rng.normal(0, 1, 3)),
                                 [rng.normal(0, 0.1), rng.normal(0, 0.1), rng.uniform(0.4, 0.8)])
                  for _ in range(12)])
    fast = silhouette_bins(T, pts, nrm, K, bins, occ)
    np.testing.assert_array_equal(fast, silhouette_bins_reference(T, pts, nrm, K, bins, occ))
    # about half the samples of a convex object face the camera
    visible = (fast >= 0).mean()
    assert 0.2 < visible < 0.6


def test_silhouette_window_prefers_the_true_pose_over_a_shifted_one():
    from kbtool.geometry.transforms import make_transform
    from kbtool.vision.color_cue import silhouette_bins, silhouette_log_likelihood

    pts, nrm = _cup_samples()
    K = np.array([[300.0, 0, 80], [0, 300, 60], [0, 0, 1]])
    T0 = make_transform(np.eye(3), [0.0, 0.0, 0.6])
    # paint the object's own pixels bin 1 on a bin-0 background
    seen = silhouette_bins(T0[None], pts, nrm, K, np.ones((120, 160), np.int32), None)
    assert (seen >= 0).sum() > 20  # the cap facing the camera
    img = np.zeros((120, 160), np.int32)
    uv = (K @ (pts + T0[:3, 3]).T).T
    u, v = np.rint(uv[:, 0] / uv[:, 2]).astype(int), np.rint(uv[:, 1] / uv[:, 2]).astype(int)
    for du in range(-3, 4):
        for dv in range(-3, 4):
            img[np.clip(v + dv, 0, 119), np.clip(u + du, 0, 159)] = 1
    cue = ColorCue(bins={"h": 2, "s": 1, "v": 1}, achromatic={"enabled": False})
    model = ColorModel(cue, np.array([[0.0, 1.0]]), ["only"], 0.2)
    shifted = T0.copy()
    shifted[0, 3] += 0.03
    ll, _ = silhouette_log_likelihood(
        silhouette_bins(np.stack([T0, shifted]), pts, nrm, K, img, None), model)
    assert ll[0] == 0.0 and ll[1] < -1.0


def test_silhouette_likelihood_matches_one_particle_at_a_time():
    from kbtool.vision.color_cue import silhouette_log_likelihood, silhouette_log_likelihood_reference

    rng = np.random.default_rng(8)
    cue = ColorCue(bins={"h": 4, "s": 2, "v": 2}, achromatic={"enabled": True})
    n_bins = cue.size()
    refs = rng.random((3, n_bins)) * (rng.random(n_bins) < 0.4)  # some bins never used
    model = ColorModel(cue, refs / refs.sum(axis=1, keepdims=True), ["a", "b", "c"], 0.2)
    bins = rng.integers(0, n_bins, (50, 80)).astype(np.int32)
    bins[rng.random(bins.shape) < 0.5] = -1
    bins[:5, 10:] = -1  # too few usable samples: the worst score
    fast, best = silhouette_log_likelihood(bins, model)
    np.testing.assert_allclose(fast, silhouette_log_likelihood_reference(bins, model), rtol=1e-12)
    assert np.all(fast[:5] == -1.0 / (2 * 0.2**2)) and best.shape == (50,)
