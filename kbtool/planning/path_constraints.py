"""TOPP-RA on a sampled path: its constraints (joint speed, joint acceleration, the ZMP).

The one module that imports ``toppra`` (only planning imports it, through
:mod:`kbtool.planning.retiming`).

Each is a canonical linear constraint of toppra at the path's grid points
``s_i``: with ``u = sdd`` and ``x = sd^2``, ``F_i (a_i u + b_i x + c_i) <= g_i``
and ``x <= xbound_i``.  A quantity ``w(s)`` along the path has
``dw/dt = w'(s) sd`` and ``d2w/dt2 = w'(s) u + w''(s) x``: ``a = w'``, ``b = w''``.

- joint speed: ``x <= (speed * vmax_j / |q_j'|)^2`` for every joint ``j``;
- joint acceleration: ``|q' u + q'' x| <= amax``, per grid point (a scale per
  point lets the retiming tighten a point that its finite differences showed
  beyond the limit);
- the ZMP of the cart-table model, ``p = c_xy - z / (g + ddc_z) ddc_xy``, inside
  each half-plane ``n . p + d <= -margin`` of the support polygon; multiplied by
  ``g + ddc_z > 0`` it is linear in the CoM's acceleration ``ddc = c' u + c'' x``:
  ``-z n . ddc_xy + e ddc_z <= -g e`` with ``e = n . c_xy + d + margin``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import toppra
import toppra.algorithm
from toppra.constraint import DiscretizationType, LinearConstraint

from kbtool.planning.zmp import GRAVITY


class GridConstraint(LinearConstraint):
    """A canonical linear constraint of a sampled path, given by its arrays at the grid points.

    The quantity constrained at grid point ``i`` is ``w_i = a_i u + b_i x_i``:
    toppra's stage ``i`` (from point ``i`` to ``i + 1``, at constant ``u_i``)
    holds it at both ends, with the slope of the interval it crosses: ``a_fwd``
    at its start and ``a_bwd`` at its end (where ``x_{i+1} = x_i + 2 ds_i u_i``).
    The samples' finite-difference value at a point is a weighted mean of the
    two stages around it, so it holds too (toppra's ``Interpolation`` scheme,
    with one slope each side of a kink).

    Args:
        grid: (N+1,) the grid points the arrays are for.
        rows: ``(a_fwd, a_bwd, b, F, g)`` of shapes (N+1, m), (N+1, m), (N+1, m),
            (N+1, k, m), (N+1, k); or None for none.
        xbound: (N+1, 2) bounds on ``x = sd^2``, or None.
    """

    def __init__(
        self,
        grid: np.ndarray,
        rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None,
        xbound: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.grid, self.rows, self.xbound = np.asarray(grid), rows, xbound
        self.identical = False
        self.discretization_type = DiscretizationType.Interpolation

    def compute_constraint_params(self, path: Any, gridpoints: np.ndarray, *args: Any, **kw: Any):
        """The stacked arrays of both ends of each stage (see the class doc).

        Raises:
            ValueError: ``gridpoints`` is not the grid the arrays were made for.
        """
        if len(gridpoints) != len(self.grid) or not np.allclose(gridpoints, self.grid):
            raise ValueError("the constraint was made for another grid")
        if self.rows is None:
            return None, None, None, None, None, None, self.xbound
        a_fwd, a_bwd, b, F, g = self.rows
        delta = np.diff(self.grid)[:, None]
        nxt_a = np.vstack([a_bwd[1:] + 2 * delta * b[1:], a_fwd[-1:]])
        nxt_b = np.vstack([b[1:], b[-1:]])
        a = np.hstack([a_fwd, nxt_a])
        bb = np.hstack([b, nxt_b])
        k, m = F.shape[1], F.shape[2]
        FF = np.zeros((len(F), 2 * k, 2 * m))
        FF[:, :k, :m] = F
        FF[:, k:, m:] = np.concatenate([F[1:], F[-1:]])
        gg = np.hstack([g, np.vstack([g[1:], g[-1:]])])
        return a, bb, np.zeros_like(a), FF, gg, None, self.xbound


def speed_bound(slopes: np.ndarray, vmax: np.ndarray) -> np.ndarray:
    """(N+1, 2) bounds on ``sd^2`` keeping every joint within ``vmax``: (N+1, n) or (n,).

    The path is the planned time: ``sd <= 1`` too, no faster than planned.

    ``slopes`` (N, n) are the joints' changes per unit path over each interval:
    an interval's mean speed is its slope times the mean of its ends' ``sd``,
    so both ends are bounded by it.
    """
    vmax = np.broadcast_to(vmax, (len(slopes) + 1, slopes.shape[1]))
    per = np.abs(slopes)
    rate = np.maximum(
        np.max(np.vstack([per, per[-1:]]) / vmax, axis=1),
        np.max(np.vstack([per[:1], per]) / vmax, axis=1),
    )  # joint speed per unit path speed, over both intervals around the point
    upper = np.minimum(1.0 / np.maximum(rate, 1e-12) ** 2, 1.0)  # never faster than planned
    return np.stack([np.zeros_like(upper), upper], axis=1)


def sides(slopes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N+1, D) the slope after and before each grid point, of (N, D) interval slopes."""
    return np.vstack([slopes, slopes[-1:]]), np.vstack([slopes[:1], slopes])


def acceleration_rows(
    slopes: np.ndarray, d2q_ds2: np.ndarray, amax: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``|q' u + q'' x| <= amax`` as rows (see :class:`GridConstraint`).

    Args:
        slopes: (N, n) joint change per unit path over each interval.
        d2q_ds2: (N+1, n) second derivatives at the grid points.
        amax: (N+1, n) limits at each grid point.
    """
    n = slopes.shape[1]
    F = np.vstack([np.eye(n), -np.eye(n)])
    g = np.hstack([amax, amax])
    N1 = len(d2q_ds2)
    fwd, bwd = sides(slopes)
    return fwd, bwd, d2q_ds2, np.broadcast_to(F, (N1, 2 * n, n)).copy(), g


def zmp_rows(
    com: np.ndarray,
    slopes: np.ndarray,
    d2c_ds2: np.ndarray,
    floor: np.ndarray,
    planes: list[np.ndarray],
    margins: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The ZMP in each grid point's polygon (see the module doc) as rows.

    Args:
        com: (N+1, 3) CoM [m].
        slopes: (N, 3) its change per unit path over each interval.
        d2c_ds2: (N+1, 3) its second derivative along the path.
        floor: (N+1,) floor height [m].
        planes: per grid point (F_i, 3) half-planes of the support polygon.
        margins: (N+1,) required distance inside it [m].
    """
    k = max(len(P) for P in planes) + 1
    N1 = len(com)
    F = np.zeros((N1, k, 3))
    g = np.ones((N1, k))
    for i, P in enumerate(planes):
        z = com[i, 2] - floor[i]
        e = P[:, :2] @ com[i, :2] + P[:, 2] + margins[i]
        F[i, : len(P), :2] = -z * P[:, :2]
        F[i, : len(P), 2] = e
        g[i, : len(P)] = -GRAVITY * e
        F[i, -1, 2] = -1.0  # the CoM falls no faster than half of gravity
        g[i, -1] = 0.5 * GRAVITY
    fwd, bwd = sides(slopes)
    return fwd, bwd, d2c_ds2, F, g


def fastest_time_law(ss: np.ndarray, constraints: list[GridConstraint]) -> np.ndarray | None:
    """(T,) path speeds ``sd`` at the grid points ``ss`` (T,), at rest at both ends.

    TOPP-RA's fastest time law under ``constraints``; None when there is none.
    """
    path = toppra.SplineInterpolator(ss, np.zeros((len(ss), 1)))  # only its interval is used
    algo = toppra.algorithm.TOPPRA(constraints, path, gridpoints=ss)
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        return None
    return np.asarray(sd)


__all__ = [
    "GridConstraint",
    "acceleration_rows",
    "fastest_time_law",
    "sides",
    "speed_bound",
    "zmp_rows",
]
