"""kbtool.vision.confidence: the second-mode search and the reasons a result is not confident."""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.schema.visual import Confidence
from kbtool.vision.confidence import confidence_reasons, second_mode
from kbtool.vision.particle_filter import FilterSettings, StateSpace, init_uniform, run_filter


def bimodal(a: np.ndarray, b: np.ndarray, gap: float):
    """Two Gaussian bumps 1 cm wide on the plane, the second ``gap`` nats lower."""

    def ll(T: np.ndarray) -> np.ndarray:
        p = T[:, :2, 3]
        da = np.sum((p - a) ** 2, axis=1) / (2 * 0.01**2)
        db = np.sum((p - b) ** 2, axis=1) / (2 * 0.01**2) + gap
        return np.maximum(-da, -db)

    return ll


def _run(gap: float, seed: int = 0):
    rng = np.random.default_rng(seed)
    space = StateSpace("xy")
    a, b = np.array([0.1, 0.1]), np.array([-0.2, -0.1])
    ll = bimodal(a, b, gap)
    p = init_uniform(np.eye(4), space, np.array([0.8, 0.6]), 1000, rng)
    settings = FilterSettings(pos_sigma=0.02, max_std_position=0.01, mode_radius=0.03)
    p, est = run_filter(p, space, ll, settings, rng)
    other = second_mode(est, space, ll, settings, 0.05, rng)
    best = float(ll(p.matrices()[est.best][None])[0])
    return est, other, best, a, b


def test_a_nearly_as_good_second_mode_is_found_and_flagged():
    est, other, best, a, b = _run(gap=0.5)
    assert other is not None
    found = {
        tuple(np.round(est.T_world_object[:2, 3], 1)),
        tuple(np.round(other.T_world_object[:2, 3], 1)),
    }
    assert found == {tuple(np.round(a, 1)), tuple(np.round(b, 1))}
    reasons = confidence_reasons(est, 2, {"shape": 1.0}, Confidence(), other, None, best)
    assert any("second hypothesis" in r for r in reasons)


def test_a_far_weaker_second_mode_leaves_the_result_confident():
    est, other, best, a, _ = _run(gap=8.0)
    assert np.linalg.norm(est.T_world_object[:2, 3] - a) < 0.01
    reasons = confidence_reasons(est, 2, {"shape": 1.0}, Confidence(), other, None, best)
    assert reasons == []


def test_a_cue_that_prefers_the_other_hypothesis_is_named():
    est, other, best, *_ = _run(gap=3.0)  # the other scores e^-3 = 0.05 of the estimate
    assert other is not None
    # the shape cue finds the rival 0.1 of the estimate: not enough to rule it out
    reasons = confidence_reasons(
        est,
        2,
        {"shape": 0.9, "color": 0.01},
        Confidence(),
        other,
        {"shape": 0.09, "color": 0.5},
        best,
    )
    assert reasons == [
        "the color cue prefers the hypothesis at "
        f"{np.round(other.T_world_object[:3, 3], 3).tolist()}"
    ]


def test_a_rival_one_cue_rules_out_is_separated():
    """A cue that finds the rival under its rule_out_ratio of the estimate separates it."""
    est, other, best, *_ = _run(gap=1.0)  # the other scores e^-1 = 0.37 of the estimate
    assert other is not None
    cues, rival = {"shape": 0.05, "color": 0.5}, {"shape": 0.8, "color": 0.01}
    conf = Confidence(min_top_weight=1e-4)  # the rival would pass as the object on its own
    # the shape cue prefers the rival 16 times, but its colour is 50 times less likely
    assert confidence_reasons(est, 2, cues, conf, other, rival, best) == []
    # a cue whose rule_out_ratio is stricter than 0.02 no longer rules it out
    reasons = confidence_reasons(
        est, 2, cues, conf, other, rival, best, {"shape": 0.05, "color": 0.01}
    )
    assert any("scores 0.37 of the estimate" in r for r in reasons)
    assert any("the shape cue prefers" in r for r in reasons)


def test_a_hopeless_rival_does_not_veto_through_one_cue():
    est, other, best, *_ = _run(gap=8.0)  # e^-8: under max_second_ratio**2 = 1 %
    assert other is not None
    reasons = confidence_reasons(
        est,
        2,
        {"shape": 0.9, "color": 0.01},
        Confidence(),
        other,
        {"shape": 0.001, "color": 0.5},
        best,
    )
    assert reasons == []


def test_second_mode_seeds_match_the_plain_suppression():
    from kbtool.vision.confidence import second_mode_seeds, second_mode_seeds_reference

    rng = np.random.default_rng(7)
    for _ in range(5):
        pos = np.c_[rng.uniform(-0.4, 0.4, (300, 2)), np.zeros(300)]
        ll = rng.normal(size=300)
        ll[rng.integers(0, 300, 20)] = 0.5  # ties: the lower index wins in both
        centre = np.array([0.1, 0.0, 0.0])
        fast = second_mode_seeds(pos, ll, centre, 0.08, 4)
        np.testing.assert_array_equal(fast, second_mode_seeds_reference(pos, ll, centre, 0.08, 4))
        assert len(fast) == 4
        assert np.all(np.linalg.norm(pos[fast] - centre, axis=1) > 0.08)
        d = np.linalg.norm(pos[fast][:, None] - pos[fast][None], axis=2)
        assert np.all(d[~np.eye(4, dtype=bool)] >= 0.08)


def test_a_third_object_does_not_hide_the_second_mode():
    """Three bumps: the estimate, a strong narrow one found first, a nearly as good one."""
    rng = np.random.default_rng(1)
    space = StateSpace("xy")
    a, b, c = np.array([0.1, 0.1]), np.array([-0.2, -0.1]), np.array([0.25, -0.2])

    def ll(T):
        p = T[:, :2, 3]
        bump = [
            np.sum((p - m) ** 2, axis=1) / (2 * 0.01**2) + g for m, g in ((a, 0), (b, 0.3), (c, 9))
        ]
        return -np.min(bump, axis=0)

    p = init_uniform(np.eye(4), space, np.array([0.8, 0.6]), 1000, rng)
    settings = FilterSettings(pos_sigma=0.02, max_std_position=0.01, mode_radius=0.03)
    p, est = run_filter(p, space, ll, settings, rng)
    other = second_mode(est, space, ll, settings, 0.05, rng)
    assert other is not None
    found = {
        tuple(np.round(est.T_world_object[:2, 3], 1)),
        tuple(np.round(other.T_world_object[:2, 3], 1)),
    }
    assert found == {tuple(np.round(a, 1)), tuple(np.round(b, 1))}


def test_an_adopted_second_mode_still_finds_the_estimate_it_replaced():
    from kbtool.vision.confidence import adopt
    from kbtool.vision.particle_filter import init_gaussian

    rng = np.random.default_rng(4)
    space = StateSpace("xy")
    a, b = np.array([0.1, 0.1]), np.array([-0.2, -0.1])
    ll = bimodal(a, b, gap=2.0)  # b is the lesser bump
    settings = FilterSettings(pos_sigma=0.02, max_std_position=0.01, mode_radius=0.03)
    # a main filter that measured the whole region first but settled on b
    _, whole = run_filter(
        init_uniform(np.eye(4), space, np.array([0.8, 0.6]), 1000, rng), space, ll, settings, rng
    )
    T_b = np.eye(4)
    T_b[:2, 3] = b
    _, main = run_filter(init_gaussian(T_b, space, 200, 0.005, 0.1, rng), space, ll, settings, rng)
    main.initial_positions, main.initial_quats = whole.initial_positions, whole.initial_quats
    main.initial_log_likelihood = whole.initial_log_likelihood
    other = second_mode(main, space, ll, settings, 0.05, rng)
    assert other is not None and np.linalg.norm(other.T_world_object[:2, 3] - a) < 0.01
    # the short search's own start lies all round a: no rival there
    assert second_mode(other.estimate, space, ll, settings, 0.05, rng) is None
    adopted = adopt(other, main)
    assert adopted is other.estimate
    np.testing.assert_array_equal(adopted.initial_positions, whole.initial_positions)
    rival = second_mode(adopted, space, ll, settings, 0.05, rng)
    assert rival is not None and np.linalg.norm(rival.T_world_object[:2, 3] - b) < 0.01


def test_the_second_mode_reason_gives_each_cues_ratio():
    from kbtool.vision.confidence import cue_ratios

    assert cue_ratios({"shape": 0.5, "color": 0.2}, {"shape": 0.55, "color": 0.2}) == (
        "; per cue: shape 1.10, color 1.00"
    )
    assert cue_ratios({"shape": 0.0}, {"shape": 0.3}) == "; per cue: shape inf"
    assert cue_ratios({"shape": 0.5}, None) == ""


def _rival(ll: float):
    from kbtool.vision.confidence import SecondMode

    T = np.eye(4)
    T[:3, 3] = [0.3, 0.1, 0.9]
    return SecondMode(T, ll, None, None)  # type: ignore[arg-type]


def test_a_look_alike_a_few_percent_behind_is_not_dismissed():
    from kbtool.vision.confidence import rival_reasons

    conf = Confidence(min_top_weight=1e-4)
    cues = {"shape": 0.5, "color": 0.6}  # the estimate: log 0.3 = -1.20
    best = float(np.log(0.3))
    # 3 % of the estimate overall, and it would pass the height test on its own
    look_alike = {"shape": 0.05, "color": 0.18}
    r = rival_reasons(cues, conf, _rival(best + np.log(0.03)), look_alike, best)
    assert len(r) == 1 and "would pass as the object on its own (likelihood 9.0e-03" in r[0]
    assert "no cue rules it out" in r[0]
    # a cue that finds it 0.08 of the estimate favours the estimate, but does not rule
    # the look-alike out (over its rule_out_ratio of 0.05)
    favoured = {"shape": 0.04, "color": 0.225}
    assert len(rival_reasons(cues, conf, _rival(best + np.log(0.03)), favoured, best)) == 1
    # one cue rules it out: confident
    separated = {"shape": 0.02, "color": 0.9}
    assert rival_reasons(cues, conf, _rival(best + np.log(0.03)), separated, best) == []
    # the same ratio without a height test in the knowledge: confident (the old rule)
    assert rival_reasons(cues, Confidence(), _rival(best + np.log(0.03)), look_alike, best) == []
    # under max_second_ratio**2 (1 %): no contender however it looks alone
    assert rival_reasons(cues, conf, _rival(best + np.log(0.005)), look_alike, best) == []


def test_a_close_rival_that_one_cue_rules_out_and_fails_alone_is_dismissed():
    """Dim light: colours alike, the shape of a bowl is not a cup's."""
    from kbtool.vision.confidence import rival_reasons

    conf = Confidence(min_top_weight=1e-3)
    cues = {"shape": 0.02, "color": 0.1}  # the estimate: 2e-3, passes
    bowl = {"shape": 0.0015, "color": 0.4}  # 6e-4: fails alone; shape 0.075 of the estimate
    best = float(np.log(2e-3))
    assert rival_reasons(cues, conf, _rival(float(np.log(6e-4))), bowl, best) == []
    # the same ratio, but no cue rules it out: flagged
    alike = {"shape": 0.012, "color": 0.05}
    r = rival_reasons(cues, conf, _rival(float(np.log(6e-4))), alike, best)
    assert len(r) == 1 and "scores 0.30 of the estimate (> 0.1; per cue: shape 0.60" in r[0]
    # a rival that passes alone is flagged whatever one cue says
    low = Confidence(min_top_weight=1e-4)
    r = rival_reasons(cues, low, _rival(float(np.log(6e-4))), bowl, best)
    assert r[0].startswith("a second hypothesis at [0.3, 0.1, 0.9] scores 0.30")


def test_a_rival_far_out_in_the_priors_tail_is_discounted():
    """After a start round a prior, a mode 3 spreads out is that much less probable."""
    from kbtool.vision.confidence import rival_reasons

    conf = Confidence(min_top_weight=1e-4)
    cues = {"shape": 0.9, "color": 0.6}
    best = float(np.log(0.54))
    mug = {"shape": 0.45, "color": 0.6}  # half as likely, passes on its own
    rival = _rival(best + np.log(0.5))
    assert rival_reasons(cues, conf, rival, mug, best)  # no prior: not confident
    # 0.5 x exp(-4.5) = 0.006 < max_second_ratio**2: no contender
    assert rival_reasons(cues, conf, rival, mug, best, log_prior_ratio=-4.5) == []
    # a prior that favours the rival only adds to the doubt
    r = rival_reasons(cues, conf, rival, mug, best, log_prior_ratio=1.0)
    assert "scores 1.36 of the estimate" in r[0] and "the prior 2.7 of the estimate's" in r[0]
