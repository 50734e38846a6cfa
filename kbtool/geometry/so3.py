"""SO(3) on unit quaternions ``[x, y, z, w]``: products, the exponential map and averages.

Rotation noise and mean poses are computed here, never on roll-pitch-yaw.
"""

from __future__ import annotations

import numpy as np


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (..., 4) quaternions [x, y, z, w]."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Inverse of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_exp(omega: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad] to unit quaternions (..., 4)."""
    omega = np.asarray(omega, dtype=np.float64)
    theta = np.linalg.norm(omega, axis=-1, keepdims=True)
    half = 0.5 * theta
    # sin(half)/theta, with its limit 1/2 at theta = 0
    k = np.where(theta > 1e-12, np.sin(half) / np.maximum(theta, 1e-12), 0.5)
    return np.concatenate([omega * k, np.cos(half)], axis=-1)


def quat_log(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) to rotation vectors (..., 3) [rad], angle in [0, pi]."""
    q = np.asarray(q, dtype=np.float64)
    q = np.where(q[..., 3:] < 0, -q, q)
    v = q[..., :3]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    theta = 2.0 * np.arctan2(s, q[..., 3:])
    k = np.where(s > 1e-12, theta / np.maximum(s, 1e-12), 2.0)
    return v * k


def quat_mean(q: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
    """Weighted mean rotation (Markley et al. 2007): the top eigenvector of sum w q q^T.

    Args:
        q: (N, 4) unit quaternions.
        w: (N,) non-negative weights (uniform if None).

    Returns:
        (4,) unit quaternion with ``w >= 0``.
    """
    q = np.asarray(q, dtype=np.float64)
    w = np.full(len(q), 1.0 / len(q)) if w is None else np.asarray(w, dtype=np.float64)
    M = np.einsum("n,ni,nj->ij", w, q, q)
    vals, vecs = np.linalg.eigh(M)
    mean = vecs[:, np.argmax(vals)]
    return mean if mean[3] >= 0 else -mean


def perturb(q: np.ndarray, sigma: float | np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Rotate each quaternion by a random rotation vector ~ N(0, sigma^2 I) (body frame)."""
    omega = (
        rng.normal(0.0, 1.0, size=q.shape[:-1] + (3,)) * np.asarray(sigma)[..., None]
        if np.ndim(sigma)
        else rng.normal(0.0, float(sigma), size=q.shape[:-1] + (3,))
    )
    return quat_multiply(q, quat_exp(omega))
