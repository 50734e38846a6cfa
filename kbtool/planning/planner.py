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
"""

from __future__ import annotations

import numpy as np

from kbtool.errors import LookupKbError, UsageError
from kbtool.geometry.transforms import axis_rotation, make_transform, rpy_to_matrix
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.names import lookup_named
from kbtool.knowledge.schema.robot import HandProfile
from kbtool.knowledge.spots import nearest_spot
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.feasibility import PlanningError, check_balance
from kbtool.planning.ik import HandTarget, IkSettings, grasp_frames, solve
from kbtool.planning.key_solver import KeySolver, foot_poses
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.timing import retimed
from kbtool.planning.transport import (
    Destination,
    backed_off,
    check_walk,
    lifted,
    moved_along,
    moved_configuration,
    walk_duration,
    walk_transform,
)

#: Segments are slowed so no joint exceeds this fraction of its velocity limit.
RETIME_SPEED = 0.9


def _choose_spot(kb: KnowledgeBase, T_obj: np.ndarray) -> str:
    return nearest_spot(kb, T_obj[:3, 3])


def stand_configuration(rm: RobotModel, spot: tuple[float, float, float]) -> np.ndarray:
    """The reference posture with the feet's midpoint on the spot, facing its yaw."""
    import pinocchio as pin

    q = rm.q_ref.copy()
    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, q)
    mid = np.mean(
        [data.oMf[rm.model.getFrameId(f.frame)].translation for f in rm.robot.profile.feet], axis=0
    )
    offset = mid[:2] - q[:2]  # feet midpoint relative to the base, base yaw 0
    x, y, yaw = spot
    c, s = np.cos(yaw), np.sin(yaw)
    q[0] = x - (c * offset[0] - s * offset[1])
    q[1] = y - (s * offset[0] + c * offset[1])
    q[3:7] = [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
    return q


def _handle_frame(
    kb: KnowledgeBase,
    instance: str,
    handle,
    T_world_obj: np.ndarray,
    shoulder: np.ndarray,
) -> tuple[np.ndarray, np.ndarray | None]:
    geom = kb.geometry(instance)
    T = T_world_obj @ geom.link_poses[handle.link] @ handle.pose.matrix()
    c = handle.constraint
    if c.type == "rigid":
        return T, None
    # turn about the free axis so the approach points away from the shoulder
    axis = np.asarray(c.axis, dtype=float)
    approach = np.asarray(handle.approach.direction, dtype=float)
    want = T[:3, 3] - shoulder
    best, best_cos = T, -np.inf
    lo, hi = (-np.pi, np.pi) if c.type == "free_axis" else (c.min, c.max)

    for theta in np.linspace(lo, hi, 73):
        R = T[:3, :3] @ axis_rotation(axis, theta)
        d = R @ approach
        cos = d[:2] @ want[:2] / max(np.linalg.norm(d[:2]) * np.linalg.norm(want[:2]), 1e-9)
        if cos > best_cos:
            best, best_cos = make_transform(R, T[:3, 3]), cos
    return best, (axis if c.type == "free_axis" else None)


def plan(
    kb: KnowledgeBase,
    rm: RobotModel,
    instance: str,
    motion: str | None,
    spot: str | None = None,
    hand: str | None = None,
    settings: IkSettings | None = None,
    hold: str | None = None,
    bring: Destination | None = None,
    place: Destination | None = None,
) -> Plan:
    """Plan stand, reach, grasp, [carry,] manipulate, [put down,] release and retreat.

    Args:
        kb: the knowledge base (object poses as they are now).
        rm: the robot model.
        instance: the instance to manipulate.
        motion: one of its motions, or None to just carry it to ``place``.
        spot: where to stand first (default: the nearest spot facing the object).
        hand: ``left`` or ``right`` (default: the handle's, or the nearer).
        settings: IK settings.
        hold: an instance the other hand grasps where it stands, keeps there
            for the whole plan and lets go of at the end (the paper's cup held
            while pouring, then both put down).
        bring: carry the object here before the motion (its key frames are
            relative to this pose).
        place: put the object down here after the motion.

    Raises:
        LookupKbError: unknown instance, motion, handle or spot.
        UsageError: no motion and nowhere to put the object, or a walk while
            the other hand holds something in place.
        PlanningError: a key posture cannot be reached; names it and the reason.
    """
    entry = kb.instance(instance)
    k = entry.knowledge
    names = [h.name for h in k.handles]
    if motion is not None:
        names = _find_motion(entry, motion).handles or names
    elif place is None:
        raise UsageError("nothing to plan: give a motion, or a place to carry the object to")
    if not names:
        raise LookupKbError(f"'{k.name}' has no handle to hold", path=entry.path, key="handles")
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
    checker = CollisionChecker(rm, kb, ignore={instance} | ({hold} if hold else set()))
    failures: list[tuple[str, PlanningError]] = []
    for name in names:  # the handles in the knowledge's order: the first that works
        for held_name in held:
            try:
                return _plan_once(
                    kb,
                    rm,
                    instance,
                    motion,
                    spot,
                    hand,
                    settings,
                    hold,
                    bring,
                    place,
                    name,
                    held_name,
                    checker,
                )
            except PlanningError as e:
                failures.append((name if held_name is None else f"{name} + {held_name}", e))
    first = failures[0][1]
    if len(failures) > 1:
        others = "; ".join(f"'{n}': {e.reason} at {e.keyframe}" for n, e in failures[1:])
        first.hint = f"{first.hint}. The other handles fail too ({others})"
    raise first


def _find_motion(entry, name: str):
    """The motion ``name`` of an instance's object."""
    k = entry.knowledge
    return lookup_named(
        {m.name: m for m in (k.manipulate.motions if k.manipulate else [])},
        name,
        f"'{k.name}' has no motion '{name}'",
        path=entry.path,
        key="manipulate.motions",
    )


def _plan_once(
    kb: KnowledgeBase,
    rm: RobotModel,
    instance: str,
    motion: str | None,
    spot: str | None,
    hand: str | None,
    settings: IkSettings | None,
    hold: str | None,
    bring: Destination | None,
    place: Destination | None,
    handle_name: str,
    hold_handle_name: str | None,
    checker: CollisionChecker,
) -> Plan:
    """:func:`plan` with the object's (and the held object's) handle chosen."""
    entry = kb.instance(instance)
    k = entry.knowledge
    m = _find_motion(entry, motion) if motion is not None else None
    handle = {h.name: h for h in k.handles}[handle_name]
    T_obj0 = entry.T_world_object
    spot_name = spot or _choose_spot(kb, T_obj0)
    q = stand_configuration(rm, kb.spot(spot_name))
    st = settings or IkSettings()
    frames = grasp_frames(rm, q)
    T_base = make_transform(rpy_to_matrix([0, 0, kb.spot(spot_name)[2]]), q[:3])
    local = np.linalg.inv(T_base) @ T_obj0
    use = hand or (
        handle.hand if handle.hand != "either" else ("left" if local[1, 3] > 0 else "right")
    )
    shoulder = frames[use][:3, 3] + np.array([0, 0, 0.3])
    T_grasp, free = _handle_frame(kb, instance, handle, T_obj0, shoulder)
    approach = T_grasp[:3, :3] @ np.asarray(handle.approach.direction, dtype=float)
    result = Plan(
        rm.robot.profile.name,
        instance,
        motion or "place",
        use,
        spot_name,
        [rm.full.names[j] for j in range(2, rm.full.njoints)],
        free_axis=free,
        end_spot=spot_name,
        held=hold,
        handle=handle.name,
    )
    hands: dict[str, HandProfile] = {h.name: h for h in rm.robot.profile.hands}
    other = next((n for n in hands if n != use), None)
    hold_target = None
    if hold is not None:
        assert other is not None and hold_handle_name is not None
        h_entry = kb.instance(hold)
        h_handle = {h.name: h for h in h_entry.knowledge.handles}[hold_handle_name]
        T_hold, free_hold = _handle_frame(
            kb, hold, h_handle, h_entry.T_world_object, frames[other][:3, 3] + np.array([0, 0, 0.3])
        )
        hold_target = HandTarget(other, T_hold, free_hold)
        result.held_free_axis, result.held_handle = free_hold, h_handle.name
        hold_approach = T_hold[:3, :3] @ np.asarray(h_handle.approach.direction, dtype=float)
    solver = KeySolver(
        rm,
        checker,
        st,
        result,
        f"'{motion}'" if motion else f"the carry of '{instance}'",
        use,
        free,
        hands[use].gripper,
        other_gripper=hands[other].gripper if other else None,
        idle=[  # a free hand stays where it hangs, out of the way
            HandTarget(n, frames[n], soft=True) for n in hands if n != use and hold is None
        ],
        feet=foot_poses(rm, q),
        q_restart=q.copy(),
        carried=(instance, kb.geometry(instance).mesh) if entry.mobility == "movable" else None,
        resting=[T_obj0],
    )
    stood = solve(rm, q, [], st)  # no target: just the stance's checks
    check_balance("stand", stood.com_margin, st)
    q_stand = rm.full_configuration(q)
    stand_clear = solver.checker.clearance(q_stand)
    if stand_clear.distance <= 0:
        raise PlanningError(
            f"the robot's reference posture at '{spot_name}' touches: {stand_clear.robot_part} "
            f"and {stand_clear.obstacle}",
            keyframe="stand",
            reason="collision",
            residual=0.0,
            hint="choose a spot farther from the furniture (--spot), or a reference posture "
            "that keeps the arms clear of it",
        )
    result.keys.append(
        KeyPosture(
            "stand", 0.0, q_stand, {}, {}, {}, stood.com_margin, stand_clear.distance, T_obj0
        )
    )
    if hold_target is not None:
        q = solver.hold_phases(
            q, hold_target, hold_approach, h_handle.approach.pregrasp, frames[use]
        )
        solver.holding.append(hold_target)
        solver.t_shift = 2.5
    pre = moved_along(T_grasp, -approach, handle.approach.pregrasp)
    q = solver.key("reach:pregrasp", 1.0, pre, q, False, T_obj0)
    q = solver.key("reach:grasp", 2.0, T_grasp, q, False, T_obj0)
    q = solver.key("grasp", 2.5, T_grasp, q, True, T_obj0)
    T_obj_handle = np.linalg.inv(T_obj0) @ T_grasp
    carry = _Carry(kb, rm, solver, T_obj_handle, q, T_obj0, 2.5, spot_name)
    if bring is not None:
        carry.to(bring, "bring", put_down=False)
    q, T_obj, t = carry.q, carry.T_obj, carry.t
    if m is not None:
        assert k.manipulate is not None
        geom = kb.geometry(instance)
        T_obj_manip = geom.link_poses[k.manipulate.link] @ k.manipulate.pose.matrix()
        T_manip0 = T_obj @ T_obj_manip
        t0 = t
        for i, kf in enumerate(m.keyframes):
            T_obj = T_manip0 @ kf.pose.matrix() @ np.linalg.inv(T_obj_manip)
            q = solver.key(
                f"manipulate[{i}]", t0 + 0.5 + kf.t, T_obj @ T_obj_handle, q, True, T_obj
            )
        t = t0 + 0.5 + m.keyframes[-1].t
        carry.q, carry.T_obj, carry.t = q, T_obj, t
    if place is not None:
        carry.to(place, "place", put_down=True)
    q, T_obj, t = carry.q, carry.T_obj, carry.t
    result.end_spot = carry.spot
    last = result.keys[-1].targets[use]
    R_grasp_now = last[:3, :3] @ T_grasp[:3, :3].T  # how the grasp frame turned since the grasp
    back_dir = R_grasp_now @ (
        T_grasp[:3, :3] @ np.asarray(handle.approach.retreat_direction, dtype=float)
        if handle.approach.retreat_direction is not None
        else -approach
    )
    retreat = moved_along(last, back_dir, handle.approach.retreat)
    q = solver.key("release", t + 0.5, last, q, False, T_obj)
    q = solver.key("retreat", t + 1.5, retreat, q, False, T_obj)
    if hold_target is not None:  # put both down: the other hand lets go last
        q = solver.key("hold:release", t + 2.0, retreat, q, False, T_obj, other_closed=False)
        T_h = hold_target.T_world_grasp
        h_back = moved_along(T_h, -hold_approach, h_handle.approach.retreat)
        solver.holding = [HandTarget(hold_target.hand, h_back, hold_target.free_axis)]
        solver.key("hold:retreat", t + 3.0, retreat, q, False, T_obj, other_closed=False)
    keys_t, keys_q = np.array([k.t for k in result.keys]), np.array([k.q for k in result.keys])
    new_t = retimed(rm, keys_t, keys_q, speed=RETIME_SPEED)
    for key, t_new in zip(result.keys, new_t, strict=True):
        key.t = float(t_new)  # slowed where a joint would pass its velocity limit
    return result


class _Carry:
    """The carried object's journey: lift, walk to another spot if needed, move or put down."""

    def __init__(
        self,
        kb: KnowledgeBase,
        rm: RobotModel,
        solver: KeySolver,
        T_obj_handle: np.ndarray,
        q: np.ndarray,
        T_obj: np.ndarray,
        t: float,
        spot: str,
    ) -> None:
        self.kb, self.rm, self.solver, self.T_obj_handle = kb, rm, solver, T_obj_handle
        self.q, self.T_obj, self.t, self.spot = q, T_obj, t, spot

    def _key(self, label: str, dt: float, T_obj: np.ndarray) -> None:
        self.t += dt
        self.q = self.solver.key(label, self.t, T_obj @ self.T_obj_handle, self.q, True, T_obj)
        self.T_obj = T_obj

    def _walk(
        self, label: str, start: tuple[float, float, float], end: tuple[float, float, float]
    ) -> None:
        """Move the whole posture and the object rigidly from one floor pose to another."""
        solver = self.solver
        M = walk_transform(start, end)
        q_from = solver.plan.keys[-1].q
        check_walk(
            self.rm,
            solver.checker,
            q_from,
            moved_configuration(q_from, M),
            label,
            (*solver.carried, self.T_obj) if solver.carried else None,
        )
        solver.idle = [HandTarget(h.hand, M @ h.T_world_grasp, soft=True) for h in solver.idle]
        solver.feet = [M @ T for T in solver.feet] if solver.feet else None
        if solver.q_restart is not None:
            solver.q_restart = moved_configuration(solver.q_restart, M)
        self.q = moved_configuration(self.q, M)
        self._key(label, walk_duration(start, end), M @ self.T_obj)

    def to(self, dest: Destination, label: str, put_down: bool) -> None:
        """Carry the object to ``dest``: lift, walk if needed, then set it there."""
        kb, solver = self.kb, self.solver
        self._key(f"{label}:lift", 0.5, lifted(self.T_obj))
        target_spot = dest.spot or _choose_spot(kb, dest.T_world_object)
        if target_spot != self.spot:
            if solver.holding:
                raise UsageError(
                    f"cannot walk from '{self.spot}' to '{target_spot}' while the other hand "
                    "holds an object where it stands",
                    hint="put the held object down first (a step of its own), or place "
                    "within reach of the spot",
                )
            a, b = kb.spot(self.spot), kb.spot(target_spot)
            # step back from the furniture, turn, walk straight, step in: rigid moves
            back_a, back_b = backed_off(a), backed_off(b)
            legs = [("step_back", back_a)]
            if abs(np.sin((b[2] - a[2]) / 2)) > 1e-6:
                legs.append(("turn", (back_a[0], back_a[1], b[2])))
            legs += [("walk", back_b), ("step_in", b)]
            here = a
            for name, there in legs:
                self._walk(f"{label}:{name}", here, there)
                here = there
            self.spot = target_spot
        T = dest.T_world_object
        if put_down:
            self.solver.resting.append(T)  # set down on its surface: touching it is fine
            self._key(f"{label}:above", 1.0, lifted(T))
            self._key(f"{label}:down", 0.5, T)
        else:
            self._key(label, 1.0, T)


__all__ = ["KeyPosture", "Plan", "PlanningError", "plan", "stand_configuration"]
