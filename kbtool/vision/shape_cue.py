"""The 3D feature-point cue: distances of measured points to the model's visible faces.

Likelihood (Okada et al. 2007, sign fixed):
``p = exp(-mean_{p in P} D(p, F_visible)^2 / (2 sigma^2))``, where ``P`` holds the
points within ``gate`` of a visible face.  A mean over the gated points alone
rewards a pose that explains five points perfectly as much as one that
explains fifty, and a pose near the truth (whose points lie a little off its
faces) below one that explains nothing.  kbtool therefore adds a support term,
``support * (log(1 + |P|) - log(1 + M))`` in log space for ``M`` measured
points near the search region: poses that explain many points are preferred,
and a pose that explains none is disfavoured rather than ruled out, which keeps
dimly lit, sparsely textured objects findable.  ``support=0`` gives the paper's
cue exactly (a pose with fewer than ``MIN_POINTS`` gated points scores the worst).

A measured point counts for a particle when the model face nearest to it faces
the camera along the point's line of sight (a point can only be an observation
of a visible face) and lies within the gate.  Distances come from a field
precomputed once per object on a grid in the object frame: each cell holds the
distance to the nearest surface point and that point's face normal, so a
particle costs one lookup per point.  :func:`shape_log_likelihood_reference` is
the brute-force point-to-face search it is tested against.

**Dense depth** (kbtool's addition, RGB-D frames): a depth image covers every
surface, so counting explained points favours whatever object shows the most
surface (a box over a mug).  With dense depth the count support term is
replaced by a *coverage* term, ``support * log(COVERAGE_FLOOR + c)``, where
``c`` is the fraction of the model's camera-facing surface samples whose
pixel holds a measured depth within ``COVERAGE_TOL * sigma`` of the sample's
depth (samples behind known objects, or without depth, are left out).  The
true pose covers nearly all its samples; a pose inside a bigger object, or on
empty table, covers few.  Not reliable where the knowledge's model differs
from the object's outline (a handle at the wrong yaw for an ``xy`` state
costs its share of the samples everywhere, which does not change the ranking),
or when an unknown object hides most of the target (hidden samples count as
not covered).  :func:`coverage_log_likelihood` is tested against
:func:`kbtool.vision.surface_samples.project_samples_reference`.
"""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.vision.distance_field import DistanceField, in_cells, point_blocks
from kbtool.vision.poses import to_object_frames
from kbtool.vision.surface_samples import project_samples, project_samples_reference

#: Fewest gated points for a particle to be scored on them.
MIN_POINTS = 5

#: Weight of the support term: how many of the measured points a pose explains.
SUPPORT = 3.0

#: A face counts as facing a point's line of sight while the cosine between its
#: normal and the ray is below this: a little past grazing, so points measured
#: at the silhouette (where the normal is square to the ray and noise flips its
#: sign) are not dropped, which would bias the pose away from the camera.
FACING_COS = 0.3


#: Depth coverage: a sample is covered within this many ``sigma`` of the measured depth.
COVERAGE_TOL = 1.5

#: Depth coverage: added to the covered fraction inside the log (no coverage is
#: strong evidence against a pose, not a verdict).
COVERAGE_FLOOR = 0.02


def shape_log_likelihood(
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    cam_world: np.ndarray,
    field: DistanceField,
    sigma: float,
    gate: float,
    support: float = SUPPORT,
    depth_noise: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Log-likelihoods of particles from the 3D feature points.

    Args:
        T_world_obj: (N, 4, 4) particle poses.
        points_world: (M, 3) feature points, world frame [m].
        cam_world: (3,) camera centre, world frame [m].
        field: the object's distance field.
        sigma: distance scale [m].
        gate: points farther than this from every visible face are ignored [m].
        support: weight of the support term (``support * (log(1 + |P|) - log(1 + M))``).
        depth_noise: ``k`` of the points' depth error ``sigma_z = k r^2`` at range
            ``r`` [1/m]; each squared distance is weighted by ``point_weights``.

    Returns:
        (N,) log-likelihoods, and (N,) number of gated points.
    """
    worst = -gate * gate / (2 * sigma * sigma)
    if len(points_world) == 0:
        return np.full(len(T_world_obj), worst), np.zeros(len(T_world_obj), dtype=int)
    n_part, n_pts = len(T_world_obj), len(points_world)
    _, Y, Z = field.dist.shape
    dist, normals = field.dist.reshape(-1), field.normals_by_axis
    # facing test: the normal against the ray from the camera, both in the
    # particle's frame and in grid units (p - cam = step (q - q_cam))
    cam = to_object_frames(T_world_obj, cam_world[None])[:, 0, :]
    q_cam = (cam - field.origin) * (1.0 / field.step) + 0.5
    # the ray's length is the same in every particle's frame: computed once
    ranges = np.linalg.norm(points_world - cam_world, axis=1)
    reach = (FACING_COS / field.step) * ranges
    w_pt = point_weights(ranges, sigma, depth_noise) if depth_noise > 0 else None
    count, ssd = np.zeros(n_part, dtype=np.int64), np.zeros(n_part)
    # only cells nearer than the gate can count: points elsewhere are not looked up
    cells = field.near_cells(gate)
    for idx, sel, q in point_blocks(T_world_obj, points_world, field, cells):
        # every (particle, point) of the block at once, as (B, S) arrays
        use = in_cells(q, cells)
        cell = q.astype(np.int64)  # floor: q >= 0 where used
        lin = (cell[0] * Y + cell[1]) * Z + cell[2]
        lin *= use  # a valid index everywhere
        d = dist.take(lin)
        qc = q_cam[idx]
        along = normals[0].take(lin) * (q[0] - qc[:, 0:1])
        along += normals[1].take(lin) * (q[1] - qc[:, 1:2])
        along += normals[2].take(lin) * (q[2] - qc[:, 2:3])
        # the float32 distances against the gate in float64, as the field's lookup does
        use &= (d < np.float64(gate)) & (along < reach.take(sel)[None, :])
        d = d.astype(np.float64)
        d2 = d * d if w_pt is None else w_pt.take(sel)[None, :] * d * d
        d2 *= use
        count[idx] = use.sum(axis=1)
        ssd[idx] = d2.sum(axis=1)
    msd = ssd / np.maximum(count, 1)
    ll = -msd / (2 * sigma * sigma) + support * (np.log1p(count) - np.log1p(n_pts))
    if support > 0:  # no points near a pose is weak evidence against it, not a verdict
        return ll, count
    return np.where(count >= MIN_POINTS, ll, worst), count


def point_weights(ranges: np.ndarray, sigma: float, depth_noise: float) -> np.ndarray:
    """Weights of points' squared distances for their depth noise.

    A point at range ``r`` carries a depth error ``sigma_z = k r^2`` (stereo:
    ``k = sigma_d / (f b)``) besides the cue's own ``sigma``; its squared
    distance counts ``sigma^2 / (sigma^2 + sigma_z^2)`` as much, so a far,
    noisy stereo point pulls less than a near one.  ``k = 0`` gives 1.

    Args:
        ranges: (M,) distances of the points from the camera [m].
        sigma: the cue's distance scale [m].
        depth_noise: ``k`` [1/m].

    Returns:
        (M,) weights in (0, 1].
    """
    sz = depth_noise * np.asarray(ranges, dtype=np.float64) ** 2
    return sigma * sigma / (sigma * sigma + sz * sz)


def shape_log_likelihood_field_reference(
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    cam_world: np.ndarray,
    field: DistanceField,
    sigma: float,
    gate: float,
    support: float = SUPPORT,
    depth_noise: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`shape_log_likelihood` one particle at a time: every point through the field."""
    out, counts = np.empty(len(T_world_obj)), np.zeros(len(T_world_obj), dtype=int)
    worst = -gate * gate / (2 * sigma * sigma)
    ray = points_world - cam_world
    r = np.linalg.norm(ray, axis=1)
    for i, T in enumerate(T_world_obj):
        p_obj = (points_world - T[:3, 3]) @ T[:3, :3]
        d, nrm = field.lookup(p_obj)
        # the normal, turned into the world, against the ray from the camera
        use = (d < gate) & (np.einsum("mi,mi->m", nrm @ T[:3, :3].T, ray) < FACING_COS * r)
        n = int(use.sum())
        w = point_weights(r[use], sigma, depth_noise)
        msd = float(np.sum(w * d[use] ** 2)) / max(n, 1)
        ll = -msd / (2 * sigma * sigma) + support * (np.log1p(n) - np.log1p(len(points_world)))
        out[i] = ll if (support > 0 or n >= MIN_POINTS) else worst
        counts[i] = n
    return out, counts


def _point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distances from points (M, 3) to triangles (F, 3, 3): (M, F), exact."""
    closest = trimesh.triangles.closest_point(
        np.repeat(tri, len(p), axis=0), np.tile(p, (len(tri), 1))
    )
    return np.linalg.norm(closest - np.tile(p, (len(tri), 1)), axis=1).reshape(len(tri), len(p)).T


def shape_log_likelihood_reference(
    T_world_obj: np.ndarray,
    points_world: np.ndarray,
    cam_world: np.ndarray,
    mesh: trimesh.Trimesh,
    sigma: float,
    gate: float,
    support: float = SUPPORT,
    depth_noise: float = 0.0,
) -> np.ndarray:
    """The plain way: per particle, exact distances from every point to every face.

    A point counts when its nearest face faces the camera along the point's
    line of sight (it could be an observation of that visible face) and lies
    within the gate.
    """
    out = np.empty(len(T_world_obj))
    worst = -gate * gate / (2 * sigma * sigma)
    for i, T in enumerate(T_world_obj):
        if len(points_world) == 0:
            out[i] = worst
            continue
        tri = np.einsum("ij,fkj->fki", T[:3, :3], mesh.triangles) + T[:3, 3]
        normals = mesh.face_normals @ T[:3, :3].T
        dist = _point_triangle_distance(points_world, tri)
        nearest = np.argmin(dist, axis=1)
        d = dist[np.arange(len(points_world)), nearest]
        ray = points_world - cam_world
        cos = np.einsum("mi,mi->m", normals[nearest], ray) / np.linalg.norm(ray, axis=1)
        facing = cos < FACING_COS
        use = (d < gate) & facing
        n = int(use.sum())
        r = np.linalg.norm(ray, axis=1)[use]
        w = sigma**2 / (sigma**2 + (depth_noise * r**2) ** 2)
        msd = float(np.mean(w * d[use] ** 2)) if n else 0.0
        ll = -msd / (2 * sigma * sigma) + support * (np.log1p(n) - np.log1p(len(points_world)))
        out[i] = ll if (support > 0 or n >= MIN_POINTS) else worst
    return out


def coverage_log_likelihood(
    T_cam_obj: np.ndarray,
    samples: np.ndarray,
    normals: np.ndarray,
    K: np.ndarray,
    depth: np.ndarray,
    occluder_depth: np.ndarray | None,
    sigma: float,
    support: float = SUPPORT,
    depth_noise: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The dense-depth coverage term of particles.

    Args:
        T_cam_obj: (N, 4, 4) particle poses in the camera frame.
        samples: (S, 3) surface samples, object frame [m].
        normals: (S, 3) their face normals.
        K: (3, 3) intrinsics of the depth-registered camera [px].
        depth: (H, W) measured depth [m] (0 = none).
        occluder_depth: (H, W) depth of known objects [m] (0 = none), or None.
        sigma: the shape cue's distance scale [m].
        support: weight of the term.
        depth_noise: ``k`` of the measured depth's error ``k z^2`` [1/m]: a sample
            is covered within ``COVERAGE_TOL * sqrt(sigma^2 + (k z^2)^2)``.

    Returns:
        (N,) log-likelihood terms and (N,) covered fractions.
    """
    u, v, z, ok = project_samples(T_cam_obj, samples, normals, K, depth.shape)
    # only the projected samples are looked at (none of a particle out of view)
    at = np.flatnonzero(ok)
    row = at // max(len(samples), 1)
    pix = v.reshape(-1).take(at) * depth.shape[1] + u.reshape(-1).take(at)
    d = depth.reshape(-1).take(pix).astype(np.float64)
    zs = z.reshape(-1).take(at)
    usable = d > 0
    if occluder_depth is not None:
        o = occluder_depth.reshape(-1).take(pix)
        usable &= ~((o > 0) & (o < zs - 0.01))
    tol = COVERAGE_TOL * np.sqrt(sigma * sigma + (depth_noise * zs * zs) ** 2)
    covered = usable & (np.abs(d - zs) < tol)
    n = len(T_cam_obj)
    n_covered = np.bincount(row[covered], minlength=n)
    frac = n_covered / np.maximum(np.bincount(row[usable], minlength=n), 1)
    return support * np.log(COVERAGE_FLOOR + frac), frac


def coverage_log_likelihood_reference(
    T_cam_obj: np.ndarray,
    samples: np.ndarray,
    normals: np.ndarray,
    K: np.ndarray,
    depth: np.ndarray,
    occluder_depth: np.ndarray | None,
    sigma: float,
    support: float = SUPPORT,
    depth_noise: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`coverage_log_likelihood` the plain way, one particle and one sample at a time."""
    u, v, z, ok = project_samples_reference(T_cam_obj, samples, normals, K, depth.shape)
    frac = np.zeros(len(T_cam_obj))
    for i in range(len(T_cam_obj)):
        usable = covered = 0
        for j in range(len(samples)):
            if not ok[i, j]:
                continue
            d, zz = float(depth[v[i, j], u[i, j]]), z[i, j]
            o = 0.0 if occluder_depth is None else float(occluder_depth[v[i, j], u[i, j]])
            if d <= 0 or 0 < o < zz - 0.01:
                continue
            usable += 1
            tol = COVERAGE_TOL * np.sqrt(sigma**2 + (depth_noise * zz * zz) ** 2)
            covered += abs(d - zz) < tol
        frac[i] = covered / max(usable, 1)
    return support * np.log(COVERAGE_FLOOR + frac), frac
