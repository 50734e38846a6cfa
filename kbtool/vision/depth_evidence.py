"""How much depth an object's estimate stands on: dense stereo where sparse is too thin.

The shape cue scores the measured points near a pose.  Sparse stereo matches
corners, and a dark, glossy or untextured object (a dark glass bottle) may
carry none: its shape cue then feeds on its neighbours' points, or on none, and
colour alone decides.  This module holds what the recogniser needs to notice it:

* :func:`scoring_features`: the frame's points made ready for scoring (points on
  known objects dropped, dense depth thinned to one point per voxel);
* :func:`depth_support`: how many measured points lie within the shape cue's
  gate of the model's camera-facing faces at a pose (the cue's own count);
* :func:`wants_dense`: too few sparse stereo points under an estimate
  (``MIN_SPARSE_POINTS``): the recogniser searches the object again on dense
  (SGBM) stereo depth;
* :func:`missing_depth`: too few points of *dense* depth under the estimate
  (``MIN_DEPTH_POINTS``: a hole in an RGB-D or SGBM depth image): the shape cue
  has no evidence, which is missing evidence, not a licence for colour alone:
  the result is not confident.  Sparse corners are missing on any untextured
  surface, so the recogniser does not apply it to them.

Not reliable where the depth under an object is wrong rather than missing
(a reflection measured behind a glossy surface): the points are counted, not
checked against the object's colour.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.image_sets import Frame
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.features import FeatureParams, FrameFeatures, voxel_downsample
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.recognition_types import EXPLAINED
from kbtool.vision.shape_cue import shape_log_likelihood

#: Fewer sparse stereo points than this under an estimate: search it again on dense depth.
MIN_SPARSE_POINTS = 15

#: Fewer measured points than this under an estimate: its shape cue has no evidence.
MIN_DEPTH_POINTS = 5


def scoring_features(
    features: FrameFeatures, occluder_depth: np.ndarray | None, camera: PinholeCamera, voxel: float
) -> FrameFeatures:
    """The features with the points the targets are scored on.

    Points that lie on known objects (within ``EXPLAINED`` of the occluder
    depth at their pixel) are explained already and dropped; dense depth points
    are thinned to one per ``voxel`` cube.

    Args:
        features: the frame's features; ``points`` (P, 3) camera frame [m],
            ``corners`` (P, 2) their pixels [px].
        occluder_depth: (H, W) depth of the known objects [m] (0: none), or None.
        camera: the colour camera (its size clips the pixels).
        voxel: the thinning cube's edge [m] (0: none).

    Returns:
        A copy of ``features`` with the kept points (the other fields shared).
    """
    points, corners = features.points, features.corners
    if occluder_depth is not None and len(points):
        uv = np.rint(corners).astype(int)
        uv[:, 0] = np.clip(uv[:, 0], 0, camera.width - 1)
        uv[:, 1] = np.clip(uv[:, 1], 0, camera.height - 1)
        known = occluder_depth[uv[:, 1], uv[:, 0]]
        explained = (known > 0) & (np.abs(points[:, 2] - known) < EXPLAINED)
        points, corners = points[~explained], corners[~explained]
    if features.dense and len(points):
        keep = voxel_downsample(points, voxel)
        points, corners = points[keep], corners[keep]
    return replace(features, points=points, corners=corners)


def depth_support(
    T_world_obj: np.ndarray, models: ObjectModels, ctx: FrameContext, points_world: np.ndarray
) -> int:
    """How many measured points lie within the shape cue's gate of the model at a pose.

    The shape cue's own count (:func:`kbtool.vision.shape_cue.shape_log_likelihood`):
    points whose nearest model face faces the camera, within ``gate``.

    Args:
        T_world_obj: (4, 4) the pose, world frame [m].
        models: the object's cue models (with a shape cue).
        ctx: the frame.
        points_world: (P, 3) the points the object is scored on, world frame [m].

    Returns:
        The count; 0 without a shape cue.
    """
    if models.shape is None or models.field is None or len(points_world) == 0:
        return 0
    _, count = shape_log_likelihood(
        T_world_obj[None],
        points_world,
        ctx.T_world_cam[:3, 3],
        models.field,
        models.shape.sigma,
        models.shape.gate,
    )
    return int(count[0])


def wants_dense(frame: Frame, features: FrameFeatures, params: FeatureParams, count: int) -> bool:
    """Whether an estimate with ``count`` points under it is searched again on dense stereo depth.

    Only a stereo frame scored on sparse corners, with ``params.stereo_dense_fallback``
    on, and fewer than ``MIN_SPARSE_POINTS`` points under the estimate.
    """
    stereo = frame.right_bgr is not None and frame.stereo is not None
    return (
        stereo
        and not features.dense
        and params.stereo_dense_fallback
        and params.depth_stride > 0
        and count < MIN_SPARSE_POINTS
    )


def missing_depth(count: int) -> str | None:
    """Why an estimate with ``count`` points under it is not confident (None: enough depth)."""
    if count >= MIN_DEPTH_POINTS:
        return None
    return (
        f"only {count} measured point{'s' if count != 1 else ''} under the estimate "
        f"(< {MIN_DEPTH_POINTS}): its shape cue has no evidence there, and colour alone "
        "does not make it confident"
    )


__all__ = [
    "MIN_DEPTH_POINTS",
    "MIN_SPARSE_POINTS",
    "depth_support",
    "missing_depth",
    "scoring_features",
    "wants_dense",
]
