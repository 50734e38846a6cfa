"""A pink limit that keeps one trajectory sample's joint changes within a budget.

The differential IK of a trajectory sample (:class:`~kbtool.planning.tracker.Tracker`)
takes several steps from the previous sample, each bounded by pink's
``VelocityLimit`` over one IK step.  Together they may move a joint several times
farther than its velocity limit allows in one sample period: a hand held back by
the collision barrier while it passes an obstacle caught up in one sample once
free (kbhumanoid's reach to the water outlet ran at 2.1 times the limits; with
IK steps bounded, Talos's reach past the bar counter did at 2.0).
:class:`SampleBudget` bounds the sum of the steps, so a hand that lags catches
up at the joints' speed limits over the next samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pink.limits import Limit


class SampleBudget(Limit):
    """``|q - q_start| <= budget`` per joint over one sample, as QP inequalities.

    Args:
        model: the (reduced) pinocchio model the IK acts on.

    Attributes:
        start: (nq,) the configuration the sample started from.
        budget: (nv,) largest change of each tangent coordinate over the sample
            [rad] or [m]; ``inf`` leaves a coordinate free (the free flyer).
    """

    def __init__(self, model: Any) -> None:
        import pinocchio as pin

        self._pin, self.model = pin, model
        self.start = pin.neutral(model)
        self.budget = np.full(model.nv, np.inf)

    def set(self, start: np.ndarray, budget: np.ndarray) -> None:
        """Start a sample at ``start`` (nq,) with ``budget`` (nv,)."""
        self.start, self.budget = np.asarray(start, dtype=float), np.asarray(budget, dtype=float)

    def compute_qp_inequalities(
        self, configuration: Any, dt: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``G dq <= h`` with ``-budget - done <= dq <= budget - done`` on the bounded rows.

        ``done`` (nv,) is what the sample has moved so far; a coordinate already
        past its budget (a feet correction moved it) may only come back.
        ``dt`` is unused: the bound is on the displacement.
        """
        rows = np.flatnonzero(np.isfinite(self.budget))
        if len(rows) == 0:
            return None
        done = self._pin.difference(self.model, self.start, configuration.q)[rows]
        b = self.budget[rows]
        upper = np.maximum(b - done, 0.0)
        lower = np.minimum(-b - done, 0.0)
        P = np.eye(self.model.nv)[rows]
        return np.vstack([P, -P]), np.concatenate([upper, -lower])


__all__ = ["SampleBudget"]
