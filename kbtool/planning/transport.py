"""Carrying an object: where it goes (a destination), and walking between spots.

A destination is an object pose in the world, either on a support surface
(``surface: bar_counter/top``, at ``xy`` in the surface frame, turned by ``yaw``) or
relative to another instance (``relative_to: water_flow``, at ``pose`` in its
frame), with the spot to stand at.  When that spot is not the one the robot
stands at, the robot walks: its whole posture, the carried object with it,
moves rigidly from one spot to the other, in legs: a step back from the spot
(:data:`STEP_BACK`), a turn on the spot to the other spot's heading if it
differs, the straight walk to the same distance in front of the other spot,
and a step in.  The walk is a base transfer, not a gait: the trajectory slides
the base along each leg (on SE(3)), and every few centimetres of it is checked
for collisions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.errors import UsageError
from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.scenario import Placement
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.feasibility import PlanningError

#: How high a carried object is lifted off its surface before it is moved [m].
LIFT = 0.05

#: Walking speed of the base transfer between spots [m/s].
WALK_SPEED = 0.3

#: Turning speed of the base transfer [rad/s].
TURN_SPEED = 0.5

#: Before walking the robot steps this far back from the spot, and it walks to
#: the same distance in front of the next spot before stepping in [m].
STEP_BACK = 0.25


@dataclass
class Destination:
    """Where an object is carried to.

    Attributes:
        T_world_object: (4, 4) the object's pose there, world frame [m].
        spot: the spot to stand at, or None for the nearest one.
        label: how messages name it, e.g. ``on bar_counter/top``.
    """

    T_world_object: np.ndarray
    spot: str | None = None
    label: str = ""


def destination(kb: KnowledgeBase, placement: Placement) -> Destination:
    """The world pose a scenario's placement names.

    Raises:
        LookupKbError: an unknown instance, support surface or spot.
        UsageError: ``xy`` lies off the support surface.
    """
    if placement.surface is not None:
        T_surface, size = kb.support(placement.surface)
        x, y = placement.xy
        if abs(x) > size[0] / 2 or abs(y) > size[1] / 2:
            raise UsageError(
                f"xy [{x}, {y}] is off the support surface '{placement.surface}' "
                f"({size[0]} x {size[1]} m, centred on its frame)",
                key="xy",
                expected=f"|x| <= {size[0] / 2}, |y| <= {size[1] / 2}",
                hint="give a position on the surface, in the surface's frame",
            )
        T = T_surface @ make_transform(
            rpy_to_matrix(np.array([0.0, 0.0, placement.yaw])), np.array([x, y, 0.0])
        )
        label = f"on {placement.surface}"
    else:
        assert placement.relative_to is not None and placement.pose is not None
        T = kb.instance(placement.relative_to).T_world_object @ placement.pose.matrix()
        label = f"at {placement.relative_to}"
    if placement.spot is not None:
        kb.spot(placement.spot)  # fail early on an unknown spot
    return Destination(T, placement.spot, label)


def moved_along(T: np.ndarray, direction: np.ndarray, distance: float) -> np.ndarray:
    """The pose ``T`` (4, 4) translated by ``distance`` [m] along a world ``direction`` (3,)."""
    out = T.copy()
    out[:3, 3] = T[:3, 3] + np.asarray(direction, dtype=float) * distance
    return out


def lifted(T: np.ndarray, height: float = LIFT) -> np.ndarray:
    """``T`` raised by ``height`` along the world's z [m]."""
    return moved_along(T, np.array([0.0, 0.0, 1.0]), height)


def spot_transform(spot: tuple[float, float, float]) -> np.ndarray:
    """(4, 4) a floor spot ``(x, y, yaw)`` as a transform."""
    x, y, yaw = spot
    return make_transform(rpy_to_matrix(np.array([0.0, 0.0, yaw])), np.array([x, y, 0.0]))


def walk_transform(
    start: tuple[float, float, float], end: tuple[float, float, float]
) -> np.ndarray:
    """(4, 4) the rigid motion that takes what stands at ``start`` to ``end``."""
    return spot_transform(end) @ np.linalg.inv(spot_transform(start))


def backed_off(spot: tuple[float, float, float], distance: float = STEP_BACK) -> tuple:
    """The floor pose ``distance`` [m] behind a spot ``(x, y, yaw)``, facing the same way."""
    x, y, yaw = spot
    return (x - distance * np.cos(yaw), y - distance * np.sin(yaw), yaw)


def walk_duration(start: tuple[float, float, float], end: tuple[float, float, float]) -> float:
    """How long the base transfer takes [s]: walking and turning at their speeds."""
    dist = float(np.hypot(end[0] - start[0], end[1] - start[1]))
    turn = abs(float(np.arctan2(np.sin(end[2] - start[2]), np.cos(end[2] - start[2]))))
    return max(dist / WALK_SPEED, turn / TURN_SPEED, 0.5)


def moved_configuration(q: np.ndarray, M: np.ndarray) -> np.ndarray:
    """A configuration (free flyer first, reduced or full) moved rigidly by ``M`` (4, 4)."""
    import pinocchio as pin

    base = pin.XYZQUATToSE3(q[:7]).homogeneous
    out = q.copy()
    out[:7] = pin.SE3ToXYZQUAT(pin.SE3(M @ base))
    return out


def check_walk_samples(
    checker: CollisionChecker,
    qs: list[np.ndarray] | np.ndarray,
    label: str,
    carried: tuple | None = None,
    T_objs: list[np.ndarray] | None = None,
    xy_start: np.ndarray | None = None,
) -> float:
    """Check the samples of a walk for collisions, with the object carried along.

    Args:
        checker: the collision checker.
        qs: (S, nq_full) the walk's configurations.
        label: the walk's key-posture label, for messages.
        carried: ``(name, mesh)`` of an object carried along, or None.
        T_objs: (S,) of (4, 4) its world pose at each sample.
        xy_start: (2,) where the base started, to say how far along a collision is.

    Returns:
        The smallest clearance along the walk [m].

    Raises:
        PlanningError: reason ``collision``: the walk passes through an obstacle.
    """
    worst = np.inf
    start = qs[0][:2] if xy_start is None else xy_start
    total = float(np.linalg.norm(qs[-1][:2] - start))
    for i, q in enumerate(qs):
        clear = checker.clearance(q)
        if carried is not None and T_objs is not None and clear.distance > 0:
            held = checker.object_clearance(carried[0], carried[1], T_objs[i])
            if held.distance <= 0:
                clear = held
        if clear.distance <= 0:
            along = float(np.linalg.norm(q[:2] - start))
            raise PlanningError(
                f"the walk {label} passes through {clear.obstacle} "
                f"({clear.robot_part}, {along:.2f} m along the {total:.2f} m walk)",
                keyframe=label,
                reason="collision",
                residual=0.0,
                hint="give the destination a spot (spot:) the robot can walk to in a "
                "straight line, or carry the object in two steps",
            )
        worst = min(worst, clear.distance)
    return worst


__all__ = [
    "LIFT",
    "STEP_BACK",
    "Destination",
    "backed_off",
    "check_walk_samples",
    "destination",
    "lifted",
    "moved_along",
    "moved_configuration",
    "walk_duration",
    "walk_transform",
]
