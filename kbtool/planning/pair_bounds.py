"""Lower bounds of pair distances from where the pairs were last measured.

The collision barrier (:class:`~kbtool.planning.barriers.CollisionBarrier`)
measures the watched pairs nearest first and stops once the next pair's lower
bound is above the distances it needs; the tighter the bound, the fewer
convex-hull distances it computes.  A bounding-box gap ignores what was
measured a moment ago, while consecutive IK steps and trajectory samples move
each shape by millimetres.  :class:`MeasuredPairs` keeps, per candidate pair,
the distance last measured and where its two shapes were then, and bounds the
distance now by

``d_now >= d_then - move_a - move_b``

where a shape's move bounds how far any point of it went: the shift of its
bounding sphere's centre plus the sphere's radius times ``|R_now R_then^T - I|``
(``= sqrt(3 - trace(R_now R_then^T))``, the largest displacement the rotation
gives a unit vector).  Each point of either shape moves at most that far, so
the distance between the shapes (between convex sets, also a penetration
depth) changes at most by the sum.  An obstacle does not move.  A pair never
measured has no bound (``-inf``).  The plain reference is the box gap alone,
which gives the same measured distances, only more of them.
"""

from __future__ import annotations

import numpy as np

#: Taken off every bound, for the measuring's own tolerance (coal's GJK) [m].
SLACK = 1e-4


def rotation_shift(R_now: np.ndarray, R_then: np.ndarray) -> np.ndarray:
    """(N,) ``|R_now R_then^T - I|`` (spectral norm) of (N, 3, 3) rotation pairs.

    It is ``2 sin(theta / 2)`` for the angle ``theta`` between them: the
    farthest a point at unit distance from the rotation's centre is carried.
    """
    trace = np.einsum("nij,nij->n", R_now, R_then)  # trace(R_now R_then^T)
    return np.sqrt(np.maximum(3.0 - trace, 0.0))


class MeasuredPairs:
    """Each candidate pair's last measured distance, and where its shapes were then.

    Args:
        n: number of candidate slots (robot-robot pairs, then shape-obstacle pairs).
        radii: (G,) each robot shape's bounding-sphere radius about its box centre [m].
    """

    def __init__(self, n: int, radii: np.ndarray) -> None:
        self.radii = np.asarray(radii, dtype=float)
        self.distance = np.full(n, -np.inf)  #: (n,) last measured [m]; -inf never
        self.centre_a = np.zeros((n, 3))
        self.centre_b = np.zeros((n, 3))
        self.rotation_a = np.tile(np.eye(3), (n, 1, 1))
        self.rotation_b = np.tile(np.eye(3), (n, 1, 1))

    def _moved(
        self, shape: np.ndarray, centre: np.ndarray, rotation: np.ndarray, c, R
    ) -> np.ndarray:
        return np.linalg.norm(c[shape] - centre, axis=1) + self.radii[shape] * rotation_shift(
            R[shape], rotation
        )

    def bounds(
        self, slot: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, R: np.ndarray
    ) -> np.ndarray:
        """(M,) lower bounds of the candidates' distances now [m] (``-inf``: none).

        Args:
            slot: (M,) the candidates' slots.
            a: (M,) their robot shapes.
            b: (M,) their other robot shapes, negative for an obstacle.
            c: (G, 3) every shape's box centre now, world frame [m].
            R: (G, 3, 3) every shape's rotation now, world frame.
        """
        if not len(slot):
            return np.zeros(0)
        out = self.distance[slot] - SLACK
        out -= self._moved(a, self.centre_a[slot], self.rotation_a[slot], c, R)
        robot = b >= 0
        if robot.any():
            s = slot[robot]
            out[robot] -= self._moved(b[robot], self.centre_b[s], self.rotation_b[s], c, R)
        return out

    def record(self, slot: int, d: float, a: int, b: int, c: np.ndarray, R: np.ndarray) -> None:
        """Keep candidate ``slot``'s distance ``d`` [m] measured with the shapes at ``c``, ``R``."""
        self.distance[slot] = d
        self.centre_a[slot], self.rotation_a[slot] = c[a], R[a]
        if b >= 0:
            self.centre_b[slot], self.rotation_b[slot] = c[b], R[b]


__all__ = ["SLACK", "MeasuredPairs", "rotation_shift"]
