"""A pink barrier keeping the centre of mass's floor projection inside the support polygon.

pink has no support-polygon barrier, so :class:`SupportPolygonBarrier` keeps
the ground projection of the centre of mass inside the polygon by a margin:
``h_i(q) = -(n_i . c_xy + d_i) - margin >= 0`` for every edge ``i``, with the
CoM Jacobian from pinocchio.  The polygon's half-planes come from
:func:`kbtool.planning.support_polygon.support_polygon`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pink.barriers import Barrier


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

    def compute_barrier(self, configuration: Any) -> np.ndarray:
        """h(q): the CoM's distance inside each edge, less the margin [m]."""
        import pinocchio as pin

        com = pin.centerOfMass(configuration.model, configuration.data, configuration.q)
        return -(self.planes[:, :2] @ com[:2] + self.planes[:, 2]) - self.margin

    def compute_jacobian(self, configuration: Any) -> np.ndarray:
        """dh/dq from the CoM Jacobian."""
        import pinocchio as pin

        J = pin.jacobianCenterOfMass(configuration.model, configuration.data, configuration.q)
        return -self.planes[:, :2] @ J[:2]
