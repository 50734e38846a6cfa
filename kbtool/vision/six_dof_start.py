"""The global 6-DoF start of ``kbtool recognize``: the range-scan pipeline on a frame's depth.

A ``6dof`` object whose prior is wider than the particle filter can cover
(:func:`prior_too_wide`) is searched in a frame with dense depth exactly as
``kbtool recognize-scan`` searches a scan: the depth points near the prior
are the scan, and :func:`kbtool.vision.cloud_recognition.recognize_cloud`
proposes hypotheses (Open3D FPFH + RANSAC), runs kbtool's particle filter
with the 3D shape cue around them, polishes the estimate by ICP and judges
it (posterior spread, weight near the best particle, share of the model the
depth explains, and a rival hypothesis away from it in position *or in
rotation*, the object's symmetry taken into account).  The image cues the
knowledge enables (colour, edges) are evaluated at the answer and reported;
the knowledge's own confidence limits apply on top of the scan pipeline's.

What it does not do: use colour or edges to choose among the hypotheses
(the depth decides), or search frames without dense depth (sparse stereo
corners are too few for FPFH descriptors; ``--init global`` refuses them,
``--init auto`` then starts from the prior).
"""

from __future__ import annotations

import time

import numpy as np

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.vision.cloud_recognition import CloudModel, CloudOptions, CloudResult, recognize_cloud
from kbtool.vision.confidence import confidence_reasons
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.features import dense_depth_points, voxel_downsample
from kbtool.vision.frame_context import FrameContext, cue_log_likelihoods
from kbtool.vision.global_start import GlobalStartParams
from kbtool.vision.object_verdict import result_record
from kbtool.vision.recognition_types import EXPLAINED, ObjectResult, RecognitionOptions

#: Rotation [rad] within which the filter's local search still pulls a particle
#: onto the right pose (the shape cue's basin of attraction, about 17 degrees).
ROTATION_REACH = 0.3


def prior_too_wide(
    spread_position: float, spread_rotation: float, particles: int, position_reach: float
) -> bool:
    """Whether a 6-DoF prior is wider than the particle filter can cover.

    The filter's first measurement must put a particle within reach of the
    true pose: within ``position_reach`` in position and ``ROTATION_REACH`` in
    rotation.  A Gaussian prior of spreads ``spread_position`` and
    ``spread_rotation`` needs about ``(spread_position / position_reach)^3 *
    (spread_rotation / ROTATION_REACH)^3`` particles for that (each ratio at
    least 1); more than the filter has means the prior is too wide.

    Args:
        spread_position: the prior's position spread [m].
        spread_rotation: its rotation spread [rad].
        particles: the filter's particle count.
        position_reach: how far a particle may be off and still be pulled in [m]
            (the shape cue's gate).

    Returns:
        True when the global start should be used instead.
    """
    cells_p = max(spread_position / max(position_reach, 1e-6), 1.0) ** 3
    cells_r = max(spread_rotation / ROTATION_REACH, 1.0) ** 3
    return bool(cells_p * cells_r > particles)


def wants_global(
    kb: KnowledgeBase,
    name: str,
    options: RecognitionOptions,
    models: ObjectModels,
    ctx: FrameContext,
) -> bool:
    """Whether a target is searched by the global 6-DoF start in this frame.

    ``--init global`` always (dense depth required); ``--init auto`` for a
    ``6dof`` object with a shape cue, in a frame with dense depth, whose prior
    (world state, ``priors``, or its knowledge pose when it rests on no
    surface) is wider than the filter can cover (:func:`prior_too_wide`).

    Raises:
        UsageError: ``--init global`` in a frame without dense depth.
    """
    entry = kb.instance(name)
    rec = entry.knowledge.recognition
    if options.init == "global":
        if not ctx.features.dense:
            raise UsageError(
                "--init global needs dense depth: an RGB-D set, or --stereo-depth dense",
                key="--init",
                hint="use --init prior or uniform for frames without depth images",
            )
        return True
    if options.init != "auto" or rec.state != "6dof" or not ctx.features.dense:
        return False
    from_prior = entry.from_world_state or name in options.priors or not entry.instance.rests_on
    if models.shape is None or not from_prior:
        return False  # a uniform start over a support surface is not a prior
    n = options.particles or rec.particles
    return prior_too_wide(rec.spread.position, rec.spread.rotation, n, models.shape.gate)


def depth_points_world(ctx: FrameContext, stride: int) -> np.ndarray:
    """(P, 3) the frame's depth image as points, world frame [m], not thinned.

    Every ``stride``-th pixel with a depth (at least every 4th), less the
    points that known objects explain (their ray-cast depth within
    ``EXPLAINED``): the scan the global start searches, as dense as
    ``recognize-scan``'s (the filter's cues use the voxel-thinned points).
    """
    depth = ctx.features.depth
    assert depth is not None
    pts, uv = dense_depth_points(depth, ctx.camera.pixel_rays(), max(1, min(stride, 4)))
    occ = ctx.occluder_depth
    if occ is not None and len(pts):
        known = occ[uv[:, 1].astype(int), uv[:, 0].astype(int)]
        pts = pts[~((known > 0) & (np.abs(pts[:, 2] - known) < EXPLAINED))]
    return pts @ ctx.T_world_cam[:3, :3].T + ctx.T_world_cam[:3, 3]


def cloud_options(kb: KnowledgeBase, name: str, ctx: FrameContext, voxel: float) -> CloudOptions:
    """The scan pipeline's settings for one object in one frame.

    ``recognize-scan``'s defaults, with the viewpoint at the camera, the
    knowledge's symmetry, and the global start's voxel no finer than the
    frame's point spacing ``voxel`` [m].
    """
    sym = kb.instance(name).knowledge.recognition.symmetry
    defaults = CloudOptions()
    return CloudOptions(
        start=GlobalStartParams(voxel=max(voxel, defaults.start.voxel)),
        viewpoint=(
            float(ctx.T_world_cam[0, 3]),
            float(ctx.T_world_cam[1, 3]),
            float(ctx.T_world_cam[2, 3]),
        ),
        symmetry=None if sym.type == "none" else sym,
    )


def recognize_global(
    kb: KnowledgeBase,
    name: str,
    models: ObjectModels,
    cloud_model: CloudModel,
    ctx: FrameContext,
    points: np.ndarray,
    prior: np.ndarray,
    voxel: float,
    rng: np.random.Generator,
) -> tuple[ObjectResult, CloudResult]:
    """Search one ``6dof`` object in a frame's depth points with the scan pipeline.

    Args:
        kb: the knowledge base.
        name: the instance.
        models: its cue models (for the image cues reported at the answer).
        cloud_model: its model for the scan pipeline (:meth:`CloudModel.build`).
        ctx: the frame.
        points: (P, 3) the frame's depth points, world frame [m], not thinned
            (:func:`depth_points_world`; the prior's position bounds them).
        prior: (4, 4) the prior world pose (its position bounds the search).
        voxel: the cues' point spacing [m] (``FeatureParams.voxel``).
        rng: randomness.

    Returns:
        The object's result and the scan pipeline's (its particles carry over).

    Raises:
        UsageError: too few depth points near the prior.
        MissingExtraError: Open3D is not installed.
    """
    t0 = time.perf_counter()
    entry = kb.instance(name)
    rec = entry.knowledge.recognition
    opts = cloud_options(kb, name, ctx, voxel)
    cr = recognize_cloud(cloud_model, points, prior[:3, 3], rec.spread.position, opts, rng)
    T = cr.T_scene_model
    depth = float(np.linalg.norm(T[:3, 3] - ctx.T_world_cam[:3, 3]))
    near = points[np.linalg.norm(points - T[:3, 3], axis=1) < cloud_model.radius + opts.gate]
    thin = near[voxel_downsample(near, voxel)] if voxel > 0 and len(near) else near
    lls = cue_log_likelihoods(T[None], models, ctx, depth, thin)
    cues = {k: float(np.exp(v[0])) for k, v in lls.items()}
    reasons = [r for r in cr.reason.split("; ") if r]
    flagged = {r.split(" ")[0] for r in reasons}  # the scan pipeline already said it
    est = cr.estimate
    for r in confidence_reasons(est, 3, cues, rec.confidence):
        if r.split(" ")[0] not in flagged:
            reasons.append(r)
    result = result_record(name, entry.knowledge, ctx, est, cues, reasons, t0, T)
    return result, cr


__all__ = [
    "ROTATION_REACH",
    "cloud_options",
    "depth_points_world",
    "prior_too_wide",
    "recognize_global",
    "wants_global",
]
