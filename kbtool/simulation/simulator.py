"""Running one planned step in the simulation: servos track the plan, measures are taken.

:func:`simulate_step` steps the physics at :data:`~kbtool.simulation.sim_model.TIMESTEP`
from the simulation's current state (whatever the previous step left: nothing
is reset or teleported between steps), sets each servo's target to the plan's
joint value interpolated at that instant, and samples the measures of
:mod:`kbtool.simulation.measures` at ``sample_rate``.  Fingers close by
contact (the plan's gripper joint is tracked like any joint, its force capped
at the URDF effort); a hand without fingers holds with a weld that this
module switches on at the grasp and off at the release, and reports.  A robot
that falls ends the step early.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from kbtool.geometry.interpolation import smooth_track
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.robot import Gripper
from kbtool.simulation.measures import (
    Sample,
    collision_vertices,
    deepest_contact,
    floor_contacts,
    footprint,
    hull_margin,
    pose_change,
    quat_xyzw_tilt,
    servo_torques,
)
from kbtool.simulation.mujoco_import import import_mujoco
from kbtool.simulation.sim_model import Simulation
from kbtool.simulation.stabiliser import Stabiliser, StabiliserStats
from kbtool.simulation.step_plan import StepPlan

#: Time the servos hold the last planned posture after the plan ends [s].
SETTLE = 0.5
#: Time after the fingers close before the object's pose in the hand is taken as the reference [s].
GRASP_SETTLE = 0.2
#: The robot has fallen when its base is this much lower than at the step's start [m] ...
FALL_DROP = 0.25
#: ... or tilted this much [rad].
FALL_TILT = 1.0


@dataclass
class StepRecord:
    """What happened in one simulated step.

    Attributes:
        name: the step.
        samples: the measures, in time order.
        fell: whether the robot fell (the step ended there).
        t_end: the plan time the simulation reached [s].
        wall_seconds: CPU wall time the physics took [s].
        grasps: hand -> ``fingers`` or ``weld`` (declared: the hand has no fingers).
        start: instance -> (4, 4) its pose when the step started.
        end: instance -> (4, 4) its pose when the step ended.
        end_joints: instance -> joint values at the end.
        q: (S, 7 + J) the robot's configuration at each sample (the plan's joint order).
        poses: instance -> (S, 4, 4) each free object's pose at each sample.
        stabiliser: what the stabiliser did (swing-foot placement).
    """

    name: str
    samples: list[Sample] = field(default_factory=list)
    fell: bool = False
    t_end: float = 0.0
    wall_seconds: float = 0.0
    grasps: dict[str, str] = field(default_factory=dict)
    start: dict[str, np.ndarray] = field(default_factory=dict)
    end: dict[str, np.ndarray] = field(default_factory=dict)
    end_joints: dict[str, dict[str, float]] = field(default_factory=dict)
    q: list[np.ndarray] = field(default_factory=list)
    poses: dict[str, list[np.ndarray]] = field(default_factory=dict)
    stabiliser: StabiliserStats = field(default_factory=StabiliserStats)


def _targets(sim: Simulation, step: StepPlan, t: np.ndarray) -> np.ndarray:
    """(len(t), nu) each servo's target at the times ``t`` [s]: the plan's joint, interpolated.

    The plan's samples are joined by :func:`smooth_track`.

    Where the plan holds a gripper closed on an object (at the value where its
    fingers touch it), the gripper and its mimic fingers are commanded on to
    the profile's ``closed`` value instead, as a gripper controller closes:
    the fingers stop on the object and the servo squeezes it, with a force
    capped at the URDF effort (see :func:`squeeze_targets`).
    """
    col = {n: i for i, n in enumerate(step.joint_names)}
    out = np.empty((len(t), len(sim.servos)))
    driven = [i for i, s in enumerate(sim.servos) if s.joint in col]
    cols = [7 + col[sim.servos[i].joint] for i in driven]
    out[:, driven] = smooth_track(step.times, step.q[:, cols], t)
    for i, s in enumerate(sim.servos):
        if s.joint not in col:  # a joint the plan does not drive holds where it is
            out[:, i] = sim.data.qpos[sim.joint_qpos[i]]
    squeeze_targets(sim, step, t, out)
    return out


#: A gripper is closed on its object while the plan keeps it this close to the
#: touching value, as a fraction of its open-closed range.
CLOSED_TOLERANCE = 0.01


def finger_joints(sim: Simulation, gripper: str) -> list[tuple[str, float, float]]:
    """A gripper joint and its mimic fingers: (joint, offset, multiplier) of each.

    MuJoCo reads a URDF ``<mimic>`` as a joint equality ``q = offset + multiplier
    * q_gripper``; the gripper itself is (``gripper``, 0, 1).
    """
    m = sim.model
    out = [(gripper, 0.0, 1.0)]
    leader = int(m.joint(gripper).id)
    for e in range(m.neq):
        if m.eq_type[e] == 2 and int(m.eq_obj2id[e]) == leader:  # mjEQ_JOINT
            c0, c1 = (float(v) for v in m.eq_data[e, :2])
            out.append((m.joint(int(m.eq_obj1id[e])).name, c0, c1))
    return out


def squeeze_targets(sim: Simulation, step: StepPlan, t: np.ndarray, targets: np.ndarray) -> None:
    """Command grippers closed on an object past the touch, in place in ``targets`` (len(t), nu).

    The plan closes a gripper only until its fingers touch the object
    (``closed_at`` of the grasp fit); tracking that value exactly would hold
    the object with no force at all.  While the plan keeps the gripper there
    (within :data:`CLOSED_TOLERANCE` of its range), its servo and those of its
    mimic fingers (equality constraints of the URDF's ``<mimic>``) aim at the
    profile's fully ``closed`` value: the fingers stop on the object and press
    it with ``kp`` times the remaining distance, at most the URDF effort.
    """
    servo = {s.joint: i for i, s in enumerate(sim.servos)}
    col = {n: i for i, n in enumerate(step.joint_names)}
    hands: dict[str, Gripper] = {
        h.name: h.gripper for h in sim.robot.profile.hands if h.gripper is not None
    }
    for g in step.grasps:
        gripper = hands.get(g.hand)
        if gripper is None or g.closed_at is None or gripper.joint not in col:
            continue
        planned = np.interp(t, step.times, step.q[:, 7 + col[gripper.joint]])
        tol = CLOSED_TOLERANCE * abs(gripper.open - gripper.closed)
        closing = np.sign(gripper.closed - gripper.open)
        held = (planned - g.closed_at) * closing >= -tol
        for name, c0, c1 in finger_joints(sim, gripper.joint):
            if name in servo:
                targets[held, servo[name]] = c0 + c1 * gripper.closed


def _frame_offset(kb: KnowledgeBase, instance: str, frame: str | None) -> np.ndarray:
    """(4, 4) a named frame (None: the manipulate frame) in the object frame."""
    k = kb.instance(instance).knowledge
    if frame is None:
        return k.manipulate.pose.matrix() if k.manipulate is not None else np.eye(4)
    for f in k.frames:
        if f.name == frame:
            return f.pose.matrix()
    return np.eye(4)


class _Tracker:
    """Per-step state the samples need: feet on the floor, grasp references."""

    def __init__(self, sim: Simulation, step: StepPlan, kb: KnowledgeBase) -> None:
        self.sim, self.step = sim, step
        m = sim.model
        self.soles = {f.name: int(m.body(f.frame).id) for f in sim.robot.profile.feet}
        self.foot_bodies = {name: {b, int(m.body_parentid[b])} for name, b in self.soles.items()}
        self.anchor: dict[str, np.ndarray] = {}
        self.foot_vertices = collision_vertices(sim, set().union(*self.foot_bodies.values()))
        closing = {
            name
            for h in sim.robot.profile.hands
            if h.gripper is not None
            for name, _, _ in finger_joints(sim, h.gripper.joint)
        }
        self.grippers = [i for i, v in enumerate(sim.servos) if v.joint in closing]
        self.hands: dict[str, int] = {
            h.name: int(m.body(h.frame).id) for h in sim.robot.profile.hands
        }
        self.free = [n for n, b in sim.scene.items() if b.kind == "free"]
        self.start = {n: sim.instance_pose(n) for n in self.free}
        self.reference: dict[str, np.ndarray] = {}
        self.articulated = {n: b for n, b in sim.scene.items() if b.joints}
        self.pour_offsets = None
        if step.pour is not None:
            self.pour_offsets = (
                _frame_offset(kb, step.pour.instance, None),
                _frame_offset(kb, step.pour.target, step.pour.target_frame),
            )

    def joints(self) -> dict[str, dict[str, float]]:
        m, d = self.sim.model, self.sim.data
        return {
            n: {j: float(d.qpos[m.joint(mj).qposadr[0]]) for j, mj in b.joints.items()}
            for n, b in self.articulated.items()
        }

    def sample(self, t: float, ctrl_error: float) -> Sample:
        sim, step = self.sim, self.step
        base = sim.base_pose()
        j = int(np.clip(np.searchsorted(step.times, t), 0, len(step.times) - 1))
        s = Sample(t)
        s.base_tilt = float(np.arccos(np.clip(base[2, 2], -1.0, 1.0)))
        s.planned_tilt = quat_xyzw_tilt(step.q[j, 3:7])
        planned = np.array([np.interp(t, step.times, step.q[:, k]) for k in range(3)])
        s.base_error = float(np.linalg.norm(base[:3, 3] - planned))
        pts, bodies = floor_contacts(sim)
        pts = np.concatenate([pts, footprint(sim, self.foot_vertices, bodies)])
        com = sim.data.subtree_com[sim.body_id(sim.robot.profile.base_link)]
        s.com_margin = hull_margin(pts, com[:2])
        for name, sole in self.soles.items():
            xy = sim.data.xpos[sole][:2].copy()
            if bodies & self.foot_bodies[name]:
                anchor = self.anchor.setdefault(name, xy)
                s.foot_slip = max(s.foot_slip, float(np.linalg.norm(xy - anchor)))
            else:
                self.anchor.pop(name, None)
        s.penetration, s.penetration_bodies = deepest_contact(sim)
        ratio = np.abs(servo_torques(sim)) / np.array([v.effort for v in sim.servos])
        ratio[self.grippers] = 0.0  # a gripper squeezes at its cap: that is its grasp force
        k = int(np.argmax(ratio))
        s.torque_ratio, s.torque_joint = float(ratio[k]), sim.servos[k].joint
        s.tracking_error = ctrl_error
        for g in step.grasps:
            if g.instance not in sim.scene or sim.scene[g.instance].kind != "free":
                continue
            T_hand_obj = np.linalg.inv(sim.body_pose(self.hands[g.hand])) @ sim.instance_pose(
                g.instance
            )
            if g.t_close + GRASP_SETTLE <= t <= g.t_open:
                ref = self.reference.setdefault(g.instance, T_hand_obj)
                s.held[g.instance] = pose_change(ref, T_hand_obj)
        s.moved = {n: pose_change(self.start[n], sim.instance_pose(n)) for n in self.free}
        s.joints = self.joints()
        pour = step.pour
        if pour is not None and self.pour_offsets is not None and pour.t0 <= t <= pour.t1:
            mouth = sim.instance_pose(pour.instance) @ self.pour_offsets[0]
            opening = sim.instance_pose(pour.target) @ self.pour_offsets[1]
            d = mouth[:3, 3] - opening[:3, 3]
            bottle = sim.instance_pose(pour.instance)
            s.pour = (
                float(np.linalg.norm(d - np.dot(d, opening[:3, 2]) * opening[:3, 2])),
                float(np.dot(d, opening[:3, 2])),
                float(np.arccos(np.clip(bottle[2, 2], -1.0, 1.0))),
            )
        return s


def _switch_welds(sim: Simulation, step: StepPlan, t: float, record: StepRecord) -> None:
    """Turn declared weld grasps on at their grasp and off at their release."""
    mujoco = import_mujoco()
    for g in step.grasps:
        eq = sim.welds.get((g.hand, g.instance))
        if eq is None:
            continue
        record.grasps[g.hand] = "weld"
        on = g.t_close <= t < g.t_open
        if on and not sim.data.eq_active[eq]:
            hand = sim.body_id(next(h.frame for h in sim.robot.profile.hands if h.name == g.hand))
            T = np.linalg.inv(sim.instance_pose(g.instance)) @ sim.body_pose(hand)
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, np.ascontiguousarray(T[:3, :3]).reshape(9))
            sim.model.eq_data[eq, 3:6] = T[:3, 3]
            sim.model.eq_data[eq, 6:10] = q
        sim.data.eq_active[eq] = on


def simulate_step(
    sim: Simulation,
    step: StepPlan,
    kb: KnowledgeBase,
    *,
    sample_rate: float = 20.0,
    frame_rate: float = 10.0,
    on_frame: Callable[[Simulation, float], None] | None = None,
) -> StepRecord:
    """Track ``step`` from the simulation's current state and measure it.

    Args:
        sim: the simulation (its state is advanced).
        step: the plan to track.
        kb: the knowledge (frames of the poured object and its target).
        sample_rate: measures per second of simulated time [Hz].
        frame_rate: calls of ``on_frame`` per second of simulated time [Hz].
        on_frame: called with the simulation and the plan time, for pictures.
    """
    mujoco = import_mujoco()
    m, d = sim.model, sim.data
    dt = float(m.opt.timestep)
    t0 = float(step.times[0])
    n = int(np.ceil((step.duration + SETTLE) / dt))
    times = t0 + dt * np.arange(n)
    targets = _targets(sim, step, times)
    every = max(1, round(1.0 / (sample_rate * dt)))
    frame_every = max(1, round(1.0 / (frame_rate * dt)))
    tracker = _Tracker(sim, step, kb)
    record = StepRecord(step.name, start={n: sim.instance_pose(n) for n in tracker.free})
    for g in step.grasps:
        record.grasps.setdefault(g.hand, "fingers")
    z0 = sim.base_pose()[2, 3]
    wall = time.perf_counter()
    settings = sim.robot.profile.servo.stabiliser
    stabiliser = Stabiliser(sim, step.joint_names, step.times, step.q, settings)
    record.stabiliser = stabiliser.stats
    balance_every = max(1, round(1.0 / (settings.rate * dt)))
    for k in range(n):
        t = float(times[k])
        if sim.welds:
            _switch_welds(sim, step, t, record)
        if k % balance_every == 0:
            stabiliser.update(t)
        d.ctrl[:] = targets[k] + stabiliser.offsets
        mujoco.mj_step(m, d)
        if k % every == 0 or k == n - 1:
            error = float(np.max(np.abs(targets[k] - d.qpos[sim.joint_qpos])))
            record.samples.append(tracker.sample(t, error))
            record.q.append(sim.configuration(step.joint_names))
            for name in tracker.free:
                record.poses.setdefault(name, []).append(sim.instance_pose(name))
            base = sim.base_pose()
            if z0 - base[2, 3] > FALL_DROP or np.arccos(np.clip(base[2, 2], -1, 1)) > FALL_TILT:
                record.fell = True
        if on_frame is not None and k % frame_every == 0:
            on_frame(sim, t)
        record.t_end = t
        if record.fell:
            break
    record.wall_seconds = time.perf_counter() - wall
    record.end = {n: sim.instance_pose(n) for n in tracker.free}
    record.end_joints = tracker.joints()
    return record
