"""Per-cue contrast of a rival hypothesis with the estimate, against each cue's own noise.

A cue's log-likelihood ratio of a rival to the estimate, ``d = ll(rival) -
ll(estimate)``, says how much that cue prefers the rival.  Whether ``d`` is
more than noise depends on how much evidence the cue had: a shape ratio of 0.3
from 40 depth points on each hypothesis is a clear difference, the same ratio
from three sparse stereo corners is not.  Each cue's noise is measured in the
frame itself, by a paired bootstrap over the cue's own evidence: the frame's
measured points (the shape cue's fit and support) and the model's surface
samples (the dense-depth coverage and the colour window) are drawn again with
replacement ``DRAWS`` times, both hypotheses are scored on each draw, and the
spread of ``d`` over the draws (half its central 68 %, robust to the few
draws that leave a hypothesis too few points) is the cue's standard error
``se``.

A cue then

- **separates** the rival when ``d < -Z * se`` (worse by more than ``Z``
  standard errors);
- **prefers the rival** when ``d > Z * se``;
- is **within noise** otherwise;
- is **missing** when it had no evidence at one of the two hypotheses (the
  shape cue with fewer than ``MIN_POINTS`` gated points: no depth under it).
  Missing evidence neither separates nor agrees.

A rival is **separated** (:func:`separated`) when at least one cue separates
it, none prefers it and none is missing: as good in colour, clearly worse in
shape, is another object.  A rival equal within noise in every cue is not: the frame does not
tell them apart.  ``Z = 3`` is the usual three-sigma level, not a figure fitted
to any scene.

The bootstrap measures the evidence's sampling noise only; points and pixels
next to each other are not independent, and a model that differs from the
object (a cup modelled without its glaze's highlights) shifts ``d`` by more
than its sampling noise.  Those errors are what the knowledge's
``max_second_ratio`` and ``rule_out_ratio`` guard; this check only decides
which cues still see a difference.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.frame_context import FrameContext, cue_log_likelihoods
from kbtool.vision.shape_cue import MIN_POINTS, shape_log_likelihood

#: Bootstrap draws per contrast (the standard error's own relative error is
#: about ``1 / sqrt(2 DRAWS)``: 13 % at 30).
DRAWS = 30

#: Standard errors a cue's log-ratio must pass to separate (or prefer) a rival.
Z = 3.0

#: Seed of the frame's contrasts' bootstrap (its own stream: measuring a rival's
#: contrast leaves the filters' draws, and so every estimate, as they were).
CONTRAST_SEED = 20

#: (2, 4, 4) poses, point indices, sample indices, whether to count -> cue -> (2,)
#: log-likelihoods, and the (2,) gated point count of the shape cue (None: no
#: shape cue, or not asked for).
Scorer = Callable[
    [np.ndarray, np.ndarray, np.ndarray, bool], tuple[dict[str, np.ndarray], np.ndarray | None]
]


@dataclass(frozen=True)
class CueContrast:
    """One cue's view of a rival against the estimate.

    Attributes:
        log_ratio: ``ll(rival) - ll(estimate)`` on the frame's whole evidence.
        se: its bootstrap standard error.
        missing: the cue had no evidence at one of the two hypotheses.
    """

    log_ratio: float
    se: float
    missing: bool = False

    def verdict(self, z: float = Z) -> str:
        """``separates``, ``prefers the rival``, ``within noise`` or ``missing``."""
        if self.missing:
            return "missing"
        if self.log_ratio < -z * self.se:
            return "separates"
        if self.log_ratio > z * self.se:
            return "prefers the rival"
        return "within noise"


def cue_contrasts(
    T_estimate: np.ndarray,
    T_rival: np.ndarray,
    score: Scorer,
    n_points: int,
    n_samples: int,
    rng: np.random.Generator,
    min_points: int,
    draws: int = DRAWS,
) -> dict[str, CueContrast]:
    """Each cue's log-ratio of the rival to the estimate, with its bootstrap standard error.

    Args:
        T_estimate: (4, 4) the estimate's pose, world frame [m].
        T_rival: (4, 4) the rival's pose [m].
        score: scores both poses on the evidence picked by point and sample indices.
        n_points: P, how many measured points the cues use.
        n_samples: S, how many surface samples the model has.
        rng: the generator the draws come from.
        min_points: fewest gated points for the shape cue to count as evidence.
        draws: bootstrap draws.

    Returns:
        cue -> its contrast.
    """
    T = np.stack([T_estimate, T_rival])
    lls, count = score(T, np.arange(n_points), np.arange(n_samples), True)
    d = {c: float(v[1] - v[0]) for c, v in lls.items()}
    boot: dict[str, list[float]] = {c: [] for c in lls}
    for _ in range(draws):
        pi = rng.integers(0, n_points, n_points) if n_points else np.arange(0)
        si = rng.integers(0, n_samples, n_samples) if n_samples else np.arange(0)
        b, _ = score(T, pi, si, False)
        for c, v in b.items():
            boot[c].append(float(v[1] - v[0]))
    out = {}
    for c in lls:
        vals = np.asarray(boot[c])
        # half the central 68 % of the draws: the standard deviation of a normal
        # spread, without the tail of draws that leave a hypothesis too few points
        se = (
            float(np.subtract(*np.percentile(vals, [84.13, 15.87])) / 2)
            if len(vals) > 1
            else np.inf
        )
        missing = c == "shape" and count is not None and int(np.min(count)) < min_points
        out[c] = CueContrast(d[c], se, missing)
    return out


def frame_scorer(
    models: ObjectModels, ctx: FrameContext, prior_depth: float, points_world: np.ndarray
) -> Scorer:
    """The :data:`Scorer` of one object's cues in one frame.

    Args:
        models: the object's cue models.
        ctx: the frame.
        prior_depth: typical distance of the object from the camera [m].
        points_world: (P, 3) the measured points the object is scored on [m].
    """
    vis = models.visibility

    def score(
        T: np.ndarray, point_idx: np.ndarray, sample_idx: np.ndarray, counted: bool
    ) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
        m = replace(
            models,
            surface_samples=models.surface_samples[sample_idx],
            surface_normals=models.surface_normals[sample_idx],
            visibility=None if vis is None else replace(vis, table=vis.table[:, :, sample_idx]),
        )
        pts = points_world[point_idx]
        lls = cue_log_likelihoods(T, m, ctx, prior_depth, pts)
        count = None
        if counted and models.shape is not None and models.field is not None:
            _, count = shape_log_likelihood(
                T,
                pts,
                ctx.T_world_cam[:3, 3],
                models.field,
                models.shape.sigma,
                models.shape.gate,
                depth_noise=ctx.features.depth_noise,
            )
        return lls, count

    return score


def rival_contrasts(
    models: ObjectModels,
    ctx: FrameContext,
    depth: float,
    points: np.ndarray,
    T_estimate: np.ndarray,
    T_rival: np.ndarray,
) -> dict[str, CueContrast]:
    """:func:`cue_contrasts` of a rival in one frame, on the cues' own evidence.

    The bootstrap draws from its own generator (:data:`CONTRAST_SEED`), and the
    shape cue counts as evidence from :data:`~kbtool.vision.shape_cue.MIN_POINTS`
    gated points.

    Args:
        models: the object's cue models.
        ctx: the frame's features and camera.
        depth: the object's distance from the camera [m].
        points: (P, 3) the measured points the cues use, world frame [m].
        T_estimate: (4, 4) the estimate's pose, world frame [m].
        T_rival: (4, 4) the rival's pose [m].
    """
    return cue_contrasts(
        T_estimate,
        T_rival,
        frame_scorer(models, ctx, depth, points),
        len(points),
        len(models.surface_samples),
        np.random.default_rng(CONTRAST_SEED),
        MIN_POINTS,
    )


def separated(contrasts: dict[str, CueContrast], z: float = Z) -> bool:
    """Whether some cue separates the rival, none prefers it and none is missing.

    A cue without evidence at one of the hypotheses (:class:`CueContrast`
    ``missing``) could have told them apart or not: the rival is then not
    separated, whatever the other cues say.
    """
    verdicts = [c.verdict(z) for c in contrasts.values()]
    return "separates" in verdicts and not {"prefers the rival", "missing"} & set(verdicts)


def contrast_text(contrasts: dict[str, CueContrast], z: float = Z) -> str:
    """``'shape -1.40 +- 0.21 (separates), color -0.05 +- 0.30 (within noise)'``.

    Each cue's log-ratio of the rival to the estimate, its standard error and
    its verdict at ``z`` standard errors.
    """
    parts = []
    for cue, c in contrasts.items():
        if c.missing:
            parts.append(f"{cue} missing (no depth under one hypothesis)")
        else:
            parts.append(f"{cue} {c.log_ratio:+.2f} +- {c.se:.2f} ({c.verdict(z)})")
    return ", ".join(parts)


__all__ = [
    "CueContrast",
    "DRAWS",
    "Scorer",
    "Z",
    "contrast_text",
    "cue_contrasts",
    "frame_scorer",
    "rival_contrasts",
    "separated",
]
