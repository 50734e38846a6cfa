"""A plan as it is built: key targets solved in order, the stance, the carried object's pose.

:class:`PlanBuilder` is the planner's working state for one attempt (one
choice of handles): the configuration reached so far, the clock, the stance,
where the manipulated object is and where it rests.  It solves the
:class:`~kbtool.planning.phases.KeyTarget` values the phase functions produce
with the (unchanging) :class:`~kbtool.planning.key_solver.KeySolver`, and
walks between spots by making a new :class:`~kbtool.planning.stance.Stance`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.spots import nearest_spot
from kbtool.planning.key_solver import KeySolver
from kbtool.planning.phases import KeyTarget, PhaseTiming, TaskHands, arrival_keys, lift_key
from kbtool.planning.plan_types import Plan
from kbtool.planning.stance import Stance
from kbtool.planning.transport import (
    Destination,
    backed_off,
    check_walk,
    moved_configuration,
    walk_duration,
    walk_transform,
)


def choose_spot(kb: KnowledgeBase, T_obj: np.ndarray) -> str:
    """The spot nearest to an object pose (4, 4), facing it."""
    return nearest_spot(kb, T_obj[:3, 3])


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
    """

    solver: KeySolver
    plan: Plan
    stance: Stance
    q: np.ndarray
    t: float
    T_obj: np.ndarray
    resting: list[np.ndarray] = field(default_factory=list)
    timing: PhaseTiming = field(default_factory=PhaseTiming)

    def run(self, targets: Iterable[KeyTarget]) -> None:
        """Solve each target from the last posture, in order, and append it to the plan."""
        for target in targets:
            key, self.q = self.solver.solve_key(target, self.q, self.stance)
            self.plan.keys.append(key)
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
            a, b = kb.spot(self.stance.spot), kb.spot(target_spot)
            # step back from the furniture, turn, walk straight, step in: rigid moves
            back_a, back_b = backed_off(a), backed_off(b)
            legs = [("step_back", back_a)]
            if abs(np.sin((b[2] - a[2]) / 2)) > 1e-6:
                legs.append(("turn", (back_a[0], back_a[1], b[2])))
            legs += [("walk", back_b), ("step_in", b)]
            here = a
            for name, there in legs:
                self._walk(hands, T_obj_handle, f"{label}:{name}", here, there)
                here = there
            self.stance = Stance(target_spot, self.stance.q, self.stance.feet, self.stance.idle)
        T = dest.T_world_object
        if put_down:
            self.resting.append(T)  # set down on its surface: touching it is fine
        self.run(arrival_keys(self.timing, self.t, hands, T_obj_handle, T, label, put_down))

    def _walk(
        self,
        hands: TaskHands,
        T_obj_handle: np.ndarray,
        label: str,
        start: tuple[float, float, float],
        end: tuple[float, float, float],
    ) -> None:
        """Move the whole posture and the object rigidly from one floor pose to another."""
        solver = self.solver
        M = walk_transform(start, end)
        q_from = self.plan.keys[-1].q
        carried = solver.carried
        check_walk(
            solver.rm,
            solver.checker,
            q_from,
            moved_configuration(q_from, M),
            label,
            (carried.name, carried.mesh, self.T_obj) if carried else None,
        )
        self.stance = self.stance.moved(M)
        self.q = moved_configuration(self.q, M)
        T = M @ self.T_obj
        t = self.t + walk_duration(start, end)
        self.run([hands.key(label, t, T @ T_obj_handle, True, T, False)])


__all__ = ["PlanBuilder", "choose_spot"]
