"""Plans joined end to end: a scenario's steps and the transitions between them as one motion.

Each plan's trajectory starts and ends at rest (:mod:`kbtool.planning.retiming`),
and a transition (:mod:`kbtool.planning.transition`) starts at the posture the
plan before it ends at and ends at the one the plan after it starts at; so the
plans put one after the other, each shifted to start where the one before
ended (the shared posture kept once), are one continuous motion.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.json_file import dumps_json
from kbtool.planning.plan_types import Plan, PlannedStep
from kbtool.planning.retiming import acceleration_limits
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.zmp import dynamics_figures, sample_support

#: Two plans join when the last posture of one and the first of the next are this close
#: (max over the configuration's coordinates) [rad] or [m].
JOIN_TOLERANCE = 1e-6


@dataclass(frozen=True)
class JoinedTrajectory:
    """Plans one after the other.

    Attributes:
        times: (T,) sample times from 0 [s].
        q: (T, nq_full) full configurations.
        footsteps: every plan's footsteps, at the joined times.
        spans: per plan, its label and its (start, end) time in the joined motion [s].
    """

    times: np.ndarray
    q: np.ndarray
    footsteps: list[PlannedStep]
    spans: list[tuple[str, float, float]]


def join_plans(plans: Sequence[tuple[str, Plan]]) -> JoinedTrajectory:
    """The labelled plans' trajectories one after the other (see the module doc).

    Raises:
        ValueError: a plan has no trajectory, or does not start where the one
            before it ends.
    """
    times: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    steps: list[PlannedStep] = []
    spans: list[tuple[str, float, float]] = []
    t0 = 0.0
    for label, p in plans:
        tr = p.trajectory
        if tr is None:
            raise ValueError(f"plan {label} has no trajectory")
        shift = t0 - float(tr.times[0])
        if qs:
            if np.max(np.abs(qs[-1][-1] - tr.q[0])) > JOIN_TOLERANCE:
                raise ValueError(f"plan {label} does not start where the one before ends")
            times.append(tr.times[1:] + shift)
            qs.append(tr.q[1:])
        else:
            times.append(tr.times + shift)
            qs.append(tr.q)
        steps += [replace(s, t_lift=s.t_lift + shift, t_land=s.t_land + shift) for s in p.footsteps]
        spans.append((label, t0, float(tr.times[-1] + shift)))
        t0 = float(tr.times[-1] + shift)
    return JoinedTrajectory(np.concatenate(times), np.vstack(qs), steps, spans)


def joined_json(rm: RobotModel, joined: JoinedTrajectory) -> dict[str, Any]:
    """The joined motion's spans and its figures, JSON-ready.

    ``max_velocity_ratio``: the largest joint change between two samples over its
    velocity limit times their interval; ``min_zmp_margin_m``: the cart-table ZMP's
    smallest distance inside the soles' polygon [m]; ``max_acceleration`` [rad/s^2]
    and ``max_acceleration_ratio`` (over the joint's limit).
    """
    support = sample_support(rm, joined.times, joined.q, joined.footsteps)
    fig = dynamics_figures(rm, joined.times, joined.q, support, acceleration_limits(rm))
    return {
        "spans": [{"plan": n, "t_start": a, "t_end": b} for n, a, b in joined.spans],
        "duration_s": float(joined.times[-1]),
        "samples": len(joined.times),
        "max_velocity_ratio": float(np.max(fig.velocity_ratios, initial=0.0)),
        "min_zmp_margin_m": fig.zmp_margin,
        "max_acceleration": fig.peak_acceleration,
        "max_acceleration_ratio": fig.peak_acceleration_ratio,
    }


def trajectory_csv(joint_names: Sequence[str], times: Any, qs: Any) -> str:
    """``trajectory.csv``'s text: time [s], the base (xyz, quaternion xyzw), the joints.

    ``times`` (T,) and ``qs`` (T, nq_full): arrays or lists of numbers.
    """
    header = ["time", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]
    rows = [",".join([*header, *joint_names])]
    for t, q in zip(times, qs, strict=True):
        rows.append(",".join([f"{t:.4f}", *(f"{v:.6f}" for v in q)]))
    return "\n".join(rows) + "\n"


def write_joined(
    rm: RobotModel, joined: JoinedTrajectory, joint_names: Sequence[str], out: Path, name: str
) -> list[Path]:
    """Write ``<name>.json`` (spans, figures, footsteps) and ``trajectory.csv`` into ``out``."""
    data = joined_json(rm, joined)
    data["footsteps"] = [
        {"foot": s.foot, "walk": s.walk, "t_lift": s.t_lift, "t_land": s.t_land}
        for s in joined.footsteps
    ]
    js = out / f"{name}.json"
    write_text_atomic(js, dumps_json(data, indent=1, path=js))
    csv = out / "trajectory.csv"
    write_text_atomic(csv, trajectory_csv(joint_names, joined.times, joined.q))
    return [js, csv]


__all__ = ["JoinedTrajectory", "join_plans", "joined_json", "trajectory_csv", "write_joined"]
