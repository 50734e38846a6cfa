"""The per-cue contrast of a rival with the estimate, against each cue's own noise."""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.schema.visual import Confidence
from kbtool.vision.confidence import SecondMode, rival_reasons
from kbtool.vision.cue_contrast import CueContrast, contrast_text, cue_contrasts, separated


def _mean_scorer(shape_offset: float, color_offset: float, n_pts: int, rng: np.random.Generator):
    """A scorer whose cues are means of per-point (shape) and per-sample (colour) terms.

    The rival (pose index 1) is worse by ``shape_offset`` and ``color_offset``
    on average; each term carries unit noise, so a mean over P terms has a
    standard error of about ``sqrt(2 / P)`` in the paired difference.
    """
    a_pts, b_pts = rng.normal(0.0, 1.0, n_pts), rng.normal(-shape_offset, 1.0, n_pts)
    a_smp, b_smp = rng.normal(0.0, 1.0, 400), rng.normal(-color_offset, 1.0, 400)

    def score(T, pi, si, counted):
        shape = np.array([a_pts[pi].mean(), b_pts[pi].mean()])
        color = np.array([a_smp[si].mean(), b_smp[si].mean()])
        return {"shape": shape, "color": color}, np.array([len(pi), len(pi)])

    return score


def _contrasts(shape_offset: float, color_offset: float, n_pts: int = 400, seed: int = 0):
    rng = np.random.default_rng(seed)
    score = _mean_scorer(shape_offset, color_offset, n_pts, rng)
    return cue_contrasts(np.eye(4), np.eye(4), score, n_pts, 400, rng, min_points=5, draws=60)


def test_the_bootstrap_standard_error_is_the_means_own():
    c = _contrasts(0.0, 0.0)
    # two independent means of 400 unit-noise terms: se of the difference sqrt(2/400)
    for cue in ("shape", "color"):
        assert 0.5 * np.sqrt(2 / 400) < c[cue].se < 1.6 * np.sqrt(2 / 400)


def test_a_rival_as_good_in_colour_but_worse_in_shape_is_separated():
    c = _contrasts(shape_offset=0.6, color_offset=0.0)
    assert c["shape"].verdict() == "separates"
    assert c["color"].verdict() == "within noise"
    assert separated(c)
    assert contrast_text(c).startswith("shape -0.") and "(separates), color" in contrast_text(c)


def test_a_rival_equal_in_every_cue_is_not_separated():
    for seed in range(5):
        c = _contrasts(0.0, 0.0, seed=seed)
        assert not separated(c), contrast_text(c)


def test_a_difference_within_the_noise_of_few_points_does_not_separate():
    # the same 0.6 shortfall on 6 points: the noise is ~0.8, no separation
    c = _contrasts(shape_offset=0.6, color_offset=0.0, n_pts=6)
    assert c["shape"].verdict() == "within noise"
    assert not separated(c)


def test_a_cue_that_prefers_the_rival_or_has_no_evidence_blocks_separation():
    worse_shape = CueContrast(-2.0, 0.1)
    assert not separated({"shape": worse_shape, "color": CueContrast(1.0, 0.1)})
    assert not separated({"color": worse_shape, "shape": CueContrast(0.0, 0.1, missing=True)})
    assert "shape missing (no depth under one hypothesis)" in contrast_text(
        {"shape": CueContrast(0.0, 0.1, missing=True)}
    )


def test_the_shape_cue_without_gated_points_is_missing():
    rng = np.random.default_rng(1)

    def score(T, pi, si, counted):
        return {"shape": np.array([0.0, -3.0]), "color": np.array([0.0, 0.0])}, np.array([40, 2])

    c = cue_contrasts(np.eye(4), np.eye(4), score, 50, 50, rng, min_points=5, draws=10)
    assert c["shape"].missing and c["shape"].verdict() == "missing"
    assert not c["color"].missing


def _rival(ll: float) -> SecondMode:
    T = np.eye(4)
    T[:3, 3] = [0.3, 0.1, 0.9]
    return SecondMode(T, ll, None, None)  # type: ignore[arg-type]


def test_rival_reasons_drop_a_rival_the_cues_separate_and_keep_an_equal_one():
    conf = Confidence(min_top_weight=1e-4)
    cues = {"shape": 0.9, "color": 0.6}
    best = float(np.log(0.54))
    # a red mug beside the red cup: half as likely overall, colours alike
    mug = {"shape": 0.45, "color": 0.6}
    rival = _rival(best + np.log(0.5))
    assert rival_reasons(cues, conf, rival, mug, best)  # the ratios alone: not confident
    apart = {"shape": CueContrast(-0.69, 0.1), "color": CueContrast(0.0, 0.3)}
    assert rival_reasons(cues, conf, rival, mug, best, contrasts=apart) == []
    equal = {"shape": CueContrast(-0.69, 0.4), "color": CueContrast(0.0, 0.3)}
    r = rival_reasons(cues, conf, rival, mug, best, contrasts=equal)
    assert len(r) == 1 and "against each cue's noise: shape -0.69 +- 0.40 (within noise)" in r[0]
    # a cue that prefers the rival by more than 1 / max_second_ratio still speaks
    liked = {"shape": 0.09, "color": 6.5}
    sep = {"shape": CueContrast(-2.3, 0.1), "color": CueContrast(2.4, 1.0)}
    r = rival_reasons(cues, conf, _rival(best + np.log(0.5)), liked, best, contrasts=sep)
    assert any("the color cue prefers" in x for x in r)
