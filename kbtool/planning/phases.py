"""A plan's phases as data: small pure functions turning poses into key targets.

Each phase (the other hand's hold, reach and grasp, the carry's lift and
arrival, the motion's key frames, release and retreat) is a function of
poses and a :class:`PhaseTiming` that returns :class:`KeyTarget` values with
their absolute times; nothing here solves IK or checks anything.  The key
solver (:mod:`kbtool.planning.key_solver`) turns each target into a checked
key posture; the planner (:mod:`kbtool.planning.planner`) chains the phases.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kbtool.planning.ik import HandTarget
from kbtool.planning.transport import lifted, moved_along


@dataclass(frozen=True)
class PhaseTiming:
    """How long each step of a phase takes at most, before retiming [s].

    Attributes:
        reach: from standing to the pre-grasp.
        approach: from the pre-grasp to the grasp.
        close: closing the gripper.
        lift: lifting the object off its surface.
        carry: from lifted to above the destination (or to where it is brought).
        lower: from above the destination down onto it.
        motion_lead: from the last key posture to the motion's first key frame.
        release: opening the gripper.
        retreat: from the grasp back along the retreat direction.
        hold_release: the other hand letting go of the held object.
        hold_retreat: the other hand's retreat.
    """

    reach: float = 1.0
    approach: float = 1.0
    close: float = 0.5
    lift: float = 0.5
    carry: float = 1.0
    lower: float = 0.5
    motion_lead: float = 0.5
    release: float = 0.5
    retreat: float = 1.0
    hold_release: float = 0.5
    hold_retreat: float = 1.0


@dataclass(frozen=True)
class KeyTarget:
    """What one key posture must reach.

    Attributes:
        label: phase and key frame, e.g. ``manipulate[2]``.
        t: its time in the plan [s].
        hands: hard grasp-frame targets, world frame; the first leads (errors name it).
        grippers: ``(hand, closed)`` for each gripper whose state the posture sets.
        soft: weak wishes (a hand kept hanging), not checked.
        T_obj: (4, 4) where the manipulated object is, world frame (None: untouched).
        resting: the object rests on a surface here (touching it is fine).
    """

    label: str
    t: float
    hands: tuple[HandTarget, ...]
    grippers: tuple[tuple[str, bool], ...] = ()
    soft: tuple[HandTarget, ...] = ()
    T_obj: np.ndarray | None = None
    resting: bool = True


@dataclass(frozen=True)
class TaskHands:
    """The hand doing the task and the other hand's duty.

    Attributes:
        use: the task hand.
        free_axis: (3,) its grasp's free axis in the grasp frame, or None.
        other: the other hand (None for a one-handed robot).
        holding: the other hand's hard targets while it holds something.
    """

    use: str
    free_axis: np.ndarray | None = None
    other: str | None = None
    holding: tuple[HandTarget, ...] = ()

    def key(
        self,
        label: str,
        t: float,
        T: np.ndarray,
        closed: bool,
        T_obj: np.ndarray | None,
        resting: bool,
        other_closed: bool | None = None,
    ) -> KeyTarget:
        """A key target for the task hand's grasp frame at ``T`` (4, 4, world frame).

        The other gripper is closed while it holds something, unless
        ``other_closed`` says otherwise.
        """
        grippers = [(self.use, closed)]
        if self.other is not None and (self.holding or other_closed is not None):
            shut = bool(self.holding) if other_closed is None else other_closed
            grippers.append((self.other, shut))
        return KeyTarget(
            label,
            t,
            (HandTarget(self.use, T, self.free_axis), *self.holding),
            tuple(grippers),
            T_obj=T_obj,
            resting=resting,
        )


def rests(T_obj: np.ndarray | None, resting: Sequence[np.ndarray]) -> bool:
    """Whether an object pose (4, 4) is one of the poses where it rests on a surface."""
    return T_obj is None or any(np.allclose(T_obj, R, atol=1e-6) for R in resting)


def hold_keys(
    timing: PhaseTiming,
    t0: float,
    target: HandTarget,
    approach: np.ndarray,
    pregrasp: float,
    hanging: HandTarget,
) -> list[KeyTarget]:
    """The other hand reaches and grasps the held object; the task hand keeps ``hanging``.

    Args:
        timing: phase durations.
        t0: the phase's start [s].
        target: the other hand's grasp target on the held object.
        approach: (3,) its approach direction, world frame.
        pregrasp: the pre-grasp distance [m].
        hanging: a soft target keeping the task hand where it hangs.
    """
    pre = HandTarget(
        target.hand, moved_along(target.T_world_grasp, -approach, pregrasp), target.free_axis
    )
    t1 = t0 + timing.reach
    t2 = t1 + timing.approach
    return [
        KeyTarget("hold:pregrasp", t1, (pre,), ((target.hand, False),), (hanging,)),
        KeyTarget("hold:grasp", t2, (target,), ((target.hand, False),), (hanging,)),
        KeyTarget("hold:close", t2 + timing.close, (target,), ((target.hand, True),), (hanging,)),
    ]


def grasp_keys(
    timing: PhaseTiming,
    t0: float,
    hands: TaskHands,
    T_grasp: np.ndarray,
    approach: np.ndarray,
    pregrasp: float,
    T_obj: np.ndarray,
) -> list[KeyTarget]:
    """Reach the pre-grasp ``pregrasp`` [m] back along ``approach`` (3,), the grasp, close."""
    t1 = t0 + timing.reach
    t2 = t1 + timing.approach
    pre = moved_along(T_grasp, -approach, pregrasp)
    return [
        hands.key("reach:pregrasp", t1, pre, False, T_obj, True),
        hands.key("reach:grasp", t2, T_grasp, False, T_obj, True),
        hands.key("grasp", t2 + timing.close, T_grasp, True, T_obj, True),
    ]


def lift_key(
    timing: PhaseTiming,
    t0: float,
    hands: TaskHands,
    T_obj_handle: np.ndarray,
    T_obj: np.ndarray,
    label: str,
) -> KeyTarget:
    """Lift the held object (pose ``T_obj``, grasped at ``T_obj_handle``) off its surface."""
    up = lifted(T_obj)
    return hands.key(f"{label}:lift", t0 + timing.lift, up @ T_obj_handle, True, up, False)


def arrival_keys(
    timing: PhaseTiming,
    t0: float,
    hands: TaskHands,
    T_obj_handle: np.ndarray,
    T_dest: np.ndarray,
    label: str,
    put_down: bool,
) -> list[KeyTarget]:
    """Move the object to ``T_dest`` (4, 4): there (brought), or above it and down (put down)."""
    if not put_down:
        return [hands.key(label, t0 + timing.carry, T_dest @ T_obj_handle, True, T_dest, False)]
    above = lifted(T_dest)
    t1 = t0 + timing.carry
    return [
        hands.key(f"{label}:above", t1, above @ T_obj_handle, True, above, False),
        hands.key(f"{label}:down", t1 + timing.lower, T_dest @ T_obj_handle, True, T_dest, True),
    ]


def motion_keys(
    timing: PhaseTiming,
    t0: float,
    hands: TaskHands,
    poses: Sequence[tuple[float, np.ndarray, np.ndarray]],
    resting: Sequence[np.ndarray],
) -> list[KeyTarget]:
    """The motion's key frames: ``(t [s] from the motion's start, T_world_obj, T_world_grasp)``.

    ``T_world_obj`` (4, 4) is where the object is, ``T_world_grasp`` (4, 4)
    where the task hand's grasp frame goes.
    """
    return [
        hands.key(
            f"manipulate[{i}]", t0 + timing.motion_lead + t, T_hand, True, T, rests(T, resting)
        )
        for i, (t, T, T_hand) in enumerate(poses)
    ]


def release_keys(
    timing: PhaseTiming,
    t0: float,
    hands: TaskHands,
    T_last: np.ndarray,
    back: np.ndarray,
    retreat: float,
    T_obj: np.ndarray | None,
    resting: bool,
) -> list[KeyTarget]:
    """Open the gripper at ``T_last`` (4, 4) and retreat ``retreat`` [m] along ``back`` (3,)."""
    t1 = t0 + timing.release
    return [
        hands.key("release", t1, T_last, False, T_obj, resting),
        hands.key(
            "retreat",
            t1 + timing.retreat,
            moved_along(T_last, back, retreat),
            False,
            T_obj,
            resting,
        ),
    ]


def hold_release_keys(
    timing: PhaseTiming,
    t0: float,
    hands: TaskHands,
    T_retreat: np.ndarray,
    held_back: HandTarget,
    T_obj: np.ndarray | None,
    resting: bool,
) -> list[KeyTarget]:
    """The other hand lets go of the held object last, then retreats to ``held_back``."""
    t1 = t0 + timing.hold_release
    let_go = hands.key("hold:release", t1, T_retreat, False, T_obj, resting, other_closed=False)
    back = TaskHands(hands.use, hands.free_axis, hands.other, (held_back,))
    return [
        let_go,
        back.key(
            "hold:retreat",
            t1 + timing.hold_retreat,
            T_retreat,
            False,
            T_obj,
            resting,
            other_closed=False,
        ),
    ]


__all__ = [
    "KeyTarget",
    "PhaseTiming",
    "TaskHands",
    "arrival_keys",
    "grasp_keys",
    "hold_keys",
    "hold_release_keys",
    "lift_key",
    "motion_keys",
    "release_keys",
    "rests",
]
