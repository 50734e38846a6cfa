"""kbtool.vision.background_ring: the ring round the colour window, fast against plain."""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.schema.visual import ColorCue
from kbtool.vision.color_cue import ColorModel, IntegralHistogram, bin_image, histogram

from .test_color_cue import hsv_image


def ring_case(rng):
    cue = ColorCue(bins={"h": 8, "s": 2, "v": 2})
    hsv = hsv_image(rng)
    hsv[20:80, 30:110, 0] = rng.integers(0, 30, (60, 80))  # a reddish region
    hsv[20:80, 30:110, 1:] = 220
    bins = bin_image(hsv, cue)
    refs = np.stack([histogram(bins[30:50, 40:60], cue.size()), histogram(bins[:20], cue.size())])
    return cue, bins, ColorModel(cue, refs, ["a", "b"], 0.2)


def test_ring_matches_reference():
    from kbtool.vision.background_ring import ring_log_likelihood, ring_log_likelihood_reference

    rng = np.random.default_rng(3)
    _, bins, model = ring_case(rng)
    mask = np.ones(bins.shape, bool)
    mask[:30, 100:] = False  # a known object nearer than the target
    integral = IntegralHistogram.build(bins, model.used_bins, stride=2, mask=mask)
    x0, y0 = rng.integers(-10, 140, 200), rng.integers(-10, 100, 200)
    inner = np.c_[x0, y0, x0 + rng.integers(4, 50, 200), y0 + rng.integers(4, 50, 200)]
    inner = ((inner // 2) * 2).astype(float)
    m = 2 * rng.integers(1, 8, 200)[:, None]
    outer = inner + np.c_[-m, -m, m, m]
    cond = rng.integers(0, 2, 200)
    fast = ring_log_likelihood(inner, outer, cond, model, integral, min_pixels=10)
    ref = ring_log_likelihood_reference(inner, outer, cond, model, bins, mask, 2, min_pixels=10)
    np.testing.assert_allclose(fast, ref, rtol=1e-6, atol=1e-9)
    assert np.all(fast <= 0) and np.any(fast < 0)


def test_ring_penalises_a_window_inside_a_bigger_object_of_its_colour():
    from kbtool.vision.background_ring import ring_boxes, ring_log_likelihood

    cue = ColorCue(bins={"h": 8, "s": 2, "v": 2}, achromatic={"enabled": False})
    hsv = np.zeros((120, 160, 3), np.uint8)
    hsv[..., 0], hsv[..., 1], hsv[..., 2] = 100, 200, 200  # blue-green scene
    hsv[40:60, 20:40, 0] = 0  # the object: a red 20 px square
    hsv[30:90, 90:150, 0] = 0  # a bigger red box
    bins = bin_image(hsv, cue)
    model = ColorModel(cue, histogram(bins[40:60, 20:40], cue.size())[None], ["red"], 0.2)
    integral = IntegralHistogram.build(bins, model.used_bins, stride=2)
    # window samples: the object's square, and the same square inside the bigger box
    us, vs = np.meshgrid(np.arange(20, 40, 2), np.arange(40, 60, 2))
    u = np.stack([us.ravel(), us.ravel() + 90])
    v = np.stack([vs.ravel(), vs.ravel() + 20])
    ok = np.ones(u.shape, bool)
    inner, outer = ring_boxes(u, v, ok, np.array([1.0, 1.0]), 500.0, 0.016)
    np.testing.assert_array_equal(inner[0], [20, 40, 39, 59])
    np.testing.assert_allclose(outer[0] - inner[0], [-8, -8, 8, 8])
    ll = ring_log_likelihood(inner, outer, np.zeros(2, int), model, integral)
    assert ll[0] == 0.0 and ll[1] < -5.0
    # a particle without usable samples has an empty window and adds nothing
    inner, outer = ring_boxes(u, v, np.zeros(u.shape, bool), np.ones(2), 500.0, 0.016)
    assert np.all(inner == 0) and np.all(outer == 0)
    assert np.all(ring_log_likelihood(inner, outer, np.zeros(2, int), model, integral) == 0)


def test_depth_aware_ring_matches_reference():
    from kbtool.vision.background_ring import (
        ring_at_depth_log_likelihood,
        ring_histograms_at_depth,
        ring_log_likelihood_reference,
    )

    rng = np.random.default_rng(5)
    _, bins, model = ring_case(rng)
    mask = np.ones(bins.shape, bool)
    mask[:30, 100:] = False
    depth = rng.uniform(0.6, 1.2, bins.shape)
    depth[rng.random(bins.shape) < 0.2] = 0.0  # dropouts
    n = 60
    x0, y0 = rng.integers(-10, 140, n), rng.integers(-10, 100, n)
    inner = np.c_[x0, y0, x0 + rng.integers(4, 50, n), y0 + rng.integers(4, 50, n)]
    inner = ((inner // 2) * 2).astype(float)
    m = 2 * rng.integers(1, 8, n)[:, None]
    outer = inner + np.c_[-m, -m, m, m]
    cond = rng.integers(0, 2, n)
    z_far = rng.uniform(0.6, 1.1, n)
    used = model.used_bins
    whole = np.bincount(bins[::2, ::2][mask[::2, ::2]], minlength=model.layout.size())
    share = whole[used] / mask[::2, ::2].sum()
    # small chunks: several gathers of particles with different box sizes
    counts, totals = ring_histograms_at_depth(
        inner, outer, z_far, bins, depth, used, 0.01, 0.003, mask, 2, chunk_cells=5000
    )
    fast = ring_at_depth_log_likelihood(counts, totals, cond, model, used, share, 2, 10)
    ref = ring_log_likelihood_reference(
        inner, outer, cond, model, bins, mask, 2, 10, depth, z_far, 0.01, 0.003
    )
    np.testing.assert_allclose(fast, ref, rtol=1e-6, atol=1e-9)
    assert np.any(fast < 0)
    # with every pixel far behind every particle, the whole ring is background
    counts, totals = ring_histograms_at_depth(
        inner, outer, z_far, bins, np.full(bins.shape, 5.0), used, 0.01, 0.0, mask
    )
    assert np.all(counts == 0) and np.any(totals > 0)
    ll = ring_at_depth_log_likelihood(counts, totals, cond, model, used, share, 2, 10)
    assert np.all(ll == 0)


def test_an_object_of_its_colour_behind_the_target_costs_it_nothing_with_depth():
    """A red can standing behind the true cup: its pixels in the ring are background."""
    from kbtool.vision.background_ring import (
        ring_at_depth_log_likelihood,
        ring_boxes,
        ring_histograms_at_depth,
        ring_log_likelihood,
    )

    cue = ColorCue(bins={"h": 8, "s": 2, "v": 2}, achromatic={"enabled": False})
    hsv = np.zeros((120, 160, 3), np.uint8)
    hsv[..., 0], hsv[..., 1], hsv[..., 2] = 100, 200, 200
    hsv[30:70, 10:50, 0] = 0  # a red can, bigger in the image, behind the cup
    hsv[40:60, 20:40, 0] = 0  # the red cup in front of it
    bins = bin_image(hsv, cue)
    model = ColorModel(cue, histogram(bins[40:60, 20:40], cue.size())[None], ["red"], 0.2)
    integral = IntegralHistogram.build(bins, model.used_bins, stride=2)
    us, vs = np.meshgrid(np.arange(20, 40, 2), np.arange(40, 60, 2))
    u, v = us.ravel()[None], vs.ravel()[None]
    inner, outer = ring_boxes(u, v, np.ones(u.shape, bool), np.array([1.0]), 500.0, 0.016)
    cond = np.zeros(1, int)
    colour_only = ring_log_likelihood(inner, outer, cond, model, integral)
    assert colour_only[0] < -5.0  # without depth the can costs the true cup
    used = model.used_bins
    share = integral.counts(np.array([[0.0, 0.0, 160.0, 120.0]]))[0][0] / (80 * 60)
    for can_depth, costs in ((1.0, True), (1.3, False)):  # beside the cup, and 30 cm behind
        depth = np.full(bins.shape, 2.0)  # the wall
        depth[30:70, 10:50] = can_depth
        depth[40:60, 20:40] = 0.98
        counts, totals = ring_histograms_at_depth(
            inner, outer, np.array([1.02]), bins, depth, used, 0.01, 0.0
        )
        ll = ring_at_depth_log_likelihood(counts, totals, cond, model, used, share)
        assert (ll[0] < -5.0) == costs
