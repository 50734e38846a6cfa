"""What the simulator needs of one plan: the joint trajectory and what must happen when.

:func:`step_plan` turns a plan (its ``plan.json`` data and its trajectory) into
a :class:`StepPlan`: the trajectory to track, each hand's grasp (when the
fingers close and open again), the objects that must end where the plan puts
them, the articulated objects' target joints and the pour's window.  It only
reads the plan: nothing here knows MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kbtool.errors import InputFileError


@dataclass(frozen=True)
class Grasp:
    """One hand holding one object.

    Attributes:
        hand: ``left`` or ``right``.
        instance: the object held.
        t_close: when the fingers are closed on it [s] (plan time).
        t_open: when they open again [s].
        closed_at: the gripper joint's value when its fingers touch the object
            (plan.json's ``grasps``) [m] or [rad]; None if the plan does not say.
    """

    hand: str
    instance: str
    t_close: float
    t_open: float
    closed_at: float | None = None


@dataclass(frozen=True)
class Pour:
    """A pour: the bottle over the container, tilted, from ``t0`` to ``t1``.

    Attributes:
        instance: the poured object (its manipulate frame is its mouth).
        target: the container.
        target_frame: the container's named frame that is its opening.
        t0: start of the planned pouring window [s].
        t1: its end [s].
        tilt: the plan's tilt of the object's z axis from the world's z there [rad].
    """

    instance: str
    target: str
    target_frame: str
    t0: float
    t1: float
    tilt: float


@dataclass(frozen=True)
class StepPlan:
    """One plan, as the simulator tracks and judges it.

    Attributes:
        name: the step's name.
        times: (T,) sample times [s], from 0.
        q: (T, 7 + J) planned configurations: base xyz [m], quaternion xyzw, joints.
        joint_names: the J joint columns of ``q``.
        hand: the hand of the plan's main grasp.
        instance: the manipulated instance.
        motion: the plan's motion.
        grasps: each hand's grasp, in time order.
        placed: instance -> (4, 4) where the plan leaves it (world) [m].
        joint_targets: instance -> its joints' values at the end [rad] or [m].
        pour: the pour, for a pour plan.
        key_times: key posture label -> time [s].
    """

    name: str
    times: np.ndarray
    q: np.ndarray
    joint_names: list[str]
    hand: str
    instance: str
    motion: str
    grasps: list[Grasp] = field(default_factory=list)
    placed: dict[str, np.ndarray] = field(default_factory=dict)
    joint_targets: dict[str, dict[str, float]] = field(default_factory=dict)
    pour: Pour | None = None
    key_times: dict[str, float] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """The plan's length [s]."""
        return float(self.times[-1] - self.times[0])


def tilt(T: np.ndarray) -> float:
    """Angle between a frame's z axis and the world's z [rad]; ``T`` (4, 4)."""
    return float(np.arccos(np.clip(T[2, 2], -1.0, 1.0)))


def _key_poses(data: dict[str, Any]) -> list[tuple[str, float, np.ndarray | None]]:
    out = []
    for k in data["keyframes"]:
        T = k.get("T_world_object")
        out.append((str(k["label"]), float(k["t"]), None if T is None else np.asarray(T, float)))
    return out


def step_plan(
    name: str,
    data: dict[str, Any],
    joint_names: list[str],
    times: np.ndarray,
    q: np.ndarray,
    movable: set[str],
    start_poses: dict[str, np.ndarray],
    pour_frame: str | None = None,
) -> StepPlan:
    """A plan as the simulator tracks and judges it.

    Args:
        name: the step's name.
        data: the plan's ``plan.json`` data (as the viewer's plan reader checks it).
        joint_names: the trajectory's joint columns.
        times: (T,) [s].
        q: (T, 7 + J) configurations.
        movable: the instances that are free bodies.
        start_poses: instance -> (4, 4) its world pose when the step starts.
        pour_frame: for a pour, the target's named frame that is its opening.

    Raises:
        InputFileError: the trajectory is empty or does not match the joints.
    """
    if len(times) < 2 or q.shape != (len(times), 7 + len(joint_names)):
        raise InputFileError(
            f"trajectory of {q.shape} for {len(joint_names)} joints and {len(times)} samples",
            hint="simulate the files of one kbtool plan run",
        )
    keys = _key_poses(data)
    at = {label: t for label, t, _ in keys}
    end = float(times[-1])
    grasps = []
    instance, hand = str(data["instance"]), str(data["hand"])
    fits = data.get("grasps") or {}

    def closed_at(h: str) -> float | None:
        value = fits.get(h, {}).get("gripper_closed_at") if isinstance(fits, dict) else None
        return float(value) if isinstance(value, int | float) else None

    if "grasp" in at:
        grasps.append(Grasp(hand, instance, at["grasp"], at.get("release", end), closed_at(hand)))
    held = data.get("held")
    if isinstance(held, str) and "hold:close" in at:
        other = "left" if hand == "right" else "right"
        grasps.append(
            Grasp(other, held, at["hold:close"], at.get("hold:release", end), closed_at(other))
        )
    placed: dict[str, np.ndarray] = {}
    last = next((T for _, _, T in reversed(keys) if T is not None), None)
    if instance in movable and last is not None:
        placed[instance] = last
    if isinstance(held, str) and held in start_poses:
        placed[held] = start_poses[held]  # held where it stands, then let go
    joints = data.get("object_joints") or {}
    targets = {instance: {str(k): float(v) for k, v in joints.items()}} if joints else {}
    pour = None
    target = data.get("target")
    if data.get("motion") == "pour" and isinstance(target, str) and pour_frame is not None:
        tilts = [(t, tilt(T)) for label, t, T in keys if T is not None and "manipulate" in label]
        if tilts:
            peak = max(v for _, v in tilts)
            window = [t for t, v in tilts if v >= 0.9 * peak]
            pour = Pour(instance, target, pour_frame, min(window), max(window), peak)
    return StepPlan(
        name,
        np.asarray(times, float),
        np.asarray(q, float),
        list(joint_names),
        hand,
        instance,
        str(data["motion"]),
        sorted(grasps, key=lambda g: g.t_close),
        placed,
        targets,
        pour,
        at,
    )
