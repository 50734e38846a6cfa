"""What a plan is: its key postures, each with the checks it passed."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from kbtool.planning.trajectory import Trajectory


@dataclass
class KeyPosture:
    """One solved key posture.

    Attributes:
        label: phase and key frame, e.g. ``manipulate[2]``.
        t: time of the key posture in the plan [s].
        q: (nq_full,) full configuration (free flyer first).
        targets: hand -> (4, 4) grasp-frame target.
        position_error: hand -> [m].
        rotation_error: hand -> [rad] (free axis exempt).
        com_margin: CoM margin inside the support polygon [m].
        clearance: smallest robot-to-fixed-object distance [m].
        T_world_object: (4, 4) where the manipulated object is in this posture.
    """

    label: str
    t: float
    q: np.ndarray
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    position_error: dict[str, float] = field(default_factory=dict)
    rotation_error: dict[str, float] = field(default_factory=dict)
    com_margin: float = 0.0
    clearance: float = float("inf")
    T_world_object: np.ndarray | None = None


@dataclass
class Plan:
    """A whole-body plan.

    Attributes:
        robot: robot name.
        instance: the manipulated instance.
        motion: the motion's name.
        hand: the hand used.
        spot: where the robot stands at the start.
        joint_names: names of the full model's actuated joints, in ``q[7:]`` order.
        keys: the key postures in order.
        free_axis: (3,) the grasp's free axis in the grasp frame, or None.
        end_spot: where the robot stands at the end (differs from ``spot`` after a walk).
        held: the instance the other hand holds, or None.
        handle: the object's handle the plan grasps.
        held_handle: the held object's handle, or None.
        held_free_axis: (3,) the held object's grasp free axis (grasp frame), or None.
        target: the instance the motion acts on (a pour's container), or None.
        object_joints: the manipulated object's joint values at the end [rad] or [m]
            (empty for a rigid object).
        trajectory: the whole-body trajectory between the key postures, every
            sample solved with the feet held (a
            :class:`~kbtool.planning.trajectory.Trajectory`), or None before it is made.
    """

    robot: str
    instance: str
    motion: str
    hand: str
    spot: str
    joint_names: list[str]
    keys: list[KeyPosture] = field(default_factory=list)
    free_axis: np.ndarray | None = None
    end_spot: str | None = None
    held: str | None = None
    handle: str = ""
    held_handle: str | None = None
    held_free_axis: np.ndarray | None = None
    target: str | None = None
    object_joints: dict[str, float] = field(default_factory=dict)
    trajectory: Trajectory | None = None


__all__ = ["KeyPosture", "Plan"]
