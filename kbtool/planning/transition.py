"""The motion between two plans: from where one ends (``retreat``) to where the next starts.

A scenario's steps are planned one after the other; each ends at its
``retreat`` posture and the next starts at its ``stand`` posture.  The
transition joins them as a plan of its own: the standing segment from the
last posture to the reference posture where the robot stands, a stepped walk
when the next plan starts at another spot (:meth:`PlanBuilder.walk_to
<kbtool.planning.plan_builder.PlanBuilder.walk_to>`), and the standing segment
into the next plan's first posture.  Its samples are solved and checked as a
plan's are (:func:`~kbtool.planning.trajectory.dense_trajectory`: feet held,
CoM margin, collisions of the robot with itself and every object where the
previous steps left them) and retimed for the ZMP and the accelerations
(:func:`~kbtool.planning.retiming.retime_plan`), and checked between the rows as
they are played (:func:`~kbtool.planning.played_contacts.repair_played_contacts`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.ik import IkSettings
from kbtool.planning.key_solver import KeySolver
from kbtool.planning.phases import PhaseTiming, TaskHands
from kbtool.planning.plan_builder import PlanBuilder
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.played_contacts import repair_played_contacts
from kbtool.planning.retiming import retime_plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import stance_at
from kbtool.planning.timing import retimed
from kbtool.planning.trajectory import RATE, dense_trajectory

#: How long each standing segment of a transition takes at most, before retiming [s].
SEGMENT_TIME = 1.5

#: The transition moves its joints at most this fraction of their velocity limits.
SPEED = 0.9


def plan_transition(
    kb: KnowledgeBase,
    rm: RobotModel,
    ends: tuple[Plan, Plan],
    settings: IkSettings | None = None,
    rate: float = RATE,
    articulation: Mapping[str, Mapping[str, float]] | None = None,
) -> Plan:
    """The plan from the last posture of ``ends[0]`` to the first of ``ends[1]``.

    Args:
        kb: the knowledge base with the objects where the first plan left them.
        rm: the robot model.
        ends: the plan before and the plan after.
        settings: IK settings (the CoM margin).
        rate: samples per second of the trajectory [Hz].
        articulation: instance -> joint values, for articulated objects moved so far.

    Returns:
        A plan with motion ``transition``, its trajectory dense and retimed; its
        first and last samples are the two plans' postures.

    Raises:
        PlanningError: a sample collides or is off balance, or the walk fails.
    """
    before, after = ends
    st = settings or IkSettings()
    checker = CollisionChecker(rm, kb, set(), articulation)
    spot_from, spot_to = before.end_spot or before.spot, after.spot
    hand = rm.robot.profile.hands[0].name
    p = Plan(
        rm.robot.profile.name,
        before.instance,
        "transition",
        hand,
        spot_from,
        list(before.joint_names),
        end_spot=spot_to,
    )
    first, last = before.keys[-1], after.keys[0]
    p.keys.append(_still(first, "from:" + first.label, 0.0))
    t = SEGMENT_TIME
    if spot_to != spot_from:
        bare = stance_at(rm, spot_from, kb.spot(spot_from))
        q_stand = rm.full_configuration(bare.q)
        for name in rm.locked:  # the grippers as the plan left them
            i = rm.full.joints[rm.full.getJointId(name)].idx_q
            q_stand[i] = first.q[i]
        p.keys.append(KeyPosture("stand", t, q_stand, com_margin=first.com_margin))
        solver = KeySolver(rm, checker, st, "the transition")
        b = PlanBuilder(solver, p, bare, bare.q.copy(), t, np.eye(4), [], PhaseTiming())
        b.walk_to(kb, TaskHands(hand), np.eye(4), "walk", spot_to)
        t = b.t + SEGMENT_TIME
    p.keys.append(_still(last, "to:" + last.label, t))
    for k in p.keys:
        k.T_world_object = None  # nothing is carried
    keys_t, keys_q = np.array([k.t for k in p.keys]), np.array([k.q for k in p.keys])
    p.retime(retimed(rm, keys_t, keys_q, speed=SPEED))
    p.trajectory = dense_trajectory(rm, p, checker, st, rate, None, SPEED)
    retime_plan(rm, p, SPEED)
    repair_played_contacts(rm, p, checker, st, SPEED)  # and clear as played between rows
    return p


def _still(key: KeyPosture, label: str, t: float) -> KeyPosture:
    """A copy of a key posture at time ``t`` with no hand targets (nothing to reach)."""
    return replace(key, label=label, t=t, targets={}, position_error={}, rotation_error={})


__all__ = ["SEGMENT_TIME", "plan_transition"]
