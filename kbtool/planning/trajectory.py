"""The trajectory between key postures: every sample a whole-body posture with the feet held.

Between two key postures that stand on the same feet, the hands' grasp
frames are interpolated in task space (position linearly, orientation along
the shortest rotation, from where forward kinematics puts them in each key
posture) and every sample is solved by a few steps of differential IK from the
previous sample, with the feet as hard equality constraints at the stance's
poses, the CoM barrier of the support polygon and joint limits active.  So the
soles stay put and the CoM margin holds at every sample, not only at the keys.
Locked joints (grippers) move linearly between their key values.  A hand that
carries the object follows the object's key-frame motion instead (its pose
interpolated between the key postures, the grasp rigid in the hand:
:mod:`kbtool.planning.hold`).  The IK of one sample is
:class:`~kbtool.planning.tracker.Tracker`; where it cannot bring a sample's soles
within :data:`SAMPLE_FOOT_LIMIT`, the segment's later attempts are tried for one
that does.

Every sample is checked for collisions: robot against itself and the fixed
objects (the watched pairs of the collision barrier, on convex hulls, and the
exact meshes when a hull touches), and the carried object while it moves.  A
segment that collides is tracked again with the collision barrier, then
with the moving hands detouring higher (:data:`DETOURS`), and when asked
(``other_paths``) on other paths of the hands (:mod:`kbtool.planning.hand_paths`),
as is then one that goes off balance; if every attempt fails the first failure
is reported.

A walk between spots (the feet move) is a stepped walk, solved and checked
sample by sample when it was planned (:mod:`kbtool.planning.stepping`); the
trajectory takes its samples.
"""

from __future__ import annotations

from contextlib import suppress
from dataclasses import dataclass, replace

import numpy as np

from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.feasibility import BALANCE_BAND, PlanningError
from kbtool.planning.hand_paths import OTHER_PATHS, hand_targets, interpolate_pose
from kbtool.planning.ik import IkSettings, grasp_frames
from kbtool.planning.key_solver import CarriedObject
from kbtool.planning.plan_types import KeyPosture, Plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import foot_poses
from kbtool.planning.timing import retimed, segment_durations
from kbtool.planning.tracker import Tracker

#: Default trajectory rate [Hz].
RATE = 20.0

#: A segment whose first clear attempt has a sample with the soles farther than this
#: from their stance poses tries the later attempts for one that holds them (half the
#: 1 mm a plan promises); when none does, the first is kept and its sole error is
#: reported (``max_foot_error_m``) [m].
SAMPLE_FOOT_LIMIT = 5e-4

#: A segment that still collides with the collision barrier on is tried again
#: with the moving hands raised by this much half-way, a detour over the obstacle [m].
DETOURS = (0.08, 0.16)

#: What joins the two key postures' labels in the name of the segment between them,
#: as a failure between them names it (``stand -> reach:pregrasp``).
BETWEEN = " -> "

#: Two key postures stand on the same feet when their soles are this close [m].
SAME_FEET = 1e-3

#: A segment is stretched for speed to at most this many times its planned
#: duration: a joint that jumps between two samples (the IK path switching
#: branches) is not smoothed by more samples, only made costlier to solve.
MAX_STRETCH = 8.0

#: A segment is solved at most this many times while it is stretched, then once
#: more with each sample's joint changes held to the speed; what is still too fast
#: is retimed interval by interval (see ``dense_trajectory``).
STRETCH_ROUNDS = 3


@dataclass(frozen=True)
class Trajectory:
    """A whole-body trajectory sampled at a rate (longer intervals where a jump was retimed).

    Attributes:
        times: (T,) sample times [s].
        q: (T, nq_full) full configurations (free flyer first).
        rate: samples per second [Hz].
        foot_error: largest sole displacement from its stance pose over the
            samples that stand still [m].
        com_margin: smallest CoM margin inside the support polygon over the samples [m].
        clearance: smallest clearance found over the samples [m] (hulls; inf when nothing
            came within the watch distance).
        zmp_margin: smallest distance of the cart-table ZMP inside the support
            polygon over the samples [m] (NaN before the dynamic retiming,
            :mod:`kbtool.planning.retiming`).
        zmp_required: the margin the retiming held the ZMP to [m] (NaN before it).
        peak_acceleration: largest joint acceleration over the samples
            [rad/s^2] or [m/s^2] (NaN before the retiming).
        peak_acceleration_ratio: that over the joint's acceleration limit.
        planned_times: (T,) the samples' times before the dynamic retiming [s]
            (the path's parameter: the planner interpolates the manipulated
            object's key poses in it), or None before the retiming.
        played_zmp_margin: the smallest cart-table ZMP margin of the rows as
            played (:mod:`kbtool.planning.played_rows`, at 100 Hz) [m] (NaN
            before the retiming).
        played_acceleration_ratio: the largest joint acceleration as played over
            its limit (NaN before the retiming).
        played_depth: the deepest contact of the rows as played between them,
            by the planner's collision model [m] (0: none; NaN: not checked).
        played_sole_drift: how far a standing sole moves between rows as played,
            where more than 1 mm [m] (0: none; NaN: not checked).
    """

    times: np.ndarray
    q: np.ndarray
    rate: float
    foot_error: float
    com_margin: float
    clearance: float
    zmp_margin: float = float("nan")
    zmp_required: float = float("nan")
    peak_acceleration: float = float("nan")
    peak_acceleration_ratio: float = float("nan")
    planned_times: np.ndarray | None = None
    played_zmp_margin: float = float("nan")
    played_acceleration_ratio: float = float("nan")
    played_depth: float = float("nan")
    played_sole_drift: float = float("nan")


def reduced_configuration(rm: RobotModel, q_full: np.ndarray) -> np.ndarray:
    """(nq,) the reduced configuration of a full one (the locked joints dropped)."""
    return np.asarray(q_full)[rm.reduced_index]


@dataclass(frozen=True)
class _Checks:
    """What every segment of one trajectory is solved and checked with."""

    rm: RobotModel
    settings: IkSettings
    checker: CollisionChecker
    barrier: CollisionBarrier
    carried: CarriedObject | None
    #: each sample's joint changes are held within ``speed`` times their velocity
    #: limits over its period (:class:`~kbtool.planning.sample_budget.SampleBudget`);
    #: None: only the IK steps' own limits
    speed: float | None = None
    #: after the straight lines, the hands' other paths are tried (and a segment off
    #: balance is tried again), :mod:`kbtool.planning.hand_paths`
    other_paths: bool = False


class _SoleSlide(Exception):
    """A sample's soles stayed farther than :data:`SAMPLE_FOOT_LIMIT` from their poses."""


@dataclass
class _Solved:
    """What the last solve of a segment found: the attempt that worked."""

    attempt: int = 0


@dataclass
class _Worst:
    """The worst values met so far over the samples."""

    foot: float = 0.0
    com: float = float("inf")
    clear: float = float("inf")


def dense_trajectory(
    rm: RobotModel,
    plan: Plan,
    checker: CollisionChecker,
    settings: IkSettings,
    rate: float = RATE,
    carried: CarriedObject | None = None,
    speed: float = 1.0,
    other_paths: bool = False,
) -> Trajectory:
    """The plan's trajectory at ``rate`` [Hz], every sample solved and checked.

    With ``other_paths`` a standing segment whose straight-line hand paths all
    collide or go off balance is tracked again on the hands' other paths
    (:mod:`kbtool.planning.hand_paths`); without, such a segment fails.

    A segment whose samples would move a joint faster than ``speed`` times its
    velocity limit is stretched (and solved again, the last time with each
    sample's joint changes held to the speed); an interval still too fast is then
    given the time it needs.  The key postures' times in ``plan`` are moved
    accordingly (a walk's solved samples and footsteps with them).

    Raises:
        PlanningError: reason ``collision`` (with the first colliding time) or
            ``balance``: a sample between two key postures is refused.
    """
    import pinocchio as pin

    barrier = CollisionBarrier(rm, checker)
    checks = _Checks(rm, settings, checker, barrier, carried, other_paths=other_paths)
    worst = _Worst()
    times: list[float] = []
    qs: list[np.ndarray] = []
    t0 = plan.keys[0].t
    new_times = [t0]
    for a, b in zip(plan.keys, plan.keys[1:], strict=False):
        duration = b.t - a.t
        feet_a = foot_poses(rm, reduced_configuration(rm, a.q))
        feet_b = foot_poses(rm, reduced_configuration(rm, b.q))
        walking = any(
            np.linalg.norm(A[:3, 3] - B[:3, 3]) > SAME_FEET
            for A, B in zip(feet_a, feet_b, strict=True)
        )
        steps = plan.dense_between(a.t, b.t) if walking else None
        last = _Solved()  # a stretched segment starts from the one solved before
        for stretch in range(STRETCH_ROUNDS):  # stretched until no joint is too fast
            n = max(1, int(np.ceil(duration * rate)))
            us = [i / n for i in range(n)]
            if steps is not None:  # a stepped walk: its samples, checked when solved
                seg = [steps.at(rm.full, a.t + u * (b.t - a.t)) for u in us]
            elif walking:  # a base transfer: rigid, checked by transport.check_walk_samples
                seg = [pin.interpolate(rm.full, a.q, b.q, u) for u in us]
            else:
                seg = _segment(checks, a, b, us, feet_a, (t0, duration), worst, last)
            per_sample = n / max(duration, 1e-9)  # samples per second
            ratio = float(segment_durations(rm, np.asarray([*seg, b.q]), speed).max()) * per_sample
            if ratio <= 1.0 + 1e-6 or walking:
                break
            capped = duration >= MAX_STRETCH * (b.t - a.t) - 1e-9
            if capped or stretch == STRETCH_ROUNDS - 1:
                # a jump stretching does not smooth (a hand the collision barrier held
                # back catching up once free): solved again with each sample's joints
                # held to the speed, so the catching up spreads over samples
                with suppress(PlanningError):  # when that collides the plain solve stands
                    slow = replace(checks, speed=speed)
                    held = _segment(slow, a, b, us, feet_a, (t0, duration), worst, last)
                    fast = segment_durations(rm, np.asarray([*held, b.q]), speed).max()
                    if fast * per_sample < ratio:
                        seg, ratio = held, fast * per_sample
                break
            duration = min(duration * ratio * 1.02, MAX_STRETCH * (b.t - a.t))
        seg_times = np.array([t0 + u * duration for u in us] + [t0 + duration])
        if not walking:  # what is left (mostly the last sample to the next key posture,
            # the tracked end off its redundancy) is given the time it needs at the speed:
            # the path is the same, those samples are farther apart than 1 / rate
            seg_times = retimed(rm, seg_times, np.asarray([*seg, b.q]), speed)
        times += list(seg_times[:-1])
        qs += seg
        t0 = float(seg_times[-1])
        new_times.append(t0)
    times.append(t0)
    qs.append(plan.keys[-1].q)
    plan.retime(np.asarray(new_times))  # the walks' samples and footsteps move with the keys
    return Trajectory(np.asarray(times), np.asarray(qs), rate, worst.foot, worst.com, worst.clear)


def _segment(
    checks: _Checks,
    a: KeyPosture,
    b: KeyPosture,
    us: list[float],
    feet: list[np.ndarray],
    clock: tuple[float, float],
    worst: _Worst,
    last: _Solved,
) -> list[np.ndarray]:
    """The samples ``us`` of one standing segment, tracked and checked (see the module doc).

    ``clock`` is the segment's start time and duration [s], for messages.
    ``last`` is what a previous solve of the segment (at another length) found:
    the attempts before the one that worked are not made again.  It is updated.
    """
    failure: PlanningError | None = None
    attempts = [(False, 0.0, "line")]
    if checks.settings.avoid_collisions:
        attempts += [(True, 0.0, "line")] + [(True, h, "line") for h in DETOURS]
    if checks.other_paths:
        attempts += list(OTHER_PATHS[: None if checks.settings.avoid_collisions else 1])
    for i in range(last.attempt, len(attempts)):
        found = _Worst()
        try:
            out = _track(checks, a, b, us, feet, clock, found, attempts[i], strict=False)
        except PlanningError as e:
            if e.reason != "collision" and not (checks.other_paths and e.reason == "balance"):
                raise
            failure = failure or e
            continue
        last.attempt = i
        if found.foot > SAMPLE_FOOT_LIMIT:  # a sole slid: a later attempt may hold it
            for j in range(i + 1, len(attempts)):
                better = _Worst()
                try:
                    out = _track(checks, a, b, us, feet, clock, better, attempts[j])
                except (PlanningError, _SoleSlide):
                    continue
                found = better
                break
        worst.foot = max(worst.foot, found.foot)
        worst.com = min(worst.com, found.com)
        worst.clear = min(worst.clear, found.clear)
        return out
    assert failure is not None
    raise failure


def _track(
    checks: _Checks,
    a: KeyPosture,
    b: KeyPosture,
    us: list[float],
    feet: list[np.ndarray],
    clock: tuple[float, float],
    worst: _Worst,
    how: tuple[bool, float, str],
    strict: bool = True,
) -> list[np.ndarray]:
    """One attempt at a segment.

    ``how`` is (collision barrier on, detour height [m], the hands' path: ``line``,
    or another of :mod:`kbtool.planning.hand_paths`).

    Raises:
        _SoleSlide: ``strict`` and a sample's soles stay off by more than
            :data:`SAMPLE_FOOT_LIMIT`.
        PlanningError: a sample collides or is off balance.
    """
    import pinocchio as pin

    rm, settings, checker, carried = checks.rm, checks.settings, checks.checker, checks.carried
    avoid, rise, path = how
    tracker = Tracker(rm, settings, feet)
    qa, qb = reduced_configuration(rm, a.q), reduced_configuration(rm, b.q)
    Fa, Fb = grasp_frames(rm, qa), grasp_frames(rm, qb)
    moving = (
        carried is not None
        and a.T_world_object is not None
        and b.T_world_object is not None
        and not np.allclose(a.T_world_object, b.T_world_object, atol=1e-9)
    )
    holder = next(iter(b.targets), None) if moving else None
    in_hand = None  # the moving object in the holder's grasp frame at a and b
    if holder is not None:
        assert a.T_world_object is not None and b.T_world_object is not None
        in_hand = (
            np.linalg.inv(Fa[holder]) @ a.T_world_object,
            np.linalg.inv(Fb[holder]) @ b.T_world_object,
        )
    budget = None  # each sample's joint changes: ``speed`` times their limits over its period
    if checks.speed is not None:
        budget = np.full(rm.model.nv, np.inf)  # the free flyer follows the feet
        budget[6:] = rm.model.velocityLimit[6:] * checks.speed * clock[1] / len(us)
    out = [a.q]
    q = qa
    label = f"{a.label}{BETWEEN}{b.label}"
    found_worst = _Worst()
    for u in us[1:]:
        q_lin = pin.interpolate(rm.full, a.q, b.q, u)
        targets = hand_targets(rm, (Fa, Fb), q_lin[tracker.index], u, path, rise)
        if in_hand is not None and holder is not None:  # the object's key-frame motion
            assert a.T_world_object is not None and b.T_world_object is not None
            T_obj_u = interpolate_pose(a.T_world_object, b.T_world_object, u)
            X = interpolate_pose(in_hand[0], in_hand[1], u)  # constant for a rigid grasp
            targets[holder] = T_obj_u @ np.linalg.inv(X)
        if rise > 0 and path != "lift":  # a detour: the moving hands pass higher in the middle
            for h, T in targets.items():
                if np.linalg.norm(Fa[h][:3, 3] - Fb[h][:3, 3]) > SAME_FEET:
                    T[2, 3] += rise * 4 * u * (1 - u)
        q = tracker.follow(
            q, targets, q_lin[tracker.index], checks.barrier if avoid else None, budget
        )
        q_full = q_lin.copy()
        q_full[tracker.index] = q  # the locked joints (grippers) as interpolated
        hands_now, feet_now = tracker.frames(q)
        t = clock[0] + u * clock[1]
        margin = tracker.margin(q)
        if margin < settings.com_margin - BALANCE_BAND:
            raise PlanningError(
                f"the trajectory {label} is off balance at t = {t:.2f} s: the centre of mass "
                f"is {margin * 100:.1f} cm inside the support polygon",
                keyframe=label,
                reason="balance",
                residual=0.0,
                hint="lower the required CoM margin, or add a key frame between them",
            )
        found = checks.barrier.closest_pairs(q, limit=1, q_full=q_full)  # grippers as they are
        clear = float(found[0][0]) if found else np.inf
        if clear <= 0:  # the hulls touch: the exact meshes decide
            exact = checker.clearance(q_full)
            if exact.distance <= 0:
                raise PlanningError(
                    f"the trajectory {label} collides at t = {t:.2f} s: {exact.robot_part} "
                    f"touches {exact.obstacle}",
                    keyframe=label,
                    reason="collision",
                    residual=0.0,
                    hint="choose another spot, or add a key frame that goes round the obstacle",
                )
            clear = exact.distance
        if moving and holder is not None and carried is not None:
            assert a.T_world_object is not None
            assert in_hand is not None  # where the hand really has the object
            T_obj = hands_now[holder] @ interpolate_pose(in_hand[0], in_hand[1], u)
            held = checker.object_clearance(carried.name, carried.mesh, T_obj)
            if held.distance <= 0:
                raise PlanningError(
                    f"the trajectory {label} collides at t = {t:.2f} s: the carried "
                    f"{carried.name} touches {held.obstacle}",
                    keyframe=label,
                    reason="collision",
                    residual=0.0,
                    hint=f"change the motion so the {carried.name} clears {held.obstacle}",
                )
            clear = min(clear, held.distance)
        errs = [
            float(np.linalg.norm(A[:3, 3] - B[:3, 3])) for A, B in zip(feet_now, feet, strict=True)
        ]
        if strict and max(errs) > SAMPLE_FOOT_LIMIT:
            raise _SoleSlide(max(errs))  # the next attempt may hold them
        found_worst.foot = max(found_worst.foot, *errs)
        found_worst.com = min(found_worst.com, margin)
        found_worst.clear = min(found_worst.clear, clear)
        out.append(q_full)
    worst.foot = max(worst.foot, found_worst.foot)
    worst.com = min(worst.com, found_worst.com)
    worst.clear = min(worst.clear, found_worst.clear)
    return out


__all__ = [
    "BETWEEN",
    "RATE",
    "Trajectory",
    "dense_trajectory",
    "interpolate_pose",
    "reduced_configuration",
]
