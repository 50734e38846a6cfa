"""How much a frame's measurements say about a 6-DoF pose correction, and where they say little.

Self-localisation moves the camera until the fixed objects' edges and
surfaces line up with the image.  Whether that pins the camera down depends
on *what* is visible, not on how well it lines up: a table top seen in depth
fixes height, roll and pitch but not where along the top the camera stands;
one straight edge fixes the distance to it and its direction but not the
slide along it.  The particle filter's spread does not show this reliably (it
has collapsed by the time it is measured, and a slide can be tight), so the
correction's observability is judged from the measurements themselves.

A small correction is a twist ``delta = (dt, dtheta)`` [m, rad] about a centre
``c`` (the camera's): a point ``X`` moves to ``X + dt + dtheta x (X - c)``.
Each measurement contributes ``J^T J / sigma^2`` to the information matrix
``H`` (6, 6) of that twist:

- a depth point on a known surface with normal ``n``: the point-to-plane
  residual ``n . (X' - p)``, ``J = [n, (X - c) x n]`` (``sigma``: the shape
  cue's scale);
- a model edge piece matched to an image segment: the perpendicular pixel
  distance of its projected end point from the segment's line, ``J = m^T
  d(pi)/dX R_cw [I, -[X - c]x]`` for the line's unit normal ``m`` (``sigma``:
  the edge cue's scale [px]).

The posterior covariance of the twist is ``(H + P^-1)^-1`` with ``P`` the
prior's (the knowledge's spread).  A direction the measurements do not reach
keeps the prior's spread: :func:`observability` reports the weakest
translation direction and rotation axis and their standard deviations, and
says the correction is unreliable when either exceeds the knowledge's limits.
Measurements are treated as independent, which overstates the information of
many neighbouring points; what it cannot overstate is a direction no
measurement constrains (a zero eigenvalue stays zero).
:func:`depth_rows_reference` and :func:`edge_rows_reference` differentiate
the residuals numerically, one measurement at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


def _skew(v: np.ndarray) -> np.ndarray:
    """(N, 3) -> (N, 3, 3) cross-product matrices: ``skew(v) @ w == v x w``."""
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def twist_move(points: np.ndarray, delta: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Points (N, 3) moved by the twist ``delta`` (6,) about ``centre`` (3,), exactly (SO(3))."""
    from scipy.spatial.transform import Rotation

    R = Rotation.from_rotvec(delta[3:]).as_matrix()
    return (points - centre) @ R.T + centre + delta[:3]


def twist_matrix(delta: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(4, 4) the rigid move of the twist ``delta`` (6,) about ``centre`` (3,)."""
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(delta[3:]).as_matrix()
    T[:3, 3] = centre + delta[:3] - T[:3, :3] @ centre
    return T


def apparent_twist(T_from: np.ndarray, T_to: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The twist (6,) ``(dt, dtheta)`` about ``centre`` (3,) moving ``T_from`` onto ``T_to``.

    Args:
        T_from: (4, 4) a pose [m].
        T_to: (4, 4) the moved pose [m].
        centre: (3,) the centre of rotation, world frame [m].
    """
    from scipy.spatial.transform import Rotation

    D = T_to @ np.linalg.inv(T_from)
    dt = D[:3, :3] @ centre + D[:3, 3] - centre
    return np.concatenate([dt, Rotation.from_matrix(D[:3, :3]).as_rotvec()])


def depth_rows(points: np.ndarray, normals: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Jacobian rows (N, 6) of point-to-plane residuals ``n . (X' - p)`` about a twist.

    Args:
        points: (N, 3) measured points on known surfaces, world frame [m].
        normals: (N, 3) unit normals of the surfaces there, world frame.
        centre: (3,) the twist's centre of rotation, world frame [m].
    """
    return np.concatenate([normals, np.cross(points - centre, normals)], axis=1)


def _numeric_rows(
    points: np.ndarray,
    residual: Callable[[int, np.ndarray], float],
    centre: np.ndarray,
    h: float,
) -> np.ndarray:
    """(N, 6) central differences of ``residual(i, moved point i)`` over the six twist axes."""
    rows = np.empty((len(points), 6))
    for i, p in enumerate(points):
        for k in range(6):
            d = np.zeros(6)
            d[k] = h
            plus = residual(i, twist_move(p[None], d, centre)[0])
            minus = residual(i, twist_move(p[None], -d, centre)[0])
            rows[i, k] = (plus - minus) / (2 * h)
    return rows


def depth_rows_reference(
    points: np.ndarray, normals: np.ndarray, centre: np.ndarray, h: float = 1e-6
) -> np.ndarray:
    """The plain way: per point, central differences of ``n . X'(delta)``."""
    return _numeric_rows(points, lambda i, X: float(normals[i] @ X), centre, h)


def edge_rows(
    ends: np.ndarray,
    line_normals: np.ndarray,
    T_cam_world: np.ndarray,
    K: np.ndarray,
    centre: np.ndarray,
) -> np.ndarray:
    """Jacobian rows (N, 6) of point-to-line image residuals ``m . pi(T_cw X')`` about a twist.

    Args:
        ends: (N, 3) end points of matched model edge pieces, world frame [m].
        line_normals: (N, 2) unit normals of the image lines they are matched to.
        T_cam_world: (4, 4) world -> camera (optical frame).
        K: (3, 3) pinhole intrinsics (no distortion: the residual's direction only) [px].
        centre: (3,) the twist's centre of rotation, world frame [m].
    """
    R = T_cam_world[:3, :3]
    Xc = ends @ R.T + T_cam_world[:3, 3]
    x, y, z = Xc[:, 0], Xc[:, 1], np.maximum(Xc[:, 2], 1e-6)
    fx, fy = K[0, 0], K[1, 1]
    # d(u, v) / d(camera point): (N, 2, 3)
    Jp = np.zeros((len(ends), 2, 3))
    Jp[:, 0, 0], Jp[:, 0, 2] = fx / z, -(fx * x + K[0, 1] * y) / (z * z)
    Jp[:, 0, 1] = K[0, 1] / z
    Jp[:, 1, 1], Jp[:, 1, 2] = fy / z, -fy * y / (z * z)
    # d(world point) / d(twist) = [I, -[X - c]x]: (N, 3, 6)
    Jm = np.concatenate(
        [np.broadcast_to(np.eye(3), (len(ends), 3, 3)), -_skew(ends - centre)], axis=2
    )
    return np.einsum("nk,nki,ij,njl->nl", line_normals, Jp, R, Jm)


def edge_rows_reference(
    ends: np.ndarray,
    line_normals: np.ndarray,
    T_cam_world: np.ndarray,
    K: np.ndarray,
    centre: np.ndarray,
    h: float = 1e-6,
) -> np.ndarray:
    """The plain way: per end point, central differences of ``m . pi(T_cw X'(delta))``."""

    def residual(i: int, X: np.ndarray) -> float:
        q = K @ (T_cam_world[:3, :3] @ X + T_cam_world[:3, 3])
        return float(line_normals[i] @ (q[:2] / q[2]))

    return _numeric_rows(ends, residual, centre, h)


@dataclass
class Observability:
    """How well a pose correction is pinned down.

    Attributes:
        covariance: (6, 6) posterior covariance of the twist ``(dt, dtheta)`` [m, rad]
            (zero rows and columns for axes the state space holds fixed).
        std: (6,) its per-axis standard deviations [m, rad].
        weak_translation: (3,) unit direction of the least-known translation, world frame.
        weak_translation_std: the standard deviation along it [m].
        weak_rotation: (3,) unit axis of the least-known rotation, world frame.
        weak_rotation_std: the standard deviation about it [rad].
        reasons: why the correction is unreliable (empty: it is not).
    """

    covariance: np.ndarray
    std: np.ndarray
    weak_translation: np.ndarray
    weak_translation_std: float
    weak_rotation: np.ndarray
    weak_rotation_std: float
    reasons: list[str]


def _weakest(C: np.ndarray) -> tuple[np.ndarray, float]:
    """The largest-variance unit direction (3,) of a (3, 3) covariance, and its std."""
    w, v = np.linalg.eigh(C)
    d = v[:, -1]
    return d * np.sign(d[np.argmax(np.abs(d))]), float(np.sqrt(max(w[-1], 0.0)))


def observability(
    H: np.ndarray,
    axes: list[int],
    prior_std: tuple[float, float],
    max_std: tuple[float, float],
) -> Observability:
    """The posterior of a twist from its information and an isotropic prior; its weak directions.

    Args:
        H: (K, K) the measurements' information about the twist's free axes.
        axes: (K,) which of the six twist axes are free (0-2 translation, 3-5 rotation).
        prior_std: the prior's standard deviation per (translation [m], rotation [rad]) axis.
        max_std: a translation direction (rotation axis) with more spread than this
            is unreliable [m] ([rad]).
    """
    prior = np.diag([prior_std[0] ** -2 if k < 3 else prior_std[1] ** -2 for k in axes])
    Cs = np.linalg.inv(H + prior)
    C = np.zeros((6, 6))
    C[np.ix_(axes, axes)] = 0.5 * (Cs + Cs.T)
    t_dir, t_std = _weakest(C[:3, :3])
    r_dir, r_std = _weakest(C[3:, 3:])
    reasons = []
    if t_std > max_std[0]:
        reasons.append(
            f"the measurements do not pin the camera along {np.round(t_dir, 2).tolist()} "
            f"(std {t_std:.3f} m > {max_std[0]:.3f} m): it can slide along what it sees"
        )
    if r_std > max_std[1]:
        reasons.append(
            f"the measurements do not pin the camera's turn about {np.round(r_dir, 2).tolist()} "
            f"(std {np.degrees(r_std):.2f} deg > {np.degrees(max_std[1]):.2f} deg)"
        )
    std = np.sqrt(np.maximum(np.diag(C), 0.0))
    return Observability(C, std, t_dir, t_std, r_dir, r_std, reasons)
