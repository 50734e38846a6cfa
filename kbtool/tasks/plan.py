"""``plan_with_vision``: recognise the object first, then plan from where it really is.

The same arguments as :func:`kbtool.planning.planner.plan` plus the images: the
object is recognised with its own visual-cue knowledge; a result that is not
confident stops with the reason; a confident one replaces the object's pose
(in memory, and in the world state when asked) before planning.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.errors import KbError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema import Pose
from kbtool.knowledge.schema.state import InstanceState
from kbtool.knowledge.world_state import now_iso, update_world_state
from kbtool.planning.ik import IkSettings
from kbtool.planning.planner import Plan, plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.transport import Destination
from kbtool.sensors.image_sets import Frame, open_image_set
from kbtool.vision.recognition import RecognitionOptions, Recognizer


class LowConfidenceError(KbError):
    """Vision could not find the object confidently enough to plan on it.

    Attributes:
        instance: the object.
        reason: why the recognition was not confident.
    """

    def __init__(self, problem: str, *, instance: str, reason: str, **kw) -> None:  # noqa: ANN003
        self.instance = instance
        self.reason = reason
        super().__init__(problem, **kw)


@dataclass
class VisionPlan:
    """A plan made after recognition.

    Attributes:
        plan: the plan.
        prior: (4, 4) the object's pose before recognition.
        recognised: (4, 4) the pose recognition found.
        frame: the image id used.
    """

    plan: Plan
    prior: np.ndarray
    recognised: np.ndarray
    frame: int


def plan_with_vision(
    kb: KnowledgeBase,
    rm: RobotModel,
    instance: str,
    motion: str | None,
    images: Path,
    *,
    spot: str | None = None,
    hand: str | None = None,
    settings: IkSettings | None = None,
    update: bool = False,
    seed: int = 0,
    hold: str | None = None,
    bring: Destination | None = None,
    place: Destination | None = None,
) -> VisionPlan:
    """Recognise ``instance`` in the image set, then plan ``motion`` from the recognised pose.

    Every frame of the set is processed (particles carry over); the last
    readable frame decides.

    Raises:
        LowConfidenceError: the object was not recognised confidently.
        PlanningError: a key posture cannot be reached.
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
    entry = kb.instance(instance)
    prior = entry.T_world_object.copy()
    entry.T_world_object = result.T_world_object
    if update:
        assert kb.world_state_path is not None
        update_world_state(
            kb.world_state_path,
            kb.environment.name,
            {
                instance: InstanceState(
                    pose=Pose.from_matrix(result.T_world_object),
                    source="recognize",
                    stamp=now_iso(),
                    std=[float(x) for x in result.std],
                    top_weight=result.top_weight,
                )
            },
        )
    p = plan(
        kb,
        rm,
        instance,
        motion,
        spot=spot,
        hand=hand,
        settings=settings,
        hold=hold,
        bring=bring,
        place=place,
    )
    return VisionPlan(p, prior, result.T_world_object, im_id)
