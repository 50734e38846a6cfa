"""The motion between two trajectory samples, checked for collisions.

A controller moves the joints along the straight line (in joint space) from
one sample to the next, and every point of the robot moves with them: a
sample-by-sample check misses a finger that clears the counter at both
samples and cuts into it half-way.  Each shape's displacement between two
configurations is bounded by its origin's displacement plus its rotation angle
times its radius (the farthest point of its box from its origin); the largest
over the shapes is the pair's *sweep* [m].  A pair is clear without a look
when the two samples' clearances add up to more than the sweep (no point can
travel farther than the sweep, so half-way it is at least their mean minus
half of it away); the others are sub-sampled so no shape moves more than
:data:`STEP` between two sub-samples, and every sub-sample is checked on the
exact meshes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kbtool.planning.collision import CollisionChecker

#: Where the motion between two samples touches: (sample k, fraction u of the
#: way to k + 1, clearance there [m], robot part, obstacle).
Contact = tuple[int, float, float, str, str]

#: No shape moves farther than this between two checked sub-samples [m].
STEP = 5e-3

#: A pair of samples whose sweep is below this is not sub-sampled: the sweep is
#: shorter than the 1 mm a plan promises, twice over [m].
NEGLIGIBLE = 2e-3


def shape_radii(checker: CollisionChecker) -> np.ndarray:
    """(G,) the distance of each robot shape's farthest box corner from its origin [m]."""
    return np.linalg.norm(np.abs(checker.box_centres) + checker.box_halves, axis=1)


def placements(checker: CollisionChecker, q_full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(G, 3) origins and (G, 3, 3) rotations of the robot's shapes in the world at ``q_full``."""
    import pinocchio as pin

    rm, geom = checker.rm, checker.geom
    data, gdata = checker.data, checker.gdata
    pin.forwardKinematics(rm.full, data, q_full)
    pin.updateGeometryPlacements(rm.full, data, geom, gdata)
    n = geom.ngeoms
    return (
        np.array([gdata.oMg[i].translation for i in range(n)]),
        np.array([gdata.oMg[i].rotation for i in range(n)]),
    )


def sweeps(checker: CollisionChecker, qs: Sequence[np.ndarray]) -> np.ndarray:
    """(T-1,) the largest displacement of any robot point between consecutive samples [m].

    ``qs`` (T, nq_full) full configurations.  Each shape's is its origin's
    displacement plus its rotation angle times its radius.
    """
    radii = shape_radii(checker)
    placed = [placements(checker, q) for q in qs]
    out = np.zeros(max(len(qs) - 1, 0))
    for k, ((pa, Ra), (pb, Rb)) in enumerate(zip(placed, placed[1:], strict=False)):
        cos = (np.einsum("nij,nij->n", Ra, Rb) - 1.0) / 2.0  # trace(Ra^T Rb) = 1 + 2 cos
        angle = np.arccos(np.clip(cos, -1.0, 1.0))
        out[k] = float(np.max(np.linalg.norm(pb - pa, axis=1) + angle * radii, initial=0.0))
    return out


def first_swept_contact(checker: CollisionChecker, qs: Sequence[np.ndarray]) -> Contact | None:
    """The first pair of consecutive samples whose straight motion touches an obstacle.

    Args:
        checker: the collision checker (robot against itself and the obstacles).
        qs: (T, nq_full) the samples, each clear by itself.

    Returns:
        ``(k, u, distance [m], robot part, obstacle)``: the motion from sample
        ``k`` to ``k + 1`` touches at the fraction ``u`` of the way (its
        clearance there, <= 0; -1 for a part inside a closed obstacle); None
        when all are clear.
    """
    import pinocchio as pin

    swept = sweeps(checker, qs)
    clear: dict[int, float] = {}

    def at(k: int) -> float:
        if k not in clear:
            clear[k] = checker.clearance(np.asarray(qs[k])).distance
        return clear[k]

    for index in np.flatnonzero(swept > NEGLIGIBLE):
        k = int(index)
        if at(k) + at(k + 1) > swept[k]:
            continue
        m = int(np.ceil(swept[k] / STEP))
        for j in range(1, m):
            u = j / m
            c = checker.clearance(pin.interpolate(checker.rm.full, qs[k], qs[k + 1], u))
            if c.distance <= 0:
                return k, u, c.distance, c.robot_part, c.obstacle
    return None


__all__ = [
    "NEGLIGIBLE",
    "Contact",
    "STEP",
    "first_swept_contact",
    "placements",
    "shape_radii",
    "sweeps",
]
