"""A barrier measured once per trajectory sample, moved to first order by each IK step.

The collision barrier (:class:`~kbtool.planning.barriers.CollisionBarrier`)
measures convex hulls pair by pair, the costliest part of an IK step; a
trajectory sample takes a few IK steps of a few milliradians each
(:class:`~kbtool.planning.tracker.Tracker`).  Measured at the sample's start
and moved linearly, the barrier gives the steps the distances measuring again
would give to first order.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pink.barriers import Barrier

#: The barrier is measured again when a step's configuration is this far from where it
#: was last measured (largest tangent coordinate) [rad] or [m].
REMEASURE = 0.005


class LinearisedBarrier(Barrier):
    """A barrier measured at the sample's start and moved to first order by each IK step.

    The collision barrier's distances ``h0`` and Jacobian ``J0`` where it was
    last measured, ``q0``; at an IK step's configuration ``q`` its value is
    ``h0 + J0 (q - q0)`` (in the tangent space).  A step farther than
    :data:`REMEASURE` from ``q0`` measures it again there (at 0.01 rad Talos's
    fingertip grazed the kitchen counter reaching for the lever).  So the barrier's
    geometry (the costliest part of a step) is measured about once per sample
    instead of once per step; every sample is still checked on the exact
    geometry after its steps.

    Args:
        inner: the barrier to measure (a pink barrier).
        configuration: the pink configuration at the sample's start.
        model: the pinocchio model the IK acts on.
    """

    def __init__(self, inner: Any, configuration: Any, model: Any) -> None:
        import pinocchio as pin

        super().__init__(dim=inner.dim, gain=inner.gain)
        self._pin, self._model, self.inner = pin, model, inner
        self._measure(configuration)

    def _measure(self, configuration: Any) -> None:
        self.q0 = np.array(configuration.q, dtype=float)
        self.h0 = np.array(self.inner.compute_barrier(configuration), dtype=float)
        self.J0 = np.array(self.inner.compute_jacobian(configuration), dtype=float)

    def _step(self, configuration: Any) -> np.ndarray:
        """(nv,) the configuration's tangent offset from ``q0``, measuring again if far."""
        dq = self._pin.difference(self._model, self.q0, configuration.q)
        if float(np.max(np.abs(dq), initial=0.0)) > REMEASURE:
            self._measure(configuration)
            return np.zeros_like(dq)
        return dq

    def compute_barrier(self, configuration: Any) -> np.ndarray:
        """h(q) to first order from where it was measured."""
        dq = self._step(configuration)  # first: it may measure again, new h0 and J0
        return self.h0 + self.J0 @ dq

    def compute_jacobian(self, configuration: Any) -> np.ndarray:
        """dh/dq where it was measured."""
        self._step(configuration)
        return self.J0


__all__ = ["REMEASURE", "LinearisedBarrier"]
