"""Batches of 6-DoF poses for particles: positions and unit quaternions, to matrices."""

from __future__ import annotations

import numpy as np

from kbtool.geometry.transforms import quat_to_matrix


def pose_matrices(positions: np.ndarray, quats: np.ndarray) -> np.ndarray:
    """(N, 4, 4) transforms from (N, 3) positions [m] and (N, 4) quaternions [x, y, z, w]."""
    T = np.zeros((len(positions), 4, 4))
    T[:, :3, :3] = quat_to_matrix(quats)
    T[:, :3, 3] = positions
    T[:, 3, 3] = 1.0
    return T


def to_object_frames(T_world_obj: np.ndarray, points_world: np.ndarray) -> np.ndarray:
    """World points in every particle's object frame.

    Args:
        T_world_obj: (N, 4, 4) particle poses.
        points_world: (M, 3) points [m].

    Returns:
        (N, M, 3) points in each object frame [m].
    """
    R = T_world_obj[:, :3, :3]
    t = T_world_obj[:, :3, 3]
    # (p - t) R for every particle: a batched matrix product (much faster than einsum)
    return np.matmul(points_world[None, :, :] - t[:, None, :], R)
