"""``plan``: whole-body manipulation from knowledge (stand, reach, grasp, manipulate, retreat).

"A robot standing at a spot controls its whole-body joint angles while holding
the target object" (Okada et al. 2007): the planner turns the key frames of an
object's manipulate frame into hand targets, ``T_world_obj(t) T_obj_handle``,
and solves one whole-body posture per key frame with the IK of
:mod:`kbtool.planning.ik`.  Every key posture is checked by forward kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kbtool.errors import LookupKbError
from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.checks.common import lookup_named
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.feasibility import (
    BALANCE_BAND,
    PlanningError,
    at_joint_limit,
    beyond_arm,
    check_balance,
)
from kbtool.planning.ik import HandTarget, IkSettings, grasp_frames, solve
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.timing import retimed

#: Segments are slowed so no joint exceeds this fraction of its velocity limit.
RETIME_SPEED = 0.9


@dataclass
class KeyPosture:
    """One solved key posture.

    Attributes:
        label: phase and key frame, e.g. ``manipulate[2]``.
        t: time of the key posture in the plan [s].
        q: (nq_full,) full configuration (free flyer first).
        targets: hand -> (4, 4) grasp-frame target.
        position_error: hand -> [m].
        rotation_error: hand -> [rad] (free axis exempt).
        com_margin: CoM margin inside the support polygon [m].
        clearance: smallest robot-to-fixed-object distance [m].
        T_world_object: (4, 4) where the manipulated object is in this posture.
    """

    label: str
    t: float
    q: np.ndarray
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    position_error: dict[str, float] = field(default_factory=dict)
    rotation_error: dict[str, float] = field(default_factory=dict)
    com_margin: float = 0.0
    clearance: float = float("inf")
    T_world_object: np.ndarray | None = None


@dataclass
class Plan:
    """A whole-body plan.

    Attributes:
        robot: robot name.
        instance: the manipulated instance.
        motion: the motion's name.
        hand: the hand used.
        spot: where the robot stands.
        joint_names: names of the full model's actuated joints, in ``q[7:]`` order.
        keys: the key postures in order.
        free_axis: (3,) the grasp's free axis in the grasp frame, or None.
    """

    robot: str
    instance: str
    motion: str
    hand: str
    spot: str
    joint_names: list[str]
    keys: list[KeyPosture] = field(default_factory=list)
    free_axis: np.ndarray | None = None


def _choose_spot(kb: KnowledgeBase, instance: str, T_obj: np.ndarray) -> str:
    from kbtool.render.render_set import nearest_spot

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
    T_world_obj: np.ndarray,  # noqa: ANN001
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
    from kbtool.evaluation.metrics import axis_rotation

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
    motion: str,
    spot: str | None = None,
    hand: str | None = None,
    settings: IkSettings | None = None,
    hold: str | None = None,
) -> Plan:
    """Plan stand, reach, grasp, manipulate and retreat for one motion of an object.

    With ``hold``, the other hand first grasps that instance where it stands and
    keeps it there for the whole motion (the paper's cup held while pouring).

    Raises:
        LookupKbError: unknown instance, motion, handle or spot.
        PlanningError: a key posture cannot be reached; names it and the reason.
    """
    entry = kb.instance(instance)
    k = entry.knowledge
    m = lookup_named(
        {m.name: m for m in (k.manipulate.motions if k.manipulate else [])},
        motion,
        f"'{k.name}' has no motion '{motion}'",
        path=entry.path,
        key="manipulate.motions",
    )
    handles = {h.name: h for h in k.handles}
    if not handles:
        raise LookupKbError(f"'{k.name}' has no handle to hold", path=entry.path, key="handles")
    handle = handles[m.handles[0]] if m.handles else k.handles[0]
    T_obj0 = entry.T_world_object
    spot_name = spot or _choose_spot(kb, instance, T_obj0)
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
        motion,
        use,
        spot_name,
        [rm.full.names[j] for j in range(2, rm.full.njoints)],
        free_axis=free,
    )
    gripper = next(h.gripper for h in rm.robot.profile.hands if h.name == use)

    other = next((h.name for h in rm.robot.profile.hands if h.name != use), None)
    holding: list[HandTarget] = []
    hold_target = None
    if hold is not None:
        if other is None:
            raise LookupKbError(
                f"robot '{rm.robot.profile.name}' has one hand: it cannot hold '{hold}' too",
                path=rm.robot.path,
                key="hands",
            )
        h_entry = kb.instance(hold)
        if not h_entry.knowledge.handles:
            raise LookupKbError(f"'{hold}' has no handle to hold", path=h_entry.path, key="handles")
        h_handle = h_entry.knowledge.handles[0]
        T_hold, free_hold = _handle_frame(
            kb, hold, h_handle, h_entry.T_world_object, frames[other][:3, 3] + np.array([0, 0, 0.3])
        )
        hold_target = HandTarget(other, T_hold, free_hold)
        hold_approach = T_hold[:3, :3] @ np.asarray(h_handle.approach.direction, dtype=float)
    idle = [
        HandTarget(h.name, frames[h.name], soft=True)
        for h in rm.robot.profile.hands
        if h.name != use and (hold is None or h.name != other)
    ]  # the other hand stays where it hangs, out of the way
    checker = CollisionChecker(rm, kb, ignore={instance} | ({hold} if hold else set()))
    other_gripper = next((h.gripper for h in rm.robot.profile.hands if h.name == other), None)

    def key(
        label: str,
        t: float,
        T: np.ndarray,
        q0: np.ndarray,
        closed: bool,
        T_obj: np.ndarray | None = None,
    ) -> np.ndarray:
        r = solve(rm, q0, [HandTarget(use, T, free), *idle, *holding], st)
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
                f"key posture {label} of '{motion}' cannot be reached ({reason}): the hand stops "
                f"{pe * 100:.1f} cm and {np.degrees(re):.1f} deg from its target",
                keyframe=label,
                reason=reason,
                residual=pe,
                hint={
                    "balance": "stand closer (--spot) or lower the required --com-margin",
                    "joint limit": "choose another spot or hand, or soften the motion",
                }.get(reason, "move the spot closer, or check the handle and the motion"),
            )
        check_balance(label, r.com_margin, st)
        ov = {}
        if gripper is not None:
            ov[gripper.joint] = gripper.closed if closed else gripper.open
        if holding and other_gripper is not None:
            ov[other_gripper.joint] = other_gripper.closed
        q_full = rm.full_configuration(r.q, ov)
        clear = checker.clearance(q_full)
        if clear.distance <= 0:
            where = "is inside" if clear.distance < 0 else "touches"
            what = "the robot collides with itself" if clear.self_collision else "collides"
            raise PlanningError(
                f"key posture {label} of '{motion}' {what}: {clear.robot_part} {where} "
                f"{clear.obstacle} (the hand is {pe * 100:.1f} cm from its target)",
                keyframe=label,
                reason="collision",
                residual=pe,
                hint="choose another spot, or change the motion so it clears the obstacle"
                + (" and the robot's body" if clear.self_collision else ""),
            )
        targets, pos, rot = {use: T}, {use: pe}, {use: re}
        for ht in holding:
            targets[ht.hand] = ht.T_world_grasp
            pos[ht.hand] = r.position_errors[ht.hand]
            rot[ht.hand] = r.rotation_errors[ht.hand]
        result.keys.append(
            KeyPosture(
                label,
                t + t_shift,
                q_full,
                targets,
                pos,
                rot,
                r.com_margin,
                clear.distance,
                T_obj0 if T_obj is None else T_obj,
            )
        )
        return r.q

    stood = solve(rm, q, [], st)  # no target: just the stance's checks
    check_balance("stand", stood.com_margin, st)
    q_stand = rm.full_configuration(q)
    result.keys.append(
        KeyPosture(
            "stand", 0.0, q_stand, {}, {}, {}, stood.com_margin, checker.clearance(q_stand).distance
        )
    )
    t_shift = 0.0
    if hold_target is not None:
        q = _hold_phases(
            rm,
            result,
            q,
            hold_target,
            hold_approach,
            h_handle.approach.pregrasp,
            frames[use],
            use,
            st,
            checker,
            other_gripper,
        )
        holding.append(hold_target)
        t_shift = 2.5
    pre = make_transform(T_grasp[:3, :3], T_grasp[:3, 3] - approach * handle.approach.pregrasp)
    q = key("reach:pregrasp", 1.0, pre, q, False)
    q = key("reach:grasp", 2.0, T_grasp, q, False)
    q = key("grasp", 2.5, T_grasp, q, True)
    T_obj_handle = np.linalg.inv(T_obj0) @ T_grasp
    geom = kb.geometry(instance)
    T_obj_manip = geom.link_poses[k.manipulate.link] @ k.manipulate.pose.matrix()
    T_manip0 = T_obj0 @ T_obj_manip
    t0 = 2.5
    for i, kf in enumerate(m.keyframes):
        T_obj = T_manip0 @ kf.pose.matrix() @ np.linalg.inv(T_obj_manip)
        q = key(f"manipulate[{i}]", t0 + 0.5 + kf.t, T_obj @ T_obj_handle, q, True, T_obj)
    t_end = t0 + 0.5 + m.keyframes[-1].t
    last = result.keys[-1].targets[use]
    back_dir = (
        T_grasp[:3, :3] @ np.asarray(handle.approach.retreat_direction, dtype=float)
        if handle.approach.retreat_direction is not None
        else -approach
    )
    retreat = make_transform(last[:3, :3], last[:3, 3] + back_dir * handle.approach.retreat)
    T_obj_end = result.keys[-1].T_world_object
    key("release", t_end + 0.5, last, q, False, T_obj_end)
    key("retreat", t_end + 1.5, retreat, q, False, T_obj_end)
    keys_t, keys_q = np.array([k.t for k in result.keys]), np.array([k.q for k in result.keys])
    new_t = retimed(rm, keys_t, keys_q, speed=RETIME_SPEED)
    for k, t_new in zip(result.keys, new_t, strict=True):
        k.t = float(t_new)  # slowed where a joint would pass its velocity limit
    return result


def _hold_phases(
    rm: RobotModel,
    result: Plan,
    q: np.ndarray,
    target: HandTarget,
    approach: np.ndarray,
    pregrasp: float,
    T_hanging: np.ndarray,
    busy: str,
    st: IkSettings,
    checker: CollisionChecker,
    gripper,
) -> np.ndarray:  # noqa: ANN001
    """The other hand reaches and grasps the held object; the first hand keeps hanging."""
    T = target.T_world_grasp
    pre = make_transform(T[:3, :3], T[:3, 3] - approach * pregrasp)
    keep = HandTarget(busy, T_hanging, soft=True)
    for label, t, goal, closed in (
        ("hold:pregrasp", 1.0, pre, False),
        ("hold:grasp", 2.0, T, False),
        ("hold:close", 2.5, T, True),
    ):
        r = solve(rm, q, [HandTarget(target.hand, goal, target.free_axis), keep], st)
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
        clear = checker.clearance(q_full)
        if clear.distance <= 0:
            raise PlanningError(
                f"key posture {label} collides: {clear.robot_part} and {clear.obstacle}"
                + (" (the robot touches itself)" if clear.self_collision else ""),
                keyframe=label,
                reason="collision",
                residual=pe,
                hint="choose another spot",
            )
        result.keys.append(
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
