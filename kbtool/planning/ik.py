"""Whole-body inverse kinematics with pink: hands to targets, feet held, CoM over the feet.

Each solve integrates pink's differential IK (QP solved by daqp through
qpsolvers) from a start posture until the hands reach their targets:

- the feet are hard equality constraints at their current poses;
- the CoM's floor projection stays inside the support polygon by a margin
  (:class:`~kbtool.planning.barriers.SupportPolygonBarrier`);
- joint position and velocity limits hold;
- a posture task toward the reference posture keeps the motion natural.

A hand target is the pose of the hand's *grasp frame* (the hand frame times its
grasp offset).  A free axis, given in the grasp frame, is left unconstrained:
the orientation cost about it is zero.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kbtool.geometry.transforms import rotation_angle
from kbtool.planning.barriers.support_polygon_barrier import SupportPolygonBarrier
from kbtool.planning.robot_model import RobotModel, grasp_frame
from kbtool.planning.support_polygon import (
    com_margin,
    foot_corners,
    support_polygon,
)

#: Orientation cost about a free grasp axis: small, not zero, so the QP stays well posed.
FREE_AXIS_COST = 1e-3

#: A free axis this close to an axis of the grasp frame (cosine) is freed; others are held.
FREE_AXIS_ALIGNED = float(np.cos(np.radians(1.0)))

#: A solve goes on until every sole is this close to where it is held [m]: the
#: feet are linearised equality constraints, so a large last step leaves them a
#: little off; this keeps every key posture far inside the 1 mm the plan promises.
FOOT_TOLERANCE = 1e-4

#: ... and until every sole is turned less than this from how it is held [rad]: the
#: position alone lets a sole pivot about its frame's origin unchecked.
FOOT_ROTATION_TOLERANCE = 1e-4


@dataclass(frozen=True)
class HandTarget:
    """Where a hand's grasp frame must go.

    Attributes:
        hand: ``left`` or ``right`` (a hand of the profile).
        T_world_grasp: (4, 4) target of the grasp frame.
        free_axis: (3,) unit axis in the grasp frame about which rotation is
            free, or None for a rigid grasp.
        soft: a weak wish (keep an idle hand out of the way), not checked.
    """

    hand: str
    T_world_grasp: np.ndarray
    free_axis: np.ndarray | None = None
    soft: bool = False


@dataclass
class IkSettings:
    """Solver settings.

    Attributes:
        dt: integration step of the differential IK [s].
        max_iterations: most steps.
        position_tolerance: hand position error to stop at [m].
        rotation_tolerance: hand rotation error to stop at [rad].
        com_margin: required CoM margin inside the support polygon [m].
        posture_cost: weight of the posture task.
        solver: QP solver name (qpsolvers).
        avoid_collisions: a key posture that collides is solved again with
            the collision-avoidance barrier (:mod:`kbtool.planning.barriers.collision_barrier`).
    """

    dt: float = 0.05
    max_iterations: int = 300
    position_tolerance: float = 5e-4
    rotation_tolerance: float = np.radians(0.5)
    com_margin: float = 0.015
    posture_cost: float = 1e-3
    solver: str = "daqp"
    avoid_collisions: bool = True


@dataclass
class IkResult:
    """The outcome of one solve.

    Attributes:
        q: (nq,) reduced-model configuration reached.
        converged: every hand within tolerance.
        position_errors: hand -> position error [m].
        rotation_errors: hand -> rotation error, free axis exempt [rad].
        com_margin: CoM margin inside the support polygon [m].
        foot_error: largest sole displacement from where the feet are held [m].
        iterations: steps taken.
        infeasible: the QP had no solution (the feet, limits and CoM barrier conflict).
    """

    q: np.ndarray
    converged: bool
    position_errors: dict[str, float] = field(default_factory=dict)
    rotation_errors: dict[str, float] = field(default_factory=dict)
    com_margin: float = 0.0
    foot_error: float = 0.0
    iterations: int = 0
    infeasible: bool = False


def grasp_error(
    T_grasp: np.ndarray, T_target: np.ndarray, free_axis: np.ndarray | None
) -> tuple[float, float]:
    """Position [m] and rotation [rad] error of a grasp frame, the free axis exempt."""
    pos = float(np.linalg.norm(T_grasp[:3, 3] - T_target[:3, 3]))
    if free_axis is None:
        return pos, float(rotation_angle(T_target[:3, :3].T @ T_grasp[:3, :3]))
    a_t = T_target[:3, :3] @ free_axis
    a_g = T_grasp[:3, :3] @ free_axis
    return pos, float(np.arccos(np.clip(a_t @ a_g, -1.0, 1.0)))


def posture_costs(rm: RobotModel, cost: float) -> np.ndarray:
    """(nv - 6,) posture-task cost per joint: ``cost`` times the profile's ``posture_weights``.

    A joint matched by several patterns takes the factor of the last one.
    """
    model = rm.model
    out = np.full(model.nv - 6, cost)
    weights = rm.robot.profile.posture_weights
    for j in range(2, model.njoints):  # after the universe and the free flyer
        factor = 1.0
        for pattern, w in weights.items():
            if fnmatch.fnmatchcase(model.names[j], pattern):
                factor = w
        idx = model.joints[j].idx_v - 6
        out[idx : idx + model.joints[j].nv] = cost * factor
    return out


def grasp_frames(rm: RobotModel, q: np.ndarray, data: Any = None) -> dict[str, np.ndarray]:
    """World pose (4, 4) of every hand's grasp frame at the reduced configuration ``q``.

    ``data`` is a pinocchio data of the reduced model to reuse (a fresh one by default).
    """
    import pinocchio as pin

    data = rm.model.createData() if data is None else data
    pin.framesForwardKinematics(rm.model, data, q)
    return {
        h.name: data.oMf[rm.model.getFrameId(grasp_frame(h.name))].homogeneous
        for h in rm.robot.profile.hands
    }


def solve(
    rm: RobotModel,
    q0: np.ndarray,
    targets: list[HandTarget],
    settings: IkSettings | None = None,
    feet: list[np.ndarray] | None = None,
    barriers: list | None = None,
) -> IkResult:
    """Move the hands to their targets from ``q0``, feet fixed.

    Args:
        rm: the robot model.
        q0: (nq,) start configuration (reduced model).
        targets: hand targets.
        settings: solver settings.
        feet: (4, 4) world pose of each foot frame of the profile, in order, to
            hold the feet at (default: where they are at ``q0``).  Holding them
            at the stance's poses keeps the small integration drift of one
            solve from adding up over a plan.
        barriers: more pink barriers to respect (collision avoidance).

    Returns:
        The result; ``converged`` is False when a target was not reached.
    """
    import pink
    import pinocchio as pin
    from pink.exceptions import NoSolutionFound
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    st = settings or IkSettings()
    model = rm.model
    data = model.createData()
    edata = model.createData()  # for the hands' errors, apart from the IK's own
    config = pink.Configuration(model, data, q0.copy())
    profile = rm.robot.profile
    foot_tasks = []
    corners = []
    for i, foot in enumerate(profile.feet):
        task = FrameTask(foot.frame, position_cost=1.0, orientation_cost=1.0)
        if feet is None:
            T = config.get_transform_frame_to_world(foot.frame)
        else:
            T = pin.SE3(feet[i][:3, :3], feet[i][:3, 3])
        task.set_target(T)
        foot_tasks.append(task)
        corners.append(
            foot_corners(T.homogeneous, (foot.size[0], foot.size[1]), foot.offset.matrix())
        )
    planes = support_polygon(np.concatenate(corners))
    held_feet = [
        (model.getFrameId(f.frame), t.transform_target_to_world.copy())
        for f, t in zip(profile.feet, foot_tasks, strict=True)
    ]
    hand_tasks = []
    for tgt in targets:
        cost = np.ones(3)
        if tgt.free_axis is not None:  # the axis is in the grasp frame's own coordinates
            axis = np.abs(np.asarray(tgt.free_axis, dtype=float))
            k = int(np.argmax(axis))
            # the task's costs are per axis of the grasp frame: an axis askew in it (a
            # grasp pitched off the object's axis) is not freed, the target's angle is held
            if axis[k] >= FREE_AXIS_ALIGNED * np.linalg.norm(axis):
                cost[k] = FREE_AXIS_COST
        if tgt.soft:
            task = FrameTask(grasp_frame(tgt.hand), position_cost=0.05, orientation_cost=0.0)
        else:
            task = FrameTask(grasp_frame(tgt.hand), position_cost=1.0, orientation_cost=cost)
        T = tgt.T_world_grasp
        task.set_target(pin.SE3(T[:3, :3], T[:3, 3]))
        hand_tasks.append((tgt, task))
    posture = PostureTask(cost=posture_costs(rm, st.posture_cost))
    posture.set_target(rm.q_ref)
    limits = [ConfigurationLimit(model), VelocityLimit(model)]
    barrier = SupportPolygonBarrier(planes, st.com_margin, gain=0.3)

    def margin_at(qq: np.ndarray) -> float:
        pin.centerOfMass(model, data, qq)
        return com_margin(planes, data.com[0][:2])

    q = q0.copy()
    result = IkResult(q, False)
    for it in range(1, st.max_iterations + 1):
        errs = _errors(rm, q, targets, edata)
        if (
            _foot_error(edata, held_feet) <= FOOT_TOLERANCE
            and _foot_turn(edata, held_feet) <= FOOT_ROTATION_TOLERANCE
            and all(
                p <= st.position_tolerance and r <= st.rotation_tolerance for p, r in errs.values()
            )
        ):
            result.converged = True
            result.iterations = it - 1
            break
        try:
            v = pink.solve_ik(
                config,
                [t for _, t in hand_tasks] + [posture],
                st.dt,
                solver=st.solver,
                constraints=foot_tasks,
                limits=limits,
                barriers=[barrier, *(barriers or [])],
                safety_break=False,
            )
        except NoSolutionFound:  # the constraints cannot all hold from here
            result.infeasible = True
            break
        # the barrier is first order: backtrack a step that would still leave the margin
        step = 1.0
        q_new = pin.integrate(model, q, v * st.dt)
        while margin_at(q_new) < st.com_margin and margin_at(q_new) < margin_at(q) and step > 1e-3:
            step /= 2
            q_new = pin.integrate(model, q, v * st.dt * step)
        q = q_new
        config.update(q)
        result.iterations = it
    errs = _errors(rm, q, targets, edata)
    result.q = q
    result.position_errors = {h: e[0] for h, e in errs.items()}
    result.rotation_errors = {h: e[1] for h, e in errs.items()}
    result.com_margin = margin_at(q)
    result.foot_error = _foot_error(edata, held_feet)
    return result


def _foot_error(data: Any, held: list[tuple[int, Any]]) -> float:
    """Largest distance [m] of a foot frame (placed in ``data``) from where it is held."""
    return max(
        (float(np.linalg.norm(data.oMf[f].translation - T.translation)) for f, T in held),
        default=0.0,
    )


def _foot_turn(data: Any, held: list[tuple[int, Any]]) -> float:
    """Largest angle [rad] of a foot frame (placed in ``data``) from how it is held."""
    import pinocchio as pin

    return max(
        (float(np.linalg.norm(pin.log3(T.rotation.T @ data.oMf[f].rotation))) for f, T in held),
        default=0.0,
    )


def _errors(
    rm: RobotModel, q: np.ndarray, targets: list[HandTarget], data: Any
) -> dict[str, tuple]:
    frames = grasp_frames(rm, q, data)
    return {
        t.hand: grasp_error(frames[t.hand], t.T_world_grasp, t.free_axis)
        for t in targets
        if not t.soft
    }
