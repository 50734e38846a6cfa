"""Rotations and homogeneous transforms, vectorised over leading axes.

Conventions (REP-103): right-handed frames, SI units.  Roll-pitch-yaw follows
URDF, ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.  Quaternions are ``[x, y, z, w]``
(ROS order).  A transform ``T_a_b`` maps points in frame ``b`` to frame ``a``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def rpy_to_matrix(rpy: ArrayLike) -> np.ndarray:
    """Roll-pitch-yaw to rotation matrices.

    Args:
        rpy: (..., 3) float64 [rad].

    Returns:
        (..., 3, 3) float64 rotation matrices.
    """
    rpy = np.asarray(rpy, dtype=np.float64)
    r, p, y = rpy[..., 0], rpy[..., 1], rpy[..., 2]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    out = np.empty(rpy.shape[:-1] + (3, 3))
    out[..., 0, 0] = cy * cp
    out[..., 0, 1] = cy * sp * sr - sy * cr
    out[..., 0, 2] = cy * sp * cr + sy * sr
    out[..., 1, 0] = sy * cp
    out[..., 1, 1] = sy * sp * sr + cy * cr
    out[..., 1, 2] = sy * sp * cr - cy * sr
    out[..., 2, 0] = -sp
    out[..., 2, 1] = cp * sr
    out[..., 2, 2] = cp * cr
    return out


def matrix_to_rpy(R: ArrayLike) -> np.ndarray:
    """Rotation matrices to roll-pitch-yaw (URDF convention).

    Args:
        R: (..., 3, 3) rotation matrices.

    Returns:
        (..., 3) float64 [rad], pitch in [-pi/2, pi/2].
    """
    R = np.asarray(R, dtype=np.float64)
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    gimbal = np.abs(R[..., 2, 0]) > 1.0 - 1e-9
    if np.any(gimbal):
        roll = np.where(gimbal, 0.0, roll)
        yaw = np.where(gimbal, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), yaw)
    return np.stack([roll, pitch, yaw], axis=-1)


def quat_to_matrix(q: ArrayLike) -> np.ndarray:
    """Unit quaternions ``[x, y, z, w]`` to rotation matrices.

    Args:
        q: (..., 4) quaternions; they are normalised first.

    Returns:
        (..., 3, 3) float64 rotation matrices.
    """
    qa = np.asarray(q, dtype=np.float64)
    qa = qa / np.linalg.norm(qa, axis=-1, keepdims=True)
    x, y, z, w = qa[..., 0], qa[..., 1], qa[..., 2], qa[..., 3]
    out = np.empty(qa.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def matrix_to_quat(R: ArrayLike) -> np.ndarray:
    """Rotation matrices to unit quaternions ``[x, y, z, w]`` with ``w >= 0``.

    Args:
        R: (..., 3, 3) rotation matrices.

    Returns:
        (..., 4) float64 quaternions.
    """
    R = np.asarray(R, dtype=np.float64)
    m = R.reshape(-1, 3, 3)
    q = np.empty((m.shape[0], 4))
    tr = np.trace(m, axis1=1, axis2=2)
    # Shepperd's method, choosing the numerically largest component per matrix.
    cand = np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    k = np.argmax(cand, axis=1)
    for i in range(m.shape[0]):
        a = m[i]
        if k[i] == 0:
            s = 2.0 * np.sqrt(max(1.0 + tr[i], 1e-300))
            q[i] = [
                (a[2, 1] - a[1, 2]) / s,
                (a[0, 2] - a[2, 0]) / s,
                (a[1, 0] - a[0, 1]) / s,
                s / 4,
            ]
        elif k[i] == 1:
            s = 2.0 * np.sqrt(max(1.0 + a[0, 0] - a[1, 1] - a[2, 2], 1e-300))
            q[i] = [
                s / 4,
                (a[0, 1] + a[1, 0]) / s,
                (a[0, 2] + a[2, 0]) / s,
                (a[2, 1] - a[1, 2]) / s,
            ]
        elif k[i] == 2:
            s = 2.0 * np.sqrt(max(1.0 + a[1, 1] - a[0, 0] - a[2, 2], 1e-300))
            q[i] = [
                (a[0, 1] + a[1, 0]) / s,
                s / 4,
                (a[1, 2] + a[2, 1]) / s,
                (a[0, 2] - a[2, 0]) / s,
            ]
        else:
            s = 2.0 * np.sqrt(max(1.0 + a[2, 2] - a[0, 0] - a[1, 1], 1e-300))
            q[i] = [
                (a[0, 2] + a[2, 0]) / s,
                (a[1, 2] + a[2, 1]) / s,
                s / 4,
                (a[1, 0] - a[0, 1]) / s,
            ]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q.reshape(R.shape[:-2] + (4,))


def make_transform(R: ArrayLike | None = None, t: ArrayLike | None = None) -> np.ndarray:
    """Build homogeneous transforms from rotations and translations.

    Args:
        R: (..., 3, 3) rotations (identity when ``None``).
        t: (..., 3) translations [m] (zero when ``None``).

    Returns:
        (..., 4, 4) float64 transforms.
    """
    R = np.eye(3) if R is None else np.asarray(R, dtype=np.float64)
    t = np.zeros(3) if t is None else np.asarray(t, dtype=np.float64)
    lead = np.broadcast_shapes(R.shape[:-2], t.shape[:-1])
    T = np.zeros(lead + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = t
    T[..., 3, 3] = 1.0
    return T


def invert_transform(T: ArrayLike) -> np.ndarray:
    """Invert rigid transforms exactly (``R^T``, ``-R^T t``).

    Args:
        T: (..., 4, 4) rigid transforms.

    Returns:
        (..., 4, 4) inverses.
    """
    T = np.asarray(T, dtype=np.float64)
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    t = -np.einsum("...ij,...j->...i", R, T[..., :3, 3])
    return make_transform(R, t)


def rotation_angle(R: ArrayLike) -> np.ndarray:
    """Angle of rotation matrices [rad], in ``[0, pi]``.

    Args:
        R: (..., 3, 3) rotations.
    """
    R = np.asarray(R, dtype=np.float64)
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def axis_rotation(axis: ArrayLike, theta: float) -> np.ndarray:
    """(3, 3) rotation by ``theta`` [rad] about a unit ``axis``."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * (K @ K)


def non_rotations(R: ArrayLike, atol: float = 1e-4) -> np.ndarray:
    """Indices of the matrices that are not rotations, for many at once.

    A rotation is orthonormal (``R R^T = I`` to ``atol``, as ``np.allclose``) with
    determinant +1; NaN, infinite or overflowing entries are never a rotation.

    Args:
        R: (N, 3, 3) matrices (or anything reshaping to it).
        atol: tolerance on ``R R^T - I``.

    Returns:
        (M,) int64 indices into the N matrices, ascending.
    """
    R = np.asarray(R, dtype=np.float64).reshape(-1, 3, 3)
    eye = np.eye(3)
    with np.errstate(all="ignore"):  # huge entries overflow: not a rotation either way
        gram = np.einsum("nij,nkj->nik", R, R)
        close = np.abs(gram - eye) <= atol + 1e-5 * eye
        ok = close.all(axis=(1, 2)) & (np.linalg.det(R) > 0)
    return np.flatnonzero(~ok)


def _non_rotations_reference(R: ArrayLike, atol: float = 1e-4) -> np.ndarray:
    """One matrix at a time with ``np.allclose`` and ``np.linalg.det``."""
    out = []
    for k, M in enumerate(np.asarray(R, dtype=np.float64).reshape(-1, 3, 3)):
        with np.errstate(all="ignore"):
            if not (np.allclose(M @ M.T, np.eye(3), atol=atol) and np.linalg.det(M) > 0):
                out.append(k)
    return np.asarray(out, dtype=np.int64)
