"""``plan_with_vision``: recognise the objects first, then plan from where they really are.

The same arguments as :func:`kbtool.planning.planner.plan` plus the images: the
object, the motion's target (a pour's cup) and the held object are each
recognised with their own visual-cue knowledge; a result that is not confident
for any of them stops with the reason; confident ones replace their poses (in
memory, and in the world state when asked) before planning.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.errors import KbError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema import Pose
from kbtool.knowledge.schema.state import InstanceState
from kbtool.knowledge.world_state import now_iso, update_world_state
from kbtool.planning.ik import IkSettings
from kbtool.planning.motion_targets import resolve_target
from kbtool.planning.planner import Plan, find_motion, plan
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.trajectory import RATE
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
        poses: every recognised instance (the object first) -> ``(prior, recognised)``,
            (4, 4) each, world frame.
    """

    plan: Plan
    prior: np.ndarray
    recognised: np.ndarray
    frame: int
    poses: dict[str, tuple[np.ndarray, np.ndarray]]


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
    rate: float = RATE,
    target: str | None = None,
    articulation: Mapping[str, Mapping[str, float]] | None = None,
) -> VisionPlan:
    """Recognise ``instance`` (and the target and held object), then plan from their poses.

    Every frame of the set is processed (particles carry over); the last
    readable frame decides.  The motion's target is resolved first (the one
    given, or the nearest with its role), so the default target is recognised too.

    Raises:
        LowConfidenceError: the object, the target or the held object was not
            recognised confidently.
        PlanningError: a key posture cannot be reached.
    """
    if motion is not None:
        target = resolve_target(kb, instance, find_motion(kb.instance(instance), motion), target)
    names = list(dict.fromkeys(n for n in (instance, target, hold) if n is not None))
    image_set = open_image_set(images)
    rec = Recognizer(kb, RecognitionOptions(objects=names, seed=seed))
    last = None
    for frame in image_set:
        if isinstance(frame, Frame):
            last = (frame.im_id, rec.process(frame).objects)
    if last is None:
        raise LowConfidenceError(
            f"no readable frame in '{images}'", instance=instance, reason="no image", path=images
        )
    im_id, results = last
    seen = {r.instance: r for r in results}
    for name in names:
        r = seen[name]
        if not r.recognized:
            raise LowConfidenceError(
                f"'{name}' was not recognised confidently in frame {im_id}: {r.reason}",
                instance=name,
                reason=r.reason,
                hint="the object may be hidden or out of view; look again from another spot",
            )
    poses = {}
    for name in names:
        entry = kb.instance(name)
        poses[name] = (entry.T_world_object.copy(), seen[name].T_world_object)
        entry.T_world_object = seen[name].T_world_object
    result = seen[instance]
    prior = poses[instance][0]
    if update:
        assert kb.world_state_path is not None
        update_world_state(
            kb.world_state_path,
            kb.environment.name,
            {
                name: InstanceState(
                    pose=Pose.from_matrix(seen[name].T_world_object),
                    source="recognize",
                    stamp=now_iso(),
                    std=[float(x) for x in seen[name].std],
                    top_weight=seen[name].top_weight,
                )
                for name in names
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
        rate=rate,
        target=target,
        articulation=articulation,
    )
    return VisionPlan(p, prior, result.T_world_object, im_id, poses)
