"""A plan request resolved in one knowledge base: :class:`PlanGoal`, internal to the planner.

Users ask with a :class:`~kbtool.planning.plan_request.PlanRequest`; the
planner (:func:`kbtool.planning.planner.plan`) resolves it with
:func:`resolve_goal` (placements to world poses, the motion's target, the
object's joints now) and every attempt works on the resolved goal.  Nothing
here is asked for twice: what the user gave is read from ``goal.request``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.planning.motion_choice import find_motion
from kbtool.planning.motion_targets import resolve_target
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.transport import Destination, destination


@dataclass(frozen=True)
class PlanGoal:
    """A :class:`~kbtool.planning.plan_request.PlanRequest` resolved in a knowledge base.

    ``instance``, ``motion``, ``spot``, ``hand`` and ``hold`` are the request's.

    Attributes:
        request: what was asked.
        target: the instance the motion acts on, resolved (the request's, or
            the nearest with the motion's target role; None for a motion without one).
        bring: ``request.bring`` as a world pose, or None.
        place: ``request.place`` as a world pose, or None.
        joints: the object's joint values now (its configuration, with what
            earlier motions left) [rad] or [m].
    """

    request: PlanRequest
    target: str | None = None
    bring: Destination | None = None
    place: Destination | None = None
    joints: Mapping[str, float] = field(default_factory=dict)

    @property
    def instance(self) -> str:
        """The instance to manipulate."""
        return self.request.instance

    @property
    def motion(self) -> str | None:
        """Its motion, or None to just carry it to ``place``."""
        return self.request.motion

    @property
    def spot(self) -> str | None:
        """Where to stand first (None: the nearest spot facing the object)."""
        return self.request.spot

    @property
    def hand(self) -> str | None:
        """The hand asked for (None: the handle's, or the nearer)."""
        return self.request.hand

    @property
    def hold(self) -> str | None:
        """The instance the other hand holds, or None."""
        return self.request.hold


def resolve_goal(
    kb: KnowledgeBase,
    request: PlanRequest,
    articulation: Mapping[str, Mapping[str, float]] | None = None,
) -> PlanGoal:
    """The goal of ``request`` in ``kb``: its placements, target and joints resolved.

    Args:
        kb: the knowledge base (object poses as they are now).
        request: what to plan.
        articulation: instance -> its joint values now, for articulated objects
            a previous motion moved (default: their configurations).

    Raises:
        LookupKbError: unknown instance, motion, target, support surface or spot.
        UsageError: a target for a motion without one (or none for a motion
            that needs one), or a placement off its support surface.
    """
    entry = kb.instance(request.instance)
    joints = dict(entry.instance.configuration)
    joints.update((articulation or {}).get(request.instance, {}))
    target = request.target
    if request.motion is not None:
        target = resolve_target(kb, request.instance, find_motion(entry, request.motion), target)
    return PlanGoal(
        request,
        target,
        destination(kb, request.bring) if request.bring is not None else None,
        destination(kb, request.place) if request.place is not None else None,
        joints,
    )


__all__ = ["PlanGoal", "resolve_goal"]
