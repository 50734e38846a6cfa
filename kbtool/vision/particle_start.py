"""Where an object's particle filter starts: its state space, settings and first particles.

Pure functions of the knowledge, the recognition options and a seeded
generator, used by :class:`~kbtool.vision.recognition.Recognizer`:

- :func:`state_space`: a movable object moves on its support surface in the
  knowledge's state (``xy``, ``xy_yaw``, ``6dof``); a fixed object used to
  localise the camera *appears* moved, in x, y, yaw (the robot on the floor) or
  in all six degrees of freedom when its knowledge says ``6dof``;
- :func:`filter_settings`: the knowledge's spreads and confidence limits as
  :class:`~kbtool.vision.particle_filter.FilterSettings`;
- :func:`initial_particles`: around the prior (Gaussian with the knowledge's
  spread), or uniform over the support surface (× SO(3) for ``6dof``);
  :func:`start_mode` says which, and :func:`prior_log_ratio` weighs a second
  mode by the Gaussian prior when the filter started from it.
"""

from __future__ import annotations

import numpy as np

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.particle_filter import (
    FilterSettings,
    Particles,
    StateSpace,
    init_gaussian,
    init_uniform,
)
from kbtool.vision.recognition_types import EXPLAINED, RecognitionOptions


def support_plane(kb: KnowledgeBase, instance: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The support plane (4, 4) an instance moves on, world frame, and the surface size (or None).

    An instance that rests on nothing moves on a horizontal plane through its
    knowledge pose, with no size.
    """
    entry = kb.instance(instance)
    if entry.instance.rests_on:
        T, size = kb.support(entry.instance.rests_on)
        return T, size
    T = np.eye(4)
    T[:3, 3] = entry.T_world_object[:3, 3]
    return T, None


def filter_settings(
    kb: KnowledgeBase, instance: str, iterations: int | None = None
) -> FilterSettings:
    """The filter settings of an instance from its knowledge (``iterations`` overrides)."""
    rec = kb.instance(instance).knowledge.recognition
    return FilterSettings(
        iterations=iterations or rec.iterations,
        pos_sigma=rec.spread.position / 2,
        rot_sigma=rec.spread.rotation / 2,
        max_std_position=rec.confidence.max_std_position,
        max_std_rotation=rec.confidence.max_std_rotation,
        mode_radius=max(3 * rec.confidence.max_std_position, 0.02),
    )


def state_space(
    kb: KnowledgeBase, instance: str, fixed: bool
) -> tuple[StateSpace, np.ndarray | None]:
    """The state space an instance's filter searches, and its support surface's size (or None).

    Args:
        kb: the knowledge base.
        instance: the instance.
        fixed: the instance localises the camera (its apparent pose is searched).
    """
    rec = kb.instance(instance).knowledge.recognition
    if fixed:
        T = np.eye(4)
        T[:3, 3] = kb.instance(instance).T_world_object[:3, 3]
        if rec.state == "6dof":  # every camera axis may be off: the object appears moved
            return StateSpace("6dof", T), None
        # the robot moves on the floor: the object appears shifted in x, y, yaw
        T[2, 3] = 0.0
        return StateSpace("xy_yaw", T), None
    plane, size = support_plane(kb, instance)
    return StateSpace(rec.state, plane), size


def start_mode(
    kb: KnowledgeBase, instance: str, size: np.ndarray | None, options: RecognitionOptions
) -> str:
    """How an instance's filter starts: ``prior`` (Gaussian round it), ``uniform`` or ``global``.

    ``auto`` starts from the prior when the pose comes from the world state, a
    ``--prior`` or when there is no support surface, else uniformly over the
    surface; a fixed (localising) object always starts from the camera prior.
    """
    entry = kb.instance(instance)
    mode = str(options.init)
    if mode == "auto":
        mode = (
            "prior"
            if (entry.from_world_state or size is None or instance in options.priors)
            else "uniform"
        )
    if entry.mobility == "fixed":  # localisation: around the camera prior
        mode = "prior"
    return mode


def prior_log_ratio(
    T_rival: np.ndarray, T_estimate: np.ndarray, T_prior: np.ndarray, spread: float, dims: int
) -> float:
    """The log ratio of the Gaussian position prior at the rival to that at the estimate.

    A filter started round the prior (:func:`initial_particles`, ``prior``) holds
    a posterior of likelihood x prior; a second mode far out in the prior's tail
    is that much less probable than its likelihood alone says.

    Args:
        T_rival: (4, 4) the rival's pose, world frame [m].
        T_estimate: (4, 4) the estimate's pose [m].
        T_prior: (4, 4) the prior pose [m].
        spread: the prior's position standard deviation [m] (> 0).
        dims: position axes the state moves in (2 for ``xy`` and ``xy_yaw``, 3 for ``6dof``).
    """
    c = T_prior[:dims, 3]
    d_r = float(np.sum((T_rival[:dims, 3] - c) ** 2))
    d_e = float(np.sum((T_estimate[:dims, 3] - c) ** 2))
    return -(d_r - d_e) / (2.0 * spread * spread)


def rival_log_prior(
    kb: KnowledgeBase,
    instance: str,
    size: np.ndarray | None,
    options: RecognitionOptions,
    kind: str,
    widen: tuple[float, float],
    T_rival: np.ndarray,
    T_estimate: np.ndarray,
) -> float:
    """:func:`prior_log_ratio` of a second mode; 0 (no prior to weigh by) when started uniformly.

    Only a filter started round a prior (:func:`start_mode` not ``uniform``)
    holds likelihood x prior; its prior is the one :func:`initial_particles`
    drew from: the knowledge's (or ``options.priors``') pose, with the
    knowledge's position spread and ``widen``'s position share [m] added in
    quadrature.

    Args:
        kb: the knowledge base.
        instance: the object's instance name.
        size: (3,) the object's size [m] (None: unknown).
        options: the recognition options.
        kind: the state space (``xy``, ``xy_yaw``, ``6dof``).
        widen: (position [m], rotation [rad]) the prior was widened by.
        T_rival: (4, 4) the rival's pose, world frame [m].
        T_estimate: (4, 4) the estimate's pose [m].
    """
    if start_mode(kb, instance, size, options) == "uniform":
        return 0.0
    entry = kb.instance(instance)
    spread = float(np.hypot(entry.knowledge.recognition.spread.position, widen[0]))
    T_prior = options.priors.get(instance, entry.T_world_object)
    return prior_log_ratio(T_rival, T_estimate, T_prior, spread, 3 if kind == "6dof" else 2)


def initial_particles(
    kb: KnowledgeBase,
    instance: str,
    space: StateSpace,
    size: np.ndarray | None,
    options: RecognitionOptions,
    rng: np.random.Generator,
    widen: tuple[float, float] = (0.0, 0.0),
) -> Particles:
    """The first particles of an instance's filter.

    ``options.init`` ``auto`` starts from the prior when the pose comes from the
    world state, a ``--prior`` or when there is no support surface, else
    uniformly over the surface; a fixed (localising) object always starts from
    the camera prior.

    ``widen`` is the camera's own remaining spread (position [m], rotation
    [rad]) when self-localisation could not correct it: a start from the prior
    is then spread over the knowledge's spread and the camera's together
    (added in quadrature), since an object placed from a camera that far off
    appears that far off.  A uniform start covers the surface already.

    Raises:
        UsageError: ``uniform`` for an instance without a support surface.
    """
    entry = kb.instance(instance)
    rec = entry.knowledge.recognition
    n = options.particles or rec.particles
    prior = options.priors.get(instance, entry.T_world_object)
    mode = start_mode(kb, instance, size, options)
    if mode == "uniform" and size is None:
        raise UsageError(
            f"--init uniform needs a support surface for '{instance}'",
            hint="give the instance rests_on: INSTANCE/SURFACE, or use --init prior",
        )
    if mode == "uniform":
        assert size is not None
        p = init_uniform(prior, space, size, n, rng, margin=0.02)
        if space.kind == "6dof":  # uniform over the surface x SO(3)
            q = rng.normal(size=(n, 4))
            p.quats = q / np.linalg.norm(q, axis=1, keepdims=True)
        return p
    pos = float(np.hypot(rec.spread.position, widen[0]))
    rot = float(np.hypot(rec.spread.rotation, widen[1]))
    return init_gaussian(prior, space, n, pos, rot, rng)


def nearby_points(
    kb: KnowledgeBase, instance: str, models: ObjectModels, ctx: FrameContext, fixed: bool
) -> np.ndarray:
    """(P, 3) the frame's measured points that can lie on the instance, world frame [m].

    Points farther from the support surface's centre (or the prior, without a
    surface) than the surface's half diagonal (0.3 m without one) plus the
    object's radius and the shape cue's gate are dropped; for a movable object
    on a surface, so are the points at or below the surface (it explains its
    own points; a stereo table top is noisy enough to escape the occlusion
    map's test).  All points when the object has no shape cue.
    """
    space, size = state_space(kb, instance, fixed)
    prior = kb.instance(instance).T_world_object
    pts = ctx.points_world()
    if len(pts) and models.shape is not None:
        centre = space.plane[:3, 3] if size is not None else prior[:3, 3]
        reach = (
            (float(np.linalg.norm(size)) / 2 if size is not None else 0.3)
            + models.radius
            + models.shape.gate
        )
        pts = pts[np.linalg.norm(pts - centre, axis=1) < reach]
        if size is not None and not fixed:
            height = (pts - space.plane[:3, 3]) @ space.plane[:3, 2]
            pts = pts[height > EXPLAINED]
    return pts


__all__ = [
    "filter_settings",
    "initial_particles",
    "nearby_points",
    "prior_log_ratio",
    "rival_log_prior",
    "start_mode",
    "state_space",
    "support_plane",
]
