"""The support polygon of the feet, the centre of mass's margin in it, and a pink barrier.

pink has no support-polygon barrier, so :class:`SupportPolygonBarrier` keeps
the ground projection of the centre of mass inside the polygon by a margin:
``h_i(q) = -(n_i . c_xy + d_i) - margin >= 0`` for every edge ``i``, with the
CoM Jacobian from pinocchio.
"""

from __future__ import annotations

import numpy as np
from pink.barriers import Barrier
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


class SupportPolygonBarrier(Barrier):
    """Keeps the CoM's floor projection at least ``margin`` inside a support polygon."""

    def __init__(
        self,
        planes: np.ndarray,
        margin: float,
        gain: float = 1.0,
        safe_displacement_gain: float = 0.0,
    ) -> None:
        self.planes = np.asarray(planes, dtype=np.float64)
        self.margin = margin
        super().__init__(
            dim=len(self.planes), gain=gain, safe_displacement_gain=safe_displacement_gain
        )

    def compute_barrier(self, configuration) -> np.ndarray:
        """h(q): the CoM's distance inside each edge, less the margin [m]."""
        import pinocchio as pin

        com = pin.centerOfMass(configuration.model, configuration.data, configuration.q)
        return -(self.planes[:, :2] @ com[:2] + self.planes[:, 2]) - self.margin

    def compute_jacobian(self, configuration) -> np.ndarray:
        """dh/dq from the CoM Jacobian."""
        import pinocchio as pin

        J = pin.jacobianCenterOfMass(configuration.model, configuration.data, configuration.q)
        return -self.planes[:, :2] @ J[:2]
