"""A plan as it is built: key targets solved in order, the stance, the carried object's pose.

:class:`PlanBuilder` is the planner's working state for one attempt (one
choice of handles): the configuration reached so far, the clock, the stance,
where the manipulated object is and where it rests.  It solves the
:class:`~kbtool.planning.phases.KeyTarget` values the phase functions produce
with the (unchanging) :class:`~kbtool.planning.key_solver.KeySolver`, and
walks between spots by making a new :class:`~kbtool.planning.stance.Stance`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.spots import nearest_spot
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.ik import grasp_frames
from kbtool.planning.key_solver import KeySolver
from kbtool.planning.leg_model import with_legs_of
from kbtool.planning.phases import KeyTarget, PhaseTiming, TaskHands, arrival_keys, lift_key
from kbtool.planning.plan_types import DenseSegment, KeyPosture, Plan, PlannedStep
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import Stance
from kbtool.planning.stepping import walk_steps
from kbtool.planning.transport import (
    Destination,
    backed_off,
    check_walk_samples,
    walk_transform,
)
from kbtool.planning.zmp import ZMP_MARGIN


def walk_legs(
    a: tuple[float, float, float],
    b: tuple[float, float, float],
    back_a: tuple[float, float, float],
    back_b: tuple[float, float, float],
    face_the_way: bool = True,
) -> list[tuple[str, tuple[float, float, float]]]:
    """The legs of a walk from spot ``a`` to ``b`` (floor poses ``(x, y, yaw)``): name, end.

    Step back from ``a`` to ``back_a``; turn to face the way to ``back_b``
    (when that is more than a step's length away, so the robot walks forward
    rather than sideways), walk there and turn to ``b``'s heading; step in.
    With ``face_the_way`` False the robot turns to ``b``'s heading at once and
    walks sideways if it must (where turning would touch the furniture).
    """
    dx, dy = back_b[0] - back_a[0], back_b[1] - back_a[1]
    far = np.hypot(dx, dy) > STEP_ASIDE
    heading = float(np.arctan2(dy, dx)) if far and face_the_way else b[2]
    legs: list[tuple[str, tuple[float, float, float]]] = [("step_back", back_a)]
    if abs(np.sin((heading - a[2]) / 2)) > 1e-6:
        legs.append(("turn", (back_a[0], back_a[1], heading)))
    legs.append(("walk", (back_b[0], back_b[1], heading)))
    if abs(np.sin((b[2] - heading) / 2)) > 1e-6:
        legs.append(("turn_back", back_b))
    legs.append(("step_in", b))
    return legs


def choose_spot(kb: KnowledgeBase, T_obj: np.ndarray) -> str:
    """The spot nearest to an object pose (4, 4), facing it."""
    return nearest_spot(kb, T_obj[:3, 3])


#: A walk whose soles stray further than this from their footsteps is refused [m].
SOLE_TOLERANCE = 5e-4

#: Walks longer than this are walked facing the way, not sideways [m].
STEP_ASIDE = 0.3

#: Before a walk that cannot keep the soles, the carried object is drawn in towards the
#: base by these horizontal distances, one after the other [m].
TUCK_DISTANCES = (0.1, 0.2)

#: A tucked object stays at least this far from the base's vertical axis [m].
TUCK_KEEP = 0.15


def tucked(T_obj: np.ndarray, base_xy: np.ndarray, distance: float) -> np.ndarray:
    """(4, 4) the object pose ``T_obj`` moved ``distance`` [m] horizontally towards ``base_xy``.

    It is moved no nearer than :data:`TUCK_KEEP` to the base's vertical axis
    (``base_xy`` (2,) [m], world frame); its orientation and height are kept.
    """
    towards = np.asarray(base_xy, dtype=float) - T_obj[:2, 3]
    gap = float(np.linalg.norm(towards))
    step = min(distance, max(gap - TUCK_KEEP, 0.0))
    T = T_obj.copy()
    if gap > 0.0:
        T[:2, 3] += towards / gap * step
    return T


@dataclass
class PlanBuilder:
    """The state of one plan attempt.

    Attributes:
        solver: solves and checks each key posture.
        plan: the plan the key postures are appended to.
        stance: where the robot stands now.
        q: (nq,) reduced configuration reached so far.
        t: time of the last key posture [s].
        T_obj: (4, 4) where the manipulated object is now, world frame.
        resting: (4, 4) poses where it rests on a surface (touching it is fine).
        timing: phase durations.
        on_key: called with each key posture once it is solved (progress), or None.
    """

    solver: KeySolver
    plan: Plan
    stance: Stance
    q: np.ndarray
    t: float
    T_obj: np.ndarray
    resting: list[np.ndarray] = field(default_factory=list)
    timing: PhaseTiming = field(default_factory=PhaseTiming)
    on_key: Callable[[KeyPosture], None] | None = None

    def run(self, targets: Iterable[KeyTarget], seed: np.ndarray | None = None) -> None:
        """Solve each target from the last posture, in order, and append it to the plan.

        ``seed`` (nq,) is where the first target's IK starts instead (default: the last posture).
        """
        for target in targets:
            start = self.q if seed is None else seed
            seed = None
            key, self.q = self.solver.solve_key(target, start, self.stance)
            self.plan.keys.append(key)
            if self.on_key is not None:
                self.on_key(key)
            self.t = target.t
            if target.T_obj is not None:
                self.T_obj = target.T_obj

    def carry_to(
        self,
        kb: KnowledgeBase,
        hands: TaskHands,
        T_obj_handle: np.ndarray,
        dest: Destination,
        label: str,
        put_down: bool,
    ) -> None:
        """Carry the object to ``dest``: lift, walk if needed, then set it there.

        Raises:
            UsageError: a walk while the other hand holds something in place.
            PlanningError: a key posture or the walk fails its checks.
        """
        self.run([lift_key(self.timing, self.t, hands, T_obj_handle, self.T_obj, label)])
        target_spot = dest.spot or choose_spot(kb, dest.T_world_object)
        if target_spot != self.stance.spot:
            if hands.holding:
                raise UsageError(
                    f"cannot walk from '{self.stance.spot}' to '{target_spot}' while the other "
                    "hand holds an object where it stands",
                    hint="put the held object down first (a step of its own), or place "
                    "within reach of the spot",
                )
            self._walk_tucked(kb, hands, T_obj_handle, label, target_spot)
        T = dest.T_world_object
        if put_down:
            self.resting.append(T)  # set down on its surface: touching it is fine
        self.run(arrival_keys(self.timing, self.t, hands, T_obj_handle, T, label, put_down))

    def walk_to(
        self,
        kb: KnowledgeBase,
        hands: TaskHands,
        T_obj_handle: np.ndarray,
        label: str,
        target_spot: str,
    ) -> None:
        """Walk from the stance's spot to ``target_spot`` in footsteps (the hand's object with it).

        Step back from the furniture, turn, walk straight, step in; where
        turning touches something, sideways.  ``T_obj_handle`` (4, 4) is the
        handle in the object's frame (identity when nothing is carried).

        Raises:
            PlanningError: the walk fails its checks.
        """
        a, b = kb.spot(self.stance.spot), kb.spot(target_spot)
        back_a, back_b = backed_off(a), backed_off(b)
        saved = self.snapshot()
        try:  # facing the way
            self._walk_legs(hands, T_obj_handle, label, a, walk_legs(a, b, back_a, back_b))
        except PlanningError as e:
            if e.reason != "collision":
                raise
            self.restore(saved)  # turning touches something: walk sideways
            sideways = walk_legs(a, b, back_a, back_b, face_the_way=False)
            self._walk_legs(hands, T_obj_handle, label, a, sideways)
        self.stance = Stance(target_spot, self.stance.q, self.stance.feet, self.stance.idle)

    def _walk_tucked(
        self,
        kb: KnowledgeBase,
        hands: TaskHands,
        T_obj_handle: np.ndarray,
        label: str,
        target_spot: str,
    ) -> None:
        """Walk to ``target_spot`` with the object as lifted, else drawn in towards the body.

        An object held out at arm's length moves the CoM so far forward that the
        legs reach their limits while the CoM sways over one foot (a foot strays:
        ``balance``).  Then the object is first drawn in horizontally towards the
        base by each of :data:`TUCK_DISTANCES` in turn (a checked key posture,
        ``label:tuck``, its IK started with the legs of the stance's posture, as
        the reach may have left them at their limits) and the walk is tried again.

        Raises:
            PlanningError: the first walk's error, when no tucked walk works either.
        """
        saved = self.snapshot()
        try:
            self.walk_to(kb, hands, T_obj_handle, label, target_spot)
            return
        except PlanningError as e:
            if e.reason != "balance":
                raise
            first = e
        for distance in TUCK_DISTANCES:
            self.restore(saved)
            T = tucked(self.T_obj, self.q[:2], distance)
            key = hands.key(
                f"{label}:tuck", self.t + self.timing.lift, T @ T_obj_handle, True, T, False
            )
            try:  # the legs solved afresh from the stance's: the reach may have left them at limits
                self.run([key], seed=with_legs_of(self.solver.rm, self.q, self.stance.q))
                self.walk_to(kb, hands, T_obj_handle, label, target_spot)
                return
            except PlanningError:
                continue
        self.restore(saved)
        raise first

    def _walk_legs(
        self,
        hands: TaskHands,
        T_obj_handle: np.ndarray,
        label: str,
        start: tuple[float, float, float],
        legs: list[tuple[str, tuple[float, float, float]]],
    ) -> None:
        here = start
        for name, there in legs:
            self._walk(hands, T_obj_handle, f"{label}:{name}", here, there)
            here = there

    def snapshot(self) -> tuple:
        """What solving more key postures changes, to undo an attempt that fails."""
        p = self.plan
        return (
            len(p.keys),
            len(p.dense),
            len(p.footsteps),
            self.stance,
            self.q,
            self.t,
            self.T_obj,
            list(self.resting),
        )

    def restore(self, saved: tuple) -> None:
        """Go back to a :meth:`snapshot`."""
        n_keys, n_dense, n_steps, self.stance, self.q, self.t, self.T_obj, resting = saved
        self.resting = list(resting)
        del self.plan.keys[n_keys:], self.plan.dense[n_dense:], self.plan.footsteps[n_steps:]

    def _walk(
        self,
        hands: TaskHands,
        T_obj_handle: np.ndarray,
        label: str,
        start: tuple[float, float, float],
        end: tuple[float, float, float],
    ) -> None:
        """Step from one floor pose to another, the object carried in the hand.

        The walk is a footstep sequence solved sample by sample
        (:func:`~kbtool.planning.stepping.walk_steps`); every sample is
        checked for collisions, the carried object too, and the walk ends in
        a checked key posture.
        """
        solver = self.solver
        rm = solver.rm
        walk = walk_steps(rm, self.q, list(self.stance.feet), start, end, solver.settings)
        if walk.sole_error > SOLE_TOLERANCE:
            raise PlanningError(
                f"the walk {label} cannot keep the soles on their footsteps: a foot strays "
                f"{walk.sole_error * 1000:.1f} mm",
                keyframe=label,
                reason="balance",
                residual=walk.sole_error,
                hint="shorten the steps (walking.step_length, step_width, step_turn in the "
                "robot profile) or carry the object closer to the body",
            )
        worst = int(np.argmin(walk.com_margins))
        if walk.com_margins[worst] < ZMP_MARGIN:
            raise PlanningError(
                f"the walk {label} cannot keep the centre of mass over its feet: at "
                f"{walk.times[worst]:.2f} s into it, it is {walk.com_margins[worst] * 100:.1f} cm "
                f"inside the support polygon ({ZMP_MARGIN * 100:.0f} cm required)",
                keyframe=label,
                reason="balance",
                residual=float(ZMP_MARGIN - walk.com_margins[worst]),
                hint="carry the object closer to the body, or give the profile's feet "
                "their real sole size (feet[].size)",
            )
        q_prev = self.plan.keys[-1].q
        qs = np.array([_keep_locked(rm, q, q_prev) for q in walk.qs])
        carried = solver.carried
        T_objs = None
        if carried is not None:
            T_inv = np.linalg.inv(T_obj_handle)
            T_objs = [grasp_frames(rm, q)[hands.use] @ T_inv for q in walk.qs]
        clearance = check_walk_samples(
            solver.checker,
            qs,
            label,
            (carried.name, carried.mesh) if carried else None,
            T_objs,
        )
        M = walk_transform(start, end)
        self.stance = self.stance.moved(M)  # the feet land where the stance carried by M has them
        t0, t = self.t, self.t + walk.duration
        # the walk's last sample is its key posture: the hand (and object) are where it took them
        T_hand = grasp_frames(rm, walk.qs[-1])[hands.use]
        self.T_obj = T_hand @ np.linalg.inv(T_obj_handle)
        self.plan.keys.append(
            KeyPosture(
                label,
                t,
                qs[-1],
                {hands.use: T_hand},
                {hands.use: 0.0},
                {hands.use: 0.0},
                float(walk.com_margins[-1]),
                clearance,
                self.T_obj,
            )
        )
        self.q, self.t = walk.qs[-1], t
        self.plan.dense.append(DenseSegment(t0 + walk.times, qs, walk.com_margins))
        names = [f.name for f in rm.robot.profile.feet]
        for st in walk.steps:
            self.plan.footsteps.append(
                PlannedStep(
                    label, names[st.step.foot], st.step.T_world_foot, t0 + st.t_lift, t0 + st.t_land
                )
            )


def _keep_locked(rm: RobotModel, q: np.ndarray, q_full_ref: np.ndarray) -> np.ndarray:
    """(nq_full,) the full configuration of ``q`` (nq,), locked joints as in ``q_full_ref``."""
    out = rm.full_configuration(q)
    for name in rm.locked:
        i = rm.full.joints[rm.full.getJointId(name)].idx_q
        out[i] = q_full_ref[i]
    return out
