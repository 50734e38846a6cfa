"""Footstep sequences: where each foot lands on a walk from one floor pose to another.

A walk from floor pose ``start`` to ``end`` (``(x, y, yaw)``, world frame) is
split into ``n`` equal increments of the *centre* pose, as few as the
profile's step limits allow (``walking.step_length``, ``step_width``,
``step_turn``).  Walking forward, back or turning, the feet alternate: step
``k`` puts one foot where the standing feet, carried rigidly from ``start`` to
centre ``c_k``, would have it, so each landing is within one increment of the
other (stance) foot; a last step brings the trailing foot beside the leading
one.  Walking sideways, the leading foot steps out and the trailing one closes
up to the standing width at each increment, so the feet never come closer
than standing (less :data:`INWARD`).  The first foot to move is the one on the
side the walk turns or slides to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.schema.robot import Walking

Pose2 = tuple[float, float, float]

#: A step may bring the feet at most this much closer together than standing [m].
INWARD = 0.02

#: A walk never takes more steps than this (a guard; real walks take tens).
MAX_STEPS = 500


@dataclass(frozen=True)
class Footstep:
    """One step: which foot moves and where it lands.

    Attributes:
        foot: index of the moving foot in the profile's ``feet``.
        T_world_foot: (4, 4) the foot frame's pose where it lands, world frame.
        centre: the walk's centre floor pose ``(x, y, yaw)`` [m, rad] after this step.
    """

    foot: int
    T_world_foot: np.ndarray
    centre: Pose2


def floor_transform(pose: Pose2) -> np.ndarray:
    """(4, 4) a floor pose ``(x, y, yaw)`` as a transform."""
    x, y, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = [x, y]
    return T


def relative(a: Pose2, b: Pose2) -> Pose2:
    """Floor pose ``b`` in the frame of ``a``: forward, left [m] and turn [rad]."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = np.cos(a[2]), np.sin(a[2])
    turn = float(np.arctan2(np.sin(b[2] - a[2]), np.cos(b[2] - a[2])))
    return (float(c * dx + s * dy), float(-s * dx + c * dy), turn)


def step_count(start: Pose2, end: Pose2, limits: Walking) -> int:
    """How many centre increments the walk needs so each is within the step limits (>= 1)."""
    fwd, left, turn = relative(start, end)
    n = max(
        abs(fwd) / limits.step_length, abs(left) / limits.step_width, abs(turn) / limits.step_turn
    )
    return max(1, int(np.ceil(n - 1e-9)))


def plan_footsteps(
    start: Pose2,
    end: Pose2,
    feet_start: list[np.ndarray],
    side_of_foot: list[float],
    limits: Walking,
) -> list[Footstep]:
    """The footsteps of a walk from ``start`` to ``end``.

    Args:
        start: the centre floor pose the robot stands at, ``(x, y, yaw)`` [m, rad].
        end: where it walks to.
        feet_start: (4, 4) world pose of each foot frame standing at ``start``.
        side_of_foot: for each foot, + for a left foot and - for a right one.
        limits: the profile's step limits.

    Returns:
        The steps in order; the feet alternate, and the last two steps leave
        the feet standing at ``end`` as they stood at ``start``.
    """
    n = step_count(start, end, limits)
    fwd, left, _ = relative(start, end)
    together = abs(left) > abs(fwd)  # sideways: the trailing foot closes up, never crosses in
    while True:  # turning swings the feet about the centre: add steps until each one fits
        steps = _sequence(start, end, feet_start, side_of_foot, n, together)
        if n >= MAX_STEPS or all(
            within_limits(step_relative_to_stance(st, stance, a, b), limits, side_of_foot[st.foot])
            for st, stance, a, b in stance_pairs(steps, feet_start)
        ):
            return steps
        n += 1


def _sequence(
    start: Pose2,
    end: Pose2,
    feet_start: list[np.ndarray],
    side_of_foot: list[float],
    n: int,
    together: bool,
) -> list[Footstep]:
    """Steps to ``n`` centre increments: alternating, or lead-and-close-up when ``together``."""
    _, left, turn = relative(start, end)
    lead_side = np.sign(turn) or np.sign(left) or 1.0
    order = sorted(range(len(feet_start)), key=lambda i: -side_of_foot[i] * lead_side)
    T_start_inv = np.linalg.inv(floor_transform(start))
    dyaw = float(np.arctan2(np.sin(end[2] - start[2]), np.cos(end[2] - start[2])))
    if together:
        plan = [(k, order[j]) for k in range(1, n + 1) for j in range(len(order))]
    else:
        plan = [(min(k, n), order[(k - 1) % len(order)]) for k in range(1, n + 2)]
    out = []
    for k, foot in plan:
        u = k / n
        c = (
            start[0] + u * (end[0] - start[0]),
            start[1] + u * (end[1] - start[1]),
            start[2] + u * dyaw,
        )
        out.append(Footstep(foot, floor_transform(c) @ T_start_inv @ feet_start[foot], c))
    return out


def stance_pairs(
    steps: list[Footstep], feet_start: list[np.ndarray]
) -> list[tuple[Footstep, np.ndarray, np.ndarray, np.ndarray]]:
    """Each step with the stance foot's pose during it and both feet's standing poses.

    Returns:
        ``(step, T_stance, T_stance_start, T_swing_start)`` per step, (4, 4) each.
    """
    where = list(feet_start)
    out = []
    for st in steps:
        stance = next(i for i in range(len(where)) if i != st.foot)
        out.append((st, where[stance], feet_start[stance], feet_start[st.foot]))
        where[st.foot] = st.T_world_foot
    return out


def within_limits(step: Pose2, limits: Walking, side: float = 0.0, tol: float = 1e-9) -> bool:
    """Whether a step ``(forward, left, turn)`` relative to the stance foot fits the limits.

    Args:
        step: the landing relative to the stance foot, less the standing offset.
        limits: the profile's step limits.
        side: + for a left swing foot, - for a right one: the foot may then
            come at most :data:`INWARD` closer to the other than standing.
        tol: slack for rounding.
    """
    fwd, left, turn = step
    outward = left * np.sign(side) if side else abs(left)
    return (
        abs(fwd) <= limits.step_length + tol
        and -INWARD - tol <= outward <= limits.step_width + tol
        and abs(left) <= limits.step_width + tol
        and abs(turn) <= limits.step_turn + tol
    )


def step_relative_to_stance(
    step: Footstep, stance: np.ndarray, stance_start: np.ndarray, swing_start: np.ndarray
) -> Pose2:
    """A landing relative to the stance foot, minus the feet's standing offset.

    Args:
        step: the step.
        stance: (4, 4) the stance foot's pose during the step.
        stance_start: (4, 4) the stance foot's pose standing at the walk's start.
        swing_start: (4, 4) the moving foot's pose standing at the walk's start.

    Returns:
        ``(forward, left, turn)`` of the landing, in the stance foot's frame,
        less the same for the standing feet: what the step limits bound.
    """

    def pose2(T: np.ndarray) -> Pose2:
        return (float(T[0, 3]), float(T[1, 3]), float(np.arctan2(T[1, 0], T[0, 0])))

    now = relative(pose2(stance), pose2(step.T_world_foot))
    nominal = relative(pose2(stance_start), pose2(swing_start))
    turn = float(np.arctan2(np.sin(now[2] - nominal[2]), np.cos(now[2] - nominal[2])))
    return (now[0] - nominal[0], now[1] - nominal[1], turn)


__all__ = [
    "Footstep",
    "floor_transform",
    "plan_footsteps",
    "relative",
    "step_count",
    "stance_pairs",
    "step_relative_to_stance",
    "within_limits",
]
