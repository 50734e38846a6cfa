"""Dynamic retiming: the trajectory's samples given times a humanoid can follow.

The samples (every one solved and checked, see :mod:`kbtool.planning.trajectory`)
stay as they are; only their times change.  The path through them is a cubic
spline of the joints (and of the CoM) over their planned times, and TOPP-RA
(``toppra``) finds the fastest time law along it with the motion at rest at
both ends and, at every sample:

- every joint within ``speed`` times its velocity limit;
- every joint's acceleration within ``acceleration`` times its limit (the
  profile's ``acceleration_limit`` and ``acceleration_limits``);
- the cart-table ZMP at least :data:`~kbtool.planning.zmp.ZMP_MARGIN` (plus
  :data:`PLAN_MARGIN`) inside the support polygon of the soles on the floor;
- the same for the ZMP with the body's centroidal angular momentum
  (:func:`~kbtool.planning.zmp.angular_momentum_terms`): a trunk that pitches
  fast moves the ZMP by centimetres the cart-table model does not see.

What a controller playing the samples sees is their finite differences, not the
spline: those are measured (:func:`~kbtool.planning.zmp.dynamics_figures`) and a
sample still beyond a limit gets a tighter bound in the next round
(:data:`ROUNDS`).  A sample whose CoM alone is closer than the margin to the
polygon's edge keeps its static margin as the bound (no timing can do better;
the planner's CoM margin keeps this from happening).
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from kbtool.planning.feasibility import PlanningError
from kbtool.planning.path_constraints import (
    GridConstraint,
    acceleration_rows,
    fastest_time_law,
    speed_bound,
    zmp_rows,
)
from kbtool.planning.plan_types import Plan, PlannedStep
from kbtool.planning.played_rows import play_rows, played_figures, row_excess
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.zmp import (
    ZMP_MARGIN,
    DynamicsFigures,
    SampleSupport,
    angular_momentum_terms,
    centroidal_turns,
    dynamics_figures,
    finite_accelerations,
    polygon_margins,
    sample_support,
    tangent_steps,
)

#: The ZMP is planned this much farther inside than :data:`ZMP_MARGIN` requires [m]:
#: the samples' finite differences are not the spline's derivatives.
PLAN_MARGIN = 0.002

#: Fraction of the acceleration limits the retiming plans for.
ACCELERATION = 0.9

#: The largest fraction of an acceleration limit a retimed sample is accepted at: a
#: strict margin below the limit, so the files' rounding of the times (0.1 ms) and
#: the central differences across a join of two plans cannot take it past 1.
ACCELERATION_KEPT = 0.99

#: A sample this little beyond a bound (a fraction of it) is within: the files
#: round times to 0.1 ms and joints to 1e-6.
ACCEPT = 5e-3

#: The ZMP is accepted this much beyond its margin [m]: the files' rounding of the
#: times moves the finite-difference accelerations by up to 0.4 %.
ROUNDING = 2e-4

#: The first and last intervals are made at most this many times longer than their
#: rest-to-rest cap where the played figures ask for them slower.
END_STRETCH = 1.0

#: Rounds of TOPP-RA, each tightening the bounds where the samples went beyond.
ROUNDS = 10


@dataclass(frozen=True)
class Retimed:
    """The samples' new times and their dynamic figures.

    Attributes:
        times: (T,) new sample times [s], from the first sample's time.
        figures: the ZMP, acceleration and velocity figures at those times.
        zmp_required: the margin the ZMP was held to [m].
        played: the same figures of the rows as played
            (:mod:`kbtool.planning.played_rows`), at its instants.
    """

    times: np.ndarray
    figures: DynamicsFigures
    zmp_required: float
    played: DynamicsFigures


def retime_plan(rm: RobotModel, plan: Plan, speed: float = 0.9) -> None:
    """Retime a plan's dense trajectory (:func:`retime_dynamics`), its keys and steps with it.

    Raises:
        PlanningError: reason ``dynamics`` (see :func:`retime_dynamics`).
    """
    tr = plan.trajectory
    assert tr is not None, "the dense trajectory is made first"
    done = retime_dynamics(rm, tr.times, tr.q, plan.footsteps, speed)
    plan.remap_times(tr.times, done.times)
    fig = done.figures
    plan.trajectory = replace(
        tr,
        times=done.times,
        zmp_margin=fig.zmp_margin,
        zmp_required=done.zmp_required,
        peak_acceleration=fig.peak_acceleration,
        peak_acceleration_ratio=fig.peak_acceleration_ratio,
        planned_times=tr.times,
        played_zmp_margin=done.played.zmp_margin,
        played_acceleration_ratio=done.played.peak_acceleration_ratio,
    )


def acceleration_limits(rm: RobotModel) -> np.ndarray:
    """(nv_full - 6,) each actuated joint's acceleration limit from the profile.

    ``acceleration_limit`` for every joint, then the patterns of
    ``acceleration_limits`` (the last matching one wins) [rad/s^2] or [m/s^2].
    """
    profile = rm.robot.profile
    out = np.full(rm.full.nv - 6, float(profile.acceleration_limit))
    for j in range(2, rm.full.njoints):
        for pattern, value in profile.acceleration_limits.items():
            if fnmatch.fnmatchcase(rm.full.names[j], pattern):
                iv = rm.full.joints[j].idx_v - 6
                out[iv : iv + rm.full.joints[j].nv] = value
    return out


def retime_dynamics(
    rm: RobotModel,
    times: np.ndarray,
    qs: np.ndarray,
    footsteps: Sequence[PlannedStep] = (),
    speed: float = 0.9,
    acceleration: float = ACCELERATION,
) -> Retimed:
    """New times for the samples so the motion is dynamically feasible (see the module doc).

    Args:
        rm: the robot model.
        times: (T,) planned sample times [s], increasing.
        qs: (T, nq_full) the samples.
        footsteps: the plan's footsteps at the planned times (a foot is off
            the floor between its lift and landing).
        speed: fraction of the velocity limits.
        acceleration: fraction of the acceleration limits.

    Raises:
        PlanningError: reason ``dynamics``: TOPP-RA finds no time law (a path
            that no timing makes feasible).
    """
    times = np.asarray(times, dtype=float)
    # the planned times, as the path's parameter (two samples at one time: 1 µs apart)
    ss = np.concatenate([[0.0], np.cumsum(np.maximum(np.diff(times), 1e-6))])
    support = sample_support(rm, times, qs, footsteps)
    steps = tangent_steps(rm, qs)[:, 6:]
    h = np.diff(ss)[:, None]
    dq, d2q = steps / h, finite_accelerations(ss, steps)
    dc = np.diff(support.com, axis=0) / h
    d2c = finite_accelerations(ss, np.diff(support.com, axis=0))
    turns = centroidal_turns(rm, qs)  # the path's: the same whatever its timing
    spin = angular_momentum_terms(ss, *turns, support)
    vmax = np.maximum(rm.full.velocityLimit[6:], 1e-9)
    amax = acceleration_limits(rm)
    static = polygon_margins(support.planes, support.com[:, :2])
    want = ZMP_MARGIN + PLAN_MARGIN
    required = np.minimum(ZMP_MARGIN, static - 1e-4)  # the CoM's own margin where it is less
    margins = np.minimum(want, static - 1e-4)  # what is planned for
    v_scale = np.full(len(ss), speed)
    a_scale = np.full(len(ss), acceleration)
    cap = np.ones(len(ss))  # the path speed's own bound at each sample (played figures)
    best: tuple[float, np.ndarray, DynamicsFigures, DynamicsFigures] | None = None
    for _ in range(ROUNDS):
        vlim = vmax[None, :] * v_scale[:, None]
        new_times, sd = _toppra(
            ss, (dq, d2q, dc, d2c), support, margins, vlim, amax * a_scale[:, None], spin, cap
        )
        new_times = times[0] + new_times
        fig = dynamics_figures(rm, new_times, qs, support, amax, steps, turns)
        excess = _excess(fig, required, speed)
        played = play_rows(new_times, qs)
        pfig = played_figures(rm, played, (new_times, times), footsteps, amax, support)
        p_excess = row_excess(played, _played_excess(pfig), len(ss))
        score = max(float(np.max(excess)), float(np.max(p_excess)))
        if best is None or score < best[0]:
            best = (score, new_times, fig, pfig)
        if score <= 1.0 + ACCEPT:
            break
        over = excess > 1.0
        spread = over | np.roll(over, 1) | np.roll(over, -1)  # the neighbours share the sample
        a_scale[spread] /= np.maximum(excess[spread], 1.05) ** 1.0
        v_scale[spread] /= np.sqrt(np.maximum(excess[spread], 1.05))
        worst = np.minimum(fig.zmp_margins, fig.spin_zmp_margins)
        short = np.maximum(required + ROUNDING - worst, 0.0) + 5e-4  # what it lacked
        margins[over] = np.minimum(margins[over] + short[over], static[over] - 1e-4)
        # what is played scales with the path speed squared (slowed by s: the
        # accelerations and the ZMP's pull by 1 / s^2): the rows it depends on are slowed
        slow = p_excess > 1.0
        cap[slow] = np.minimum(
            cap[slow], sd[slow] / np.sqrt(np.maximum(p_excess[slow], 1.05) * 1.05)
        )
    assert best is not None
    return Retimed(best[1], best[2], float(np.min(required)), best[3])


def _played_excess(fig: DynamicsFigures) -> np.ndarray:
    """(P,) how far beyond its bounds each played instant is (<= 1 within).

    The ZMP is held to :data:`~kbtool.planning.zmp.ZMP_MARGIN` (or the CoM's
    own margin where that is less), the accelerations to their limits and the
    velocities to theirs; the ZMP's excess is its pull toward the edge over
    what the margin allows (it scales with the path speed squared).
    """
    need = np.minimum(ZMP_MARGIN + ROUNDING, fig.static_margins - 1e-4)
    pull = fig.static_margins - fig.zmp_margins
    zmp = np.where(
        fig.zmp_margins < need,
        np.maximum(pull / np.maximum(fig.static_margins - need, 1e-4), 1.0 + 2 * ACCEPT),
        0.0,
    )
    acc = fig.acceleration_ratios * (1 + ACCEPT) / ACCELERATION_KEPT
    v = np.concatenate([fig.velocity_ratios, [0.0]])
    v = np.maximum(v, np.concatenate([[0.0], fig.velocity_ratios])) * (1 + ACCEPT)
    return np.maximum.reduce([zmp, acc, v])


def _excess(fig: DynamicsFigures, required: np.ndarray, speed: float) -> np.ndarray:
    """(T,) how far beyond its bounds each sample is (<= 1 within)."""
    worst = np.minimum(fig.zmp_margins, fig.spin_zmp_margins)  # both ZMPs count
    zmp = (fig.static_margins - worst) / np.maximum(
        fig.static_margins - required, 1e-4
    )  # the ZMP's pull toward the edge over what the margin allows
    short = worst < required + ROUNDING
    zmp = np.where(short, np.maximum(zmp, 1.0 + 2 * ACCEPT), 0.0)
    v = np.concatenate([fig.velocity_ratios, [0.0]]) / speed
    v = np.maximum(v, np.concatenate([[0.0], fig.velocity_ratios]) / speed)
    # accepted within 1 + ACCEPT: the limits themselves are kept, not ACCEPT beyond them,
    # and the accelerations at most ACCELERATION_KEPT of theirs
    acc = fig.acceleration_ratios * (1 + ACCEPT) / ACCELERATION_KEPT
    return np.maximum.reduce([zmp, acc, v * (1 + ACCEPT)])


def _toppra(
    ss: np.ndarray,
    derivatives: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    support: SampleSupport,
    margins: np.ndarray,
    vmax: np.ndarray,
    amax: np.ndarray,
    spin: tuple[np.ndarray, np.ndarray],
    cap: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(T,) times from 0 of the fastest time law along the grid ``ss`` (T,), and its (T,) speeds.

    ``derivatives``: the joints' slopes (T-1, n) and second derivatives (T, n),
    the CoM's (T-1, 3) and (T, 3); ``vmax``, ``amax``: (T, n) limits at each
    sample; ``margins``: (T,) the ZMP's [m]; ``spin``: the angular momentum's
    terms (:func:`~kbtool.planning.zmp.angular_momentum_terms`), a second ZMP bound;
    ``cap``: (T,) each sample's largest path speed ``ds/dt`` (1: as planned).
    """
    dq, d2q, dc, d2c = derivatives
    planes, floor = support.planes, support.floor
    sd = fastest_time_law(
        ss,
        [
            GridConstraint(
                ss, None, speed_bound(dq, vmax) * np.stack([np.ones_like(cap), cap**2], 1)
            ),
            GridConstraint(ss, acceleration_rows(dq, d2q, amax)),
            GridConstraint(ss, zmp_rows(support.com, dc, d2c, floor, planes, margins)),
            GridConstraint(
                ss, zmp_rows(support.com, dc + spin[0], d2c + spin[1], floor, planes, margins)
            ),
        ],
    )
    if sd is None or np.any(~np.isfinite(sd)):
        raise PlanningError(
            "no timing of the trajectory keeps its ZMP inside the feet and its joints "
            "within their speed and acceleration limits",
            keyframe="trajectory",
            reason="dynamics",
            residual=0.0,
            hint="raise the profile's acceleration limits, or the required CoM margin",
        )
    sd = np.maximum(sd, 0.0)
    h = np.diff(ss)
    dt = 2 * h / np.maximum(sd[1:] + sd[:-1], 1e-9)
    # toppra's solver can slow the sample next to a rest end to nothing when that
    # end's interval is a jump (one transition took 29 minutes): the first and last
    # intervals take at most 3 times a rest-to-rest move of their joints at their
    # limits and of the CoM at 0.05 m/s^2 (well within what the ZMP margin allows)
    joints = np.sqrt(np.max(np.abs(dq) * h[:, None] / amax[1:], axis=1))
    com = np.sqrt(np.linalg.norm(dc, axis=1) * h / 0.05)
    end = np.maximum(6 * np.maximum(joints, com), h)
    for i in (0, len(dt) - 1):  # longer where the played figures slowed its ends, at most
        # END_STRETCH times (PCHIP leaves a row at rest with the slope of its neighbours:
        # slowing the end interval only scales that start by 1 / s)
        dt[i] = min(dt[i], end[i] * min(1.0 / max(min(cap[i], cap[i + 1]), 1e-6), END_STRETCH))
    return np.concatenate([[0.0], np.cumsum(dt)]), sd


__all__ = [
    "ACCELERATION",
    "PLAN_MARGIN",
    "Retimed",
    "acceleration_limits",
    "retime_dynamics",
    "retime_plan",
]
