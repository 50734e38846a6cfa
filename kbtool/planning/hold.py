"""The hold: from the grasp to the release, the object rigid in the hand.

Once the hand has closed on the object, the object does not turn in it: the
angle about a free grasp axis is chosen once, at the grasp, and every key
posture until the release (and every trajectory sample between them) keeps
it, so the object's motion in the world is exactly its key-frame motion.

The angles are tried best first: the best is the one whose approach points
away from the shoulder in the worst of the object's poses over the hold
(:func:`~kbtool.planning.grip.hold_angles`: the grasp and the motion's key
frames); when a key posture fails, the next is tried, at most
:data:`ANGLE_TRIES`, and the grip's own angle last; when none works, the
error of the attempt that got furthest stands.  The pre-grasp
and the retreat (the hand open) stay free about the handle's axis.
This module runs the phases; the phases themselves are
:mod:`kbtool.planning.phases`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.object import Motion
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.grip import Grip, hold_angles, turned_grip
from kbtool.planning.ik import HandTarget
from kbtool.planning.motion_targets import motion_poses
from kbtool.planning.phases import (
    KeyTarget,
    TaskHands,
    arrival_keys,
    grasp_keys,
    hold_release_keys,
    lift_key,
    motion_keys,
    release_keys,
    rests,
)
from kbtool.planning.plan_builder import PlanBuilder
from kbtool.planning.plan_goal import PlanGoal
from kbtool.planning.transport import lifted, moved_along

#: Most fixed angles about a free grasp axis tried, best first.
ANGLE_TRIES = 4


@dataclass(frozen=True)
class Hold:
    """What the hold of one plan attempt works on.

    Attributes:
        kb: the knowledge base.
        goal: what is planned.
        motion: the goal's motion, or None (a carry only).
        T_obj0: (4, 4) where the object stands before the grasp, world frame.
        shoulder: (3,) the point the task hand's approach should point away from, world frame.
        axis: (3,) the handle's free axis (grasp frame), or None: the pre-grasp is
            free about it, the grasp on is not.
        held: the other hand's grip on the held object (rigid), or None.
    """

    kb: KnowledgeBase
    goal: PlanGoal
    motion: Motion | None
    T_obj0: np.ndarray
    shoulder: np.ndarray
    axis: np.ndarray | None = None
    held: Grip | None = None


def grasp_and_hold(b: PlanBuilder, hold: Hold, hands: TaskHands, g: Grip) -> Grip:
    """Grasp with ``g``, do the motion (and carries), release: the object rigid in the hand.

    Returns:
        The rigid grip the hold used.

    Raises:
        PlanningError: no angle about the free axis works (the first attempt's error).
    """
    saved = b.snapshot()
    if g.free_axis is None:
        return _hold_once(b, hold, hands, g)
    ranked = hold_angles(g, hold.T_obj0, _object_poses(hold, g), hold.shoulder)[:ANGLE_TRIES]
    tries = ranked + ([0.0] if 0.0 not in ranked else [])  # and the grip's own angle
    failures: list[tuple[int, float, PlanningError]] = []
    for angle in tries:
        b.restore(saved)
        try:
            return _hold_once(b, hold, hands, turned_grip(g, angle))
        except PlanningError as e:
            failures.append((len(b.plan.keys), -abs(angle), e))
    # the attempt that got furthest says why; among equals the grip's own angle
    raise max(failures, key=lambda f: f[:2])[2]


def _object_poses(hold: Hold, g: Grip) -> list[np.ndarray]:
    """(4, 4) poses of the object over the hold known before solving: the grasp, the motion."""
    goal, out = hold.goal, [hold.T_obj0]
    if hold.motion is not None:
        start = hold.T_obj0
        if goal.bring is not None:
            start = goal.bring.T_world_object
        elif goal.target is not None:
            start = lifted(hold.T_obj0)
        T_obj_handle = np.linalg.inv(hold.T_obj0) @ g.T_grasp
        poses = motion_poses(
            hold.kb,
            goal.instance,
            hold.motion,
            start,
            T_obj_handle,
            g.handle.link,
            goal.joints,
            goal.target,
        )
        out += [p.T_obj for p in poses]
    return out


def _hold_once(b: PlanBuilder, hold: Hold, hands: TaskHands, g: Grip) -> Grip:
    """One attempt: reach and grasp with ``g``, then everything up to the release.

    A rigid ``g`` is held as it is; a free axis stays free (the probe).
    """
    kb, goal, timing = hold.kb, hold.goal, b.timing
    hands = replace(hands, free_axis=g.free_axis)
    pre, reach, close = grasp_keys(
        timing, b.t, hands, g.T_grasp, g.approach, g.handle.approach.pregrasp, hold.T_obj0
    )
    # the open hand comes in straight, turned as it will hold: turning about the
    # handle's axis on the way in would sweep the fingers through the object
    b.run([pre, reach, close])
    T_obj_handle = np.linalg.inv(hold.T_obj0) @ g.T_grasp
    if goal.bring is not None:
        b.carry_to(kb, hands, T_obj_handle, goal.bring, "bring", put_down=False)
    if hold.motion is not None:
        if goal.target is not None:  # carry it to the target first: lift it off its surface
            b.run([lift_key(timing, b.t, hands, T_obj_handle, b.T_obj, "bring")])
        poses = motion_poses(
            kb,
            goal.instance,
            hold.motion,
            b.T_obj,
            T_obj_handle,
            g.handle.link,
            goal.joints,
            goal.target,
        )
        triples = [(p.t, p.T_obj, p.T_hand) for p in poses]
        b.run(motion_keys(timing, b.t, hands, triples, b.resting))
        b.plan.object_joints = dict(poses[-1].joints)
        if goal.target is not None and goal.place is None:  # and put it back where it was
            b.run(arrival_keys(timing, b.t, hands, T_obj_handle, hold.T_obj0, "return", True))
    if goal.place is not None:
        b.carry_to(kb, hands, T_obj_handle, goal.place, "place", put_down=True)
    b.plan.end_spot = b.stance.spot
    _release(b, hands, g, hold.held, hold.axis)
    return g


def _free(key: KeyTarget, axis: np.ndarray | None) -> KeyTarget:
    """``key`` with its task hand free about ``axis`` (the hand does not hold the object)."""
    return replace(key, hands=(replace(key.hands[0], free_axis=axis), *key.hands[1:]))


def _release(
    b: PlanBuilder, hands: TaskHands, g: Grip, held: Grip | None, axis: np.ndarray | None
) -> None:
    """Open the hand and retreat; with a held object, the other hand lets go last."""
    last = b.plan.keys[-1].targets[hands.use]
    R_grasp_now = last[:3, :3] @ g.T_grasp[:3, :3].T  # how the grasp frame turned since the grasp
    a = g.handle.approach
    back = R_grasp_now @ (
        g.T_grasp[:3, :3] @ np.asarray(a.retreat_direction, dtype=float)
        if a.retreat_direction is not None
        else -g.approach
    )
    resting = rests(b.T_obj, b.resting)
    let_go, back_off = release_keys(b.timing, b.t, hands, last, back, a.retreat, b.T_obj, resting)
    # and backs off straight, as it let go (turning, the fingers would sweep through it)
    b.run([let_go, back_off])
    if held is None or hands.other is None:
        return
    h_back = moved_along(held.T_grasp, -held.approach, held.handle.approach.retreat)
    retreat = b.plan.keys[-1].targets[hands.use]
    back_target = HandTarget(hands.other, h_back)
    b.run(hold_release_keys(b.timing, b.t, hands, retreat, back_target, b.T_obj, resting))


__all__ = ["ANGLE_TRIES", "Hold", "grasp_and_hold"]
