"""Walking by steps: a footstep sequence turned into a quasi-static whole-body trajectory.

Each step of :func:`~kbtool.planning.footsteps.plan_footsteps` has four
phases:

- *shift* (double support): the centre of mass moves over the stance foot,
  on a quintic (zero velocity and acceleration at both ends), taking at least
  :data:`SHIFT` of the profile's ``walking.step_time`` and long enough that
  the cart-table ZMP leaves the CoM by at most :data:`SHIFT_ZMP_OFFSET`
  (:func:`shift_duration`);
- *dwell* (double support, :data:`DWELL` [s]): the CoM rests over the stance
  foot, so the weight is on it (the ZMP under the CoM) before the other foot lifts;
- *swing* (single support, :data:`SWING` of ``step_time``): the other foot
  lifts by ``walking.step_height``, moves to its landing pose and sets down,
  the CoM held over the stance foot;
- *settle* (:data:`SETTLE` of ``step_time``): both feet down, the CoM still
  over the stance foot.

After the last step the CoM returns between the feet, as a shift.  The CoM is
at rest whenever a foot lifts or lands, so the ZMP is then under it, inside
the stance sole.  Every
sample is solved by whole-body IK with pink from the previous one: the feet
on the floor are hard equality constraints at their poses (so a support sole
never slides), the swing foot a hard constraint along its path, the CoM a
task, and the base keeps its height and turns with the walk's centre.  Only
the legs move: the upper body is locked as the walk found it, so a carried
object rides along.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from kbtool.knowledge.schema.robot import Walking
from kbtool.planning.footsteps import Footstep, Pose2, floor_transform, plan_footsteps
from kbtool.planning.ik import IkSettings
from kbtool.planning.leg_model import leg_joints, legs_model
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon

#: Phase fractions of ``walking.step_time``: the least CoM shift, the swing, the settle.
SHIFT, SWING, SETTLE = 0.35, 0.5, 0.15

#: The CoM rests over the stance foot this long before the other foot lifts [s].
DWELL = 0.15

#: A CoM shift is slow enough that its cart-table ZMP stays this close to the CoM [m].
SHIFT_ZMP_OFFSET = 0.025

#: Peak acceleration of a quintic shift over distance ``d`` in time ``T``: this times d / T^2.
QUINTIC_PEAK = 10.0 / np.sqrt(3.0)

#: In single support the CoM waits at most this far from the stance sole's centre
#: towards the other foot [m]: it stays well inside the sole, whose inner edge a
#: leg sagging under the body's weight would otherwise bring it over.
SWAY_INSET = 0.01

#: Trajectory sample spacing of a walk [s].
SAMPLE_DT = 0.04

#: Samples are slowed so no joint passes this fraction of its velocity limit.
SPEED = 0.9

#: Posture cost of the legs during a walk: it keeps the knees bent as in the reference posture.
LEG_POSTURE_COST = 0.3

#: IK iterations per sample while the CoM still moves to its target.
ITERATIONS = 6

#: Most IK iterations per sample: the soles are held more firmly than the CoM is aimed.
MAX_ITERATIONS = 30

#: The feet are held this close to their poses at every sample (position and rotation) [m, rad].
FOOT_TOLERANCE = 1e-5

#: The CoM's floor projection is aimed this close to its target per sample [m].
COM_TOLERANCE = 1e-3


class _PhaseTimes(NamedTuple):
    """One step's phase boundaries from the walk's start [s]: start, shift end, lift, land, end."""

    t0: float
    t_shift: float
    t_lift: float
    t_land: float
    t1: float


@dataclass(frozen=True)
class StepTiming:
    """When one step's foot leaves and lands, from the walk's start [s].

    Attributes:
        step: the footstep.
        t_lift: the swing foot leaves the floor.
        t_land: it lands.
    """

    step: Footstep
    t_lift: float
    t_land: float


@dataclass
class Walk:
    """A stepped walk.

    Attributes:
        steps: the footsteps with their times.
        times: (S,) sample times from the walk's start [s].
        qs: (S, nq) reduced configurations.
        support: for each sample, the indices of the feet on the floor.
        com_margins: (S,) CoM margin inside the support polygon of the feet on the floor [m].
        feet: (4, 4) world pose of each foot frame at the end.
        sole_error: the largest error of a foot held on the floor or along its
            swing path, over all samples (position [m] and rotation [rad]).
    """

    steps: list[StepTiming]
    times: np.ndarray
    qs: np.ndarray
    support: list[tuple[int, ...]] = field(default_factory=list)
    com_margins: np.ndarray = field(default_factory=lambda: np.zeros(0))
    feet: list[np.ndarray] = field(default_factory=list)
    sole_error: float = 0.0

    @property
    def duration(self) -> float:
        """Length of the walk [s]."""
        return float(self.times[-1])


def _smooth(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def _quintic(u: float) -> float:
    """0 -> 1 with zero velocity and acceleration at both ends, for ``u`` in [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def shift_duration(distance: float, height: float, least: float) -> float:
    """How long a quintic CoM shift over ``distance`` [m] takes at least [s].

    Its peak acceleration is :data:`QUINTIC_PEAK` ``distance / T^2``; the
    cart-table ZMP is then ``height / g`` times that from the CoM (``height``
    [m] over the floor), kept within :data:`SHIFT_ZMP_OFFSET`.  Never under ``least``.
    """
    need = np.sqrt(QUINTIC_PEAK * abs(distance) * height / (9.81 * SHIFT_ZMP_OFFSET))
    return float(max(least, need))


def _sole_centre(rm: RobotModel, foot: int, T_foot: np.ndarray) -> np.ndarray:
    return (T_foot @ rm.robot.profile.feet[foot].offset.matrix())[:2, 3]


def _over_stance(
    rm: RobotModel, stance: int, T_stance: np.ndarray, T_other: np.ndarray
) -> np.ndarray:
    """(2,) where the CoM waits in single support: over the stance sole's centre.

    It is :data:`SWAY_INSET` from the centre towards the other foot (a narrow
    sole, at most a third of its half width), so the body sways no further
    than it must while the CoM stays well inside the sole.
    """
    centre = _sole_centre(rm, stance, T_stance)
    inward = T_other[:2, 3] - T_stance[:2, 3]
    side = T_stance[:2, 1] * np.sign(inward @ T_stance[:2, 1])  # the sole's y axis, inwards
    half_width = rm.robot.profile.feet[stance].size[1] / 2
    return centre + side * min(SWAY_INSET, half_width / 3)


def _polygon(rm: RobotModel, feet: dict[int, np.ndarray]) -> np.ndarray:
    """(E, 3) the support polygon of the feet on the floor (foot index -> (4, 4) pose)."""
    prof = rm.robot.profile.feet
    corners = [
        foot_corners(T, (prof[i].size[0], prof[i].size[1]), prof[i].offset.matrix())
        for i, T in feet.items()
    ]
    return support_polygon(np.concatenate(corners))


def _swing_pose(T_a: np.ndarray, T_b: np.ndarray, u: float, height: float) -> np.ndarray:
    """The swing foot between lift-off ``T_a`` and landing ``T_b`` (4, 4) at phase ``u``."""
    import pinocchio as pin

    s = _smooth((u - 0.25) / 0.5)  # lift straight up first, set straight down last
    M = pin.SE3(T_a[:3, :3], T_a[:3, 3]).inverse() * pin.SE3(T_b[:3, :3], T_b[:3, 3])
    T = T_a @ pin.exp6(s * pin.log6(M)).homogeneous
    T = T.copy()
    # sin^2: the foot leaves and touches the floor at rest (a sine lands at pi h / T_swing)
    T[2, 3] += height * np.sin(np.pi * min(max(u, 0.0), 1.0)) ** 2
    return T


def walk_steps(
    rm: RobotModel,
    q0: np.ndarray,
    feet0: list[np.ndarray],
    start: Pose2,
    end: Pose2,
    settings: IkSettings | None = None,
    walking: Walking | None = None,
) -> Walk:
    """Step from floor pose ``start`` to ``end`` (``(x, y, yaw)`` [m, rad], world frame).

    Args:
        rm: the robot model.
        q0: (nq,) reduced configuration standing at ``start`` (hands as they are).
        feet0: (4, 4) world pose of each foot frame at ``q0``.
        start: the centre floor pose the robot stands at.
        end: the one it walks to.
        settings: IK settings (solver and posture cost).
        walking: step limits and timing (default: the profile's).

    Returns:
        The walk.  Only the legs and the base move: the upper body keeps its
        joint positions, so an object held in a hand is carried along with
        the base, which keeps its height and turns with the walk's centre.
    """
    import pink
    import pinocchio as pin
    from pink.limits import ConfigurationLimit
    from pink.tasks import ComTask, FrameTask, PostureTask

    st = settings or IkSettings()
    wk = walking or rm.robot.profile.walking
    prof = rm.robot.profile
    model = rm.model
    sides = [1.0 if f.name == "left" else -1.0 for f in prof.feet]
    steps = plan_footsteps(start, end, list(feet0), sides, wk)
    T_start_inv = np.linalg.inv(floor_transform(start))

    legs = leg_joints(rm)
    wm, to_walk, from_walk = legs_model(rm, q0, legs)  # the upper body rides on the base
    qw = to_walk(q0)
    config = pink.Configuration(wm, wm.createData(), qw.copy())
    base = FrameTask(prof.base_link, position_cost=0.0, orientation_cost=10.0)
    T_base0 = config.get_transform_frame_to_world(prof.base_link).homogeneous
    com = ComTask(cost=[20.0, 20.0, 0.0])
    posture = PostureTask(cost=LEG_POSTURE_COST)
    posture.set_target(to_walk(rm.q_ref))  # legs bent as in the reference posture
    limits = [ConfigurationLimit(wm)]
    foot_tasks = [FrameTask(f.frame, position_cost=1.0, orientation_cost=1.0) for f in prof.feet]
    model = wm
    q0 = qw

    where = [np.array(T) for T in feet0]
    com_z = float(pin.centerOfMass(model, config.data, q0)[2])
    com_xy = np.array(pin.centerOfMass(model, config.data, q0)[:2])
    timings: list[StepTiming] = []
    # per phase: its times, moving foot, its lift-off and landing poses, the body centre from, to
    plan: list[tuple[_PhaseTimes, int | None, Any, Any, Pose2, Pose2]] = []
    cs = [start] + [s.centre for s in steps]  # the centre each step lands on
    t = 0.0
    goal_from = com_xy
    height = com_z - float(np.mean([T[2, 3] for T in feet0]))  # the CoM over the floor
    for k, step in enumerate(steps):
        mid_from, mid_to = _mean_pose(cs[max(k - 1, 0)], cs[k]), _mean_pose(cs[k], cs[k + 1])
        stance_i = next(j for j in range(len(where)) if j != step.foot)
        goal = _over_stance(rm, stance_i, where[stance_i], where[step.foot])
        t_shift = t + shift_duration(
            float(np.linalg.norm(goal - goal_from)), height, SHIFT * wk.step_time
        )
        t_lift = t_shift + DWELL
        t_land = t_lift + SWING * wk.step_time
        times_k = _PhaseTimes(t, t_shift, t_lift, t_land, t_land + SETTLE * wk.step_time)
        plan.append((times_k, step.foot, where[step.foot], step.T_world_foot, mid_from, mid_to))
        timings.append(StepTiming(step, t_lift, t_land))
        where[step.foot] = step.T_world_foot
        goal_from = goal
        t = times_k.t1
    final = np.mean([_sole_centre(rm, j, T) for j, T in enumerate(where)], axis=0)
    t_back = t + shift_duration(
        float(np.linalg.norm(final - goal_from)), height, SHIFT * wk.step_time
    )
    back = _PhaseTimes(t, t_back, t_back, t_back, t_back)
    plan.append((back, None, None, None, end, end))  # CoM back between feet

    where = [np.array(T) for T in feet0]
    times, qs, support, margins = [], [], [], []
    worst_foot = 0.0
    q = q0.copy()
    com_from = com_target = com_xy
    breaks = sorted({b for ph in plan for b in ph[0]})
    seg = 0
    for ts in _sample_times(breaks):
        while seg < len(plan) - 1 and ts > plan[seg][0].t1 + 1e-9:
            _, foot, _, T_land, *_ = plan[seg]
            if foot is not None and T_land is not None:
                where[foot] = T_land
            com_from = com_target
            seg += 1
        ph, foot, T_lift, T_land, c_from, c_to = plan[seg]
        u = (ts - ph.t0) / max(ph.t1 - ph.t0, 1e-9)
        u_shift = (ts - ph.t0) / max(ph.t_shift - ph.t0, 1e-9)
        stance_feet = {j: where[j] for j in range(len(where)) if j != foot}
        swing_T = None
        on_floor = dict(enumerate(where))
        if foot is not None and T_lift is not None and T_land is not None:
            us = (ts - ph.t_lift) / (ph.t_land - ph.t_lift)
            if 0.0 < us < 1.0:
                swing_T = _swing_pose(T_lift, T_land, us, wk.step_height)
                on_floor = stance_feet
            elif us >= 1.0:
                on_floor = {**stance_feet, foot: T_land}
            stance_i = next(iter(stance_feet))
            goal = _over_stance(rm, stance_i, where[stance_i], where[foot])
        else:
            goal = np.mean([_sole_centre(rm, j, T) for j, T in on_floor.items()], axis=0)
        com_target = com_from + _quintic(u_shift) * (goal - com_from)
        centre = _interp_pose(c_from, c_to, _smooth(u))
        M = floor_transform(centre) @ T_start_inv
        com.set_target(np.array([com_target[0], com_target[1], com_z]))
        base.set_target(pin.SE3(M @ T_base0))
        constraints = []
        for j, task in enumerate(foot_tasks):
            T = on_floor.get(j, swing_T if j == foot else None)
            if T is None:
                continue
            task.set_target(pin.SE3(T[:3, :3], T[:3, 3]))
            constraints.append(task)
        for it in range(MAX_ITERATIONS):
            v = pink.solve_ik(
                config,
                [com, base, posture],
                st.dt,
                solver=st.solver,
                constraints=constraints,
                limits=limits,
                safety_break=False,
            )
            q = pin.integrate(model, q, v * st.dt)
            config.update(q)
            c_now = pin.centerOfMass(model, config.data, q)[:2]
            foot_err = max(float(np.linalg.norm(c.compute_error(config))) for c in constraints)
            com_ok = np.linalg.norm(c_now - com_target) < COM_TOLERANCE or it >= ITERATIONS
            if com_ok and foot_err < FOOT_TOLERANCE:
                break
        worst_foot = max(worst_foot, foot_err)
        c_now = np.array(pin.centerOfMass(model, config.data, q)[:2])
        times.append(ts)
        qs.append(from_walk(q))
        support.append(tuple(sorted(on_floor)))
        margins.append(com_margin(_polygon(rm, on_floor), c_now))
    qs_a = np.asarray(qs)
    old_t = np.asarray(times)
    new_t = _slowed(rm, old_t, qs_a)
    timings = [
        StepTiming(tm.step, *(float(np.interp(t, old_t, new_t)) for t in (tm.t_lift, tm.t_land)))
        for tm in timings
    ]
    return Walk(timings, new_t, qs_a, support, np.asarray(margins), where, worst_foot)


def _sample_times(breaks: list[float]) -> list[float]:
    """Sample times about :data:`SAMPLE_DT` apart that include every phase boundary [s]."""
    out = [breaks[0]]
    for a, b in zip(breaks, breaks[1:], strict=False):
        n = max(1, int(np.ceil((b - a) / SAMPLE_DT - 1e-9)))
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return out


def _slowed(rm: RobotModel, times: np.ndarray, qs: np.ndarray, speed: float = SPEED) -> np.ndarray:
    """(S,) sample times stretched where a joint would pass ``speed`` of its velocity limit.

    Slower only makes a quasi-static walk more so.
    """
    import pinocchio as pin

    limits = np.maximum(rm.model.velocityLimit[6:], 1e-9) * speed
    dts = [
        max(t1 - t0, float(np.max(np.abs(pin.difference(rm.model, a, b)[6:]) / limits)))
        for t0, t1, a, b in zip(times, times[1:], qs, qs[1:], strict=False)
    ]
    return np.concatenate([[float(times[0])], float(times[0]) + np.cumsum(dts)])


def _mean_pose(a: Pose2, b: Pose2) -> Pose2:
    d = float(np.arctan2(np.sin(b[2] - a[2]), np.cos(b[2] - a[2])))
    return ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, a[2] + d / 2)


def _interp_pose(a: Pose2, b: Pose2, u: float) -> Pose2:
    d = float(np.arctan2(np.sin(b[2] - a[2]), np.cos(b[2] - a[2])))
    return (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * d)


__all__ = ["SAMPLE_DT", "StepTiming", "Walk", "walk_steps"]
