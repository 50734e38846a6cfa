"""What ``plan`` is asked to do: the one plan request type, and the defaults it shares.

:class:`PlanRequest` is how a plan is asked for everywhere: ``kbtool plan``
builds one from its options, a scenario step is turned into one
(:meth:`PlanRequest.from_step`), :func:`kbtool.tasks.plan.plan` takes one and
:func:`kbtool.planning.planner.plan_request` plans one (resolving it into the
planner's :class:`~kbtool.planning.plan_goal.PlanGoal`).

Light on purpose (no planner, no numpy): the CLI imports it to build its
options without slowing ``kbtool --help``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from kbtool.errors import UsageError
from kbtool.io.seed import check_seed

if TYPE_CHECKING:
    from kbtool.knowledge.schema.scenario import Placement, ScenarioStep

Hand = Literal["left", "right"]

DEFAULT_RATE = 20.0
"""Trajectory rate of the written files [Hz]."""
DEFAULT_COM_MARGIN = 0.015
"""Required CoM margin inside the support polygon [m] (``IkSettings.com_margin``)."""


@dataclass(frozen=True)
class PlanRequest:
    """What to plan.

    Attributes:
        instance: the instance to manipulate.
        motion: one of its motions (None: just carry it to ``place``).
        spot: where to stand first (default: the nearest spot facing the object).
        hand: ``left`` or ``right`` (default: the handle's, or the nearer).
        hold: an instance the other hand holds where it stands, then lets go.
        bring: carry the object here before the motion.
        place: put the object down here after the motion.
        images: recognise the object (and the target and the held object) in
            this image set first (None: plan from the knowledge's poses).
        update: with ``images``: write the recognised pose to the world state.
        com_margin: required CoM margin inside the support polygon [m].
        seed: seed of the recognition.
        target: the instance the motion acts on, e.g. the cup a pour goes into
            (default: the nearest instance with the motion's target role).
    """

    instance: str
    motion: str | None = None
    spot: str | None = None
    hand: Hand | None = None
    hold: str | None = None
    bring: Placement | None = None
    place: Placement | None = None
    images: Path | None = None
    update: bool = False
    com_margin: float = DEFAULT_COM_MARGIN
    seed: int = 0
    target: str | None = None

    @classmethod
    def from_step(cls, step: ScenarioStep, images: Path | str | None = None) -> PlanRequest:
        """The request of a scenario step (``images`` used when the step is ``with_vision``)."""
        return cls(
            step.object,
            step.motion,
            spot=step.spot,
            hand=step.hand,
            hold=step.hold,
            bring=step.bring,
            place=step.place,
            images=Path(images) if step.with_vision and images is not None else None,
            target=step.target,
        )

    def __post_init__(self) -> None:
        if isinstance(self.images, str):  # str or Path, as every path kbtool takes
            object.__setattr__(self, "images", Path(self.images))
        check_seed(self.seed)
        if self.motion is None and self.place is None:
            raise UsageError(
                f"nothing to plan for '{self.instance}': give a motion, a place, or both",
                hint="e.g. kbtool plan tea_bottle pour",
            )
        if self.hand not in (None, "left", "right"):
            raise UsageError(f"hand must be left or right, not '{self.hand}'", key="hand")
        if self.update and self.images is None:
            raise UsageError("update needs images to recognise the object in", key="update")
