"""6-DoF recognition of one model in a range scan (a point cloud, no image).

The library path for scans such as the laser scans that ship with OpenCV's
surface-matching samples: the global start (:mod:`kbtool.vision.global_start`)
proposes hypotheses, kbtool's particle filter starts around them and refines
them with the 3D shape cue (:func:`kbtool.vision.shape_cue.shape_log_likelihood`,
the paper's ``exp(-mean D^2 / 2 sigma^2)`` with kbtool's support term), and the
result is judged by its posterior spread, the weight near the best particle
and the fraction of the model's points the scan explains.

The filter chooses among the hypotheses and says how sure it is; a last
point-to-plane ICP polishes its estimate (``polish``).  The prior only bounds
the search region (points farther than the model's radius plus
``position_spread`` from the prior position are dropped); its rotation is not
used.  This is not ``kbtool recognize``'s image pipeline: there
is no camera image, no colour or edge cue and no occlusion map.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from kbtool.errors import UsageError
from kbtool.knowledge.schema.visual import Symmetry
from kbtool.vision.global_start import (
    GlobalStartParams,
    Hypothesis,
    distinct,
    global_hypotheses,
    particles_around,
    polish,
    score_poses,
    surface_points_and_normals,
    turned_apart,
)
from kbtool.vision.particle_filter import (
    Estimate,
    FilterSettings,
    Particles,
    StateSpace,
    run_filter,
)
from kbtool.vision.shape_cue import SUPPORT, DistanceField, shape_log_likelihood


@dataclass(frozen=True)
class CloudOptions:
    """How to recognise a model in a scan.

    Attributes:
        start: the global start's settings.
        particles: filter particles.
        iterations: most filter iterations.
        sigma: shape cue distance scale [m].
        gate: shape cue gate [m].
        score_voxel: scene points scored by the filter are thinned to one per
            cube of this size [m].
        pos_sigma: particle spread around each hypothesis [m].
        rot_sigma: rotation spread around each hypothesis [rad].
        max_std_position: confident only with a position std under this [m] ...
        max_std_rotation: ... a rotation std under this [rad] ...
        min_mode_mass: ... this much weight near the best particle ...
        min_fitness: ... and this fraction of the model's points explained ...
        max_second_ratio: ... and no global hypothesis away from the estimate
            explaining more than this share of what the estimate explains (at
            the global start's inlier distance): two poses that fit about equally
            well are an ambiguity, not an answer.
        viewpoint: (3,) where the scanner stood, scene frame [m] (the shape cue
            counts only points on faces turned towards it).
        polish: refine the filter's estimate by a last point-to-plane ICP (the
            paper's mean-squared-distance cue resolves a pose to about ``sigma``;
            ICP to a fraction of it).
        oriented: the scan is seen from ``viewpoint`` (a range scan, a depth
            image): the global start turns the scan's normals towards it and
            takes the model's from its mesh, so that the FPFH descriptors do not
            depend on the scan's frame.  False for clouds sampled all round
            (merged scans, synthetic tests): Open3D's normals then.
        symmetry: the model's rotational symmetry (None: none).  A hypothesis
            turned from the estimate only about a symmetry axis is the same
            pose, not a rival; one turned otherwise is a rival even at the same
            position (an ambiguous object is reported as such).
    """

    start: GlobalStartParams = field(default_factory=GlobalStartParams)
    particles: int = 200
    iterations: int = 10
    sigma: float = 0.003
    gate: float = 0.01
    score_voxel: float = 0.008
    pos_sigma: float = 0.004
    rot_sigma: float = 0.05
    max_std_position: float = 0.01
    max_std_rotation: float = 0.1
    min_mode_mass: float = 0.5
    min_fitness: float = 0.2
    max_second_ratio: float = 0.8
    viewpoint: tuple[float, float, float] = (0.0, 0.0, 0.0)
    polish: bool = True
    oriented: bool = True
    symmetry: Symmetry | None = None


@dataclass
class CloudModel:
    """A model ready to be searched for.

    Attributes:
        mesh: the model's mesh, model frame [m].
        points: (M, 3) surface samples for the global start and the fitness [m].
        normals: (M, 3) their outward unit normals.
        field: its distance field for the shape cue.
        radius: bounding-sphere radius about the model origin [m].
    """

    mesh: trimesh.Trimesh
    points: np.ndarray
    field: DistanceField
    radius: float
    normals: np.ndarray | None = None

    @classmethod
    def build(cls, mesh: trimesh.Trimesh, gate: float, samples: int = 20_000) -> CloudModel:
        """Sample the surface and tabulate the distance field (once per model)."""
        radius = float(np.max(np.linalg.norm(np.asarray(mesh.vertices), axis=1)))
        field_ = DistanceField.build(mesh, gate + 0.01)
        pts, normals = surface_points_and_normals(mesh, samples)
        return cls(mesh, pts, field_, radius, normals)


@dataclass
class CloudResult:
    """The answer for one scan.

    Attributes:
        T_scene_model: (4, 4) the estimated pose [m] (polished, when asked).
        recognized: confident by the options' thresholds.
        reason: why not ('' when confident).
        fitness: fraction of model points within ``2 * sigma`` of a scan point.
        std: (6,) posterior std (x, y, z [m], rotation axes [rad]).
        mode_mass: weight within the mode radius of the best particle.
        hypotheses: the global start's hypotheses.
        estimate: the filter's estimate (before the polish).
        particles: the filter's particles after its last measurement, scene frame.
    """

    T_scene_model: np.ndarray
    recognized: bool
    reason: str
    fitness: float
    std: np.ndarray
    mode_mass: float
    hypotheses: list[Hypothesis]
    estimate: Estimate
    particles: Particles


def _thin(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per occupied cube of size ``voxel`` (the first met)."""
    keys = np.floor(points / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return points[np.sort(first)]


def _rival(
    T: np.ndarray, hyps: list[Hypothesis], p: GlobalStartParams, symmetry: Symmetry | None
) -> Hypothesis | None:
    """The best hypothesis that is not the estimate (farther or more turned than distinct)."""
    away = [h for h in hyps if distinct(T, [h], p, symmetry)]
    return max(away, key=lambda h: h.fitness, default=None)


def recognize_cloud(
    model: CloudModel,
    scene_points: np.ndarray,
    prior_position: np.ndarray | None,
    position_spread: float,
    options: CloudOptions,
    rng: np.random.Generator,
) -> CloudResult:
    """Find the model in a scan: global start, then the particle filter.

    Args:
        model: the model.
        scene_points: (S, 3) the scan, scene frame [m].
        prior_position: (3,) roughly where the model's origin is, or None (anywhere).
        position_spread: how far the prior position may be off [m].
        options: settings.
        rng: randomness.

    Raises:
        UsageError: too few points near the prior, or a non-finite scan.
        MissingExtraError: Open3D is not installed.
    """
    pts = np.asarray(scene_points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        raise UsageError("the scan must be finite (S, 3) points", key="scene")
    if prior_position is not None:
        reach = model.radius + position_spread + options.gate
        pts = pts[np.linalg.norm(pts - np.asarray(prior_position), axis=1) < reach]
    view = np.asarray(options.viewpoint, dtype=np.float64)
    if options.oriented:
        hyps = global_hypotheses(model.points, pts, options.start, rng, model.normals, view)
    else:
        hyps = global_hypotheses(model.points, pts, options.start, rng)
    p = particles_around(
        hyps, np.eye(4), options.particles, options.pos_sigma, options.rot_sigma, rng
    )
    scored = _thin(pts, options.score_voxel)

    def loglik(T: np.ndarray) -> np.ndarray:
        ll, _ = shape_log_likelihood(
            T, scored, view, model.field, options.sigma, options.gate, support=SUPPORT
        )
        return ll

    settings = FilterSettings(
        iterations=options.iterations,
        pos_sigma=options.pos_sigma / 2,
        rot_sigma=options.rot_sigma / 2,
        max_std_position=options.max_std_position / 2,
        max_std_rotation=options.max_std_rotation / 2,
        mode_radius=max(3 * options.max_std_position, 0.01),
    )
    p, est = run_filter(p, StateSpace("6dof"), loglik, settings, rng)
    T = est.T_world_object
    if options.polish:
        T = polish(model.points, pts, T, options.start)
    thin_model = _thin(model.points, options.start.voxel)
    fitness = float(score_poses(T[None], thin_model, pts, 2 * options.sigma)[0])
    reasons = []
    if np.any(est.std[:3] > options.max_std_position):
        reasons.append(f"position std {np.max(est.std[:3]):.4f} m > {options.max_std_position} m")
    if np.any(est.std[3:] > options.max_std_rotation):
        reasons.append(
            f"rotation std {np.max(est.std[3:]):.3f} rad > {options.max_std_rotation} rad"
        )
    if est.mode_mass < options.min_mode_mass:
        reasons.append(f"only {est.mode_mass:.2f} of the weight near the best particle")
    if fitness < options.min_fitness:
        reasons.append(f"the scan explains {fitness:.2f} of the model (< {options.min_fitness})")
    rival = _rival(T, hyps, options.start, options.symmetry)
    if rival is not None:
        tol = options.start.match_distance * options.start.voxel
        own = float(score_poses(T[None], thin_model, pts, tol)[0])
        if rival.fitness > options.max_second_ratio * own:
            reasons.append(_rival_reason(T, rival, own, options))
    return CloudResult(
        T, not reasons, "; ".join(reasons), fitness, est.std, est.mode_mass, hyps, est, p
    )


def _rival_reason(T: np.ndarray, rival: Hypothesis, own: float, options: CloudOptions) -> str:
    """Why a rival hypothesis makes the estimate ambiguous: where it is and how it is turned."""
    R = rival.T_scene_model
    where = np.round(R[:3, 3], 3).tolist()
    away = float(np.linalg.norm(R[:3, 3] - T[:3, 3]))
    turned = np.degrees(turned_apart(T[:3, :3], R[:3, :3], options.symmetry))
    return (
        f"a second hypothesis at {where} ({away * 100:.1f} cm away, turned {turned:.0f} deg) "
        f"explains {rival.fitness:.2f} of the model against the estimate's {own:.2f} "
        f"(> {options.max_second_ratio} of it)"
    )


__all__ = ["CloudModel", "CloudOptions", "CloudResult", "recognize_cloud"]
