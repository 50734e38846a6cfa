"""``plan``: whole-body manipulation from knowledge.

"A robot standing at a spot controls its whole-body joint angles while holding
the target object" (Okada et al. 2007): the planner turns the key frames of an
object's manipulate frame into hand targets, ``T_world_obj(t) T_obj_handle``,
and solves one whole-body posture per key frame with the IK of
:mod:`kbtool.planning.ik`.  Every key posture is checked by forward kinematics.

The phases: stand at a spot; reach the pre-grasp and the grasp; close the
gripper; optionally lift the object and carry it somewhere (walking to another
spot if needed, see :mod:`kbtool.planning.transport`); follow the motion's key
frames; optionally carry the object to where it is put down; release; retreat.
With a held object, the other hand grasps it first and lets go last.

The phases are data (:mod:`kbtool.planning.phases`, timed by a
:class:`~kbtool.planning.phases.PhaseTiming`); each key target is solved and
checked by :meth:`~kbtool.planning.key_solver.KeySolver.solve_key`, which owns
the retry policy.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextlib import suppress
from dataclasses import dataclass, field, replace

import numpy as np

from kbtool.errors import LookupKbError, UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.object import Handle
from kbtool.knowledge.spots import facing_spots
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.grip import Grip, grip, reached_angle, turned_grip, turned_over
from kbtool.planning.hand_fit import GraspFit, fit_free_grasp, links_beside
from kbtool.planning.hold import Hold, grasp_and_hold
from kbtool.planning.ik import HandTarget, IkSettings, grasp_frames
from kbtool.planning.key_solver import CarriedObject, KeySolver
from kbtool.planning.motion_choice import find_motion, handle_of, task_hand
from kbtool.planning.phases import PhaseTiming, TaskHands, hold_keys
from kbtool.planning.plan_attempts import TURNED, failed_elsewhere, held_grips
from kbtool.planning.plan_builder import PlanBuilder, choose_spot
from kbtool.planning.plan_goal import PlanGoal, resolve_goal
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.played_contacts import held_spans, repair_played_contacts
from kbtool.planning.retiming import retime_plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import (
    Stance,
    spots_to_try,
    stance_at,
    stand_configuration,
    stand_key,
)
from kbtool.planning.timing import retimed
from kbtool.planning.trajectory import BETWEEN, RATE, dense_trajectory

#: Segments are slowed so no joint exceeds this fraction of its velocity limit.
RETIME_SPEED = 0.9

#: A recognised object's perception margin is this many position stds (the filter's
#: spread of 4-7 mm covers the kitchen sample's 1.5-5.4 mm errors; 3 would not let the
#: hands open round the bottle).
PERCEPTION_SIGMAS = 1.0

#: Without a given spot, the plan is tried from this many spots facing the object,
#: nearest first: a long-armed robot folds its arm in front of its body where it
#: stands a step back from a counter (Talos's pour, 30 and 37 cm from the bar counter).
SPOT_TRIES = 2

#: The approach is chosen this far above the hand's hanging grasp frame, as a shoulder [m].
SHOULDER_RISE = 0.3


def plan(
    kb: KnowledgeBase,
    rm: RobotModel,
    request: PlanRequest,
    *,
    articulation: Mapping[str, Mapping[str, float]] | None = None,
    uncertainty: Mapping[str, float] | None = None,
    rate: float = RATE,
    on_key: Callable[[KeyPosture], None] | None = None,
    settings: IkSettings | None = None,
    timing: PhaseTiming | None = None,
) -> Plan:
    """Plan stand, reach, grasp, [carry,] manipulate, [put down,] release and retreat.

    What to plan is ``request`` (:class:`~kbtool.planning.plan_request.PlanRequest`),
    on the poses ``kb`` holds; the keywords are the world the plan starts in and
    how it is computed.  Recognition (``request.images``) is not done here: the
    caller recognises first and passes the knowledge base with the recognised
    poses (see :func:`kbtool.tasks.plan.plan`).  The request is resolved into a
    :class:`~kbtool.planning.plan_goal.PlanGoal` (:func:`resolve_goal`).

    With ``request.hold`` the other hand grasps that instance where it stands,
    keeps it there for the whole plan and lets go of it at the end.  With
    ``request.bring`` the motion's key frames are relative to where the object
    is brought.  With a target (``request.target``, or the motion's default) the
    object is lifted and carried to it, the key frames in its frame are
    followed, and the object is put back where it was (unless
    ``request.place`` says otherwise).

    Args:
        kb: the knowledge base (object poses as they are now).
        rm: the robot model.
        request: what to plan (without a ``spot``, the nearest spot facing the
            object is tried first, then the next nearest where no handle plans from
            it, see :data:`SPOT_TRIES`).  When nothing plans, the attempts that failed
            only between two key postures are made again, the hands on their other
            paths (:mod:`kbtool.planning.hand_paths`).
        articulation: instance -> its joint values now, for articulated objects
            a previous motion moved (default: their configurations).
        uncertainty: instance -> the position std of its recognised pose [m]
            (the particle filter's spread).  The hands open and clear it, and a
            carried object clears everything, by :data:`PERCEPTION_SIGMAS` times
            it more (its perception margin, in ``plan.perception_margins``).
        rate: samples per second of the plan's dense trajectory [Hz]
            (:mod:`kbtool.planning.trajectory`).
        on_key: called with each key posture as it is solved (progress).
        settings: IK solver settings; their ``com_margin`` is the request's
            (another one is a usage error).
        timing: phase durations [s] (default :class:`~kbtool.planning.phases.PhaseTiming`).

    Raises:
        LookupKbError: unknown instance, motion, handle or spot.
        UsageError: a walk while the other hand holds something in place, a
            target for a motion without one (or none for a motion that needs one),
            or ``settings`` with a CoM margin other than the request's.
        PlanningError: a key posture cannot be reached, or a trajectory sample
            between two is refused; names it and the reason.
    """
    goal = resolve_goal(kb, request, articulation)
    entry = kb.instance(goal.instance)
    k = entry.knowledge
    names = [h.name for h in k.handles]
    if goal.motion is not None:
        names = find_motion(entry, goal.motion).handles or names
    if not names:
        raise LookupKbError(f"'{k.name}' has no handle to hold", path=entry.path, key="handles")
    hold = goal.hold
    held: list[str | None] = [None]
    if hold is not None:
        h_entry = kb.instance(hold)
        held = [h.name for h in h_entry.knowledge.handles]
        if not held:
            raise LookupKbError(f"'{hold}' has no handle to hold", path=h_entry.path, key="handles")
        if len(rm.robot.profile.hands) < 2:
            raise LookupKbError(
                f"robot '{rm.robot.profile.name}' has one hand: it cannot hold '{hold}' too",
                path=rm.robot.path,
                key="hands",
            )
    ignore = {goal.instance} | ({hold} if hold else set())
    checker = CollisionChecker(rm, kb, ignore, articulation)
    if settings is not None and settings.com_margin not in (
        IkSettings.com_margin,
        request.com_margin,
    ):
        raise UsageError(
            "the CoM margin is the request's: give it as PlanRequest(com_margin=...)",
            key="settings.com_margin",
            hint=f"the request asks for {request.com_margin} m",
        )
    st = replace(settings or IkSettings(), com_margin=request.com_margin)
    tm = timing or PhaseTiming()
    failures: list[tuple[str, str, PlanningError]] = []
    margins = {n: PERCEPTION_SIGMAS * s for n, s in (uncertainty or {}).items()}
    tools = _Tools(checker, st, tm, rate, articulation, margins, on_key)
    spots = [goal.spot] if goal.spot is not None else facing_spots(kb, entry.T_world_object[:3, 3])
    tried: list[str] = []
    between: list[tuple[PlanGoal, tuple[str, str | None], bool, bool]] = []
    # the nearest spot first, then the next facing the object, then (no spot given)
    # the nearest stepped in as far as the robot's body allows: a short reach; and
    # all of it again with the hand turned over on a free axis (thumb down)
    order = spots_to_try(rm, kb, checker, spots[:SPOT_TRIES], goal.spot is None)
    for turned in (False, True):
        # turned over, the spots of the first pass again (the stepped-in one not re-measured)
        for at in list(dict.fromkeys(tried)) if turned else order:
            tried.append(at)
            at_goal = replace(goal, request=goal.request.updated(spot=at))
            for name in names:  # the handles in the knowledge's order: the first that works
                if turned and turned_over(handle_of(entry, name)) is None:
                    continue
                for held_name, far in held_grips(held):
                    try:
                        return _plan_once(kb, rm, at_goal, (name, held_name), tools, far, turned)
                    except PlanningError as e:
                        what = name if held_name is None else f"{name} + {held_name}"
                        what += (" (far side)" if far else "") + (TURNED if turned else "")
                        failures.append((at, what, e))
                        if BETWEEN in (e.keyframe or ""):  # its key postures held, not the path
                            between.append((at_goal, (name, held_name), far, turned))
    wider = replace(tools, other_paths=True)  # those again, the hands on other paths
    for at_goal, chosen, far, turned in between:
        with suppress(PlanningError):
            return _plan_once(kb, rm, at_goal, chosen, wider, far, turned)
    first = failures[0][2]
    first.hint = first.hint + "".join(
        failed_elsewhere(failures, at, i == 0) for i, at in enumerate(dict.fromkeys(tried))
    )
    raise first


@dataclass(frozen=True)
class _Tools:
    """What every attempt of one plan shares."""

    checker: CollisionChecker
    settings: IkSettings
    timing: PhaseTiming
    rate: float
    configurations: Mapping[str, Mapping[str, float]] | None = None
    margins: Mapping[str, float] = field(default_factory=dict)
    on_key: Callable[[KeyPosture], None] | None = None
    #: the dense trajectory tries the hands' other paths (:mod:`kbtool.planning.hand_paths`)
    other_paths: bool = False


def _plan_once(
    kb: KnowledgeBase,
    rm: RobotModel,
    goal: PlanGoal,
    handles: tuple[str, str | None],
    tools: _Tools,
    far_side: bool = False,
    turned: bool = False,
) -> Plan:
    """:func:`plan` with the object's (and the held object's) handle chosen.

    With ``far_side`` the held object is taken on its far side from the task
    object (see :func:`~kbtool.planning.plan_attempts.held_grips`); with
    ``turned`` the task hand holds its handle turned over
    (:func:`~kbtool.planning.grip.turned_over`).
    """
    entry = kb.instance(goal.instance)
    T_obj0 = entry.T_world_object
    spot_name = goal.spot or choose_spot(kb, T_obj0)
    bare = stance_at(rm, spot_name, kb.spot(spot_name))
    frames = grasp_frames(rm, bare.q)
    handle = handle_of(entry, handles[0])
    handle = (turned_over(handle) or handle) if turned else handle
    use = task_hand(rm, goal, handle, bare, T_obj0)
    up = np.array([0.0, 0.0, SHOULDER_RISE])
    g = grip(kb, goal.instance, handle, T_obj0, frames[use][:3, 3] + up, goal.joints)
    hand_names = [h.name for h in rm.robot.profile.hands]
    other = next((n for n in hand_names if n != use), None)
    geom = kb.geometry(goal.instance, dict(goal.joints) if goal.joints else None)
    link_mesh = geom.links[handle.link].copy().apply_transform(geom.link_poses[handle.link])
    margin = tools.margins.get(goal.instance, 0.0)
    what = f"{goal.instance} '{handle.name}'"
    fit, g = fit_free_grasp(
        rm,
        use,
        geom.mesh,
        T_obj0,
        g,
        what,
        link_mesh,
        margin,
        friction=entry.knowledge.friction,
        beside=links_beside(geom, handle.link),
    )
    fits = {use: fit}
    held_grip0: Grip | None = None
    if goal.hold is not None and handles[1] is not None and other is not None:
        h_entry = kb.instance(goal.hold)
        held_grip0 = grip(
            kb,
            goal.hold,
            handle_of(h_entry, handles[1]),
            h_entry.T_world_object,
            frames[other][:3, 3] + up,
            far_from=g.T_grasp[:3, 3] if far_side else None,
        )
        fits[other], held_grip0 = fit_free_grasp(
            rm,
            other,
            kb.geometry(goal.hold).mesh,
            h_entry.T_world_object,
            held_grip0,
            f"{goal.hold} '{handles[1]}'",
            margin=tools.margins.get(goal.hold, 0.0),
            friction=h_entry.knowledge.friction,
        )
    # every object is an obstacle: the held one to all but the hand that holds it,
    # an articulated one but for the link the hand moves (the movable object the
    # hand carries is checked as it moves, and its grasp is fitted to it)
    movable = entry.mobility == "movable"
    checker = CollisionChecker(
        rm,
        kb,
        {goal.instance} if movable else set(),
        tools.configurations,
        attached={goal.hold: other} if goal.hold is not None and other is not None else {},
        skip_links={} if movable else {goal.instance: {handle.link}},
        margins=tools.margins,
    )
    tools = replace(tools, checker=checker)
    with rm.grasp_shift({hand: fit.shift for hand, fit in fits.items()}):
        return _plan_fitted(
            kb, rm, goal, tools, _Setup(spot_name, bare, frames, handle, use, g, held_grip0, fits)
        )


@dataclass(frozen=True)
class _Setup:
    """What :func:`_plan_once` chose before the grasps are fitted."""

    spot_name: str
    bare: Stance
    frames: dict[str, np.ndarray]
    handle: Handle
    use: str
    g: Grip
    held_grip: Grip | None
    fits: dict[str, GraspFit]


def _plan_fitted(
    kb: KnowledgeBase, rm: RobotModel, goal: PlanGoal, tools: _Tools, su: _Setup
) -> Plan:
    """:func:`_plan_once` with the grasps fitted and the grasp frames shifted to them."""
    spot_name, bare, frames, handle, use, g = (
        su.spot_name,
        su.bare,
        su.frames,
        su.handle,
        su.use,
        su.g,
    )
    entry = kb.instance(goal.instance)
    T_obj0 = entry.T_world_object
    up = np.array([0.0, 0.0, SHOULDER_RISE])
    hand_names = [h.name for h in rm.robot.profile.hands]
    other = next((n for n in hand_names if n != use), None)
    idle = (
        ()
        if goal.hold
        else tuple(HandTarget(n, frames[n], soft=True) for n in hand_names if n != use)
    )
    stance = Stance(spot_name, bare.q, bare.feet, idle)
    result = Plan(
        rm.robot.profile.name,
        goal.instance,
        goal.motion or "place",
        use,
        spot_name,
        [rm.full.names[j] for j in range(2, rm.full.njoints)],
        free_axis=g.free_axis,
        end_spot=spot_name,
        held=goal.hold,
        handle=handle.name,
        target=goal.target,
        object_joints=dict(goal.joints),
        grasps={hand: fit.as_json() for hand, fit in su.fits.items()},
        perception_margins=dict(tools.margins),
    )
    solver = KeySolver(
        rm,
        tools.checker,
        tools.settings,
        f"'{goal.motion}'" if goal.motion else f"the carry of '{goal.instance}'",
        {
            h.name: h.gripper.model_copy(
                update={"closed": su.fits[h.name].close, "open": su.fits[h.name].open}
            )
            if h.name in su.fits
            else h.gripper
            for h in rm.robot.profile.hands
            if h.gripper is not None
        },
        CarriedObject(goal.instance, kb.geometry(goal.instance).mesh)
        if entry.mobility == "movable"
        else None,
    )
    result.keys.append(stand_key(rm, tools.checker, tools.settings, stance, T_obj0))
    b = PlanBuilder(
        solver, result, stance, stance.q.copy(), 0.0, T_obj0, [T_obj0], tools.timing, tools.on_key
    )
    hands = TaskHands(use, g.free_axis, other)
    held_grip: Grip | None = None
    if su.held_grip is not None and other is not None:
        held_grip = su.held_grip
        held_target = HandTarget(other, held_grip.T_grasp, held_grip.free_axis)
        result.held_free_axis, result.held_handle = held_grip.free_axis, held_grip.handle.name
        hanging = HandTarget(use, frames[use], soft=True)
        *reach, close = hold_keys(
            tools.timing,
            b.t,
            held_target,
            held_grip.approach,
            held_grip.handle.approach.pregrasp,
            hanging,
        )
        b.run(reach)
        # the hand closes where it reached the handle: the held object is rigid in it
        held_grip = turned_grip(held_grip, reached_angle(held_grip, grasp_frames(rm, b.q)[other]))
        held_target = HandTarget(other, held_grip.T_grasp)
        b.run([replace(close, hands=(held_target,))])
        hands = TaskHands(use, g.free_axis, other, (held_target,))
    motion = find_motion(entry, goal.motion) if goal.motion is not None else None
    shoulder = frames[use][:3, 3] + up
    grasp_and_hold(b, Hold(kb, goal, motion, T_obj0, shoulder, g.free_axis, held_grip), hands, g)
    keys_t, keys_q = np.array([k.t for k in result.keys]), np.array([k.q for k in result.keys])
    # slowed where a joint would pass its velocity limit (walks and footsteps with the keys)
    result.retime(retimed(rm, keys_t, keys_q, speed=RETIME_SPEED))
    result.trajectory = dense_trajectory(  # and stretched where its samples are too fast
        rm,
        result,
        tools.checker,
        tools.settings,
        tools.rate,
        solver.carried,
        RETIME_SPEED,
        other_paths=tools.other_paths,
    )
    retime_plan(rm, result, RETIME_SPEED)  # then timed for the ZMP and the accelerations
    # and where the rows as played touch between them, solved samples are bridged in
    held = (
        (
            CarriedObject(goal.hold, kb.geometry(goal.hold).mesh),
            kb.instances[goal.hold].T_world_object,
        )
        if goal.hold
        else None
    )
    spans = held_spans(rm, result, solver.carried, held)
    repair_played_contacts(rm, result, tools.checker, tools.settings, RETIME_SPEED, spans)
    return result


__all__ = [
    "Grip",
    "KeyPosture",
    "Plan",
    "PlanningError",
    "find_motion",
    "grip",
    "plan",
    "stand_configuration",
]
