"""When a recognition result counts: the confidence checks and the second-mode search.

The paper judges a result by the particles' spread and the best particle's
likelihood ("height").  A filter that has collapsed onto a wrong object passes
both: its spread is tight and the wrong object looks like the right one to
some cue.  kbtool adds (``recognition.confidence`` in the knowledge):

- **mode mass**: at least ``min_mode_mass`` of the posterior weight lies within
  the mode radius of the best particle;
- **second mode**: the best ``SECOND_SEEDS`` hypotheses of the filter's
  *first* measurement that lie away from the estimate and from each other
  (more than ``separation``: twice the object's radius, at least 5 cm) are
  each refined by a short filter of their own (:func:`second_mode`); the best
  of them is the second mode.  If it ends up better than the estimate, it becomes
  the estimate (the main filter had settled on a lesser mode).  The result is
  not confident when the other hypothesis is a rival (:func:`rival_reasons`)
  that no cue rules out (finds under that cue's ``rule_out_ratio``):
  more than ``max_second_ratio`` of the estimate's likelihood, unless it fails
  the object's height test on its own and a cue still separates it; or within
  ``max_second_ratio`` and its square while it would pass as the object on its
  own (a look-alike);
- **cue agreement**: nor when any single cue finds a contender (over
  ``max_second_ratio**2`` of the estimate, passing on its own) more than
  ``1 / max_second_ratio`` times likelier than the estimate (a spot of another
  colour altogether may suit the shape cue's few sparse points better than the
  object does, but it is no contender);
- **the camera's doubt**: an object seen from a camera that self-localisation
  could not pin down is no surer than that camera
  (:func:`kbtool.vision.frame_doubts.camera_doubt`);
- the spread and height checks of before.

Not reliable when the first measurement never sampled the competing object
(a prior far too narrow for the scene, or a tiny object among 1000 particles
over a wide surface), or when both hypotheses sit within ``separation``
(two touching objects): then only the spread and mode mass speak.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from kbtool.knowledge.schema.visual import Confidence
from kbtool.vision.cue_contrast import CueContrast, contrast_text, separated
from kbtool.vision.particle_filter import (
    Estimate,
    FilterSettings,
    Particles,
    StateSpace,
    init_gaussian,
    run_filter,
)
from kbtool.vision.poses import pose_matrices

#: Particles and iterations of the second-mode search.
SECOND_PARTICLES = 200
SECOND_ITERATIONS = 6

#: Hypotheses the second-mode search refines.  Three missed a look-alike when two
#: unknown objects of the target's colour scored higher on the first measurement
#: (a red bowl and a red can beside a red mug and the red cup).
SECOND_SEEDS = 5

#: A cue's default ``rule_out_ratio``: a rival it finds 20 times less likely than
#: the estimate is ruled out ("strong" evidence on Kass and Raftery's scale).
RULE_OUT_RATIO = 0.05


@dataclass
class SecondMode:
    """The best hypothesis found away from the estimate.

    Attributes:
        T_world_object: (4, 4) its pose [m].
        log_likelihood: its best particle's summed log-likelihood.
        particles: the search's particles.
        estimate: the search's estimate.
    """

    T_world_object: np.ndarray
    log_likelihood: float
    particles: Particles
    estimate: Estimate


def separation(radius: float) -> float:
    """How far [m] a second hypothesis must lie from the estimate to count as another."""
    return max(2.0 * radius, 0.05)


def second_mode_seeds(
    positions: np.ndarray, log_likelihood: np.ndarray, centre: np.ndarray, sep: float, count: int
) -> np.ndarray:
    """The best initial hypotheses away from the estimate and from each other.

    Greedy non-maximum suppression: in order of likelihood, a hypothesis is
    taken when it lies ``sep`` or more from ``centre`` and from every one taken
    before, until ``count`` are taken.

    Args:
        positions: (N, 3) initial particle positions [m].
        log_likelihood: (N,) their log-likelihoods.
        centre: (3,) the estimate's position [m].
        sep: the separation [m].
        count: most seeds returned.

    Returns:
        (K,) indices into ``positions``, best first, K <= count.
    """
    far = np.linalg.norm(positions - centre, axis=1) > sep
    order = np.flatnonzero(far)[np.argsort(-log_likelihood[far], kind="stable")]
    taken: list[int] = []
    for k in order:
        if len(taken) == count:
            break
        if all(np.linalg.norm(positions[k] - positions[j]) >= sep for j in taken):
            taken.append(int(k))
    return np.asarray(taken, dtype=np.int64)


def second_mode_seeds_reference(
    positions: np.ndarray, log_likelihood: np.ndarray, centre: np.ndarray, sep: float, count: int
) -> np.ndarray:
    """The same by repeated arg-max over the not yet suppressed hypotheses."""
    alive = [i for i in range(len(positions)) if np.linalg.norm(positions[i] - centre) > sep]
    taken: list[int] = []
    while alive and len(taken) < count:
        best = max(alive, key=lambda i: (log_likelihood[i], -i))
        taken.append(best)
        alive = [i for i in alive if np.linalg.norm(positions[i] - positions[best]) >= sep]
    return np.asarray(taken, dtype=np.int64)


def second_mode(
    est: Estimate,
    space: StateSpace,
    log_likelihood: Callable[[np.ndarray], np.ndarray],
    settings: FilterSettings,
    sep: float,
    rng: np.random.Generator,
    seeds: int = SECOND_SEEDS,
) -> SecondMode | None:
    """Refine the best first-measurement hypotheses lying ``sep`` or more from the estimate.

    Up to ``seeds`` hypotheses (:func:`second_mode_seeds`: apart from the
    estimate and from each other) are each refined by a short filter; the
    best refined one that stays away from the estimate is returned.  One seed
    alone can miss the competitor when a third object's hypothesis scored
    higher on the first measurement.

    Returns:
        The refined hypothesis, or None when there is none (every initial
        particle was near the estimate, or every search drifted back to it).
    """
    if est.initial_positions is None or est.initial_log_likelihood is None:
        return None
    assert est.initial_quats is not None
    centre = est.T_world_object[:3, 3]
    picks = second_mode_seeds(est.initial_positions, est.initial_log_likelihood, centre, sep, seeds)
    spread = min(settings.pos_sigma, sep / 4)
    local = replace(
        settings,
        iterations=SECOND_ITERATIONS,
        min_iterations=SECOND_ITERATIONS,
        pos_sigma=spread / 2,
    )
    best: SecondMode | None = None
    for k in picks:
        T0 = pose_matrices(est.initial_positions[k : k + 1], est.initial_quats[k : k + 1])[0]
        p = init_gaussian(T0, space, SECOND_PARTICLES, spread, settings.rot_sigma, rng)
        p, e = run_filter(p, space, log_likelihood, local, rng)
        if np.linalg.norm(e.T_world_object[:3, 3] - centre) < sep:
            continue
        ll = float(log_likelihood(p.matrices()[e.best : e.best + 1])[0])
        if best is None or ll > best.log_likelihood:
            best = SecondMode(e.T_world_object, ll, p, e)
    return best


def adopt(other: SecondMode, est: Estimate) -> Estimate:
    """The second mode's estimate, to replace ``est`` (the main filter settled on a lesser mode).

    Its first measurement becomes the main filter's: the rivals of the adopted
    estimate are sought over the whole region the main filter measured, not
    among the short search's own start, which lies all round it (there would be
    none, and a wrong swap would stay confident).

    Returns:
        ``other.estimate``, changed in place.
    """
    e = other.estimate
    e.initial_positions, e.initial_quats = est.initial_positions, est.initial_quats
    e.initial_log_likelihood = est.initial_log_likelihood
    return e


def cue_ratios(cues: dict[str, float], other: dict[str, float] | None) -> str:
    """``'; per cue: shape 1.10, color 0.95'``: each cue's likelihood there over here.

    A ratio near 1 is a cue that does not separate the two hypotheses (colour
    in dim light, the shape of two cups); the reason shows which cues did.
    Empty when there are no cue values for the other hypothesis.
    """
    if not other:
        return ""
    parts = []
    for cue, there in other.items():
        here = cues.get(cue, 0.0)
        parts.append(f"{cue} {there / here:.2f}" if here > 0 else f"{cue} inf")
    return "; per cue: " + ", ".join(parts)


def ruling_cues(
    cues: dict[str, float],
    second_cues: dict[str, float] | None,
    rule_out: dict[str, float] | None = None,
) -> list[str]:
    """The cues that rule a second hypothesis out: each finds it under its ``rule_out_ratio``.

    A cue's likelihood ratio of the rival to the estimate is the evidence that
    cue alone gives for the rival being the object.  Under the cue's
    ``rule_out_ratio`` (the knowledge's cue parameter, by default 0.05: odds of
    20 to 1 against, "strong" evidence on Kass and Raftery's scale of Bayes
    factors) that cue has ruled the rival out, whatever the others say: a place
    whose colour the object's histogram finds 50 times less likely is not the
    object, however well a few sparse points there fit its shape.

    Args:
        cues: cue -> likelihood at the estimate's best particle.
        second_cues: cue -> likelihood at the rival (None: not known).
        rule_out: cue -> its ``rule_out_ratio`` (a cue not named: ``RULE_OUT_RATIO``).
    """
    rule_out = rule_out or {}
    return [
        c
        for c, v in (second_cues or {}).items()
        if cues.get(c, 0.0) > 0 and v / cues[c] < rule_out.get(c, RULE_OUT_RATIO)
    ]


def rival_reasons(
    cues: dict[str, float],
    conf: Confidence,
    second: SecondMode,
    second_cues: dict[str, float] | None,
    best_log_likelihood: float,
    rule_out: dict[str, float] | None = None,
    contrasts: dict[str, CueContrast] | None = None,
    log_prior_ratio: float = 0.0,
) -> list[str]:
    """Why a second hypothesis makes the result not confident (empty: it does not).

    The rival's posterior ratio to the estimate, ``r`` (its likelihood ratio
    times the position prior's ratio when the filter started round a prior;
    the likelihood ratio alone after a uniform start), is weighed together
    with whether the rival would pass as the object *on its own*: its best
    particle's likelihood (the product of its cue likelihoods) at least the
    knowledge's ``min_top_weight``.  A rival that some cue rules out
    (:func:`ruling_cues`: that cue finds it under its ``rule_out_ratio`` of the
    estimate) is separated and withholds nothing.  Otherwise, with
    ``m = max_second_ratio``:

    - ``r > m`` and it passes on its own: two hypotheses fit nearly as well;
    - ``r > m`` but it fails on its own and at least one cue still separates
      (finds it under ``m`` of the estimate: the shape of a bowl against a
      cup's, when dim light leaves their colours alike): that cue rules it out,
      and the result may be confident;
    - ``m^2 <= r <= m``, it passes on its own (only when the knowledge sets a
      ``min_top_weight``) and no cue rules it out (a cue that finds it under ``m``
      but over its ``rule_out_ratio`` favours the estimate without separating
      the two): two places each look like the object, one a little better.
      The cue likelihoods treat every point and pixel as independent, so a
      ratio of a few percent is what an object that differs from its model
      (an open cup modelled as a closed cylinder) loses against a look-alike
      that happens to fit the model better; the frame does not tell them apart;
    - neither of the two above when the cues' contrasts (measured against
      each cue's own noise, :mod:`kbtool.vision.cue_contrast`) separate the
      rival: some cue finds it worse by more than its noise, none better and
      none lacks evidence.  A look-alike in colour that is clearly another
      shape is another object; one equal within noise in every cue is not;
    - a rival that passes on its own and is a contender (``r >= m^2``) also
      makes the result not confident when any single cue finds it more than
      ``1 / m`` times likelier than the estimate.

    Args:
        cues: cue -> likelihood at the estimate's best particle.
        conf: the object's confidence knowledge.
        second: the second hypothesis.
        second_cues: cue -> likelihood there (None: not known, it passes on its own).
        best_log_likelihood: summed log-likelihood of the estimate's best particle.
        rule_out: cue -> its ``rule_out_ratio`` (default ``RULE_OUT_RATIO`` for each).
        contrasts: cue -> the rival against the estimate with the cue's noise
            (None: not measured; only the ratios speak).
        log_prior_ratio: log of the position prior at the rival over that at the
            estimate (0: no prior, a uniform start).
    """
    if ruling_cues(cues, second_cues, rule_out):
        return []
    m = conf.max_second_ratio
    ratio = float(np.exp(min(second.log_likelihood - best_log_likelihood + log_prior_ratio, 50.0)))
    where = np.round(second.T_world_object[:3, 3], 3).tolist()
    rival_score = float(np.prod(list(second_cues.values()))) if second_cues else 1.0
    alone = rival_score >= conf.min_top_weight
    # a cue that still separates: it finds the rival under m of the estimate
    separates = [
        c for c, v in (second_cues or {}).items() if cues.get(c, 0.0) > 0 and v / cues[c] < m
    ]
    per_cue = cue_ratios(cues, second_cues)
    if contrasts:
        per_cue += f"; against each cue's noise: {contrast_text(contrasts)}"
    if log_prior_ratio:
        per_cue += f"; the prior {float(np.exp(max(log_prior_ratio, -50.0))):.2g} of the estimate's"
    apart = bool(contrasts) and separated(contrasts or {})
    reasons = []
    if apart:
        pass  # some cue sees another object, none sees this one: no look-alike
    elif ratio > m and (alone or not separates):
        reasons.append(
            f"a second hypothesis at {where} scores {ratio:.2f} of the estimate (> {m}{per_cue}; "
            "no cue rules it out)"
        )
    elif m * m <= ratio <= m and alone and conf.min_top_weight > 0:
        # already no cue rules it out (above): a cue that merely favours the estimate
        # (under m, over its rule_out_ratio) does not tell a look-alike apart
        reasons.append(
            f"a second hypothesis at {where} would pass as the object on its own "
            f"(likelihood {rival_score:.1e} >= {conf.min_top_weight}) and scores {ratio:.3f} "
            f"of the estimate (>= {m * m:.2g}), and no cue rules it out (none finds it "
            f"under its rule_out_ratio of the estimate{per_cue}): two places look like "
            "the object"
        )
    # a rival far below the threshold overall (under its square: 1 % by default;
    # e.g. a spot whose colour shares nothing with the object) is no contender,
    # even where one cue alone likes it
    contender = ratio >= m * m and alone
    for cue, value in (second_cues or {}).items() if contender else ():
        mine = cues.get(cue, 0.0)
        if value > 0 and (mine <= 0 or value / mine > 1.0 / m):
            reasons.append(f"the {cue} cue prefers the hypothesis at {where}")
    return reasons


def confidence_reasons(
    est: Estimate,
    n_position: int,
    cues: dict[str, float],
    conf: Confidence,
    second: SecondMode | None = None,
    second_cues: dict[str, float] | None = None,
    best_log_likelihood: float | None = None,
    rule_out: dict[str, float] | None = None,
    contrasts: dict[str, CueContrast] | None = None,
    log_prior_ratio: float = 0.0,
) -> list[str]:
    """Why a result is not confident (empty: it is).

    Args:
        est: the filter's estimate.
        n_position: how many of ``est.std``'s axes are positions.
        cues: cue -> likelihood at the estimate's best particle.
        conf: the object's confidence knowledge.
        second: the second-mode search's result, if any.
        second_cues: cue -> likelihood at the second hypothesis.
        best_log_likelihood: summed log-likelihood of the estimate's best particle.
        rule_out: cue -> the cue's ``rule_out_ratio`` (:func:`ruling_cues`).
        contrasts: cue -> the second hypothesis against the estimate with the
            cue's noise (:func:`rival_reasons`).
        log_prior_ratio: log of the position prior there over at the estimate.
    """
    reasons = []
    std = est.std
    if np.any(std[:n_position] > conf.max_std_position):
        reasons.append(f"position std {np.max(std[:n_position]):.3f} m > {conf.max_std_position} m")
    if len(std) > n_position and np.any(std[n_position:] > conf.max_std_rotation):
        reasons.append(
            f"rotation std {np.max(std[n_position:]):.3f} rad > {conf.max_std_rotation} rad"
        )
    score = float(np.prod(list(cues.values()))) if cues else 0.0
    if score < conf.min_top_weight:
        reasons.append(f"best particle's likelihood {score:.2e} < {conf.min_top_weight}")
    if est.mode_mass < conf.min_mode_mass:
        reasons.append(
            f"only {est.mode_mass:.2f} of the weight near the best particle "
            f"(< {conf.min_mode_mass})"
        )
    if second is not None and best_log_likelihood is not None:
        reasons += rival_reasons(
            cues,
            conf,
            second,
            second_cues,
            best_log_likelihood,
            rule_out,
            contrasts,
            log_prior_ratio,
        )
    return reasons
