"""One key posture at a time: solve the IK, check it, and say why it fails.

:class:`KeySolver` holds what stays the same over a plan (the robot, the
collision checker, the grippers, the carried object) and turns a
:class:`~kbtool.planning.phases.KeyTarget` into a checked
:class:`~kbtool.planning.plan_types.KeyPosture`, or a
:class:`~kbtool.planning.feasibility.PlanningError` naming the key posture
and the reason: out of reach, joint limit, balance or collision.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from kbtool.knowledge.schema.robot import Gripper
from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.collision_hints import profile_fix_hint
from kbtool.planning.feasibility import (
    BALANCE_BAND,
    PlanningError,
    at_joint_limit,
    beyond_arm,
    check_balance,
)
from kbtool.planning.ik import HandTarget, IkResult, IkSettings, solve
from kbtool.planning.phases import KeyTarget
from kbtool.planning.plan_types import KeyPosture
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import Stance

if TYPE_CHECKING:
    import trimesh

_HINTS = {
    "balance": "stand closer (--spot) or lower the required --com-margin",
    "joint limit": "choose another spot or hand, or soften the motion",
}


@dataclass(frozen=True)
class CarriedObject:
    """The manipulated object as the collision checks see it.

    Attributes:
        name: its instance name.
        mesh: its mesh in its object frame [m].
    """

    name: str
    mesh: trimesh.Trimesh


@dataclass(frozen=True)
class KeySolver:
    """Solves and checks the key postures of one plan; nothing in it changes during the plan.

    Attributes:
        rm: the robot model.
        checker: collision checker against the fixed objects (and the robot itself).
        settings: IK settings.
        what: how messages name the motion, e.g. ``'pour'``.
        grippers: hand -> its gripper, for the hands that have one.
        carried: the manipulated object (movable), checked against the fixed
            objects wherever it is off its resting poses; or None.
    """

    rm: RobotModel
    checker: CollisionChecker
    settings: IkSettings
    what: str
    grippers: Mapping[str, Gripper] = field(default_factory=dict)
    carried: CarriedObject | None = None

    @cached_property
    def _barrier(self) -> CollisionBarrier:
        return CollisionBarrier(self.rm, self.checker)

    def solve_key(
        self, target: KeyTarget, q0: np.ndarray, stance: Stance
    ) -> tuple[KeyPosture, np.ndarray]:
        """Solve, check and retry one key posture: the one place the retry policy lives.

        The feet are held at the stance's poses.  A posture that collides is
        solved again from ``q0`` with the collision-avoidance barrier
        (:mod:`kbtool.planning.barriers.collision_barrier`) when the settings
        allow it; a posture stuck at a joint limit is solved again from the
        stance's posture, without and with the barrier, unless the hand carries
        the object there: a posture solved afresh lands on another arm branch
        (Talos's cup wash turned ``arm_right_3`` by 4.5 rad between two key
        postures 4 cm apart), which no trajectory joins without a jump of the
        arm and the object in it, so the hold tries its next grasp angle
        instead.  A retry that would repeat an attempt already made (same start,
        same barrier) is skipped: the solve is deterministic.  The first error
        stands when every retry fails too.

        Args:
            target: what the posture must reach.
            q0: (nq,) reduced start configuration.
            stance: where the robot stands.

        Returns:
            The checked key posture and the reduced configuration reached (nq,).

        Raises:
            PlanningError: the target cannot be reached, or the posture falls
                over or collides (also when the carried object does).
        """
        object_clearance = self._check_carried(target)
        try:
            return self._attempt(target, q0, stance, False, object_clearance)
        except PlanningError as e:
            retries = []
            if e.reason == "collision" and self.settings.avoid_collisions:
                retries.append((q0, True))
            carrying = target.T_obj is not None and not target.resting
            if e.reason == "joint limit" and not carrying:  # stuck on the way from the last
                retries += [(stance.q, False), (stance.q, True)]
            tried = [(q0, False)]
            for start, avoid in retries:
                if any(a == avoid and np.array_equal(s, start) for s, a in tried):
                    continue  # the same solve again (the stance's posture was the start)
                tried.append((start, avoid))
                try:
                    return self._attempt(target, start, stance, avoid, object_clearance)
                except PlanningError:
                    continue
            raise

    def _check_carried(self, target: KeyTarget) -> float:
        """Refuse a key posture whose carried object (off its resting poses) hits an obstacle.

        Returns:
            The object's clearance [m] (inf when it rests or nothing is carried).
        """
        if self.carried is None or target.T_obj is None or target.resting:
            return float("inf")
        name = self.carried.name
        clear = self.checker.object_clearance(name, self.carried.mesh, target.T_obj)
        if clear.distance <= 0:
            where = "is inside" if clear.distance < 0 else "touches"
            raise PlanningError(
                f"key posture {target.label} of {self.what}: the carried {name} {where} "
                f"{clear.obstacle}",
                keyframe=target.label,
                reason="collision",
                residual=0.0,
                hint=f"change the motion or the destination so the {name} clears {clear.obstacle}",
            )
        return clear.distance

    def _attempt(
        self,
        target: KeyTarget,
        q0: np.ndarray,
        stance: Stance,
        avoid: bool,
        object_clearance: float,
    ) -> tuple[KeyPosture, np.ndarray]:
        """One attempt at :meth:`solve_key`, with or without collision avoidance."""
        rm, st, label = self.rm, self.settings, target.label
        lead = target.hands[0]
        barriers = [self._barrier] if avoid else None
        targets = [*target.hands, *target.soft, *stance.idle]
        r = solve(rm, q0, targets, st, list(stance.feet), barriers)
        pe, re = r.position_errors[lead.hand], r.rotation_errors[lead.hand]
        if not r.converged:
            reason = self._reason(r, lead)
            raise PlanningError(
                f"key posture {label} of {self.what} cannot be reached ({reason}): the "
                f"{lead.hand} hand stops {pe * 100:.1f} cm and {np.degrees(re):.1f} deg from "
                "its target",
                keyframe=label,
                reason=reason,
                residual=pe,
                hint=_HINTS.get(reason, "move the spot closer, or check the handle and the motion"),
            )
        check_balance(label, r.com_margin, st)
        ov = {}
        for hand, closed in target.grippers:
            g = self.grippers.get(hand)
            if g is not None:
                ov[g.joint] = g.closed if closed else g.open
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
                + (" and the robot's body, " if clear.self_collision else ", ")
                + profile_fix_hint(rm, clear.robot_part, clear.self_collision, clear.obstacle),
            )
        key = KeyPosture(
            label,
            target.t,
            q_full,
            {h.hand: h.T_world_grasp for h in target.hands},
            {h.hand: r.position_errors[h.hand] for h in target.hands},
            {h.hand: r.rotation_errors[h.hand] for h in target.hands},
            r.com_margin,
            min(clear.distance, object_clearance),
            target.T_obj,
        )
        return key, r.q

    def _reason(self, r: IkResult, lead: HandTarget) -> str:
        """Why a solve stopped short: beyond the arm, balance, a joint limit, or reach."""
        # beyond the arm's length it is reach; otherwise a CoM held at its margin
        # means balance stopped the hand, and a joint at its limit the limit
        T = lead.T_world_grasp
        if beyond_arm(self.rm, r.q, lead.hand, T, whole_body=True):
            return "out of reach"
        if r.infeasible or r.com_margin < self.settings.com_margin + BALANCE_BAND:
            return "balance"
        if beyond_arm(self.rm, r.q, lead.hand, T):
            return "out of reach"
        return "joint limit" if at_joint_limit(self.rm, r.q) else "out of reach"


__all__ = ["CarriedObject", "KeySolver"]
