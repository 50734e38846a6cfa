"""A particle filter over object poses: measure, resample, update, with annealing.

Particles are world-frame poses (positions and unit quaternions).  The state
space restricts how they move: ``xy`` slides them on a support plane, ``xy_yaw``
also turns them about its normal, ``6dof`` moves them freely.  Rotation noise
is applied on SO(3) through the exponential map and the mean rotation is the
quaternion average; roll-pitch-yaw is never perturbed or averaged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from kbtool.geometry.so3 import quat_exp, quat_log, quat_mean, quat_multiply
from kbtool.geometry.transforms import matrix_to_quat, quat_to_matrix
from kbtool.vision.poses import pose_matrices


@dataclass
class StateSpace:
    """How particles may move.

    Attributes:
        kind: ``xy``, ``xy_yaw`` or ``6dof``.
        plane: (4, 4) the support plane's frame (x, y in the plane, z its normal), world.
    """

    kind: str
    plane: np.ndarray = field(default_factory=lambda: np.eye(4))

    @property
    def dims(self) -> int:
        """Number of state variables."""
        return {"xy": 2, "xy_yaw": 3, "6dof": 6}[self.kind]


@dataclass
class Particles:
    """A weighted particle set.

    Attributes:
        positions: (N, 3) world positions of the object frame [m].
        quats: (N, 4) world orientations [x, y, z, w].
        log_weights: (N,) unnormalised log weights.
    """

    positions: np.ndarray
    quats: np.ndarray
    log_weights: np.ndarray

    @property
    def n(self) -> int:
        """Number of particles."""
        return len(self.positions)

    def matrices(self) -> np.ndarray:
        """(N, 4, 4) world poses."""
        return pose_matrices(self.positions, self.quats)

    def weights(self) -> np.ndarray:
        """(N,) normalised weights (log-sum-exp)."""
        lw = self.log_weights - np.max(self.log_weights)
        w = np.exp(lw)
        return w / w.sum()

    def copy(self) -> Particles:
        """An independent copy."""
        return Particles(self.positions.copy(), self.quats.copy(), self.log_weights.copy())


def init_gaussian(
    T_prior: np.ndarray,
    space: StateSpace,
    n: int,
    pos_sigma: float,
    rot_sigma: float,
    rng: np.random.Generator,
) -> Particles:
    """Particles spread around a prior pose."""
    p = Particles(
        np.repeat(T_prior[None, :3, 3], n, axis=0),
        np.repeat(matrix_to_quat(T_prior[:3, :3])[None], n, axis=0),
        np.zeros(n),
    )
    diffuse(p, space, pos_sigma, rot_sigma, rng)
    return p


def init_uniform(
    T_prior: np.ndarray,
    space: StateSpace,
    size: np.ndarray,
    n: int,
    rng: np.random.Generator,
    margin: float = 0.0,
) -> Particles:
    """Particles uniform over the support rectangle (and over yaw for ``xy_yaw``).

    Args:
        T_prior: (4, 4) prior pose (its rotation is kept for ``xy``).
        space: the state space; its plane is the support surface frame.
        size: (2,) the rectangle's extent [m].
        n: number of particles.
        rng: randomness.
        margin: keep this far from the rectangle's edges [m].
    """
    half = np.maximum(np.asarray(size) / 2 - margin, 1e-3)
    local = np.column_stack(
        [rng.uniform(-half[0], half[0], n), rng.uniform(-half[1], half[1], n), np.zeros(n)]
    )
    P = space.plane
    # keep the prior's height above the plane
    height = (np.linalg.inv(P) @ T_prior[:, 3])[2]
    local[:, 2] = height
    pos = local @ P[:3, :3].T + P[:3, 3]
    q = np.repeat(matrix_to_quat(T_prior[:3, :3])[None], n, axis=0)
    if space.kind in ("xy_yaw", "6dof"):
        axis = P[:3, 2]
        q = quat_multiply(quat_exp(axis[None] * rng.uniform(-np.pi, np.pi, (n, 1))), q)
    return Particles(pos, q, np.zeros(n))


def diffuse(
    p: Particles, space: StateSpace, pos_sigma: float, rot_sigma: float, rng: np.random.Generator
) -> None:
    """The process model: random walk within the state space, in place."""
    n = p.n
    P = space.plane[:3, :3]
    if space.kind == "6dof":
        p.positions += rng.normal(0.0, pos_sigma, (n, 3))
        p.quats = quat_multiply(p.quats, quat_exp(rng.normal(0.0, rot_sigma, (n, 3))))
    else:
        p.positions += rng.normal(0.0, pos_sigma, (n, 2)) @ P[:, :2].T
        if space.kind == "xy_yaw":
            yaw = rng.normal(0.0, rot_sigma, (n, 1))
            p.quats = quat_multiply(quat_exp(P[:, 2][None] * yaw), p.quats)
    p.quats /= np.linalg.norm(p.quats, axis=1, keepdims=True)


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices drawn by systematic resampling: (N,) int."""
    n = len(weights)
    positions = (rng.random() + np.arange(n)) / n
    cdf = np.cumsum(weights)
    cdf[-1] = 1.0
    return np.searchsorted(cdf, positions)


def effective_sample_size(weights: np.ndarray) -> float:
    """1 / sum w^2."""
    return float(1.0 / np.sum(weights * weights))


@dataclass
class Estimate:
    """The filter's answer after a frame.

    Attributes:
        T_world_object: (4, 4) estimated pose (weighted mean near the best particle).
        std: (D,) posterior standard deviations per state axis ([m], then [rad]).
        top_weight: the largest normalised weight.
        best: index of the best particle.
        iterations: iterations run.
        mode_mass: total weight within ``mode_radius`` of the best particle.
        initial_positions: (N, 3) the particles of the first measurement [m] ...
        initial_quats: (N, 4) ... their orientations ...
        initial_log_likelihood: (N,) ... and their log-likelihoods (for the second-mode check).
    """

    T_world_object: np.ndarray
    std: np.ndarray
    top_weight: float
    best: int
    iterations: int
    mode_mass: float = 1.0
    initial_positions: np.ndarray | None = None
    initial_quats: np.ndarray | None = None
    initial_log_likelihood: np.ndarray | None = None


def summarize(p: Particles, space: StateSpace, mode_radius: float, iterations: int) -> Estimate:
    """Mean pose near the best particle, posterior spread over all particles."""
    w = p.weights()
    best = int(np.argmax(w))
    P = space.plane[:3, :3]
    local = (p.positions - space.plane[:3, 3]) @ P  # plane coordinates
    mean_local = w @ local
    pos_std = np.sqrt(np.maximum(w @ (local - mean_local) ** 2, 0.0))
    q_mean = quat_mean(p.quats, w)
    rot = quat_log(quat_multiply(np.repeat(q_mean[None], p.n, 0) * [-1, -1, -1, 1], p.quats))
    rot_std = np.sqrt(np.maximum(w @ rot**2, 0.0))
    near = np.linalg.norm(p.positions - p.positions[best], axis=1) < mode_radius
    wn = w * near
    wn /= wn.sum()
    T = np.eye(4)
    T[:3, 3] = wn @ p.positions

    T[:3, :3] = quat_to_matrix(quat_mean(p.quats[near], wn[near]))
    if space.kind == "xy":
        std = pos_std[:2]
    elif space.kind == "xy_yaw":
        std = np.concatenate([pos_std[:2], [np.sqrt(w @ ((rot @ P[:, 2]) ** 2))]])
    else:
        std = np.concatenate([pos_std, rot_std])
    return Estimate(T, std, float(w[best]), best, iterations, float(np.sum(w * near)))


@dataclass
class FilterSettings:
    """Iteration, annealing and resampling settings.

    Attributes:
        iterations: most iterations per frame.
        min_iterations: fewest iterations per frame.
        pos_sigma: initial diffusion of positions [m].
        rot_sigma: initial diffusion of rotations [rad].
        anneal: factor applied to the diffusion after each iteration.
        min_pos_sigma: diffusion floor [m].
        min_rot_sigma: diffusion floor [rad].
        resample_below: resample when the effective sample size falls under this fraction of N.
        max_std_position: convergence: position std under this [m] ...
        max_std_rotation: ... and rotation std under this [rad].
        mode_radius: the estimate averages particles this close to the best [m].
    """

    iterations: int = 15
    min_iterations: int = 4
    pos_sigma: float = 0.02
    rot_sigma: float = 0.1
    anneal: float = 0.8
    min_pos_sigma: float = 0.002
    min_rot_sigma: float = 0.01
    resample_below: float = 0.5
    max_std_position: float = 0.02
    max_std_rotation: float = 0.2
    mode_radius: float = 0.03


LogLikelihood = Callable[[np.ndarray], np.ndarray]


def run_filter(
    p: Particles,
    space: StateSpace,
    log_likelihood: LogLikelihood,
    settings: FilterSettings,
    rng: np.random.Generator,
) -> tuple[Particles, Estimate]:
    """Iterate measure, resample, update on one frame until converged or the cap.

    Args:
        p: the particles (modified and returned).
        space: the state space.
        log_likelihood: (N, 4, 4) world poses -> (N,) summed cue log-likelihoods.
        settings: iteration settings.
        rng: randomness.

    Returns:
        The particles after the last measurement (weights kept), and the estimate.
    """
    pos_s, rot_s = settings.pos_sigma, settings.rot_sigma
    est = None
    first = None
    for it in range(1, settings.iterations + 1):
        # w_t = w_{t-1} p(z | x_t): weights carry over until a resampling resets them
        ll = log_likelihood(p.matrices())
        if first is None:
            first = (p.positions.copy(), p.quats.copy(), ll.copy())
        p.log_weights = p.log_weights + ll
        est = summarize(p, space, settings.mode_radius, it)
        est.initial_positions, est.initial_quats, est.initial_log_likelihood = first
        pos_ok = np.all(
            est.std[: min(space.dims, 3) if space.kind == "6dof" else 2]
            <= settings.max_std_position
        )
        rot_ok = space.kind == "xy" or np.all(
            est.std[2 if space.kind == "xy_yaw" else 3 :] <= settings.max_std_rotation
        )
        if it >= settings.min_iterations and pos_ok and rot_ok:
            break
        if it == settings.iterations:
            break
        w = p.weights()
        if effective_sample_size(w) < settings.resample_below * p.n:
            idx = systematic_resample(w, rng)
            p = Particles(p.positions[idx], p.quats[idx], np.zeros(p.n))
        diffuse(p, space, pos_s, rot_s, rng)
        pos_s = max(pos_s * settings.anneal, settings.min_pos_sigma)
        rot_s = max(rot_s * settings.anneal, settings.min_rot_sigma)
    assert est is not None
    return p, est
