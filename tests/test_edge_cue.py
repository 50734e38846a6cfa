"""kbtool.vision.edge_cue: the paper's D_edge through a label map, against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.vision.edge_cue import (
    SUPPORT,
    EdgeModel,
    SegmentMap,
    d_edge,
    edge_log_likelihood,
    edge_log_likelihood_reference,
)


def test_fast_matches_brute_force():
    rng = np.random.default_rng(0)
    segs = np.c_[rng.uniform(0, 300, (40, 2)), rng.uniform(0, 300, (40, 2))]
    seg_map = SegmentMap.build(segs, 320, 320)
    n, q = 30, 25
    p0 = rng.uniform(20, 280, (n, q, 2))
    p1 = p0 + rng.normal(0, 8, (n, q, 2))
    use = rng.random((n, q)) > 0.1
    fast = edge_log_likelihood(p0, p1, use, seg_map, 6.0, 1.5, 0.5, 30.0)
    ref = edge_log_likelihood_reference(p0, p1, use, segs, 6.0, 1.5, 0.5, 30.0)
    # the label map is exact up to pixel rounding of the nearest segment
    assert np.corrcoef(fast, ref)[0, 1] > 0.97
    assert np.median(np.abs(fast - ref)) < 0.05 * np.abs(ref).max()


def test_perfect_match_scores_zero_distance():
    segs = np.array([[10.0, 10.0, 200.0, 10.0], [10.0, 100.0, 10.0, 300.0]])
    seg_map = SegmentMap.build(segs, 320, 320)
    xs = np.linspace(20, 180, 9)
    p0 = np.stack([xs, np.full(9, 10.0)], -1)[None]
    p1 = p0 + [10.0, 0.0]
    use = np.ones((1, 9), bool)
    # the paper's term alone (support 0): a perfect match is D_edge = 0
    assert edge_log_likelihood(p0, p1, use, seg_map, 6.0, 1.5, 0.5, 30.0, support=0.0)[0] == 0.0
    shifted = edge_log_likelihood(
        p0 + [0, 5], p1 + [0, 5], use, seg_map, 6.0, 1.5, 0.5, 30.0, support=0.0
    )
    assert shifted[0] < -1.0
    # with the support term, each matching piece adds to the score
    full = edge_log_likelihood(p0, p1, use, seg_map, 6.0, 1.5, 0.5, 30.0)
    assert full[0] == pytest.approx(SUPPORT * np.log1p(9))


def test_fewer_pieces_in_view_do_not_score_better():
    """Half the pieces missing their edge by 5 px, or the same half pushed out of
    view: the paper's D_edge prefers the second, the support term the first."""
    segs = np.array([[10.0, 10.0, 300.0, 10.0]])
    seg_map = SegmentMap.build(segs, 320, 320)
    xs = np.linspace(20, 280, 12)
    p0 = np.stack([xs, np.full(12, 10.0)], -1)[None]
    p1 = p0 + [10.0, 0.0]
    off = p0.copy(), p1.copy()
    off[0][0, 6:, 1] += 5
    off[1][0, 6:, 1] += 5
    all_in, half_in = np.ones((1, 12), bool), np.r_[np.ones(6), np.zeros(6)].astype(bool)[None]
    missing = edge_log_likelihood(*off, all_in, seg_map, 6.0, 1.5, 0.5, 30.0)
    out_of_view = edge_log_likelihood(*off, half_in, seg_map, 6.0, 1.5, 0.5, 30.0)
    assert missing[0] < out_of_view[0]  # both match 6 pieces; the misses cost
    partly = edge_log_likelihood(p0, p1, half_in, seg_map, 6.0, 1.5, 0.5, 30.0)
    whole = edge_log_likelihood(p0, p1, all_in, seg_map, 6.0, 1.5, 0.5, 30.0)
    assert whole[0] > partly[0]  # all 12 pieces matched beats 6


def test_d_edge_is_the_mean_of_non_zero_values():
    values = np.array([[0.0, 2.0, 4.0, 0.0]])
    assert d_edge(values, np.ones((1, 4), bool))[0] == 3.0


def test_pieces_and_visibility_normals():
    segs = np.array([[0, 0, 0, 0.1, 0, 0.0]])
    normals = np.array([[[0, 0, 1.0], [0, -1.0, 0]]])
    m = EdgeModel.from_segments(segs, normals, 0.025)
    assert m.pieces.shape == (4, 2, 3) and not m.always_visible.any()
    np.testing.assert_allclose(m.pieces[-1, 1], [0.1, 0, 0])
