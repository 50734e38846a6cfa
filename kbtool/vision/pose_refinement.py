"""Gauss-Newton refinement of a fixed object's apparent pose on depth points and image edges.

The particle filter finds the basin; this finishes it.  At the current pose
the measurements are associated afresh each iteration:

- **depth**: measured points within the shape cue's gate of the mesh, whose
  closest mesh face faces the camera; residual the signed point-to-plane
  distance ``n . (p - q)`` to the exact closest point ``q`` [m], scale the
  shape cue's ``sigma``;
- **edges**: end points of the visible model edge pieces whose nearest image
  segment runs along them (``|cos| >= MATCH_ALIGNMENT``) within the gate;
  residual the end point's distance from the segment's line [px], scale the
  edge cue's ``sigma``.  With a depth image, a match also needs a measured
  depth near the piece within ``DEPTH_TOLERANCE`` (plus the gate's reach) of
  the piece's own: straight edges of unmodelled things behind or in front
  (floor tiles, a wall, a shelf) are not matched.  The gate starts at the
  cue's ``max_dist`` and halves down to ``sigma``, so a start a few
  centimetres off still finds its edges and the end is not pulled by
  neighbours.

The gate and the robust scale's floor narrow only once the pose has settled
at their width (a step under ``LEVEL_TOLERANCE``, or ``LEVEL_ITERATIONS``
at one width): narrowed every iteration, a start 3 cm off had rejected the
table's far edge before reaching it and stopped 1.4 cm off.  Each step is
held within one prior spread (a trust region in the prior's metric): from
a start a few centimetres off, part of the associations are wrong, and one
linear step from them leapt 18 cm.

Residuals are weighted by Tukey's biweight on a robust scale (see
:attr:`Rows.weights`) and the camera prior enters as a Gaussian on the twist
(the knowledge's spread), so the answer is the maximum a posteriori pose:
along a direction no measurement reaches, the prior holds it (no slide).
Twists are about the camera centre (see :mod:`kbtool.vision.pose_information`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh

from kbtool.vision.cue_models import ObjectModels
from kbtool.vision.depth_edges import depth_consistent
from kbtool.vision.edge_cue import _point_segment_distance, project_pieces
from kbtool.vision.frame_context import FrameContext
from kbtool.vision.pose_information import depth_rows, edge_rows, twist_matrix

#: A matched edge piece: |cos| of the angle between it and its segment at least this.
MATCH_ALIGNMENT = 0.95

#: A matched edge's depth must lie within this [m] (plus the gate's reach at its
#: depth) of a measured depth near it (:func:`kbtool.vision.depth_edges.depth_consistent`).
DEPTH_TOLERANCE = 0.03

#: Tukey's biweight constant (95 % efficiency for Gaussian residuals), and the
#: smallest robust scale, as fractions of the cue's sigma.
TUKEY = 4.685
MIN_SCALE = 0.05

#: Most Gauss-Newton iterations, and the step [m, rad] under which it stops.
ITERATIONS = 30
TOLERANCE = 1e-5

#: The gate and the robust scale's floor narrow when a step falls below this
#: [m, rad] (the pose has settled at their width), or after this many iterations.
LEVEL_TOLERANCE = 1e-3
LEVEL_ITERATIONS = 4


@dataclass
class Rows:
    """Linearised measurements at one pose.

    Attributes:
        J: (N, 6) Jacobian rows of the scaled residuals with respect to the twist.
        r: (N,) residuals divided by their scale (dimensionless).
        n_depth: how many rows are depth points (the rest are edge end points).
    """

    J: np.ndarray
    r: np.ndarray
    n_depth: int

    def weights(self, floor: float = 0.0) -> np.ndarray:
        """(N,) Tukey biweights, each kind of measurement on its own robust scale.

        The scale is the residuals' median absolute deviation (as a standard
        deviation), kept within ``[max(floor, MIN_SCALE), 1]`` cue sigmas:
        measurements that belong to something else (the floor beside a box's
        foot, a mug on a table top) get weight zero instead of pulling the
        pose.  :func:`refine` lowers ``floor`` from 1 as it converges, so a
        start a few centimetres off does not reject the very measurements
        that would correct it.
        """
        w = np.zeros(len(self.r))
        lo = max(floor, MIN_SCALE)
        for part in (slice(0, self.n_depth), slice(self.n_depth, len(self.r))):
            r = self.r[part]
            if len(r) == 0:
                continue
            scale = float(np.clip(1.4826 * np.median(np.abs(r - np.median(r))), lo, 1.0))
            u = r / (TUKEY * scale)
            w[part] = np.where(np.abs(u) < 1.0, (1.0 - u * u) ** 2, 0.0)
        return w

    def information(self) -> np.ndarray:
        """(6, 6) ``J^T W J``: the weighted information about the twist (converged weights)."""
        return self.J.T @ (self.weights()[:, None] * self.J)


def edge_matches(
    models: ObjectModels,
    ctx: FrameContext,
    T_world_obj: np.ndarray,
    prior_depth: float,
    gate_px: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """End points of visible model edge pieces lying along an image segment.

    Args:
        models: the object's cue models (edges on).
        ctx: the frame.
        T_world_obj: (4, 4) the object's pose, scored from ``ctx``'s camera.
        prior_depth: the object's typical distance [m] (the pieces' length).
        gate_px: both end points within this distance of the segment [px].

    Returns:
        (M, 3) world end points [m], (M, 2) unit normals of their segments' lines
        and (M,) signed distances from those lines [px].
    """
    none = np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(0)
    if models.edges is None or len(ctx.features.segments) == 0:
        return none
    pieces = ctx.pieces(models, prior_depth)
    if len(pieces.pieces) == 0:
        return none
    T_cam_obj = ctx.T_cam_world @ T_world_obj
    p0, p1, use = project_pieces(pieces, T_cam_obj[None], ctx.camera, ctx.occluder_depth)
    p0, p1, use = p0[0], p1[0], use[0]
    seg_map = ctx.segments()
    H, W = seg_map.nearest.shape
    mid = 0.5 * (p0 + p1)
    xi = np.clip(np.rint(mid[:, 0]).astype(int), 0, W - 1)
    yi = np.clip(np.rint(mid[:, 1]).astype(int), 0, H - 1)
    idx = seg_map.nearest[yi, xi]
    seg = seg_map.segments[np.maximum(idx, 0)]
    a, b = seg[:, :2], seg[:, 2:]
    u = b - a
    length = np.maximum(np.linalg.norm(u, axis=1), 1e-9)
    piece = p1 - p0
    cos = np.abs(np.einsum("ij,ij->i", piece, u)) / np.maximum(
        np.linalg.norm(piece, axis=1) * length, 1e-9
    )
    near = (_point_segment_distance(p0, a, b) < gate_px) & (
        _point_segment_distance(p1, a, b) < gate_px
    )
    ok = use & (idx >= 0) & near & (cos >= MATCH_ALIGNMENT)
    depth = ctx.features.depth
    if depth is not None and ok.any():
        # the edge must be where the depth says something of its own depth is: a
        # floor tile's joint behind a table top, a wall's edges, are not its edges
        z = 0.5 * (pieces.pieces[ok, 0] + pieces.pieces[ok, 1]) @ T_cam_obj[:3, :3].T
        z = z[:, 2] + T_cam_obj[2, 3]
        tol = DEPTH_TOLERANCE + z * gate_px / ctx.camera.K[0, 0]
        radius = int(np.ceil(gate_px))
        ok[np.flatnonzero(ok)] = depth_consistent(depth, mid[ok], z, tol, radius)
    if not ok.any():
        return none
    m = np.stack([-u[ok, 1], u[ok, 0]], axis=1) / length[ok, None]
    ends = pieces.pieces[ok].reshape(-1, 3) @ T_world_obj[:3, :3].T + T_world_obj[:3, 3]
    uv = np.stack([p0[ok], p1[ok]], axis=1).reshape(-1, 2)
    m2 = np.repeat(m, 2, axis=0)
    r = np.einsum("ij,ij->i", uv - np.repeat(a[ok], 2, axis=0), m2)
    return ends, m2, r


def surface_matches(
    models: ObjectModels,
    mesh: trimesh.Trimesh,
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    cam_world: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measured points near the object's camera-facing surface.

    Args:
        models: the object's cue models (shape on).
        mesh: the object's mesh, object frame [m].
        T_world_obj: (4, 4) the object's pose.
        points_world: (P, 3) measured points, world frame [m].
        cam_world: (3,) the camera centre, world frame [m].

    Returns:
        (M, 3) closest surface points [m], (M, 3) unit normals there (world) and
        (M,) signed point-to-plane distances ``n . (p - q)`` [m].
    """
    none = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
    if models.shape is None or models.field is None or len(points_world) == 0:
        return none
    R, t = T_world_obj[:3, :3], T_world_obj[:3, 3]
    p_obj = (points_world - t) @ R
    d, _ = models.field.lookup(p_obj)
    p_obj = p_obj[d < models.shape.gate + models.field.step]  # the field's cells: a coarse gate
    if len(p_obj) == 0:
        return none
    q, dist, tri = trimesh.proximity.closest_point(mesh, p_obj)
    n = np.asarray(mesh.face_normals)[tri]
    cam_obj = (cam_world - t) @ R
    facing = np.einsum("ij,ij->i", n, p_obj - cam_obj) < 0
    keep = (dist < models.shape.gate) & facing
    if not keep.any():
        return none
    r = np.einsum("ij,ij->i", n[keep], p_obj[keep] - q[keep])
    return q[keep] @ R.T + t, n[keep] @ R.T, r


def rows_at(
    models: ObjectModels,
    mesh: trimesh.Trimesh,
    ctx: FrameContext,
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    prior_depth: float,
    gate_px: float,
) -> Rows:
    """Every measurement's scaled residual and Jacobian row at a pose (twist about the camera)."""
    c = ctx.T_world_cam[:3, 3]
    J, r = [np.zeros((0, 6))], [np.zeros(0)]
    n_depth = 0
    if models.shape is not None:
        q, n, rd = surface_matches(models, mesh, T_world_obj, points_world, c)
        # moving the surface by the twist changes n . (p - q) by -n . dq
        J.append(-depth_rows(q, n, c) / models.shape.sigma)
        r.append(rd / models.shape.sigma)
        n_depth = len(rd)
    if models.edges is not None:
        ends, m, re = edge_matches(models, ctx, T_world_obj, prior_depth, gate_px)
        J.append(edge_rows(ends, m, ctx.T_cam_world, ctx.camera.K, c) / models.edges.sigma)
        r.append(re / models.edges.sigma)
    return Rows(np.concatenate(J), np.concatenate(r), n_depth)


def refine(
    T_start: np.ndarray,
    rows: Callable[[np.ndarray, float], Rows],
    prior_twist: Callable[[np.ndarray], np.ndarray],
    prior_info: np.ndarray,
    axes: list[int],
    centre: np.ndarray,
    gates: tuple[float, float],
) -> tuple[np.ndarray, Rows]:
    """Maximum a posteriori pose by Gauss-Newton from ``T_start`` (4, 4).

    Args:
        T_start: (4, 4) the starting pose.
        rows: (pose, edge gate [px]) -> the linearised measurements there.
        prior_twist: pose -> (6,) its twist from the prior's mean.
        prior_info: (6,) the prior's information per twist axis.
        axes: the free twist axes.
        centre: (3,) the twists' centre of rotation [m].
        gates: (first, last) edge gate [px]; halved once the pose settles, as is the
            robust scale's floor (from one cue sigma down to ``MIN_SCALE``).

    Returns:
        The refined pose and the measurements at it (at the last gate).
    """
    T = T_start.copy()
    gate, floor = gates[0], 1.0
    settled = 0  # iterations at the current gate and floor
    for _ in range(ITERATIONS):
        m = rows(T, gate)
        Js = m.J[:, axes]
        w = m.weights(floor)
        P = np.diag(prior_info[axes])
        A = Js.T @ (w[:, None] * Js) + P
        b = Js.T @ (w * m.r) + P @ prior_twist(T)[axes]
        step = np.zeros(6)
        step[axes] = -np.linalg.solve(A, b)
        # a trust region of one prior spread: the associations of a start a few
        # centimetres off are partly wrong, and the linear step from them can
        # leap far past the answer (18 cm from a 4 cm prior in a dim frame)
        reach = float(np.sqrt(np.sum(prior_info[axes] * step[axes] ** 2)))
        step *= min(1.0, 1.0 / max(reach, 1e-12))
        T = twist_matrix(step, centre) @ T
        size = float(np.max(np.abs(step)))
        last = gate <= gates[1] and floor <= MIN_SCALE
        if last and size < TOLERANCE:
            break
        settled += 1
        if size < LEVEL_TOLERANCE or settled >= LEVEL_ITERATIONS:
            # narrow only once the pose has settled at this width: a start a few
            # centimetres off otherwise rejects an edge it has not reached yet
            gate, floor = max(gate / 2, gates[1]), max(floor / 2, MIN_SCALE)
            settled = 0
    return T, rows(T, gates[1])
