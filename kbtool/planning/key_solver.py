"""One key posture at a time: solve the IK, check it, and say why it fails.

:class:`KeySolver` holds what stays the same over a plan (the robot, the
collision checker, the hand in use and the other hand's duty) and turns a hand
target into a checked :class:`~kbtool.planning.plan_types.KeyPosture`, or a
:class:`~kbtool.planning.feasibility.PlanningError` naming the key posture
and the reason: out of reach, joint limit, balance or collision.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kbtool.knowledge.schema.robot import Gripper
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.collision_barrier import CollisionBarrier
from kbtool.planning.feasibility import (
    BALANCE_BAND,
    PlanningError,
    at_joint_limit,
    beyond_arm,
    check_balance,
)
from kbtool.planning.ik import HandTarget, IkSettings, solve
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.transport import moved_along

_HINTS = {
    "balance": "stand closer (--spot) or lower the required --com-margin",
    "joint limit": "choose another spot or hand, or soften the motion",
}


@dataclass
class KeySolver:
    """Solves and checks the key postures of one plan, appending them to it.

    Attributes:
        rm: the robot model.
        checker: collision checker against the fixed objects (and the robot itself).
        settings: IK settings.
        plan: the plan the key postures are appended to.
        what: how messages name the motion, e.g. ``'pour'``.
        hand: the hand doing the task.
        free_axis: (3,) its grasp's free axis in the grasp frame, or None.
        gripper: its gripper (or None).
        holding: hard targets of the other hand while it holds something.
        other_gripper: the other hand's gripper (or None).
        idle: soft targets keeping a free hand out of the way.
        carried: the manipulated object's name and mesh (object frame), checked
            against the fixed objects wherever it is off its resting poses.
        resting: (4, 4) poses where the object rests on a surface (touching it is fine).
        t_shift: added to every key time [s].
        feet: (4, 4) world poses the feet are held at (None: where they are at each start).
        q_restart: (nq,) the stance at the current spot: a posture stuck at a joint
            limit is solved again from it.
    """

    rm: RobotModel
    checker: CollisionChecker
    settings: IkSettings
    plan: Plan
    what: str
    hand: str
    free_axis: np.ndarray | None = None
    gripper: Gripper | None = None
    holding: list[HandTarget] = field(default_factory=list)
    other_gripper: Gripper | None = None
    idle: list[HandTarget] = field(default_factory=list)
    carried: tuple[str, object] | None = None
    resting: list[np.ndarray] = field(default_factory=list)
    t_shift: float = 0.0
    feet: list[np.ndarray] | None = None
    q_restart: np.ndarray | None = None

    _barrier: object | None = field(default=None, init=False, repr=False)

    def _solve(self, q0: np.ndarray, targets: list[HandTarget], avoid: bool = False):
        barriers = None
        if avoid:
            if self._barrier is None:
                self._barrier = CollisionBarrier(self.rm, self.checker)
            barriers = [self._barrier]
        return solve(self.rm, q0, targets, self.settings, self.feet, barriers)

    def key(
        self,
        label: str,
        t: float,
        T: np.ndarray,
        q0: np.ndarray,
        closed: bool,
        T_obj: np.ndarray | None = None,
        other_closed: bool | None = None,
    ) -> np.ndarray:
        """Move the hand's grasp frame to ``T`` from ``q0`` and record the checked posture.

        A posture that collides is solved again with the collision-avoidance
        barrier (:mod:`kbtool.planning.collision_barrier`) when the settings
        allow it; the first solve's error stands if that fails too.

        Args:
            label: key posture name, e.g. ``manipulate[2]``.
            t: its time [s] (before ``t_shift``).
            T: (4, 4) grasp-frame target, world frame.
            q0: (nq,) reduced start configuration; the feet stay where they are in it.
            closed: whether the hand's gripper is closed.
            T_obj: (4, 4) where the manipulated object is (None: where it started).
            other_closed: the other gripper's state (default: closed while holding).

        Returns:
            The reduced configuration reached.

        Raises:
            PlanningError: the target cannot be reached, or the posture falls
                over or collides.
        """
        object_clearance = self._check_carried(label, T_obj)
        return self._retried(
            q0,
            lambda start, avoid: self._key(
                label, t, T, start, closed, T_obj, other_closed, avoid, object_clearance
            ),
        )

    def _retried(self, q0: np.ndarray, attempt):
        """``attempt(q0, avoid=False)``, then the retries its failure calls for.

        A collision is solved again from ``q0`` with the collision barrier (when
        the settings allow it); a posture stuck at a joint limit is solved again
        from the stance, without and with the barrier.  The first error stands
        when every retry fails too.
        """
        try:
            return attempt(q0, False)
        except PlanningError as e:
            retries = []
            if e.reason == "collision" and self.settings.avoid_collisions:
                retries.append((q0, True))
            if e.reason == "joint limit" and self.q_restart is not None:
                # stuck at a limit on the way from the last posture: start afresh
                retries += [(self.q_restart, False), (self.q_restart, True)]
            for start, avoid in retries:
                try:
                    return attempt(start, avoid)
                except PlanningError:
                    continue
            raise

    def _check_carried(self, label: str, T_obj: np.ndarray | None) -> float:
        """Refuse a key posture whose carried object (off its resting poses) hits an obstacle.

        Returns:
            The object's clearance [m] (inf when it rests or nothing is carried).
        """
        if self.carried is None or T_obj is None:
            return float("inf")
        if any(np.allclose(T_obj, R, atol=1e-6) for R in self.resting):
            return float("inf")
        name, mesh = self.carried
        clear = self.checker.object_clearance(name, mesh, T_obj)
        if clear.distance <= 0:
            where = "is inside" if clear.distance < 0 else "touches"
            raise PlanningError(
                f"key posture {label} of {self.what}: the carried {name} {where} {clear.obstacle}",
                keyframe=label,
                reason="collision",
                residual=0.0,
                hint=f"change the motion or the destination so the {name} clears {clear.obstacle}",
            )
        return clear.distance

    def _key(
        self,
        label: str,
        t: float,
        T: np.ndarray,
        q0: np.ndarray,
        closed: bool,
        T_obj: np.ndarray | None,
        other_closed: bool | None,
        avoid: bool,
        object_clearance: float,
    ) -> np.ndarray:
        """One attempt at :meth:`key`, with or without collision avoidance."""
        rm, st, use = self.rm, self.settings, self.hand
        r = self._solve(q0, [HandTarget(use, T, self.free_axis), *self.idle, *self.holding], avoid)
        pe, re = r.position_errors[use], r.rotation_errors[use]
        if not r.converged:
            # beyond the arm's length it is reach; otherwise a CoM held at its margin
            # means balance stopped the hand, and a joint at its limit the limit
            if beyond_arm(rm, r.q, use, T, whole_body=True):
                reason = "out of reach"
            elif r.infeasible or r.com_margin < st.com_margin + BALANCE_BAND:
                reason = "balance"
            elif beyond_arm(rm, r.q, use, T):
                reason = "out of reach"
            else:
                reason = "joint limit" if at_joint_limit(rm, r.q) else "out of reach"
            raise PlanningError(
                f"key posture {label} of {self.what} cannot be reached ({reason}): the hand "
                f"stops {pe * 100:.1f} cm and {np.degrees(re):.1f} deg from its target",
                keyframe=label,
                reason=reason,
                residual=pe,
                hint=_HINTS.get(reason, "move the spot closer, or check the handle and the motion"),
            )
        check_balance(label, r.com_margin, st)
        ov = {}
        if self.gripper is not None:
            ov[self.gripper.joint] = self.gripper.closed if closed else self.gripper.open
        if self.other_gripper is not None and (self.holding or other_closed is not None):
            shut = bool(self.holding) if other_closed is None else other_closed
            ov[self.other_gripper.joint] = (
                self.other_gripper.closed if shut else self.other_gripper.open
            )
        q_full = rm.full_configuration(r.q, ov)
        clear = self.checker.clearance(q_full)
        if clear.distance <= 0:
            where = "is inside" if clear.distance < 0 else "touches"
            verb = "the robot collides with itself" if clear.self_collision else "collides"
            raise PlanningError(
                f"key posture {label} of {self.what} {verb}: {clear.robot_part} {where} "
                f"{clear.obstacle} (the hand is {pe * 100:.1f} cm from its target)",
                keyframe=label,
                reason="collision",
                residual=pe,
                hint="choose another spot, or change the motion so it clears the obstacle"
                + (" and the robot's body" if clear.self_collision else ""),
            )
        targets, pos, rot = {use: T}, {use: pe}, {use: re}
        for ht in self.holding:
            targets[ht.hand] = ht.T_world_grasp
            pos[ht.hand] = r.position_errors[ht.hand]
            rot[ht.hand] = r.rotation_errors[ht.hand]
        self.plan.keys.append(
            KeyPosture(
                label,
                t + self.t_shift,
                q_full,
                targets,
                pos,
                rot,
                r.com_margin,
                min(clear.distance, object_clearance),
                T_obj,
            )
        )
        return r.q

    def hold_phases(
        self,
        q: np.ndarray,
        target: HandTarget,
        approach: np.ndarray,
        pregrasp: float,
        T_hanging: np.ndarray,
    ) -> np.ndarray:
        """The other hand reaches and grasps the held object; the task hand keeps hanging.

        Args:
            q: (nq,) reduced start configuration.
            target: the other hand's grasp target on the held object.
            approach: (3,) its approach direction, world frame.
            pregrasp: the pre-grasp distance [m].
            T_hanging: (4, 4) where the task hand's grasp frame hangs.

        Returns:
            The reduced configuration with the held object grasped.
        """
        rm, st = self.rm, self.settings
        T = target.T_world_grasp
        pre = moved_along(T, -approach, pregrasp)
        keep = HandTarget(self.hand, T_hanging, soft=True)
        gripper = self.other_gripper

        def attempt(label: str, goal: np.ndarray, closed: bool, start: np.ndarray, avoid: bool):
            r = self._solve(start, [HandTarget(target.hand, goal, target.free_axis), keep], avoid)
            pe = r.position_errors[target.hand]
            if not r.converged:
                raise PlanningError(
                    f"key posture {label} cannot be reached: the {target.hand} hand stops "
                    f"{pe * 100:.1f} cm from the held object's handle",
                    keyframe=label,
                    reason="out of reach",
                    residual=pe,
                    hint="stand closer to both objects, or hold the other one with the other hand",
                )
            check_balance(label, r.com_margin, st)
            ov = {gripper.joint: gripper.closed if closed else gripper.open} if gripper else {}
            q_full = rm.full_configuration(r.q, ov)
            clear = self.checker.clearance(q_full)
            if clear.distance <= 0:
                raise PlanningError(
                    f"key posture {label} collides: {clear.robot_part} and {clear.obstacle}"
                    + (" (the robot touches itself)" if clear.self_collision else ""),
                    keyframe=label,
                    reason="collision",
                    residual=pe,
                    hint="choose another spot",
                )
            return r, pe, q_full, clear

        for label, t, goal, closed in (
            ("hold:pregrasp", 1.0, pre, False),
            ("hold:grasp", 2.0, T, False),
            ("hold:close", 2.5, T, True),
        ):
            r, pe, q_full, clear = self._retried(
                q,
                lambda start, avoid, label=label, goal=goal, closed=closed: attempt(
                    label, goal, closed, start, avoid
                ),
            )
            self.plan.keys.append(
                KeyPosture(
                    label,
                    t,
                    q_full,
                    {target.hand: goal},
                    {target.hand: pe},
                    {target.hand: r.rotation_errors[target.hand]},
                    r.com_margin,
                    clear.distance,
                )
            )
            q = r.q
        return q


def foot_poses(rm: RobotModel, q: np.ndarray) -> list[np.ndarray]:
    """(4, 4) world pose of each foot frame of the profile at the reduced configuration ``q``."""
    import pinocchio as pin

    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, q)
    return [data.oMf[rm.model.getFrameId(f.frame)].homogeneous for f in rm.robot.profile.feet]


__all__ = ["KeySolver", "foot_poses"]
