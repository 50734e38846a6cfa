"""Global 6-DoF start: pose hypotheses of a model in a point cloud, with no usable prior.

For a ``6dof`` object whose prior says little (a random rotation, a position a
few centimetres off), the particle filter's local search cannot find the
object: its particles would have to cover SO(3) densely.  This module asks a
well-kept library instead: Open3D's FPFH descriptors and feature-matching
RANSAC (``registration_ransac_based_on_feature_matching``), run a few times
with different seeds, each answer polished by a short point-to-plane ICP.
The distinct best answers become the hypotheses the filter starts around
(:func:`particles_around`), and the filter refines and judges them
(:func:`kbtool.vision.cloud_recognition.recognize_cloud`, used by both
``kbtool recognize-scan`` and ``kbtool recognize``'s global start).  The
normals' sign, on which FPFH depends, is fixed by the model's mesh and by the
sensor's viewpoint, so that the answer does not depend on the cloud's frame.

What it does not do: recognise an object the model does not describe, or
pick between two copies of an object (it returns both as hypotheses).  Not
reliable when the visible part of the object has fewer than a few hundred
points at ``voxel`` spacing, or when the object is mostly a plane or a
cylinder (its FPFH descriptors are then the same everywhere).

Open3D is an optional extra (``pip install 'kbtool[global]'``), imported on
first use; without it :func:`global_hypotheses` raises
:class:`~kbtool.errors.MissingExtraError` naming the extra.
:func:`score_poses` (numpy + a k-d tree) ranks hypotheses by their inlier
fraction; :func:`score_poses_reference` is the brute-force version it is
tested against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kbtool.errors import MissingExtraError, UsageError
from kbtool.geometry.transforms import axis_rotation, matrix_to_quat, rotation_angle
from kbtool.knowledge.schema.visual import Symmetry
from kbtool.vision.even_samples import even_surface_samples
from kbtool.vision.particle_filter import Particles, StateSpace, diffuse

#: Fewest points a cloud needs (after thinning) for FPFH + RANSAC to mean anything.
MIN_POINTS = 30


@dataclass(frozen=True)
class GlobalStartParams:
    """Settings of the global hypothesis search.

    Attributes:
        voxel: both clouds are thinned to one point per cube of this size [m].
        normal_radius: normals are fitted within ``normal_radius * voxel``.
        feature_radius: FPFH descriptors gather ``feature_radius * voxel``.
        match_distance: a correspondence is an inlier within ``match_distance * voxel``.
        iterations: RANSAC iterations per run.
        runs: independent RANSAC runs (different seeds).
        hypotheses: most hypotheses returned.
        distinct_position: hypotheses closer than this are one [m] ...
        distinct_rotation: ... unless turned by more than this [rad].
    """

    voxel: float = 0.005
    normal_radius: float = 2.5
    feature_radius: float = 5.0
    match_distance: float = 1.5
    iterations: int = 20_000
    runs: int = 3
    hypotheses: int = 3
    distinct_position: float = 0.02
    distinct_rotation: float = 0.35

    def __post_init__(self) -> None:
        for name in ("voxel", "normal_radius", "feature_radius", "match_distance"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise UsageError(f"{name} must be a positive number, not {v}", key=name)
        for name in ("iterations", "runs", "hypotheses"):
            if getattr(self, name) < 1:
                raise UsageError(f"{name} must be at least 1", key=name)


@dataclass
class Hypothesis:
    """One global pose hypothesis.

    Attributes:
        T_scene_model: (4, 4) the model's pose in the scene cloud's frame [m].
        fitness: fraction of the thinned model points with a scene point within
            ``match_distance * voxel`` (at most about one half for a full model
            seen from one side).
        inlier_rmse: RMS distance of those inliers [m].
    """

    T_scene_model: np.ndarray
    fitness: float
    inlier_rmse: float


def load_open3d() -> Any:
    """The open3d module (imported on first use), or a MissingExtraError naming the extra."""
    try:
        import open3d as o3d
    except ImportError as e:
        raise MissingExtraError(
            "the global 6-DoF start (--init global) needs Open3D",
            key="init",
            hint="pip install 'kbtool[global]'  (or use --init prior / uniform)",
        ) from e
    # Open3D's warnings go to the process's stdout (which may be a JSON report): errors only
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    return o3d


def _prepare(
    o3d: Any,
    points: np.ndarray,
    p: GlobalStartParams,
    what: str,
    features: bool = True,
    normals: np.ndarray | None = None,
    viewpoint: np.ndarray | None = None,
) -> tuple[Any, Any]:
    """Thin, fit normals and describe one cloud: (point cloud, FPFH features or None).

    FPFH descriptors depend on the normals' sign, so both clouds' normals must
    point out of the surface: the model's follow its mesh's (``normals``), the
    scene's are turned towards the sensor (``viewpoint``).  Left to Open3D,
    the sign follows the cloud's coordinate axes, and the same scan in another
    frame would give other descriptors.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        raise UsageError(f"the {what} must be finite (N, 3) points", key=what)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    if normals is not None:
        cloud.normals = o3d.utility.Vector3dVector(np.asarray(normals, dtype=np.float64))
    cloud = cloud.voxel_down_sample(p.voxel)
    if len(cloud.points) < MIN_POINTS:
        raise UsageError(
            f"the {what} has {len(cloud.points)} points at {p.voxel} m spacing "
            f"(fewer than {MIN_POINTS})",
            key=what,
            hint="a smaller voxel, or a cloud that sees more of the object",
        )
    search = o3d.geometry.KDTreeSearchParamHybrid
    # with normals already there, Open3D keeps the new ones on their side
    cloud.estimate_normals(search(radius=p.normal_radius * p.voxel, max_nn=30))
    if viewpoint is not None:
        cloud.orient_normals_towards_camera_location(np.asarray(viewpoint, dtype=np.float64))
    if not features:
        return cloud, None
    fpfh = o3d.pipelines.registration.compute_fpfh_feature(
        cloud, search(radius=p.feature_radius * p.voxel, max_nn=100)
    )
    return cloud, fpfh


def turned_apart(R_a: np.ndarray, R_b: np.ndarray, symmetry: Symmetry | None = None) -> float:
    """The angle [rad] between two orientations (3, 3) that the shape can tell apart.

    Without symmetry: the angle of ``R_a^T R_b``.  With ``continuous`` symmetry
    about the model axis ``a``: the angle between the two poses' axes
    ``R_a a`` and ``R_b a`` (a turn about the axis changes nothing).  With
    ``discrete`` symmetry of order ``k``: the least angle of
    ``R_a^T R_b Rot(a, 2 pi j / k)`` over ``j``.
    """
    R = np.asarray(R_a).T @ np.asarray(R_b)
    if symmetry is None or symmetry.type == "none":
        return float(rotation_angle(R))
    axis = np.asarray(symmetry.axis, dtype=np.float64)
    if symmetry.type == "continuous":
        return float(np.arccos(np.clip(axis @ (R @ axis), -1.0, 1.0)))
    turns = [axis_rotation(axis, 2 * np.pi * j / symmetry.order) for j in range(symmetry.order)]
    return float(min(rotation_angle(R @ S) for S in turns))


def distinct(
    T: np.ndarray, kept: list[Hypothesis], p: GlobalStartParams, symmetry: Symmetry | None = None
) -> bool:
    """Whether pose ``T`` (4, 4) lies farther or is turned more than ``distinct_*`` from all.

    A turn the shape's ``symmetry`` does not show (:func:`turned_apart`) does
    not make two poses distinct: they are one pose of a symmetric object.
    Positions are compared at the symmetry axis' ``offset`` point.
    """
    at = np.append(symmetry.offset, 1.0) if symmetry is not None else np.array([0, 0, 0, 1.0])
    for h in kept:
        dt = np.linalg.norm((T @ at)[:3] - (h.T_scene_model @ at)[:3])
        dr = turned_apart(T[:3, :3], h.T_scene_model[:3, :3], symmetry)
        if dt < p.distinct_position and dr < p.distinct_rotation:
            return False
    return True


def global_hypotheses(
    model_points: np.ndarray,
    scene_points: np.ndarray,
    params: GlobalStartParams,
    rng: np.random.Generator,
    model_normals: np.ndarray | None = None,
    viewpoint: np.ndarray | None = None,
) -> list[Hypothesis]:
    """Pose hypotheses of a model in a scene, best first.

    Args:
        model_points: (M, 3) points on the model's surface, model frame [m]
            (mesh vertices or surface samples).
        scene_points: (S, 3) measured points, scene frame [m].
        params: search settings.
        rng: randomness (seeds Open3D's RANSAC, one seed per run).
        model_normals: (M, 3) outward unit normals at ``model_points`` (None:
            Open3D's, whose sign depends on the model frame).
        viewpoint: (3,) where the sensor stood, scene frame [m]: the scene's
            normals are turned towards it (None: Open3D's sign).

    Returns:
        Up to ``params.hypotheses`` distinct hypotheses, sorted by fitness.

    Raises:
        MissingExtraError: Open3D is not installed.
        UsageError: a cloud is not finite (N, 3), or too sparse at ``voxel``.
    """
    o3d = load_open3d()
    reg = o3d.pipelines.registration
    src, f_src = _prepare(o3d, model_points, params, "model cloud", normals=model_normals)
    dst, f_dst = _prepare(o3d, scene_points, params, "scene cloud", viewpoint=viewpoint)
    dist = params.match_distance * params.voxel
    found: list[Hypothesis] = []
    for _ in range(params.runs):
        o3d.utility.random.seed(int(rng.integers(0, 2**31 - 1)))
        r = reg.registration_ransac_based_on_feature_matching(
            src,
            dst,
            f_src,
            f_dst,
            True,  # mutual filter: only correspondences that are each other's nearest
            dist,
            reg.TransformationEstimationPointToPoint(False),
            3,
            [
                reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
                reg.CorrespondenceCheckerBasedOnDistance(dist),
            ],
            reg.RANSACConvergenceCriteria(params.iterations, 0.999),
        )
        icp = reg.registration_icp(
            src, dst, dist, r.transformation, reg.TransformationEstimationPointToPlane()
        )
        T = np.asarray(icp.transformation, dtype=np.float64).copy()
        found.append(Hypothesis(T, float(icp.fitness), float(icp.inlier_rmse)))
    found.sort(key=lambda h: -h.fitness)
    kept: list[Hypothesis] = []
    for h in found:
        if len(kept) < params.hypotheses and distinct(h.T_scene_model, kept, params):
            kept.append(h)
    return kept


def polish(
    model_points: np.ndarray,
    scene_points: np.ndarray,
    T_scene_model: np.ndarray,
    params: GlobalStartParams,
) -> np.ndarray:
    """A pose refined by point-to-plane ICP (Open3D) at the search's inlier distance.

    Args:
        model_points: (M, 3) model points, model frame [m].
        scene_points: (S, 3) scene points [m].
        T_scene_model: (4, 4) the starting pose [m].
        params: the voxel and ``match_distance`` set the inlier distance.

    Returns:
        (4, 4) the refined pose.
    """
    o3d = load_open3d()
    reg = o3d.pipelines.registration
    src, _ = _prepare(o3d, model_points, params, "model cloud", features=False)
    dst, _ = _prepare(o3d, scene_points, params, "scene cloud", features=False)
    dist = params.match_distance * params.voxel
    icp = reg.registration_icp(
        src, dst, dist, T_scene_model, reg.TransformationEstimationPointToPlane()
    )
    return np.asarray(icp.transformation, dtype=np.float64).copy()


def score_poses(
    T_scene_model: np.ndarray, model_points: np.ndarray, scene_points: np.ndarray, tol: float
) -> np.ndarray:
    """Inlier fraction of each pose: model points within ``tol`` of a scene point.

    Args:
        T_scene_model: (N, 4, 4) poses [m].
        model_points: (M, 3) model points, model frame [m].
        scene_points: (S, 3) scene points [m].
        tol: inlier distance [m].

    Returns:
        (N,) fractions in [0, 1].
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(scene_points)
    moved = np.matmul(model_points[None], np.transpose(T_scene_model[:, :3, :3], (0, 2, 1)))
    moved += T_scene_model[:, None, :3, 3]
    d, _ = tree.query(moved.reshape(-1, 3), distance_upper_bound=tol)
    return np.mean(np.isfinite(d).reshape(len(T_scene_model), -1), axis=1)


def score_poses_reference(
    T_scene_model: np.ndarray, model_points: np.ndarray, scene_points: np.ndarray, tol: float
) -> np.ndarray:
    """The plain way: every model point against every scene point, one pose at a time."""
    out = np.empty(len(T_scene_model))
    for i, T in enumerate(T_scene_model):
        moved = model_points @ T[:3, :3].T + T[:3, 3]
        d = np.linalg.norm(moved[:, None, :] - scene_points[None, :, :], axis=2).min(axis=1)
        out[i] = np.mean(d < tol)
    return out


def particles_around(
    hypotheses: list[Hypothesis],
    T_world_scene: np.ndarray,
    n: int,
    pos_sigma: float,
    rot_sigma: float,
    rng: np.random.Generator,
) -> Particles:
    """Filter particles spread around hypotheses, shared in proportion to their fitness.

    Args:
        hypotheses: at least one.
        T_world_scene: (4, 4) the scene cloud's frame in the world [m].
        n: number of particles.
        pos_sigma: position spread [m].
        rot_sigma: rotation spread [rad].
        rng: randomness.

    Returns:
        ``n`` particles, world frame, equal weights.
    """
    if not hypotheses:
        raise UsageError("no hypotheses to start from", key="init")
    fit = np.array([max(h.fitness, 1e-3) for h in hypotheses])
    counts = np.floor(n * fit / fit.sum()).astype(int)
    counts[0] += n - counts.sum()
    T = np.stack([T_world_scene @ h.T_scene_model for h in hypotheses])
    which = np.repeat(np.arange(len(hypotheses)), counts)
    p = Particles(T[which, :3, 3].copy(), matrix_to_quat(T[which, :3, :3]), np.zeros(n))
    diffuse(p, StateSpace("6dof"), pos_sigma, rot_sigma, rng)
    return p


def surface_points(mesh: Any, n: int = 5000) -> np.ndarray:
    """(n', 3) evenly spread samples of a trimesh mesh's surface, its frame [m] (seeded)."""
    return surface_points_and_normals(mesh, n)[0]


def surface_points_and_normals(mesh: Any, n: int = 5000) -> tuple[np.ndarray, np.ndarray]:
    """(n', 3) evenly spread surface samples [m] and (n', 3) their faces' outward normals."""
    pts, faces = even_surface_samples(mesh, n, seed=0)
    normals = np.asarray(mesh.face_normals, dtype=np.float64)[faces]
    return np.asarray(pts, dtype=np.float64), normals


def global_particles(
    model_points: np.ndarray,
    points_world: np.ndarray,
    n: int,
    pos_sigma: float,
    rot_sigma: float,
    params: GlobalStartParams,
    rng: np.random.Generator,
    dense: bool = True,
) -> Particles:
    """The ``--init global`` start: hypotheses from the frame's points, particles around them.

    Args:
        model_points: (M, 3) model surface samples, object frame [m].
        points_world: (P, 3) the frame's depth points near the object, world frame [m].
        n: number of particles.
        pos_sigma: position spread around each hypothesis [m].
        rot_sigma: rotation spread [rad].
        params: search settings.
        rng: randomness.
        dense: the points are dense depth samples (not sparse stereo corners).

    Raises:
        MissingExtraError: Open3D is not installed.
        UsageError: no dense depth, or too few points.
    """
    if not dense:
        raise UsageError(
            "--init global needs dense depth: an RGB-D set, or --stereo-depth dense",
            key="--init",
            hint="use --init prior or uniform for frames without depth images",
        )
    hyps = global_hypotheses(model_points, points_world, params, rng)
    return particles_around(hyps, np.eye(4), n, pos_sigma, rot_sigma, rng)


__all__ = [
    "GlobalStartParams",
    "global_particles",
    "load_open3d",
    "surface_points",
    "surface_points_and_normals",
    "turned_apart",
    "Hypothesis",
    "global_hypotheses",
    "particles_around",
    "polish",
    "score_poses",
    "score_poses_reference",
]
