"""Contacts of the rows as played, and solved samples bridged in where they touch.

Between two rows a controller plays a cubic in time
(:func:`~kbtool.planning.played_rows.play_rows`), not the rows' own path: where
two rows are far apart (an interval the retiming gave time because the IK
moved a joint far in one sample) that cubic can swing a finger through the
furniture although both rows are clear.  :func:`played_touches` checks the
played configurations between the rows with the planner's own collision model
(the watched pairs on hulls, the exact meshes where a hull touches), the robot
against itself and every obstacle (a held object included, as an obstacle to
the hands that do not hold it).  :func:`repair_played_contacts` solves samples
inside each touching interval (the hands on the straight line between the two
rows' poses, the feet held, the collision barrier on: each checked as the
trajectory's samples are) and retimes, for at most :data:`PASSES` passes.
What still touches is reported (``Trajectory.played_depth``), never hidden.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.collision import Clearance, CollisionChecker
from kbtool.planning.feasibility import BALANCE_BAND
from kbtool.planning.ik import IkSettings, grasp_frames
from kbtool.planning.key_solver import CarriedObject
from kbtool.planning.motion_bound import displacement_bound, joint_reaches
from kbtool.planning.plan_types import Plan, PlannedStep
from kbtool.planning.played_rows import PLAYED_RATE, play_rows
from kbtool.planning.retiming import retime_plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.stance import foot_poses
from kbtool.planning.support_polygon import foot_corners
from kbtool.planning.tracker import Tracker
from kbtool.planning.trajectory import (
    SAME_FEET,
    SAMPLE_FOOT_LIMIT,
    interpolate_pose,
    reduced_configuration,
)

#: Rounds of bridging and retiming at most.
PASSES = 3

#: A touching interval is split into this many by solved samples.
PARTS = 4

#: A bridged part lasts at least this long in the planned time [s]: ``trajectory.csv``
#: writes times to 0.1 ms, which moves a 5 ms interval's accelerations by ~20 %.
MIN_PART = 0.01

#: A standing sole that moves this far between rows as played is reported (the rows
#: hold the soles to 0.5 mm) [m].
SOLE_DRIFT = 1e-3

#: What a sole that slid is reported as touching (:attr:`PlayedTouch.obstacle`).
SOLE = "floor (the sole slid)"

#: A bridge is kept only if none of its steps moves a joint more than this fraction of
#: the interval's largest change: else the solved samples did not divide the motion,
#: and retiming the jump that is left stretches it (and its drift between rows) further.
EVEN = 0.75

#: A held object counts as touching when it is played this deep in anything [m]: it
#: stands on its support when taken (depth 0), and its hand is tracked to 0.5 mm.
HELD_TOUCH = 5e-4


@dataclass(frozen=True)
class HeldSpan:
    """An object rigid in a hand between two key postures.

    Attributes:
        name: its instance name.
        mesh: its mesh in its object frame [m].
        hand: the hand that holds it.
        keys: the first and last key postures' indices in the plan (their times
            are the span's, whatever the timing).
        X_hand_object: (4, 4) the object in the hand's grasp frame.
    """

    name: str
    mesh: Any
    hand: str
    keys: tuple[int, int]
    X_hand_object: np.ndarray


def held_spans(
    rm: RobotModel,
    plan: Plan,
    carried: CarriedObject | None,
    held: tuple[CarriedObject, np.ndarray] | None = None,
) -> list[HeldSpan]:
    """Where objects move with a hand: the carried one, and the one the other hand holds.

    Args:
        rm: the robot model.
        plan: the plan (its key postures).
        carried: the manipulated object, when it is movable: rigid in the hand
            that has a target in every interval of key postures it moves over.
        held: the object the other hand holds and its (4, 4) pose in the world:
            in that hand from ``hold:close`` to ``hold:release``.
    """
    out: list[HeldSpan] = []
    keys = plan.keys
    for i, (a, b) in enumerate(zip(keys, keys[1:], strict=False)):
        if carried is None or a.T_world_object is None or b.T_world_object is None:
            continue
        holder = next(iter(b.targets), None)
        if holder is None or np.allclose(a.T_world_object, b.T_world_object, atol=1e-9):
            continue
        F = grasp_frames(rm, reduced_configuration(rm, a.q))[holder]
        out.append(
            HeldSpan(
                carried.name, carried.mesh, holder, (i, i + 1), np.linalg.inv(F) @ a.T_world_object
            )
        )
    labels = [k.label for k in keys]
    if held is not None and "hold:close" in labels and "hold:release" in labels:
        i0, i1 = labels.index("hold:close"), labels.index("hold:release")
        hand = next(iter(keys[i0].targets), None)
        if hand is not None:
            F = grasp_frames(rm, reduced_configuration(rm, keys[i0].q))[hand]
            out.append(
                HeldSpan(held[0].name, held[0].mesh, hand, (i0, i1), np.linalg.inv(F) @ held[1])
            )
    return out


@dataclass(frozen=True)
class PlayedTouch:
    """The deepest touch played inside one interval of rows.

    Attributes:
        interval: the interval's first row.
        t: the played instant [s].
        depth: how deep [m] (> 0: inside).
        robot_part: the robot's collision geometry.
        obstacle: the instance or other robot part touched.
    """

    interval: int
    t: float
    depth: float
    robot_part: str
    obstacle: str


def held_depth(checker: CollisionChecker, span: HeldSpan, T_world_object: np.ndarray) -> float:
    """How deep a held object's vertices are in the obstacles [m] (0: none inside).

    Signed distances of its mesh's vertices, at its pose ``T_world_object``
    (4, 4), into each obstacle (other than itself) whose box they reach.
    """
    import trimesh

    pts = _placed(span, T_world_object)
    depth = 0.0
    for name, _, mesh in checker.obstacles:
        if name == span.name:
            continue
        lo, hi = mesh.bounds
        near = pts[np.all((pts >= lo - 1e-9) & (pts <= hi + 1e-9), axis=1)]
        if len(near):
            depth = max(depth, float(np.max(trimesh.proximity.signed_distance(mesh, near))))
    return depth


def played_touches(
    rm: RobotModel,
    checker: CollisionChecker,
    barrier: CollisionBarrier,
    times: np.ndarray,
    qs: np.ndarray,
    spans: Sequence[tuple[HeldSpan, float, float]] = (),
    footsteps: Sequence[PlannedStep] = (),
    rate: float = PLAYED_RATE,
) -> list[PlayedTouch]:
    """The deepest touch of each interval whose played configurations touch, by interval.

    Args:
        rm: the robot model.
        checker: the plan's collision checker.
        barrier: its watched pairs (:class:`CollisionBarrier` of ``checker``).
        times: (T,) the rows' (timed) times [s].
        qs: (T, nq_full) the rows.
        spans: the held objects and their spans' start and end times [s]: each
            played where its hand puts it, touching when deeper than
            :data:`HELD_TOUCH`.
        footsteps: the plan's footsteps at ``times``: a foot not in a step is
            standing, and its sole moving more than :data:`SOLE_DRIFT` from the
            nearer row's is a touch of :data:`SOLE` (reported, not bridged).
        rate: the rate the rows are played at [Hz].
    """
    played = play_rows(times, qs, rate)
    reaches = joint_reaches(rm, checker.geom, checker.box_centres, checker.box_halves)
    rows: dict[int, _Row] = {}
    worst: dict[int, PlayedTouch] = {}
    for t, q in zip(played.times, played.q, strict=True):
        i = int(np.searchsorted(times, t, side="right")) - 1
        if i >= len(times) - 1 or t - times[i] < 1e-6:
            continue  # a row: checked when it was solved
        k = i if t - times[i] <= times[i + 1] - t else i + 1  # the nearer row
        if k not in rows:
            rows[k] = _Row.of(rm, barrier, qs[k])
        row, touches = rows[k], []
        reduced = reduced_configuration(rm, q)
        up = {s.foot for s in footsteps if s.t_lift < t < s.t_land}
        for name, drift in row.sole_drifts(rm, reduced, up):
            if drift > SOLE_DRIFT:
                touches.append(Clearance(-drift, name, SOLE))
        if row.clear <= displacement_bound(rm, reaches, qs[k], q):  # it may touch
            found = barrier.closest_pairs(reduced, limit=1, q_full=q)
            if found and float(found[0][0]) <= 0:
                exact = checker.clearance(q)
                if exact.distance <= 0:
                    touches.append(exact)
        now = [s for s, t0, t1 in spans if t0 <= t <= t1]
        frames = grasp_frames(rm, reduced) if now else {}
        for span in now:
            T = frames[span.hand] @ span.X_hand_object
            at_row = row.held(rm, checker, span)
            moved = float(np.max(np.linalg.norm(_placed(span, T) - at_row.points, axis=1)))
            if at_row.clear > moved or at_row.depth + moved <= HELD_TOUCH:
                continue  # it cannot reach anything, or no deeper than allowed
            got = checker.object_clearance(span.name, span.mesh, T)
            if got.distance <= 0:  # touching: how deep its vertices are in the obstacle
                depth = held_depth(checker, span, T)
                if depth > HELD_TOUCH:
                    touches.append(Clearance(-depth, span.name, got.obstacle))
        for c in touches:
            if i not in worst or -c.distance > worst[i].depth:
                worst[i] = PlayedTouch(i, float(t), -c.distance, c.robot_part, c.obstacle)
    return [worst[i] for i in sorted(worst)]


def _soles(rm: RobotModel, reduced: np.ndarray) -> list[np.ndarray]:
    """(4, 3) each foot's sole corners in the world at a reduced configuration [m]."""
    return [
        foot_corners(T, (f.size[0], f.size[1]), f.offset.matrix())
        for T, f in zip(foot_poses(rm, reduced), rm.robot.profile.feet, strict=True)
    ]


def _placed(span: HeldSpan, T_world_object: np.ndarray) -> np.ndarray:
    """(V, 3) the held object's vertices at its pose (4, 4) [m]."""
    return np.asarray(span.mesh.vertices) @ T_world_object[:3, :3].T + T_world_object[:3, 3]


@dataclass(frozen=True)
class _HeldAtRow:
    """A held object at a row: its vertices, its clearance and depth there [m]."""

    points: np.ndarray
    clear: float
    depth: float


@dataclass
class _Row:
    """What a row's played neighbours are bounded by: its hull clearance [m], its held objects."""

    q: np.ndarray
    clear: float
    objects: dict[str, _HeldAtRow]
    soles: list[np.ndarray]

    @classmethod
    def of(cls, rm: RobotModel, barrier: CollisionBarrier, q: np.ndarray) -> _Row:
        reduced = reduced_configuration(rm, q)
        found = barrier.closest_pairs(reduced, limit=1, q_full=q)
        return cls(q, float(found[0][0]) if found else np.inf, {}, _soles(rm, reduced))

    def sole_drifts(
        self, rm: RobotModel, reduced: np.ndarray, up: set[str]
    ) -> list[tuple[str, float]]:
        """(foot, how far its sole's corners are from this row's [m]) of the standing feet."""
        now = _soles(rm, reduced)
        return [
            (f.name, float(np.max(np.linalg.norm(a - b, axis=1))))
            for f, a, b in zip(rm.robot.profile.feet, now, self.soles, strict=True)
            if f.name not in up
        ]

    def held(self, rm: RobotModel, checker: CollisionChecker, span: HeldSpan) -> _HeldAtRow:
        """The span's object at this row (measured once)."""
        if span.name not in self.objects:
            T = grasp_frames(rm, reduced_configuration(rm, self.q))[span.hand] @ span.X_hand_object
            clear = checker.object_clearance(span.name, span.mesh, T).distance
            depth = held_depth(checker, span, T) if clear <= 0 else 0.0
            self.objects[span.name] = _HeldAtRow(_placed(span, T), clear, depth)
        return self.objects[span.name]


def bridge_samples(
    rm: RobotModel,
    checker: CollisionChecker,
    barrier: CollisionBarrier,
    settings: IkSettings,
    qa: np.ndarray,
    qb: np.ndarray,
    parts: int = PARTS,
) -> list[np.ndarray] | None:
    """(parts - 1) solved samples between two standing rows ``qa``, ``qb`` (nq_full,), or None.

    The hands go on the straight line (and the shortest rotation) between their
    poses at the two rows, the soles stay at ``qa``'s, the locked joints move
    linearly; each sample is checked for balance, soles and contacts.  None:
    the rows stand on different feet, a sample is refused, or the samples do
    not divide the motion (:data:`EVEN`).
    """
    import pinocchio as pin

    ra, rb = reduced_configuration(rm, qa), reduced_configuration(rm, qb)
    feet = foot_poses(rm, ra)
    for A, B in zip(feet, foot_poses(rm, rb), strict=True):
        if np.linalg.norm(A[:3, 3] - B[:3, 3]) > SAME_FEET:
            return None  # a step: its samples are the walk's
    Fa, Fb = grasp_frames(rm, ra), grasp_frames(rm, rb)
    tracker = Tracker(rm, settings, feet)
    q, out = ra, []
    for k in range(1, parts):
        u = k / parts
        targets = {h: interpolate_pose(Fa[h], Fb[h], u) for h in Fa}
        q_lin = pin.interpolate(rm.full, qa, qb, u)
        q = tracker.follow(q, targets, q_lin[tracker.index], barrier)
        q_full = q_lin.copy()
        q_full[tracker.index] = q
        if tracker.margin(q) < settings.com_margin - BALANCE_BAND:
            return None
        _, feet_now = tracker.frames(q)
        if any(
            np.linalg.norm(A[:3, 3] - B[:3, 3]) > SAMPLE_FOOT_LIMIT
            for A, B in zip(feet_now, feet, strict=True)
        ):
            return None
        found = barrier.closest_pairs(q, limit=1, q_full=q_full)
        if found and float(found[0][0]) <= 0 and checker.clearance(q_full).distance <= 0:
            return None
        out.append(q_full)
    path = [qa, *out, qb]
    steps = [
        float(np.max(np.abs(pin.difference(rm.full, a, b)[6:])))
        for a, b in zip(path, path[1:], strict=False)
    ]
    if max(steps) > EVEN * float(np.max(np.abs(pin.difference(rm.full, qa, qb)[6:]))):
        return None  # the IK did not divide the motion (a jump stays a jump): no better
    return out


def repair_played_contacts(
    rm: RobotModel,
    plan: Plan,
    checker: CollisionChecker,
    settings: IkSettings,
    speed: float,
    spans: Sequence[HeldSpan] = (),
    barrier: CollisionBarrier | None = None,
) -> list[PlayedTouch]:
    """Bridge and retime a retimed plan's touching intervals; the touches that remain.

    ``spans``: the held objects (:func:`held_spans`), checked as played too;
    ``barrier``: the checker's watched pairs (made from ``checker`` when None).
    Sets the trajectory's ``played_depth`` (0 when nothing touches as played) and
    ``played_sole_drift`` (0 when no standing sole slides more than :data:`SOLE_DRIFT`;
    a slide is reported, not bridged).
    """
    barrier = CollisionBarrier(rm, checker) if barrier is None else barrier
    touches: list[PlayedTouch] = []
    for rnd in range(PASSES + 1):
        tr = plan.trajectory
        assert tr is not None and tr.planned_times is not None, "the plan is retimed first"
        timed = [(s, plan.keys[s.keys[0]].t, plan.keys[s.keys[1]].t) for s in spans]
        touches = played_touches(rm, checker, barrier, tr.times, tr.q, timed, plan.footsteps)
        if not touches or rnd == PASSES:
            break
        planned, qs = list(tr.planned_times), list(tr.q)
        bridged = False
        for touch in reversed(touches):  # from the end: the indices before stay
            if touch.obstacle == SOLE:  # reported only: bridged, the slide moved elsewhere
                continue  # (Talos's wash: 2.1 mm became 3.7, and its cup drifted in the hand)
            i = touch.interval
            if planned[i + 1] - planned[i] < PARTS * MIN_PART:
                continue  # parts this short: the files' 0.1 ms times would bend their accelerations
            found = bridge_samples(rm, checker, barrier, settings, qs[i], qs[i + 1])
            if found is None:
                continue
            ts = np.linspace(planned[i], planned[i + 1], len(found) + 2)[1:-1]
            planned[i + 1 : i + 1] = list(ts)
            qs[i + 1 : i + 1] = found
            bridged = True
        if not bridged:
            break
        plan.remap_times(tr.times, tr.planned_times)  # the keys back on the planned clock
        plan.trajectory = replace(
            tr, times=np.asarray(planned), q=np.asarray(qs), planned_times=None
        )
        retime_plan(rm, plan, speed)
    tr = plan.trajectory
    assert tr is not None
    plan.trajectory = replace(
        tr,
        played_depth=max((t.depth for t in touches if t.obstacle != SOLE), default=0.0),
        played_sole_drift=max((t.depth for t in touches if t.obstacle == SOLE), default=0.0),
    )
    return touches


__all__ = [
    "PARTS",
    "PASSES",
    "HELD_TOUCH",
    "SOLE",
    "SOLE_DRIFT",
    "HeldSpan",
    "PlayedTouch",
    "bridge_samples",
    "held_depth",
    "held_spans",
    "played_touches",
    "repair_played_contacts",
]
