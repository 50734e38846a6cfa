"""Self-localisation: the camera pose a fixed object's appearance implies, and how sure it is.

The recogniser's particle filter estimates where a fixed object *appears* to
be when the frame is scored with the camera prior; here that becomes a camera
correction (:func:`localize_camera`):

1. **several hypotheses**: the filter's estimate, its second mode (if any)
   and the prior itself are each refined by Gauss-Newton on the depth points
   and matched image edges with the camera prior as a Gaussian
   (:mod:`kbtool.vision.pose_refinement`);
2. **the best one** by the cue likelihood the filter uses plus the prior's
   log-density (the maximum a posteriori hypothesis);
3. **observability**: the information ``H`` of its measurements about the
   6-DoF twist (:mod:`kbtool.vision.pose_information`); a direction it
   hardly reaches (the slide along a straight edge; the position on a table
   top seen only in depth) keeps the prior's spread and makes the result not
   confident, with the direction in the reason.  Along such a direction the
   refinement keeps the prior rather than the filter's drift;
4. **the prior's gate**: a correction farther from the prior than its 99 %
   chi-square bound (a slide far along an edge that some other feature
   seems to pin) is not confident either;
5. **competing alignments**: when another start refines to a camera farther
   than the confident spread from the best with a posterior more than the
   knowledge's ``max_second_ratio`` of the best's, the frame holds two
   alignments and the pick is not confident (:func:`competing_alignments`).
   The information of step 3 cannot see this: it is computed at the best
   alignment, and a handful of clutter edges pinning an otherwise free slide
   look like a well-constrained answer there.

The edges matched include the depth image's outlines
(:func:`with_depth_edges`): in dim light the grey image may show none of
the fixed object's edges while its depth still does.

Before any of this, the measured points' dominant planes are matched to the
fixed objects' flat faces (:func:`with_plane_correction`,
:mod:`kbtool.vision.depth_planes`): a table or counter top fixes the
camera's height, roll and pitch whatever unmodelled edges surround it, and
the search (even an ``xy_yaw`` one, which cannot move those three) starts
from the corrected camera.  When the edges then cannot fix the rest, the
objects are still searched from the plane-corrected camera (taken halfway to
the edges' where the two disagree:
:func:`kbtool.vision.camera_localization.plane_check`).

Not reliable when every hypothesis settled on the same wrong alignment that
is locally well constrained (an edge matched to its neighbour): the
information is computed where the refinement ended, so it vouches for that
alignment, and with no start elsewhere nothing competes.  The filter's own
spread and second-mode checks still apply.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import trimesh

from kbtool.errors import UsageError
from kbtool.geometry.transforms import make_transform, rotation_angle, rpy_to_matrix
from kbtool.sensors.image_sets import Frame
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.depth_edges import depth_edge_segments
from kbtool.vision.depth_planes import (
    Plane,
    PlaneCorrection,
    fit_planes,
    match_planes,
    plane_correction,
)
from kbtool.vision.features import FeatureParams
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.pose_information import Observability, apparent_twist, observability
from kbtool.vision.pose_refinement import Rows, refine, rows_at
from kbtool.vision.recognition_types import Localization

#: A direction is not pinned down when its posterior spread exceeds this share of
#: the prior's (the measurements shrank its variance less than four-fold), even
#: within the knowledge's ``max_std_*``.
MAX_PRIOR_SHARE = 0.5


def offset_camera(T_world_cam: np.ndarray, error: tuple[float, ...]) -> np.ndarray:
    """A camera pose made wrong on purpose (to rehearse a bad prior).

    Args:
        T_world_cam: (4, 4) the camera pose.
        error: ``(dx, dy, dyaw)``: a base move on the floor, turning about the
            world's z axis through its origin [m, rad]; or ``(dx, dy, dz, droll,
            dpitch, dyaw)``: the camera centre moved in the world frame and the
            camera turned about its centre by world roll-pitch-yaw [m, rad].

    Raises:
        UsageError: not 3 or 6 values.
    """
    e = [float(v) for v in error]
    if len(e) == 3:
        dx, dy, dyaw = e
        R = rpy_to_matrix(np.array([0.0, 0.0, dyaw]))
        return make_transform(R, np.array([dx, dy, 0.0])) @ T_world_cam
    if len(e) != 6:
        raise UsageError(
            f"a camera prior offset has 3 or 6 values, not {len(e)}",
            key="--camera-prior-offset",
            hint="dx,dy,dz,droll,dpitch,dyaw",
        )
    T = T_world_cam.copy()
    T[:3, :3] = rpy_to_matrix(np.array(e[3:])) @ T_world_cam[:3, :3]
    T[:3, 3] = T_world_cam[:3, 3] + np.array(e[:3])
    return T


#: The localiser's particle filter scores at most this many of the measured points.
FILTER_POINTS = 2000


def filter_points(points: np.ndarray, most: int = FILTER_POINTS) -> np.ndarray:
    """An even share (K, 3) of the measured points (P, 3) for the localiser's particle filter.

    The filter only has to find the basin of the camera correction: its shape
    cue is a *mean* squared distance, which every ``k``-th point estimates
    as well as all of them (dense depth points come in image order, so the
    share is spread over the image).  The refinement then uses every point.
    Scoring 800 particles on all ~15 000 points of a table top took most of
    a localisation's 17-20 s.
    """
    k = -(-len(points) // most) if most > 0 else 1
    return points[:: max(k, 1)]


def with_depth_edges(ctx: FrameContext, params: FeatureParams) -> FrameContext:
    """The frame with its depth image's outlines added to the straight edges.

    Self-localisation matches the fixed object's edges; in dim light the grey
    image may show none of them while the depth image still does
    (:mod:`kbtool.vision.depth_edges`).  Frames without a depth image are
    returned as they are.

    Args:
        ctx: the frame.
        params: the feature settings (the split threshold and shortest segment).
    """
    f = ctx.features
    if f.depth is None:
        return ctx
    extra = depth_edge_segments(
        f.depth, params.split_px, params.min_line_px, depth_noise=f.depth_noise
    )
    if len(extra) == 0:
        return ctx
    features = replace(f, segments=np.concatenate([f.segments.reshape(-1, 4), extra]))
    return FrameContext(features, ctx.camera, ctx.T_world_cam, ctx.occluder_depth)


def with_plane_correction(
    ctx: FrameContext,
    points_cam: np.ndarray,
    model: list[Plane],
    prior_std: tuple[float, float],
    rng: np.random.Generator,
) -> tuple[FrameContext, PlaneCorrection]:
    """The frame scored from the camera its measured planes imply (height, roll, pitch).

    The dominant planes among the frame's points (world frame, under the camera
    prior) are matched to the fixed objects' flat faces within the prior's reach,
    and the camera moved by the smallest correction that lays them on those
    faces (:func:`kbtool.vision.depth_planes.plane_correction`).  A correction
    beyond the prior's bound (three spreads in position or rotation) is refused:
    the match was to the wrong plane.

    Args:
        ctx: the frame, scored with the camera prior.
        points_cam: (P, 3) measured points, camera frame [m] (those on known objects too).
        model: the fixed objects' flat faces, world frame.
        prior_std: the camera prior's (position [m], rotation [rad]) standard deviation.
        rng: the generator of the plane search.

    Returns:
        The frame from the corrected camera (the frame itself when nothing matched)
        and the correction (the identity then).
    """
    none = PlaneCorrection(np.eye(4), [], np.zeros((0, 3)))
    if len(points_cam) == 0 or not model:
        return ctx, none
    pts = points_cam @ ctx.T_world_cam[:3, :3].T + ctx.T_world_cam[:3, 3]
    eye = ctx.T_world_cam[:3, 3]
    pairs = match_planes(fit_planes(pts, rng, eye=eye), model, eye, prior_std)
    corr = plane_correction(pairs, eye)
    moved = float(np.linalg.norm(corr.D[:3, :3] @ eye + corr.D[:3, 3] - eye))
    if not pairs or moved > 3 * prior_std[0] or rotation_angle(corr.D[:3, :3]) > 3 * prior_std[1]:
        return ctx, none
    T = corr.D @ ctx.T_world_cam
    return FrameContext(ctx.features, ctx.camera, T, ctx.occluder_depth), corr


@dataclass
class Correction:
    """A camera correction and how well the frame pins it down.

    Attributes:
        T_world_cam: (4, 4) the corrected camera pose [m].
        T_seen: (4, 4) where the object appears from the camera prior, refined [m].
        twist: (6,) the apparent move of the object the correction undoes,
            about the camera centre [m, rad].
        observability: the posterior's spread and weak directions.
        hypotheses: how many starting poses were refined.
    """

    T_world_cam: np.ndarray
    T_seen: np.ndarray
    twist: np.ndarray
    observability: Observability
    hypotheses: int


def confident_limits(
    max_std: tuple[float, float], prior_std: tuple[float, float]
) -> tuple[float, float]:
    """The most (position [m], rotation [rad]) spread a confident camera correction may keep.

    The knowledge's ``max_std_*``, and at most ``MAX_PRIOR_SHARE`` of the prior's
    spread (a direction the measurements hardly shrank is not pinned down).
    """
    return (
        min(max_std[0], MAX_PRIOR_SHARE * prior_std[0]),
        min(max_std[1], MAX_PRIOR_SHARE * prior_std[1]),
    )


#: A correction outside this share of the prior's mass is not confident (chi-square gate).
PRIOR_GATE = 0.99

#: Twist axes each fixed-object state space can move: 6-DoF, or a base on the floor.
STATE_AXES = {"6dof": [0, 1, 2, 3, 4, 5], "xy_yaw": [0, 1, 5]}


def localize_camera(
    models: ObjectModels,
    mesh: trimesh.Trimesh,
    ctx: FrameContext,
    T_known: np.ndarray,
    starts: list[np.ndarray],
    points_world: np.ndarray,
    log_likelihood: Callable[[np.ndarray], np.ndarray],
    state: str,
    prior_std: tuple[float, float],
    max_std: tuple[float, float],
    max_second_ratio: float,
) -> Correction:
    """The camera pose from a fixed object's hypotheses, refined, ranked and checked.

    Args:
        models: the object's cue models.
        mesh: its mesh, object frame [m].
        ctx: the frame, scored with the camera prior.
        T_known: (4, 4) the object's pose in the knowledge [m].
        starts: (4, 4) poses where the object may appear (the filter's answers) [m].
        points_world: (P, 3) measured points near the object, world frame [m].
        log_likelihood: (N, 4, 4) poses -> (N,) the filter's summed cue log-likelihoods.
        state: ``6dof`` or ``xy_yaw`` (a base on the floor: x, y and yaw only).
        prior_std: the camera prior's (position [m], rotation [rad]) standard deviation.
        max_std: the most (position [m], rotation [rad]) spread a confident result may keep.
        max_second_ratio: another refined hypothesis farther away than that spread
            whose posterior is more than this share of the best's makes the result
            not confident (:func:`competing_alignments`).
    """
    c = ctx.T_world_cam[:3, 3]
    axes = STATE_AXES[state]
    depth = float(np.linalg.norm(T_known[:3, 3] - c))
    info = np.array([prior_std[0] ** -2] * 3 + [prior_std[1] ** -2] * 3)
    gates = (models.edges.max_dist, models.edges.sigma) if models.edges else (0.0, 0.0)

    # while the edge gate is wider than its last width the pose is still on its
    # way to the basin: an even share of the depth points steers it as well
    # (see filter_points); the last width, and the information, use every point
    coarse = filter_points(points_world)

    def rows(T: np.ndarray, gate: float) -> Rows:
        pts = points_world if gate <= gates[1] else coarse
        return rows_at(models, mesh, ctx, T, pts, depth, gate)

    def prior_twist(T: np.ndarray) -> np.ndarray:
        return apparent_twist(T_known, T, c)

    hyps: list[tuple[float, np.ndarray, Rows]] = []
    for T0 in [*starts, T_known]:
        T, m = refine(T0, rows, prior_twist, info, axes, c, gates)
        d = prior_twist(T)[axes]
        score = float(log_likelihood(T[None])[0]) - 0.5 * float(np.sum(info[axes] * d * d))
        hyps.append((score, T, m))
    k = int(np.argmax([h[0] for h in hyps]))
    _, T, m = hyps[k]
    limits = confident_limits(max_std, prior_std)
    obs = observability(m.information()[np.ix_(axes, axes)], axes, prior_std, limits)
    cams = [T_known @ np.linalg.inv(h[1]) @ ctx.T_world_cam for h in hyps]
    obs.reasons += competing_alignments(
        np.array([h[0] for h in hyps]), np.array(cams), k, max_second_ratio, limits
    )
    # the correction must be one the prior allows: its Mahalanobis distance under
    # the prior against the chi-square quantile of the free axes
    from scipy.stats import chi2

    d = prior_twist(T)[axes]
    mahal = float(np.sqrt(np.sum(info[axes] * d * d)))
    gate = float(np.sqrt(chi2.ppf(PRIOR_GATE, len(axes))))
    if mahal > gate:
        obs.reasons.append(
            f"the correction is {mahal:.1f} prior spreads (> {gate:.1f}, the prior's "
            f"{PRIOR_GATE:.0%} bound): farther than the camera prior allows"
        )
    # the object appears at T from the prior: the camera is where it sees it at T_known
    T_world_cam = T_known @ np.linalg.inv(T) @ ctx.T_world_cam
    return Correction(T_world_cam, T, prior_twist(T), obs, len(starts) + 1)


def competing_alignments(
    scores: np.ndarray,
    cameras: np.ndarray,
    best: int,
    max_second_ratio: float,
    limits: tuple[float, float],
) -> list[str]:
    """Why the best camera is not confident: other refined hypotheses nearly as good, elsewhere.

    The starting poses (the filter's estimate, its second mode, the prior)
    are refined independently.  When the measurements pin the camera down,
    they all end where the best one does, or in a clearly worse local
    optimum.  When two of them end apart and both fit, the frame holds two
    alignments (the table's edge matched, or a slide pinned by clutter edges
    at two places) and the best is a coin toss between them: the same rule
    as the recogniser's second mode (:mod:`kbtool.vision.confidence`), with
    the posterior ratio ``exp(score_j - score_best)`` against
    ``max_second_ratio``.  Hypotheses closer than the confident spread
    ``limits`` to the best are the same answer.

    Args:
        scores: (K,) each hypothesis' log posterior (cue log-likelihood plus
            the prior's log-density).
        cameras: (K, 4, 4) the camera pose each implies [m].
        best: the index of the best hypothesis.
        max_second_ratio: the largest posterior ratio a distinct hypothesis may have.
        limits: (position [m], rotation [rad]) within which two cameras are one answer.
    """
    reasons = []
    Tb = cameras[best]
    for j in range(len(scores)):
        ratio = float(np.exp(min(scores[j] - scores[best], 0.0)))
        if j == best or ratio <= max_second_ratio:
            continue
        dp = float(np.linalg.norm(cameras[j][:3, 3] - Tb[:3, 3]))
        dr = float(rotation_angle(cameras[j][:3, :3].T @ Tb[:3, :3]))
        if dp > limits[0] or dr > limits[1]:
            reasons.append(
                f"another alignment {dp * 100:.1f} cm and {np.degrees(dr):.1f} deg away "
                f"fits nearly as well (posterior ratio {ratio:.2f} > {max_second_ratio}): "
                "the frame does not tell them apart"
            )
            break
    return reasons


def localization(
    instance: str,
    recognized: bool,
    reason: str,
    corr: Correction,
    T_prior: np.ndarray,
    frame: Frame,
    T_base_cam: np.ndarray | None,
) -> Localization:
    """The report of one self-localisation: the corrected pose, the correction and the error.

    Args:
        instance: the fixed instance localised against.
        recognized: whether the result is confident.
        reason: why not ('' when it is).
        corr: the correction.
        T_prior: (4, 4) the camera prior the frame was scored with [m].
        frame: the frame (its camera pose, when the set has one, gives the error).
        T_base_cam: (4, 4) the robot's base -> camera, for the base pose (None: no robot).
    """
    T = corr.T_world_cam
    loc = Localization(instance, recognized, T, reason=reason, std=corr.observability.std)
    loc.correction_position = float(np.linalg.norm(T[:3, 3] - T_prior[:3, 3]))
    loc.correction_rotation = float(rotation_angle(T[:3, :3].T @ T_prior[:3, :3]))
    if T_base_cam is not None:
        loc.T_world_base = T @ np.linalg.inv(T_base_cam)
    if frame.T_world_cam is not None:
        loc.error_position = float(np.linalg.norm(T[:3, 3] - frame.T_world_cam[:3, 3]))
        loc.error_rotation = float(rotation_angle(T[:3, :3].T @ frame.T_world_cam[:3, :3]))
    return loc
