"""The support polygon of the feet and the centre of mass's margin in it.

The barrier that keeps the CoM inside it during IK is
:class:`~kbtool.planning.barriers.SupportPolygonBarrier`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull


def foot_corners(
    T_world_sole: np.ndarray, size: tuple[float, float], offset: np.ndarray | None = None
) -> np.ndarray:
    """(4, 2) floor corners of a sole rectangle [m].

    Args:
        T_world_sole: (4, 4) sole frame in the world.
        size: (length, width) of the rectangle [m].
        offset: (4, 4) rectangle centre in the sole frame.
    """
    T = T_world_sole @ (np.eye(4) if offset is None else offset)
    lx, ly = size[0] / 2, size[1] / 2
    local = np.array([[lx, ly, 0, 1], [-lx, ly, 0, 1], [-lx, -ly, 0, 1], [lx, -ly, 0, 1.0]])
    return (local @ T.T)[:, :2]


def support_polygon(corners: np.ndarray) -> np.ndarray:
    """Half-planes ``a x + b y + c <= 0`` (unit normals) of the hull of foot corners: (F, 3)."""
    return ConvexHull(np.asarray(corners)).equations


def com_margin(planes: np.ndarray, com_xy: np.ndarray) -> float:
    """Distance of the CoM projection inside the polygon [m] (negative outside)."""
    return float(-np.max(planes[:, :2] @ com_xy + planes[:, 2]))
