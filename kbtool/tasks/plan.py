"""``plan``: one plan request, with or without recognising the object first, and its files.

:class:`PlanRequest` says what to plan; :func:`plan` is the one place that
decides between planning from the knowledge's pose and recognising the object
first (``images``): the object is recognised with its own visual-cue
knowledge, a result that is not confident stops with the reason, and a
confident one gives a knowledge base with the object at the recognised pose
(a new value, ``KnowledgeBase.with_pose``; and the world state file when
asked) to plan on.  The CLI and scenarios both go through it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import KbError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.world_state import record
from kbtool.planning import planner
from kbtool.planning.ik import IkSettings
from kbtool.planning.plan_output import write_plan
from kbtool.planning.plan_types import Plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.transport import destination
from kbtool.reports.snapshots import write_pictures
from kbtool.sensors.image_sets import Frame, open_image_set
from kbtool.tasks.plan_request import DEFAULT_RATE, PlanRequest
from kbtool.vision.recognition import RecognitionOptions, Recognizer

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
    """

    prior: np.ndarray
    T_world_object: np.ndarray
    frame: int

    @property
    def moved(self) -> float:
        """How far recognition moved the object from its prior [m]."""
        return float(np.linalg.norm(self.T_world_object[:3, 3] - self.prior[:3, 3]))


@dataclass
class PlanResult:
    """A plan, how vision placed the object (when it was asked to), and the files written."""

    plan: Plan
    recognised: Recognised | None = None
    files: list[Path] = field(default_factory=list)


def recognise_before_planning(
    kb: KnowledgeBase, instance: str, images: Path, *, update: bool = False, seed: int = 0
) -> Recognised:
    """Recognise ``instance`` in every frame of a set; the last readable frame decides.

    ``kb`` is not changed (it is immutable): the caller plans on
    ``kb.with_pose(instance, found.T_world_object)``.  With ``update``, a movable
    instance's pose is written to the world state.

    Raises:
        LowConfidenceError: no readable frame, or the object was not recognised confidently.
    """
    image_set = open_image_set(images)
    rec = Recognizer(kb, RecognitionOptions(objects=[instance], seed=seed))
    last = None
    for frame in image_set:
        if isinstance(frame, Frame):
            last = (frame.im_id, rec.process(frame).objects[0])
    if last is None:
        raise LowConfidenceError(
            f"no readable frame in '{images}'", instance=instance, reason="no image", path=images
        )
    im_id, result = last
    if not result.recognized:
        raise LowConfidenceError(
            f"'{instance}' was not recognised confidently in frame {im_id}: {result.reason}",
            instance=instance,
            reason=result.reason,
            hint="the object may be hidden or out of view; look again from another spot",
        )
    prior = kb.instance(instance).T_world_object
    if update and kb.instance(instance).mobility == "movable":  # fixed ones have no state
        assert kb.world_state_path is not None
        record(kb.world_state_path, kb.environment.name, {instance: result})
    found = Recognised(prior, result.T_world_object, im_id)
    log.info("recognised %s in frame %d, %.3f m from its prior", instance, im_id, found.moved)
    return found


def plan(
    kb: KnowledgeBase,
    rm: RobotModel,
    request: PlanRequest,
    *,
    out: Path | None = None,
    rate: float = DEFAULT_RATE,
    pictures: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> PlanResult:
    """Plan a request: recognise the object first when it names images, then plan, then write.

    Args:
        kb: the knowledge base (object poses as they are now).
        rm: the robot model.
        request: what to plan.
        out: folder for plan.json and trajectory.csv (None: no files).
        rate: trajectory rate of the files [Hz].
        pictures: with ``out``: PNG snapshots and GLB scenes of the key postures.
        progress: called with (snapshots written, snapshots total).

    Raises:
        LowConfidenceError: with images, the object was not recognised confidently.
        PlanningError: a key posture cannot be reached.
        LookupKbError: unknown instance, motion, handle or spot.
    """
    found = None
    if request.images is not None:
        found = recognise_before_planning(
            kb, request.instance, request.images, update=request.update, seed=request.seed
        )
        kb = kb.with_pose(request.instance, found.T_world_object)  # a new value
    result = planner.plan(
        kb,
        rm,
        request.instance,
        request.motion,
        spot=request.spot,
        hand=request.hand,
        settings=IkSettings(com_margin=request.com_margin),
        hold=request.hold,
        bring=destination(kb, request.bring) if request.bring else None,
        place=destination(kb, request.place) if request.place else None,
    )
    files = write_plan_files(kb, rm, result, out, rate, pictures, progress) if out else []
    return PlanResult(result, found, files)


def write_plan_files(
    kb: KnowledgeBase,
    rm: RobotModel,
    result: Plan,
    out: Path,
    rate: float = DEFAULT_RATE,
    pictures: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Write plan.json, trajectory.csv and (with ``pictures``) snapshots and scenes into ``out``."""
    files = write_plan(rm, result, out, rate)
    if pictures:
        files += write_pictures(kb, rm, result, out, progress=progress)
    return files
