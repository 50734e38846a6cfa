"""Which motion, handle and hand a plan uses: lookups in an instance's knowledge.

Pure functions on the knowledge and the stance; the planner
(:mod:`kbtool.planning.planner`) calls them before it solves anything.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.knowledge_base import InstanceEntry
from kbtool.knowledge.names import lookup_named
from kbtool.knowledge.schema.object import Handle, Motion
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import Stance

if TYPE_CHECKING:  # the goal is built from find_motion's lookups (plan_goal imports this)
    from kbtool.planning.plan_goal import PlanGoal

__all__ = ["find_motion", "handle_of", "task_hand"]


def find_motion(entry: InstanceEntry, name: str) -> Motion:
    """The motion ``name`` of an instance's object.

    Raises:
        LookupKbError: the object has no such motion (the hint names the closest).
    """
    k = entry.knowledge
    return lookup_named(
        {m.name: m for m in (k.manipulate.motions if k.manipulate else [])},
        name,
        f"'{k.name}' has no motion '{name}'",
        path=entry.path,
        key="manipulate.motions",
    )


def handle_of(entry: InstanceEntry, name: str) -> Handle:
    """The handle ``name`` of an instance's object (known to exist)."""
    return {h.name: h for h in entry.knowledge.handles}[name]


def task_hand(
    rm: RobotModel, goal: PlanGoal, handle: Handle, stance: Stance, T_obj: np.ndarray
) -> str:
    """The hand given, else the handle's, else the one on the object's side of the robot."""
    if goal.hand is not None:
        return goal.hand
    if handle.hand != "either":
        return handle.hand
    yaw = 2 * np.arctan2(stance.q[5], stance.q[6])
    T_base = make_transform(rpy_to_matrix(np.array([0.0, 0.0, float(yaw)])), stance.q[:3])
    local = np.linalg.inv(T_base) @ T_obj
    return "left" if local[1, 3] > 0 else "right"
