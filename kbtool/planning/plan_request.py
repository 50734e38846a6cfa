"""What ``plan`` is asked to do: :class:`PlanRequest`, the one plan request type.

A plan is asked for the same way everywhere: ``kbtool plan`` builds a
:class:`PlanRequest` from its options, a scenario step is turned into one
(:meth:`PlanRequest.from_step`), :func:`kbtool.tasks.plan.plan` (``kbtool.plan``)
takes one, and so does the planner itself
(:func:`kbtool.planning.planner.plan`), which resolves it in the knowledge
base into its internal :class:`~kbtool.planning.plan_goal.PlanGoal`.

A request is a frozen pydantic model: unknown fields, NaN, a negative CoM
margin, a seed out of range or a request with nothing to do raise a
:class:`~kbtool.errors.UsageError` naming the field (``key``), never a
pydantic error.  No planner and no numpy are imported here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, StrictBool, ValidationError, field_validator, model_validator
from pydantic_core import PydanticUndefined

from kbtool.errors import UsageError
from kbtool.io.seed import check_seed
from kbtool.io.strict_model import StrictModel
from kbtool.knowledge.schema.base import Name
from kbtool.knowledge.schema.scenario import Placement, ScenarioStep
from kbtool.planning.plan_defaults import (
    DEFAULT_COM_MARGIN,
    DEFAULT_RATE,
    MAX_COM_MARGIN,
    Hand,
)


class PlanRequest(StrictModel):
    """What to plan: an object, one of its motions, and how to do it.

    Built with keywords, e.g. ``PlanRequest(instance="tea_bottle", motion="pour",
    hold="cup")``; frozen (change one with :meth:`updated`, which checks again).

    Attributes:
        instance: the instance to manipulate.
        motion: one of its motions (None: just carry it to ``place``).
        spot: where to stand first, ``instance/spot`` (default: the nearest
            spot facing the object).
        hand: ``left`` or ``right`` (default: the handle's, or the nearer).
        hold: another instance the other hand grasps where it stands, keeps
            there for the whole plan and lets go of at the end (the paper's cup
            held while pouring).
        bring: carry the object here before the motion (its key frames are
            relative to this pose; walking there if needed).
        place: put the object down here after the motion (walking if needed).
        target: the instance the motion acts on, e.g. the cup a pour goes into
            (default: the nearest instance with the motion's target role); only
            with a motion.
        images: recognise the object (and the target and the held object) in
            this image set first (None: plan from the knowledge's poses).
        update: with ``images``: write the recognised poses to the world state.
        seed: seed of the recognition, 0 .. 2**32 - 1.
        com_margin: required CoM margin inside the support polygon [m],
            0 .. 0.5.

    Raises:
        UsageError: a field that is unknown, of the wrong type, NaN or out of
            range (``key`` names it), nothing to plan (no motion and no
            place), a target without a motion, ``update`` without ``images``,
            or ``hold`` naming the object itself.
    """

    instance: Name
    motion: Name | None = None
    spot: str | None = Field(default=None, min_length=1, max_length=200)
    hand: Hand | None = None
    hold: Name | None = None
    bring: Placement | None = None
    place: Placement | None = None
    target: Name | None = None
    images: Path | None = None
    update: StrictBool = False
    seed: int = 0
    com_margin: float = Field(
        default=DEFAULT_COM_MARGIN, ge=0.0, le=MAX_COM_MARGIN, allow_inf_nan=False
    )

    @classmethod
    def from_step(
        cls, step: ScenarioStep, images: Path | str | None = None, *, seed: int = 0
    ) -> PlanRequest:
        """The request of a scenario step.

        Args:
            step: the step.
            images: the scenario's image set, used when the step is ``with_vision``.
            seed: seed of the recognition.
        """
        return cls(
            instance=step.object,
            motion=step.motion,
            spot=step.spot,
            hand=step.hand,
            hold=step.hold,
            bring=step.bring,
            place=step.place,
            target=step.target,
            images=Path(images) if step.with_vision and images is not None else None,
            seed=seed,
        )

    def updated(self, **changes: Any) -> PlanRequest:
        """A copy with ``changes`` applied, checked as a new request.

        Raises:
            UsageError: as the constructor.
        """
        return type(self)(**{**dict(self), **changes})

    @model_validator(mode="wrap")
    @classmethod
    def _located(cls, data: Any, handler: Any) -> Any:
        # pydantic's errors become a usage error naming the field
        try:
            return handler(data)
        except ValidationError as e:
            raise _usage_error(e) from e

    @field_validator("seed", mode="before")
    @classmethod
    def _whole_seed(cls, value: object) -> int:
        return check_seed(value)  # a bool, a float or a str is not a seed

    @model_validator(mode="after")
    def _something_to_do(self) -> PlanRequest:
        if self.motion is None and self.place is None:
            raise UsageError(
                f"nothing to plan for '{self.instance}': give a motion, a place, or both",
                key="motion",
                hint="e.g. kbtool plan tea_bottle pour",
            )
        if self.motion is None and self.target is not None:
            raise UsageError(
                "a target goes with a motion", key="target", hint="give the motion, e.g. pour"
            )
        if self.update and self.images is None:
            raise UsageError("update needs images to recognise the object in", key="update")
        if self.hold is not None and self.hold == self.instance:
            raise UsageError(
                f"the other hand cannot hold '{self.hold}': it is the object manipulated",
                key="hold",
                hint="hold another instance, or leave hold out",
            )
        return self


def _usage_error(e: ValidationError) -> UsageError:
    """The first of pydantic's errors as a usage error naming its field."""
    first = e.errors()[0]
    key = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in first["loc"])[1:] or None
    field = PlanRequest.model_fields.get(str(first["loc"][0])) if first["loc"] else None
    expected = None
    if field is not None and field.annotation is not None:
        expected = getattr(field.annotation, "__name__", None) or str(field.annotation)
    default = field.default if field is not None else PydanticUndefined
    return UsageError(
        f"plan request: {first['msg']}, got {str(first.get('input'))[:60]}",
        key=key,
        expected=expected,
        hint="see PlanRequest's fields"
        + ("" if default in (PydanticUndefined, None) else f" (default {default!r})"),
    )


__all__ = ["DEFAULT_COM_MARGIN", "DEFAULT_RATE", "Hand", "PlanRequest"]
