"""The paths the hands' grasp frames follow between two key postures that stand on the same feet.

A standing segment of a dense trajectory (:mod:`kbtool.planning.trajectory`)
is first tracked with each hand on the straight line between where forward
kinematics puts it in the two key postures (position linearly, orientation
along the shortest rotation).  When nothing plans that way, the planner makes
again the attempts that failed between two key postures, and there a segment
that collides or goes off balance tries other paths (:data:`OTHER_PATHS`):

- ``joints``: each moving hand where the joint-space interpolation of the two
  key postures puts it.  A straight line between two reachable hand poses may
  pass a wrist or elbow limit that the arm can only go round; the hand is held
  back there, and the whole body, straining after it, is dragged off balance.
- ``lift``: each moving hand turned as in ``joints``, but its position first
  rising, in place, to a height above the higher of its two ends, then going
  across and down onto the end: a hand hanging below a counter's edge comes up
  before it reaches over the top.

A hand that does not move between the two key postures (one holding an object
still) keeps its pose on every path.
"""

from __future__ import annotations

import numpy as np

from kbtool.planning.ik import grasp_frames
from kbtool.planning.robot_model import RobotModel

#: A hand moves between two key postures when its grasp frame moves more than this [m]
#: or turns more than this [rad].
STILL = 1e-3

#: The attempts tried after the straight lines, in order: (collision barrier on,
#: height [m], path).  The height is the detour's rise half-way for ``joints``
#: (as for the straight lines) and the height above the higher end for ``lift``.
OTHER_PATHS: tuple[tuple[bool, float, str], ...] = (
    (False, 0.0, "joints"),
    (True, 0.0, "joints"),
    (True, 0.08, "joints"),
    (True, 0.16, "joints"),
    (True, 0.08, "lift"),
    (True, 0.16, "lift"),
)


def interpolate_pose(A: np.ndarray, B: np.ndarray, u: float) -> np.ndarray:
    """(4, 4) the pose ``u`` in [0, 1] of the way from ``A`` to ``B`` (straight line, slerp)."""
    import pinocchio as pin

    out = np.eye(4)
    out[:3, 3] = (1 - u) * A[:3, 3] + u * B[:3, 3]
    out[:3, :3] = A[:3, :3] @ pin.exp3(u * pin.log3(A[:3, :3].T @ B[:3, :3]))
    return out


def moves(A: np.ndarray, B: np.ndarray) -> bool:
    """Whether a grasp frame at ``A`` (4, 4) moves to ``B`` (by more than :data:`STILL`)."""
    import pinocchio as pin

    turn = float(np.linalg.norm(pin.log3(A[:3, :3].T @ B[:3, :3])))
    return bool(np.linalg.norm(A[:3, 3] - B[:3, 3]) > STILL or turn > STILL)


def lifted_point(a: np.ndarray, b: np.ndarray, u: float, rise: float) -> np.ndarray:
    """(3,) the point ``u`` in [0, 1] along the ``lift`` path from ``a`` to ``b`` (3,) [m].

    Straight up to ``rise`` above the higher end in the first half, then across
    and down onto ``b`` in the second, each leg eased (smoothstep, at rest at
    its ends).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    top = max(a[2], b[2]) + rise
    if u <= 0.5:
        s = _ease(2 * u)
        return np.array([a[0], a[1], a[2] + s * (top - a[2])])
    s = _ease(2 * u - 1)
    over = np.array([a[0], a[1], top])
    return over + s * (b - over)


def _ease(s: float) -> float:
    """Smoothstep: 0 at 0 and 1 at 1, with zero slope at both."""
    return s * s * (3 - 2 * s)


def hand_targets(
    rm: RobotModel,
    ends: tuple[dict[str, np.ndarray], dict[str, np.ndarray]],
    q_lin: np.ndarray,
    u: float,
    path: str,
    rise: float,
) -> dict[str, np.ndarray]:
    """Each hand's grasp-frame target (4, 4, world frame) at ``u`` in [0, 1] of a segment.

    Args:
        rm: the robot model.
        ends: each hand's grasp frame at the segment's two key postures.
        q_lin: (nq,) the joint-space interpolation at ``u`` (reduced configuration).
        u: how far along the segment.
        path: ``line``, ``joints`` or ``lift`` (see the module doc).
        rise: for ``lift``, how far above the higher end the hand passes [m].
    """
    Fa, Fb = ends
    line = {h: interpolate_pose(Fa[h], Fb[h], u) for h in Fa}
    if path == "line":
        return line
    along = grasp_frames(rm, q_lin)
    out = {}
    for h, T in line.items():
        if not moves(Fa[h], Fb[h]):
            out[h] = T
            continue
        out[h] = along[h].copy()
        if path == "lift":
            out[h][:3, 3] = lifted_point(Fa[h][:3, 3], Fb[h][:3, 3], u, rise)
    return out


__all__ = [
    "OTHER_PATHS",
    "STILL",
    "hand_targets",
    "interpolate_pose",
    "lifted_point",
    "moves",
]
