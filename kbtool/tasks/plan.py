"""``plan``: one plan request, with or without recognising the objects first, and its files.

:class:`PlanRequest` says what to plan; :func:`plan` is the one place that
decides between planning from the knowledge's poses and recognising first
(``images``): the object, the motion's target (a pour's cup) and the held
object are each recognised with their own visual-cue knowledge; a result that
is not confident for any of them stops with the reason, and confident ones
replace their poses (in memory, and in the world state when asked) before
planning.  The CLI and scenarios both go through it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import KbError
from kbtool.io.staged_output import StagedOutput
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.world_state import record
from kbtool.planning import planner
from kbtool.planning.motion_targets import resolve_target
from kbtool.planning.plan_defaults import DEFAULT_RATE
from kbtool.planning.plan_output import write_plan
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.plan_types import Plan
from kbtool.planning.plan_world import PlanWorld
from kbtool.planning.robot_model import RobotModel
from kbtool.reports.snapshots import write_pictures
from kbtool.sensors.frame_selection import FrameSelection
from kbtool.sensors.image_sets import open_image_set
from kbtool.tasks.recognize_set import recognize_set
from kbtool.vision.recognition import RecognitionOptions

log = logging.getLogger(__name__)


class LowConfidenceError(KbError):
    """Vision could not find the object confidently enough to plan on it.

    Attributes:
        instance: the object.
        reason: why the recognition was not confident.
    """

    def __init__(self, problem: str, *, instance: str, reason: str, **kw: Any) -> None:
        self.instance = instance
        self.reason = reason
        super().__init__(problem, **kw)


@dataclass(frozen=True)
class Recognised:
    """Where vision found the object before planning.

    Attributes:
        prior: (4, 4) the object's pose before recognition [m].
        T_world_object: (4, 4) the pose recognition found [m].
        frame: the image id that decided.
        std_position: the largest position std of the recognised pose [m]
            (the particle filter's spread).
    """

    prior: np.ndarray
    T_world_object: np.ndarray
    frame: int
    std_position: float = 0.0

    @property
    def moved(self) -> float:
        """How far recognition moved the object from its prior [m]."""
        return float(np.linalg.norm(self.T_world_object[:3, 3] - self.prior[:3, 3]))


@dataclass
class PlanResult:
    """A plan, how vision placed the objects (when it was asked to), and the files written.

    Attributes:
        plan: the plan.
        recognised: where vision found the manipulated object, or None.
        files: the files written.
        seen: every recognised instance (the object, the target, the held one).
        world: every instance's pose and joints the plan used (recognised ones applied).
    """

    plan: Plan
    recognised: Recognised | None = None
    files: list[Path] = field(default_factory=list)
    seen: dict[str, Recognised] = field(default_factory=dict)
    world: PlanWorld | None = None


def recognise_before_planning(
    kb: KnowledgeBase,
    instance: str,
    images: Path | str,
    *,
    update: bool = False,
    seed: int = 0,
    also: Sequence[str] = (),
    progress: Callable[[int, int], None] | None = None,
    frames: FrameSelection | None = None,
) -> dict[str, Recognised]:
    """Recognise ``instance`` (and the instances in ``also``) in every frame of a set.

    The frames are recognised as ``kbtool recognize`` recognises them (one frame
    policy, :func:`~kbtool.tasks.recognize_set.frame_policy`: folder sets are
    independent shots, bags sequences), so both agree on the same images.  The
    last readable frame decides; ``frames`` picks the frames used (None: all).
    ``kb`` is not changed (it is immutable): the caller plans on
    ``kb.with_pose(name, found[name].T_world_object)``.  With ``update``, the
    movable instances' poses are written to the world state.

    Returns:
        instance -> where it was found, ``instance`` first.

    Raises:
        LowConfidenceError: no readable frame, or one of them was not recognised confidently.
    """
    names = list(dict.fromkeys([instance, *also]))
    image_set = (frames or FrameSelection()).apply(open_image_set(images))
    log.info("recognising %s in %d frames of %s", ", ".join(names), len(image_set), images)
    report = recognize_set(
        kb, image_set, RecognitionOptions(objects=names, seed=seed), progress=progress
    )
    last = (report.frames[-1].im_id, report.frames[-1].objects) if report.frames else None
    if last is None:
        raise LowConfidenceError(
            f"no readable frame in '{images}'", instance=instance, reason="no image", path=images
        )
    im_id, results = last
    by_name = {r.instance: r for r in results}
    for name in names:
        if not by_name[name].recognized:
            raise LowConfidenceError(
                f"'{name}' was not recognised confidently in frame {im_id}: {by_name[name].reason}",
                instance=name,
                reason=by_name[name].reason,
                hint="the object may be hidden or out of view; look again from another spot",
            )
    found = {}
    for name in names:
        prior = kb.instance(name).T_world_object
        std = np.asarray(by_name[name].std, dtype=float)
        n_pos = 2 if len(std) in (2, 3) else 3  # xy, xy_yaw: 2 positions; else 3
        spread = float(np.max(std[:n_pos])) if len(std) else 0.0
        found[name] = Recognised(prior, by_name[name].T_world_object, im_id, spread)
        log.info("recognised %s in frame %d, %.3f m from its prior", name, im_id, found[name].moved)
    movable = [n for n in names if kb.instance(n).mobility == "movable"]  # fixed: no state
    if update and movable:
        assert kb.world_state_path is not None
        record(
            kb.world_state_path,
            kb.environment.name,
            {n: by_name[n] for n in movable},
            root=kb.write_root,
        )
    return found


def plan(
    kb: KnowledgeBase,
    rm: RobotModel,
    request: PlanRequest,
    *,
    out: Path | str | None = None,
    rate: float = DEFAULT_RATE,
    pictures: bool = True,
    progress: PhaseProgress | None = None,
    articulation: Mapping[str, Mapping[str, float]] | None = None,
    moved: Sequence[str] = (),
    frames: FrameSelection | None = None,
) -> PlanResult:
    """Plan a request: recognise the objects first when it names images, then plan, then write.

    Args:
        kb: the knowledge base (object poses as they are now).
        rm: the robot model.
        request: what to plan.
        out: folder for plan.json and trajectory.csv (None: no files).
        rate: rate of the plan's dense trajectory and of the files [Hz].
        pictures: with ``out``: PNG snapshots and GLB scenes of the key postures.
        progress: called with (steps done, steps total, phase) as each phase
            moves: ``recognising frames`` (per frame), ``planning key postures``,
            ``writing files``, ``snapshots`` (per key posture).
        articulation: instance -> its joint values now, for articulated objects a
            previous step moved (default: their configurations).
        moved: instances a previous step moved (recorded as such in the plan's world).
        frames: with images: which frames to recognise in (None: all).

    Raises:
        LowConfidenceError: with images, the object, the target or the held
            object was not recognised confidently.
        PlanningError: a key posture cannot be reached.
        LookupKbError: unknown instance, motion, handle or spot.
    """
    out = Path(out) if out is not None else None
    target = request.target
    if request.motion is not None:  # the default target is recognised too
        motion = planner.find_motion(kb.instance(request.instance), request.motion)
        target = resolve_target(kb, request.instance, motion, target)
    seen: dict[str, Recognised] = {}
    if request.images is not None:
        also = [n for n in (target, request.hold) if n is not None]
        seen = recognise_before_planning(
            kb,
            request.instance,
            request.images,
            update=request.update,
            seed=request.seed,
            also=also,
            progress=_phase(progress, "recognising frames"),
            frames=frames,
        )
        for name, where in seen.items():
            kb = kb.with_pose(name, where.T_world_object)  # a new value each
    log.info("planning %s %s", request.instance, request.motion or "(carry)")
    if progress is not None:
        progress(0, 1, "planning key postures")
    solved: list[str] = []

    def on_key(key: Any) -> None:  # the number of key postures is known only at the end
        solved.append(key.label)
        if progress is not None:
            progress(len(solved), 0, f"planning key postures: {key.label}")
        log.info("key posture %d solved: %s", len(solved), key.label)

    result = planner.plan(
        kb,
        rm,
        request.updated(target=target),  # the default target, recognised above too
        articulation=articulation,
        rate=rate,
        uncertainty={n: r.std_position for n, r in seen.items()},
        on_key=on_key,
    )
    log.info("planned %d key postures", len(result.keys))
    if progress is not None:
        progress(1, 1, "planning key postures")
    world = PlanWorld.of(kb, articulation=articulation, vision=seen, moved=moved)
    files = write_plan_files(kb, rm, result, out, rate, pictures, progress, world) if out else []
    return PlanResult(result, seen.get(request.instance), files, seen, world)


#: A progress callback that also names the phase: ``(done, total, phase)``.
PhaseProgress = Callable[[int, int, str], None]


def _phase(progress: PhaseProgress | None, phase: str) -> Callable[[int, int], None] | None:
    """A ``(done, total)`` callback reporting into ``progress`` under ``phase``."""
    if progress is None:
        return None
    report = progress

    def update(done: int, total: int) -> None:
        report(done, total, phase)

    return update


def write_plan_files(
    kb: KnowledgeBase,
    rm: RobotModel,
    result: Plan,
    out: Path,
    rate: float = DEFAULT_RATE,
    pictures: bool = True,
    progress: PhaseProgress | None = None,
    world: PlanWorld | None = None,
) -> list[Path]:
    """Write plan.json, trajectory.csv and (with ``pictures``) snapshots and scenes into ``out``.

    Everything is written into a hidden folder beside ``out`` and moved into
    place at the end: a full or read-only disk, an error or SIGTERM leaves
    ``out`` as it was (never a plan.json without its pictures). With ``world``
    (the poses and joints the plan used), plan.json records it and the pictures
    draw it, whatever ``kb`` holds.

    Returns:
        The files written (their final paths in ``out``).

    Raises:
        WriteError: ``out`` cannot be written (``write-failed``, naming ``out``).
    """
    with StagedOutput(out) as stage:
        files = write_plan_into(kb, rm, result, stage.tmp, rate, pictures, progress, world)
    return [out / f.relative_to(stage.tmp) for f in files]


def write_plan_into(
    kb: KnowledgeBase,
    rm: RobotModel,
    result: Plan,
    folder: Path,
    rate: float = DEFAULT_RATE,
    pictures: bool = True,
    progress: PhaseProgress | None = None,
    world: PlanWorld | None = None,
) -> list[Path]:
    """Write a plan's files straight into ``folder`` (a staging folder, see write_plan_files)."""
    log.info("writing plan.json and trajectory.csv to %s", folder)
    if progress is not None:
        progress(0, 1, "writing files")
    files = write_plan(rm, result, folder, rate, world.to_json() if world is not None else None)
    if world is not None:
        kb = world.apply(kb)
    if pictures:
        log.info("rendering %d snapshots", len(result.keys))
        files += write_pictures(kb, rm, result, folder, progress=_phase(progress, "snapshots"))
    return files
