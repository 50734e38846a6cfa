"""Whether a simulated step succeeded: every measure against its limit, with the reason.

:func:`judge_step` turns a :class:`~kbtool.simulation.simulator.StepRecord` into
:class:`Check` results; a step succeeds only if every check holds.  The limits
are the module constants below (SI units).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.simulation.measures import pose_change
from kbtool.simulation.simulator import StepRecord
from kbtool.simulation.step_plan import StepPlan

#: Most the base may tilt beyond the plan's tilt [rad] (10 deg).
MAX_TILT_ERROR = np.radians(10.0)
#: Most the base may be off the plan's base [m].
MAX_BASE_ERROR = 0.05
#: Least CoM margin inside the feet's contact polygon [m] (0: over the support).
MIN_COM_MARGIN = 0.0
#: Longest time the CoM may be outside the support, e.g. between contacts of a step [s].
MAX_COM_OUTSIDE = 0.1
#: Most a foot may slide on the floor while it stands [m].
MAX_FOOT_SLIP = 0.01
#: Deepest contact penetration accepted [m] (MuJoCo's soft contacts sink ~1 mm under a foot).
MAX_PENETRATION = 0.005
#: Most a held object may shift in the hand [m] and turn [rad] ...
MAX_HELD_SHIFT, MAX_HELD_TURN = 0.02, np.radians(10.0)
#: ... and beyond this shift it is dropped [m].
DROPPED_SHIFT = 0.05
#: Placed objects must end this close to the plan's pose [m], [rad].
MAX_PLACE_SHIFT, MAX_PLACE_TURN = 0.01, np.radians(5.0)
#: An object not (yet) grasped must stay this still [m], [rad].
MAX_PUSH_SHIFT, MAX_PUSH_TURN = 0.01, np.radians(5.0)
#: An articulated object's joint must end this close to its target [rad] or [m].
MAX_JOINT_ERROR = 0.05
#: During the pour the mouth must be over the opening (within its radius less this) [m] ...
POUR_MARGIN = 0.005
#: ... and tilted to the plan's tilt less this [rad].
POUR_TILT_SLACK = np.radians(15.0)
#: Longest total time a servo may ask for more than its effort limit [s].
MAX_SATURATED = 0.1


@dataclass(frozen=True)
class Check:
    """One measure of one step.

    Attributes:
        name: what is checked (``upright``, ``com_over_support``, ...).
        ok: whether it held.
        value: the worst value measured.
        limit: its limit.
        unit: of value and limit.
        reason: a sentence saying what happened (when it failed, why).
    """

    name: str
    ok: bool
    value: float
    limit: float
    unit: str
    reason: str


def _upright(rec: StepRecord) -> list[Check]:
    s = rec.samples
    tilt = max((x.base_tilt - x.planned_tilt for x in s), default=0.0)
    base = max((x.base_error for x in s), default=0.0)
    dt = s[1].t - s[0].t if len(s) > 1 else 0.0
    outside = sum(dt for x in s if x.com_margin < MIN_COM_MARGIN)
    worst = min((x.com_margin for x in s), default=0.0)
    slip = max((x.foot_slip for x in s), default=0.0)
    fell = " the robot fell" if rec.fell else ""
    return [
        Check(
            "upright",
            not rec.fell and tilt <= MAX_TILT_ERROR and base <= MAX_BASE_ERROR,
            float(np.degrees(tilt)),
            float(np.degrees(MAX_TILT_ERROR)),
            "deg",
            f"base tilted {np.degrees(tilt):.1f} deg beyond the plan, {base * 100:.1f} cm off "
            f"it{fell}" + (f" at t = {rec.t_end:.2f} s" if rec.fell else ""),
        ),
        Check(
            "com_over_support",
            outside <= MAX_COM_OUTSIDE,
            outside,
            MAX_COM_OUTSIDE,
            "s",
            f"CoM outside the feet's support for {outside:.2f} s (worst margin "
            + ("no foot on the floor" if np.isinf(worst) else f"{worst * 100:.1f} cm")
            + ")",
        ),
        Check(
            "foot_slip",
            slip <= MAX_FOOT_SLIP,
            slip * 1000,
            MAX_FOOT_SLIP * 1000,
            "mm",
            f"a standing foot slid {slip * 1000:.1f} mm",
        ),
    ]


def _penetration(rec: StepRecord) -> Check:
    worst = max(rec.samples, key=lambda x: x.penetration, default=None)
    depth = worst.penetration if worst else 0.0
    where = (
        f" ({worst.penetration_bodies[0]} in {worst.penetration_bodies[1]} at t = {worst.t:.2f} s)"
        if worst and depth > 0
        else ""
    )
    return Check(
        "penetration",
        depth <= MAX_PENETRATION,
        depth * 1000,
        MAX_PENETRATION * 1000,
        "mm",
        f"deepest contact {depth * 1000:.1f} mm{where}",
    )


def _torques(rec: StepRecord) -> Check:
    s = rec.samples
    dt = s[1].t - s[0].t if len(s) > 1 else 0.0
    over = [x for x in s if x.torque_ratio > 1.0]
    peak = max(s, key=lambda x: x.torque_ratio, default=None)
    ratio = peak.torque_ratio if peak else 0.0
    return Check(
        "joint_torques",
        len(over) * dt <= MAX_SATURATED,
        ratio,
        1.0,
        "x effort",
        f"servos asked up to {ratio:.2f} x the URDF effort"
        + (f" ({peak.torque_joint}), over it for {len(over) * dt:.2f} s" if peak else ""),
    )


def _grasps(rec: StepRecord, step: StepPlan) -> list[Check]:
    out = []
    for g in step.grasps:
        if g.instance not in rec.start:
            continue  # not a free body (the lever): its joint target judges the grasp
        before = [
            x.moved[g.instance] for x in rec.samples if g.instance in x.moved and x.t < g.t_close
        ]
        if before:
            shift = max(d for d, _ in before)
            turn = max(a for _, a in before)
            out.append(
                Check(
                    f"{g.instance}_still_before_grasp",
                    shift <= MAX_PUSH_SHIFT and turn <= MAX_PUSH_TURN,
                    shift * 100,
                    MAX_PUSH_SHIFT * 100,
                    "cm",
                    f"{g.instance} pushed {shift * 100:.1f} cm and {np.degrees(turn):.0f} deg "
                    f"by the {g.hand} hand before its fingers closed",
                )
            )
        held = [x.held[g.instance] for x in rec.samples if g.instance in x.held]
        if not held and rec.t_end < g.t_close:
            continue
        shift = max((d for d, _ in held), default=np.inf)
        turn = max((a for _, a in held), default=np.inf)
        dropped = shift > DROPPED_SHIFT
        out.append(
            Check(
                f"{g.instance}_held",
                shift <= MAX_HELD_SHIFT and turn <= MAX_HELD_TURN,
                shift * 100,
                MAX_HELD_SHIFT * 100,
                "cm",
                (f"{g.instance} dropped: " if dropped else f"{g.instance} ")
                + f"moved {shift * 100:.1f} cm and {np.degrees(turn):.0f} deg in the {g.hand} "
                f"hand ({rec.grasps.get(g.hand, 'fingers')})",
            )
        )
    return out


def _placed(rec: StepRecord, step: StepPlan) -> list[Check]:
    out = []
    for name, T_plan in step.placed.items():
        if name not in rec.end:
            continue
        shift, turn = pose_change(T_plan, rec.end[name])
        out.append(
            Check(
                f"{name}_placed",
                shift <= MAX_PLACE_SHIFT and turn <= MAX_PLACE_TURN,
                shift * 100,
                MAX_PLACE_SHIFT * 100,
                "cm",
                f"{name} ended {shift * 100:.1f} cm and {np.degrees(turn):.1f} deg from its "
                "planned pose",
            )
        )
    involved = {g.instance for g in step.grasps} | set(step.placed)
    for name, T0 in rec.start.items():
        if name in involved or name not in rec.end:
            continue
        shift, turn = pose_change(T0, rec.end[name])
        if shift > MAX_PUSH_SHIFT or turn > MAX_PUSH_TURN:
            out.append(
                Check(
                    f"{name}_untouched",
                    False,
                    shift * 100,
                    MAX_PUSH_SHIFT * 100,
                    "cm",
                    f"{name}, which the plan does not touch, moved {shift * 100:.1f} cm",
                )
            )
    return out


def _joints(rec: StepRecord, step: StepPlan) -> list[Check]:
    out = []
    for name, targets in step.joint_targets.items():
        for joint, target in targets.items():
            got = rec.end_joints.get(name, {}).get(joint)
            err = abs(got - target) if got is not None else np.inf
            out.append(
                Check(
                    f"{name}_{joint}",
                    err <= MAX_JOINT_ERROR,
                    float(got) if got is not None else float("nan"),
                    float(target),
                    "rad",
                    f"{joint} ended at "
                    + (f"{got:.3f}" if got is not None else "?")
                    + f" rad, target {target:.3f} rad",
                )
            )
    return out


def _pour(rec: StepRecord, step: StepPlan, opening: float) -> list[Check]:
    pour = step.pour
    if pour is None or rec.t_end < pour.t0:  # no pour planned, or the simulation ended before it
        return []
    window = [x.pour for x in rec.samples if x.pour is not None]
    if not window:
        return [Check("pour", False, np.inf, opening, "cm", "no sample in the pouring window")]
    off = max(p[0] for p in window)
    low = min(p[1] for p in window)
    tilt = min(p[2] for p in window)
    ok = off <= opening - POUR_MARGIN and low > 0.0 and tilt >= pour.tilt - POUR_TILT_SLACK
    return [
        Check(
            "pour",
            ok,
            off * 100,
            (opening - POUR_MARGIN) * 100,
            "cm",
            f"mouth up to {off * 100:.1f} cm off the {pour.target}'s axis (opening radius "
            f"{opening * 100:.1f} cm), lowest {low * 100:.1f} cm over it, tilted at least "
            f"{np.degrees(tilt):.0f} deg (plan {np.degrees(pour.tilt):.0f})",
        )
    ]


def judge_step(rec: StepRecord, step: StepPlan, opening: float = 0.0) -> list[Check]:
    """Every check of a simulated step.

    Args:
        rec: what happened.
        step: what was planned.
        opening: radius of the pour target's opening [m] (pours only).
    """
    return [
        *_upright(rec),
        _penetration(rec),
        _torques(rec),
        *_grasps(rec, step),
        *_placed(rec, step),
        *_joints(rec, step),
        *_pour(rec, step, opening),
    ]
