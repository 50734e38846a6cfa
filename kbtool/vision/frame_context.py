"""One frame made ready for scoring: features, the camera pose and per-object look-up tables."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kbtool.knowledge.schema.visual import ShapeCue
from kbtool.sensors.camera import PinholeCamera
from kbtool.vision.background_ring import (
    RING_WIDTH,
    ring_at_depth_log_likelihood,
    ring_boxes,
    ring_histograms_at_depth,
    ring_log_likelihood,
)
from kbtool.vision.color_cue import (
    IntegralHistogram,
    bin_image,
    color_log_likelihood,
    projected_boxes,
    silhouette_bins,
    silhouette_log_likelihood,
)
from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.edge_cue import EdgeModel, SegmentMap, edge_log_likelihood, project_pieces
from kbtool.vision.features import FrameFeatures
from kbtool.vision.shape_cue import SUPPORT, coverage_log_likelihood, shape_log_likelihood
from kbtool.vision.surface_samples import project_samples


@dataclass
class FrameContext:
    """What the cues look up in one frame.

    Attributes:
        features: the frame's features.
        camera: the colour camera.
        T_world_cam: (4, 4) camera pose used for scoring (the prior for self-localisation).
        occluder_depth: (H, W) depth of known objects [m] (0 = none), or None.
        segment_map: nearest-segment look-up of the straight edges.
    """

    features: FrameFeatures
    camera: PinholeCamera
    T_world_cam: np.ndarray
    occluder_depth: np.ndarray | None = None
    segment_map: SegmentMap | None = None
    _integrals: dict = field(default_factory=dict)
    _bins: dict = field(default_factory=dict)
    _pieces: dict = field(default_factory=dict)

    @property
    def T_cam_world(self) -> np.ndarray:
        """(4, 4) world -> camera."""
        return np.linalg.inv(self.T_world_cam)

    def points_world(self) -> np.ndarray:
        """(P, 3) feature points in the world frame [m]."""
        pts = self.features.points
        return pts @ self.T_world_cam[:3, :3].T + self.T_world_cam[:3, 3]

    def segments(self) -> SegmentMap:
        """The nearest-segment map, built on first use."""
        if self.segment_map is None:
            self.segment_map = SegmentMap.build(
                self.features.segments, self.camera.width, self.camera.height
            )
        return self.segment_map

    def bin_image(self, models: ObjectModels) -> np.ndarray:
        """(H, W) int32 histogram bin of every pixel for an object's layout (cached)."""
        assert models.color is not None
        layout = models.color
        key_layout = (
            layout.bins.h,
            layout.bins.s,
            layout.bins.v,
            tuple(layout.ranges.h),
            tuple(layout.ranges.s),
            tuple(layout.ranges.v),
            layout.achromatic.enabled,
            layout.achromatic.s_min,
            layout.achromatic.v_min,
        )
        if key_layout not in self._bins:
            self._bins[key_layout] = bin_image(self.features.hsv, layout)
        return self._bins[key_layout]

    def integral(self, models: ObjectModels, near_depth: float | None) -> IntegralHistogram:
        """Integral histogram of an object's used bins (nearer known objects masked out)."""
        assert models.color is not None and models.color_model is not None
        bins = self.bin_image(models)
        key = models.instance
        if key not in self._integrals:
            self._integrals[key] = IntegralHistogram.build(
                bins, models.color_model.used_bins, 2, self.color_mask(near_depth)
            )
        return self._integrals[key]

    def color_mask(self, near_depth: float | None) -> np.ndarray | None:
        """(H, W) pixels the colour cue counts: none on a known object nearer than near_depth."""
        if self.occluder_depth is None or near_depth is None:
            return None
        d = self.occluder_depth
        return ~((d > 0) & (d < near_depth - 0.05))

    def pieces(self, models: ObjectModels, depth: float) -> EdgeModel:
        """The object's edges cut into pieces about ``sample_px`` long at ``depth``."""
        assert models.edges is not None and models.segments is not None
        key = models.instance
        if key not in self._pieces:
            length = models.edges.sample_px * depth / self.camera.K[0, 0]
            self._pieces[key] = EdgeModel.from_segments(
                models.segments, models.segment_normals, length
            )
        return self._pieces[key]


def ring_term(
    inner: np.ndarray,
    outer: np.ndarray,
    z_far: np.ndarray,
    condition: np.ndarray,
    models: ObjectModels,
    ctx: FrameContext,
    prior_depth: float,
) -> np.ndarray:
    """The background ring's colour term of every particle (:mod:`~kbtool.vision.background_ring`).

    With a depth image, ring pixels clearly behind the object count as
    background (they show its boundary whatever their colour); without one,
    the integral-histogram ring of colour alone.  A hypothesis floating in front
    of a real object of its colour sees that object's colour in its window and
    the object behind it in its ring, so its ring costs it nothing; the dense
    depth's coverage term of the shape cue, on whenever there is a depth image,
    is what rules it out.

    Args:
        inner: (N, 4) window boxes [px].
        outer: (N, 4) the boxes widened by the ring [px].
        z_far: (N,) depth of each particle's farthest visible sample [m] (-inf: none).
        condition: (N,) the colour condition each window matched best.
        models: the object's cue models.
        ctx: the frame.
        prior_depth: typical distance of the object from the camera [m].

    Returns:
        (N,) log-likelihood terms (<= 0).
    """
    assert models.color_model is not None
    near = prior_depth - models.radius
    integral = ctx.integral(models, near)
    depth = ctx.features.depth
    if depth is None:
        return ring_log_likelihood(inner, outer, condition, models.color_model, integral)
    used = models.color_model.used_bins
    H, W = integral.valid.shape[0] - 1, integral.valid.shape[1] - 1
    whole, n_whole = integral.counts(np.array([[0.0, 0.0, W * 2.0, H * 2.0]]))
    sigma = models.shape.sigma if models.shape is not None else ShapeCue().sigma
    counts, totals = ring_histograms_at_depth(
        inner,
        outer,
        z_far,
        ctx.bin_image(models),
        depth,
        used,
        sigma,
        ctx.features.depth_noise,
        ctx.color_mask(near),
        integral.stride,
    )
    share = whole[0] / max(int(n_whole[0]), 1)
    return ring_at_depth_log_likelihood(
        counts, totals, condition, models.color_model, used, share, integral.stride
    )


def cue_log_likelihoods(
    T_world_obj: np.ndarray,
    models: ObjectModels,
    ctx: FrameContext,
    prior_depth: float,
    points_world: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Every enabled cue's log-likelihood of every particle.

    Args:
        T_world_obj: (N, 4, 4) particle poses.
        models: the object's cue models.
        ctx: the frame.
        prior_depth: typical distance of the object from the camera [m].
        points_world: (P, 3) feature points to use (default: all of the frame's).

    Returns:
        cue name -> (N,) log-likelihoods.
    """
    out: dict[str, np.ndarray] = {}
    T_cw = ctx.T_cam_world
    T_cam_obj = np.matmul(T_cw[None], T_world_obj)
    # the samples the model's own surface hides (a mug's far inner wall) are no evidence
    visible = None if models.visibility is None else models.visibility.lookup(T_cam_obj)
    if models.shape is not None:
        assert models.field is not None  # built with the shape cue
        pts = ctx.points_world() if points_world is None else points_world
        dense = ctx.features.depth is not None and len(models.surface_samples) > 0
        ll, _ = shape_log_likelihood(
            T_world_obj,
            pts,
            ctx.T_world_cam[:3, 3],
            models.field,
            models.shape.sigma,
            models.shape.gate,
            support=0.0 if dense else SUPPORT,
            depth_noise=ctx.features.depth_noise,
        )
        if dense:
            assert ctx.features.depth is not None
            cov, _ = coverage_log_likelihood(
                T_cam_obj,
                models.surface_samples,
                models.surface_normals,
                ctx.camera.K,
                ctx.features.depth,
                ctx.occluder_depth,
                models.shape.sigma,
                depth_noise=ctx.features.depth_noise,
                visible=visible,
            )
            ll = ll + cov
        out["shape"] = ll
    if models.color is not None and models.color.window == "silhouette":
        assert models.color_model is not None
        sil = silhouette_bins(
            T_cam_obj,
            models.surface_samples,
            models.surface_normals,
            ctx.camera.K,
            ctx.bin_image(models),
            ctx.occluder_depth,
            visible,
        )
        out["color"], condition = silhouette_log_likelihood(sil, models.color_model)
        if RING_WIDTH > 0:  # the scene round the window must not look like the object
            u, v, z, ok = project_samples(
                T_cam_obj,
                models.surface_samples,
                models.surface_normals,
                ctx.camera.K,
                ctx.bin_image(models).shape,
            )
            if visible is not None:
                ok &= visible
            inner, outer = ring_boxes(u, v, ok, T_cam_obj[:, 2, 3], ctx.camera.K[0, 0], RING_WIDTH)
            z_far = np.where(ok, z, -np.inf).max(axis=1)
            out["color"] = out["color"] + ring_term(
                inner, outer, z_far, condition, models, ctx, prior_depth
            )
    elif models.color is not None:
        corners = (
            np.matmul(models.box[None], np.transpose(T_cam_obj[:, :3, :3], (0, 2, 1)))
            + T_cam_obj[:, None, :3, 3]
        )
        uv, z, _ = ctx.camera.project(corners)
        assert models.color_model is not None
        boxes = projected_boxes(uv, z, ctx.camera.width, ctx.camera.height, models.color.box_scale)
        ll, _ = color_log_likelihood(
            boxes, models.color_model, ctx.integral(models, prior_depth - models.radius)
        )
        out["color"] = ll
    if models.edges is not None:
        e = models.edges
        p0, p1, use = project_pieces(
            ctx.pieces(models, prior_depth), T_cam_obj, ctx.camera, ctx.occluder_depth
        )
        out["edges"] = edge_log_likelihood(
            p0, p1, use, ctx.segments(), e.sigma, e.d_thr, e.a_thr, e.max_dist
        )
    return out
