"""A plan on disk: JSON (key postures with their checks, and the trajectory) and a joint CSV."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.json_file import dumps_json
from kbtool.planning.joined_trajectory import trajectory_csv
from kbtool.planning.plan_types import Plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.trajectory import Trajectory


def trajectory_samples(rm: RobotModel, plan: Plan, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """The plan's trajectory: its dense one (see :mod:`kbtool.planning.trajectory`) if made.

    Returns:
        times (T,) [s] and full configurations (T, nq_full); without a dense
        trajectory, the joint-space interpolation of :func:`interpolate` at ``rate`` [Hz].
    """
    if plan.trajectory is not None:
        return plan.trajectory.times, plan.trajectory.q
    return interpolate(rm, plan, rate)


def interpolate(rm: RobotModel, plan: Plan, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """The joint-space interpolation between the key postures at ``rate`` [Hz] (the reference).

    Between two key postures the configurations are interpolated (the free
    flyer on SE(3) by pinocchio); where the plan has samples solved one by one
    (a stepped walk, :class:`~kbtool.planning.plan_types.DenseSegment`), the
    trajectory is interpolated between those samples instead.

    Returns:
        times (T,) [s] and configurations (T, nq_full).
    """
    import pinocchio as pin

    times, qs = [], []
    for a, b in zip(plan.keys, plan.keys[1:], strict=False):
        n = max(1, int(np.ceil((b.t - a.t) * rate)))
        seg = plan.dense_between(a.t, b.t)
        for i in range(n):
            t = a.t + i / n * (b.t - a.t)
            times.append(t)
            qs.append(
                pin.interpolate(rm.full, a.q, b.q, i / n) if seg is None else seg.at(rm.full, t)
            )
    times.append(plan.keys[-1].t)
    qs.append(plan.keys[-1].q)
    return np.asarray(times), np.asarray(qs)


def footsteps_json(plan: Plan) -> list[dict[str, Any]]:
    """The plan's footsteps: walk, foot, landing pose (x, y, yaw) and times."""
    out = []
    for st in plan.footsteps:
        T = st.T_world_foot
        out.append(
            {
                "walk": st.walk,
                "foot": st.foot,
                "xyz": [float(v) for v in T[:3, 3]],
                "yaw": float(np.arctan2(T[1, 0], T[0, 0])),
                "t_lift": st.t_lift,
                "t_land": st.t_land,
            }
        )
    return out


def velocity_ratio(rm: RobotModel, times: np.ndarray, qs: np.ndarray) -> float:
    """Largest joint speed along a trajectory as a fraction of its limit (<= 1 is fine)."""
    import pinocchio as pin

    worst = 0.0
    limits = np.maximum(rm.full.velocityLimit[6:], 1e-9)
    for t0, t1, a, b in zip(times, times[1:], qs, qs[1:], strict=False):
        if t1 <= t0:
            continue
        v = pin.difference(rm.full, a, b)[6:] / (t1 - t0)
        worst = max(worst, float(np.max(np.abs(v) / limits)))
    return worst


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


#: A played contact deeper than this makes a plan not executable [m].
PLAYED_DEPTH_LIMIT = 1e-3


def played_misses(tr: Trajectory | None) -> list[str]:
    """What the rows as played miss, in words (empty: executable as played, or not retimed).

    The ZMP at least the margin the retiming held it to (1 cm, or the CoM's own
    where that is less) inside the soles, every joint within its acceleration
    limit, nothing deeper than :data:`PLAYED_DEPTH_LIMIT` in anything.
    """
    if tr is None or not np.isfinite(tr.played_zmp_margin):
        return []
    out = []
    if tr.played_zmp_margin < tr.zmp_required - 2e-4:
        out.append(
            f"the ZMP comes {tr.played_zmp_margin * 100:.2f} cm inside the soles "
            f"({tr.zmp_required * 100:.1f} cm required)"
        )
    if tr.peak_acceleration_ratio > 1.0 + 5e-3:  # the retiming's best round, at the rows
        out.append(f"a joint accelerates at {tr.peak_acceleration_ratio:.2f} of its limit at a row")
    if tr.played_acceleration_ratio > 1.0 + 5e-3:
        out.append(f"a joint accelerates at {tr.played_acceleration_ratio:.2f} of its limit")
    if np.isfinite(tr.played_depth) and tr.played_depth > PLAYED_DEPTH_LIMIT:
        out.append(f"a contact {tr.played_depth * 1000:.1f} mm deep between rows")
    if np.isfinite(tr.played_sole_drift) and tr.played_sole_drift > PLAYED_DEPTH_LIMIT:
        out.append(f"a standing sole slides {tr.played_sole_drift * 1000:.1f} mm between rows")
    return out


def dynamics_json(tr: Trajectory | None) -> dict[str, Any]:
    """The trajectory's dynamic figures (:mod:`kbtool.planning.retiming`); None when not retimed.

    ``min_zmp_margin_m``: the cart-table ZMP's smallest distance inside the support
    polygon [m]; ``zmp_margin_required_m``: what it was held to [m];
    ``max_acceleration``: the largest joint acceleration [rad/s^2] (or [m/s^2]);
    ``max_acceleration_ratio``: the largest over its joint's limit (<= 1 is within);
    ``played``: the same as the rows are played (by a shape-preserving cubic at
    100 Hz, as ``kbtool simulate`` plays them): ``min_zmp_margin_m``,
    ``max_acceleration_ratio`` and ``deepest_contact_m`` (the planner's
    collision model between the rows; 0 when nothing touches), ``sole_drift_m``
    (a standing sole's largest slide between rows where over 1 mm; 0: none), ``executable``
    and ``misses`` (:func:`played_misses`).
    """
    nan = float("nan")
    return {
        "min_zmp_margin_m": _finite_or_none(tr.zmp_margin if tr else nan),
        "zmp_margin_required_m": _finite_or_none(tr.zmp_required if tr else nan),
        "max_acceleration": _finite_or_none(tr.peak_acceleration if tr else nan),
        "max_acceleration_ratio": _finite_or_none(tr.peak_acceleration_ratio if tr else nan),
        "played": {
            "min_zmp_margin_m": _finite_or_none(tr.played_zmp_margin if tr else nan),
            "max_acceleration_ratio": _finite_or_none(tr.played_acceleration_ratio if tr else nan),
            "deepest_contact_m": _finite_or_none(tr.played_depth if tr else nan),
            "sole_drift_m": _finite_or_none(tr.played_sole_drift if tr else nan),
            "executable": not played_misses(tr) if tr else None,
            "misses": played_misses(tr),
        },
    }


def within_limits(rm: RobotModel, q: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether every joint of a full configuration is within its limits."""
    lo, hi = rm.full.lowerPositionLimit[7:], rm.full.upperPositionLimit[7:]
    return bool(np.all(q[7:] >= lo - tol) and np.all(q[7:] <= hi + tol))


def plan_json(rm: RobotModel, plan: Plan, rate: float) -> dict[str, Any]:
    """The plan as JSON-ready data (the trajectory at its own rate when it is dense)."""
    times, qs = trajectory_samples(rm, plan, rate)
    tr = plan.trajectory
    keys = []
    for k in plan.keys:
        keys.append(
            {
                "label": k.label,
                "t": k.t,
                "base": {"xyz": [float(v) for v in k.q[:3]], "quat": [float(v) for v in k.q[3:7]]},
                "joints": dict(zip(plan.joint_names, (float(v) for v in k.q[7:]), strict=True)),
                "checks": {
                    "hand_error_m": k.position_error,
                    "hand_error_deg": {
                        h: float(np.degrees(v)) for h, v in k.rotation_error.items()
                    },
                    "com_margin_m": k.com_margin,
                    "clearance_m": k.clearance if np.isfinite(k.clearance) else None,
                    "within_joint_limits": within_limits(rm, k.q),
                },
            }
        )
        if tr is not None and tr.planned_times is not None:  # the key's time on the path
            keys[-1]["t_planned"] = float(np.interp(k.t, tr.times, tr.planned_times))
        if k.T_world_object is not None:  # where the manipulated object is (the viewer moves it)
            keys[-1]["T_world_object"] = [[float(v) for v in row] for row in k.T_world_object]
    return {
        "tool": "kbtool plan",
        "robot": plan.robot,
        "instance": plan.instance,
        "motion": plan.motion,
        "hand": plan.hand,
        "spot": plan.spot,
        "end_spot": plan.end_spot or plan.spot,
        "held": plan.held,
        "handle": plan.handle,
        "held_handle": plan.held_handle,
        "target": plan.target,
        "object_joints": plan.object_joints,
        "grasps": plan.grasps,
        "perception_margin_m": plan.perception_margins,
        "joint_names": plan.joint_names,
        "keyframes": keys,
        "footsteps": footsteps_json(plan),
        "walk_min_com_margin_m": min(
            (float(np.min(seg.com_margins)) for seg in plan.dense if len(seg.com_margins)),
            default=None,
        ),
        "trajectory": {
            "rate_hz": tr.rate if tr is not None else rate,
            "dense": tr is not None,
            "max_foot_error_m": tr.foot_error if tr is not None else None,
            "min_com_margin_m": tr.com_margin if tr is not None else None,
            "max_velocity_ratio": velocity_ratio(rm, times, qs),
            **dynamics_json(tr),
            "planned_times": (
                [float(t) for t in tr.planned_times]
                if tr is not None and tr.planned_times is not None
                else None
            ),
            "times": [float(t) for t in times],
            "q": [[float(v) for v in q] for q in qs],
        },
    }


def write_plan(
    rm: RobotModel, plan: Plan, out: Path, rate: float, world: dict[str, Any] | None = None
) -> list[Path]:
    """Write ``plan.json`` and ``trajectory.csv`` into ``out`` (atomically); returns them.

    ``world`` (a :meth:`~kbtool.planning.plan_world.PlanWorld.to_json`) is stored
    under the key ``world``: the poses and joints the plan was made with.
    """
    data = plan_json(rm, plan, rate)
    if world is not None:
        data["world"] = world
    js = out / "plan.json"
    write_text_atomic(js, dumps_json(data, indent=1, path=js))
    csv = out / "trajectory.csv"
    times, qs = data["trajectory"]["times"], data["trajectory"]["q"]
    write_text_atomic(csv, trajectory_csv(plan.joint_names, times, qs))
    return [js, csv]
