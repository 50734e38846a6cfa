"""Planes in the measured points, matched to fixed objects' planes: a camera correction.

A table or counter top fills much of a depth image, and a plane is what a
depth sensor measures best: one plane fixes the camera's height above it and
its two tilts (roll and pitch about the plane), whatever edges, grooves,
overhangs and clutter the knowledge does not model.  This module

1. finds the dominant planes in the measured points by RANSAC
   (:func:`fit_planes`, scored against :func:`plane_inlier_counts`; the
   plain loop :func:`plane_inlier_counts_reference` is tested beside it), each
   polished by least squares on its inliers;
2. lists the large flat faces of the fixed objects' meshes in the world
   (:func:`model_planes`: trimesh's coplanar facets, so a box gives its top
   and sides);
3. matches each measured plane to a model plane within the camera prior's
   reach (normals within ``3`` rotation spreads, offsets within ``3``
   position spreads) and computes the camera move that puts every matched
   measured plane onto its model plane (:func:`plane_correction`): the
   rotation about the camera centre that turns the measured normals onto the
   model's (the smallest one for a single plane family, Kabsch for two or
   more), and the smallest translation that fixes the offsets.  Along the
   directions no plane fixes (the slide in a table top's plane, the turn about
   its normal) the prior is kept: the edges must fix those.

4. checks the matched planes against each other (:func:`plane_reach`): a
   measured top whose points reach past the measured front's plane is
   impossible for the modelled box (an overhang, or a recessed front); along
   that front's normal the planes then give an interval, and the camera is
   put at its middle.

Not reliable when an unmodelled plane lies within the prior's reach of a
modelled one and outnumbers it (a tray covering most of a table top, a
shelf board just above a counter): the match then takes its height.  A
measured plane is matched by its centroid lying in the model face's outline,
not by its whole extent.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

#: RANSAC: hypotheses per plane, points scored per hypothesis, inlier distance [m].
HYPOTHESES = 256
SCORED = 3000
THRESHOLD = 0.01

#: A plane needs at least this share of the points (and ``MIN_POINTS``) to count.
MIN_SHARE = 0.08
MIN_POINTS = 150

#: Model faces smaller than this [m^2] are no plane worth matching.
MIN_AREA = 0.02

#: A match: normals within this many rotation spreads, offsets within this many
#: position spreads of the camera prior.
MATCH_SPREADS = 3.0

#: A measured plane keeps at most this many of its inliers (an even share), for its extent.
EXTENT_POINTS = 1000

#: A matched face contradicts the model when at least ``REACH_SHARE`` of its inliers
#: lie farther than ``REACH_TOLERANCE`` [m] past another matched face's plane (a
#: slice of clutter standing on a top is a few per cent of a front's inliers); its
#: reach is then their ``REACH_QUANTILE`` (:func:`plane_reach`).
REACH_TOLERANCE = 0.02
REACH_SHARE = 0.1
REACH_QUANTILE = 0.99


@dataclass(frozen=True)
class Plane:
    """A plane ``n . x = d``.

    Attributes:
        normal: (3,) unit normal (a measured plane's faces its camera).
        offset: ``d`` [m].
        support: how many points lie on it (a model plane: its area [m^2]).
        points: (K, 3) where it is: a measured plane's inlier centroid (K = 1), a
            model face's corners [m] (empty: unbounded).
        inliers: (L, 3) an even share of a measured plane's inliers, its extent [m]
            (empty for a model plane).
    """

    normal: np.ndarray
    offset: float
    support: float
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    inliers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def contains(self, p: np.ndarray, margin: float) -> bool:
        """Whether point p (3,) projects into this face's bounding rectangle grown by margin [m]."""
        if len(self.points) == 0:
            return True
        u = np.cross(self.normal, [1.0, 0.0, 0.0] if abs(self.normal[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        v = np.cross(self.normal, u)
        B = np.stack([u, v])
        c = self.points @ B.T
        q = B @ p
        return bool(np.all(q >= c.min(axis=0) - margin) and np.all(q <= c.max(axis=0) + margin))


def plane_inlier_counts(
    points: np.ndarray, normals: np.ndarray, offsets: np.ndarray, threshold: float
) -> np.ndarray:
    """(H,) how many points (P, 3) lie within ``threshold`` [m] of each plane (H, 3), (H,)."""
    dist = np.abs(normals @ points.T - offsets[:, None])
    return np.count_nonzero(dist < threshold, axis=1)


def plane_inlier_counts_reference(
    points: np.ndarray, normals: np.ndarray, offsets: np.ndarray, threshold: float
) -> np.ndarray:
    """The plain way: each plane, each point, one at a time."""
    out = np.zeros(len(normals), dtype=int)
    for h in range(len(normals)):
        for p in points:
            if abs(float(np.dot(normals[h], p)) - float(offsets[h])) < threshold:
                out[h] += 1
    return out


def _polish(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The least-squares plane (normal (3,), offset) through points (K, 3)."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    n = vt[2]
    return n, float(n @ centre)


def fit_planes(
    points: np.ndarray,
    rng: np.random.Generator,
    eye: np.ndarray | None = None,
    max_planes: int = 3,
    threshold: float = THRESHOLD,
) -> list[Plane]:
    """The dominant planes among measured points, largest first.

    Args:
        points: (P, 3) measured points [m].
        rng: the generator that draws RANSAC's point triples.
        eye: (3,) the camera centre in the points' frame: normals are turned to face it.
        max_planes: at most this many planes.
        threshold: a point within this distance lies on a plane [m].

    Returns:
        Planes with at least ``max(MIN_POINTS, MIN_SHARE * P)`` inliers each; their
        inliers are removed before the next is sought.
    """
    pts = np.asarray(points, dtype=np.float64)
    need = max(MIN_POINTS, int(MIN_SHARE * len(pts)))
    planes: list[Plane] = []
    while len(planes) < max_planes and len(pts) >= need:
        tri = pts[rng.integers(len(pts), size=(HYPOTHESES, 3))]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        norm = np.linalg.norm(n, axis=1)
        ok = norm > 1e-9
        if not ok.any():
            break
        n = n[ok] / norm[ok, None]
        d = np.einsum("ij,ij->i", n, tri[ok, 0])
        scored = pts[rng.choice(len(pts), min(SCORED, len(pts)), replace=False)]
        best = int(np.argmax(plane_inlier_counts(scored, n, d, threshold)))
        nb, db = n[best], float(d[best])
        for _ in range(2):  # polish on the inliers, then take the inliers again
            on = np.abs(pts @ nb - db) < threshold
            if on.sum() < 3:
                break
            nb, db = _polish(pts[on])
        on = np.abs(pts @ nb - db) < threshold
        if on.sum() < need:
            break
        if eye is not None and float(nb @ eye) - db < 0:
            nb, db = -nb, -db
        inl = pts[on]
        share = inl[:: max(1, -(-len(inl) // EXTENT_POINTS))]
        planes.append(Plane(nb, db, float(on.sum()), inl.mean(axis=0)[None], share))
        pts = pts[~on]
    return planes


def model_planes(
    mesh: trimesh.Trimesh, T_world_obj: np.ndarray, min_area: float = MIN_AREA
) -> list[Plane]:
    """The large flat faces of an object's mesh, world frame (support = area [m^2]).

    Args:
        mesh: the mesh, object frame [m].
        T_world_obj: (4, 4) its pose [m].
        min_area: smaller coplanar facets are left out [m^2].
    """
    R, t = T_world_obj[:3, :3], T_world_obj[:3, 3]
    out = []
    V = np.asarray(mesh.vertices)
    for faces, area, n, o in zip(
        mesh.facets, mesh.facets_area, mesh.facets_normal, mesh.facets_origin, strict=True
    ):
        if area >= min_area:
            nw, ow = R @ n, R @ o + t
            corners = V[np.unique(mesh.faces[faces])] @ R.T + t
            out.append(Plane(nw, float(nw @ ow), float(area), corners))
    return out


@dataclass
class PlaneCorrection:
    """A world-frame camera move from matched planes.

    Attributes:
        D: (4, 4) the move: the corrected camera is ``D @ T_world_cam`` [m].
        matches: (measured, model) plane pairs used.
        fixed: (K, 3) unit world directions along which the planes fix the
            camera's position (their normals; K = 0 when nothing matched).
        reach: (unit world direction (3,), gap [m]) for each matched face whose
            measured plane another matched face reaches past (:func:`plane_reach`):
            along it the planes give an interval that wide, and the camera is put
            at its middle.
    """

    D: np.ndarray
    matches: list[tuple[Plane, Plane]]
    fixed: np.ndarray
    reach: list[tuple[np.ndarray, float]] = field(default_factory=list)


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, 3) the smallest rotation taking unit vector a onto unit vector b."""
    v, c = np.cross(a, b), float(a @ b)
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return np.eye(3)
    k = v / s
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * Kx + (1 - c) * Kx @ Kx


def match_planes(
    measured: list[Plane], model: list[Plane], eye: np.ndarray, prior_std: tuple[float, float]
) -> list[tuple[Plane, Plane]]:
    """Each measured plane with the model plane it can be, given the camera prior.

    A model plane facing away from the camera cannot be seen.  Of those within
    ``MATCH_SPREADS`` prior spreads in angle and offset whose outline holds the
    measured plane's centroid (within the same reach), the closest in offset;
    each model plane is matched once (to its best-supported measured plane).
    Two table tops 5 cm apart in height are told apart by where they are, not
    by which height is nearer a prior 3 cm off.
    """
    pairs: list[tuple[Plane, Plane]] = []
    used: set[int] = set()
    for m in sorted(measured, key=lambda p: -p.support):
        best, best_d = -1, np.inf
        for k, q in enumerate(model):
            if k in used or float(q.normal @ eye) - q.offset <= 0:
                continue
            angle = float(np.arccos(np.clip(m.normal @ q.normal, -1.0, 1.0)))
            dd = abs(float(q.normal @ eye) - q.offset - (float(m.normal @ eye) - m.offset))
            reach = MATCH_SPREADS * prior_std[0]
            if angle <= MATCH_SPREADS * prior_std[1] and dd <= reach:
                if dd < best_d and (not len(m.points) or q.contains(m.points[0], reach)):
                    best, best_d = k, dd
        if best >= 0:
            used.add(best)
            pairs.append((m, model[best]))
    return pairs


def plane_correction(pairs: list[tuple[Plane, Plane]], eye: np.ndarray) -> PlaneCorrection:
    """The smallest camera move that lays each measured plane on its model plane.

    Args:
        pairs: (measured, model) planes, both world frame under the camera prior.
        eye: (3,) the prior's camera centre, world [m]: the rotation's centre.

    Returns:
        The move ``D``: a point ``p`` measured under the prior is at ``D p`` under
        the corrected camera.  No pairs: the identity.
    """
    D = np.eye(4)
    if not pairs:
        return PlaneCorrection(D, [], np.zeros((0, 3)))
    a = np.array([m.normal for m, _ in pairs])
    b = np.array([q.normal for _, q in pairs])
    w = np.array([m.support for m, _ in pairs])
    if np.linalg.matrix_rank(b, tol=0.2) >= 2:  # two directions: the whole rotation
        U, _, Vt = np.linalg.svd((b * w[:, None]).T @ a)
        R = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
    else:
        R = _rotation_between(a[0], b[0])
    # a measured plane another matched face reaches past stands for an interval:
    # it is laid at the interval's middle (half the reach out from the plane)
    gaps = plane_reach(pairs)
    out = np.array([0.5 * gaps.get(j, 0.0) for j in range(len(pairs))])
    # n_q . (R (p - eye) + eye + t) = d_q with n_q . R (p - eye) = d_m - n_m . eye
    rhs = np.array([q.offset - m.offset + m.normal @ eye - q.normal @ eye for m, q in pairs])
    t, *_ = np.linalg.lstsq(b, rhs - out, rcond=None)  # the smallest move: the rest the prior's
    D[:3, :3] = R
    D[:3, 3] = eye - R @ eye + t
    reach = [(pairs[j][1].normal.copy(), g) for j, g in gaps.items()]
    return PlaneCorrection(D, pairs, b, reach)


def plane_reach(pairs: list[tuple[Plane, Plane]]) -> dict[int, float]:
    """How far [m] each matched face's measured plane is reached past by another's inliers.

    In the model, face ``i`` lies behind face ``j``'s plane (a box's top behind
    its front's plane, meeting it at their shared edge).  When at least
    ``REACH_SHARE`` of the inliers of the measured plane matched to ``i`` lie
    more than ``REACH_TOLERANCE`` in front of the measured plane matched to
    ``j``, the two contradict the model: a top that overhangs the front, or a front recessed
    under the top.  Plane ``j`` alone would put the camera at the recess; the
    top's edge, at the overhang; the modelled face could be anywhere between.

    Args:
        pairs: (measured, model) planes, both world frame under the camera prior
            (measured normals face the camera, model normals point out).

    Returns:
        {j: the largest reach past measured plane ``j``} for every ``j`` reached past.
    """
    gaps: dict[int, float] = {}
    for i, (mi, qi) in enumerate(pairs):
        if len(mi.inliers) == 0 or len(qi.points) == 0:
            continue
        for j, (mj, qj) in enumerate(pairs):
            if i == j or abs(float(qi.normal @ qj.normal)) > 0.5:
                continue
            if float(np.max(qi.points @ qj.normal - qj.offset)) > 1e-6:
                continue  # the model's face i is not behind j's plane: nothing to contradict
            past = mi.inliers @ mj.normal - mj.offset
            if float(np.mean(past > REACH_TOLERANCE)) >= REACH_SHARE:
                gaps[j] = max(gaps.get(j, 0.0), float(np.quantile(past, REACH_QUANTILE)))
    return gaps


def fixed_planes(kb_meshes: list[tuple[trimesh.Trimesh, np.ndarray]]) -> list[Plane]:
    """Every large flat face of the fixed objects, world frame (several objects jointly).

    Args:
        kb_meshes: (mesh, T_world_obj (4, 4)) of each fixed instance.
    """
    return [p for mesh, T in kb_meshes for p in model_planes(mesh, T)]


__all__ = [
    "Plane",
    "PlaneCorrection",
    "fit_planes",
    "fixed_planes",
    "match_planes",
    "model_planes",
    "plane_correction",
    "plane_inlier_counts",
    "plane_inlier_counts_reference",
    "plane_reach",
]
