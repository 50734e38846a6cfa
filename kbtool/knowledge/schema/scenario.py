"""A scenario: a sequence of manipulations that ``kbtool plan --scenario`` runs end to end."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from kbtool.knowledge.schema.base import Finite, Name, Pose, StrictModel


class Placement(StrictModel):
    """Where a carried object goes: on a support surface, or relative to an instance.

    Attributes:
        surface: a support surface, ``instance/surface``: the object's frame goes to
            ``xy`` in the surface frame, turned by ``yaw`` about its normal.
        xy: position on the surface [m].
        yaw: turn about the surface normal [rad].
        relative_to: an instance: the object's frame goes to ``pose`` in its frame.
        pose: the object's pose in ``relative_to``'s frame.
        spot: where to stand there (default: the nearest spot facing it); the
            robot walks there when it is not where it stands.
    """

    surface: str | None = Field(default=None, description="Support surface 'instance/surface'.")
    xy: list[Finite] = Field(default_factory=lambda: [0.0, 0.0], min_length=2, max_length=2)
    yaw: Finite = 0.0
    relative_to: Name | None = Field(default=None, description="Instance the pose is in.")
    pose: Pose | None = None
    spot: str | None = None

    @model_validator(mode="after")
    def _one_reference(self) -> Placement:
        if (self.surface is None) == (self.relative_to is None):
            raise ValueError(
                "give exactly one of 'surface' (a support surface) or 'relative_to' (an instance)"
            )
        if self.relative_to is not None and self.pose is None:
            raise ValueError("'relative_to' needs a 'pose' in that instance's frame")
        if self.surface is not None and self.pose is not None:
            raise ValueError("'pose' goes with 'relative_to'; on a surface give 'xy' and 'yaw'")
        return self


class ScenarioStep(StrictModel):
    """One manipulation: an object, one of its motions, and how to do it.

    Attributes:
        name: the step's name.
        object: the instance to manipulate.
        motion: one of its motions (none: just carry the object to ``place``).
        bring: carry the object here (walking if needed) before the motion starts.
        place: put the object down here after the motion (walking if needed).
        spot: where to stand (default: the nearest spot facing the object).
        hand: which hand (default: the handle's, or the nearer one).
        with_vision: recognise the object in the scenario's images first.
        hold: an instance the other hand holds where it stands throughout the
            step, and lets go of at the end.
        target: the instance the motion acts on (a pour's container); default:
            the nearest instance with the motion's target role.
    """

    name: Name
    object: Name
    motion: Name | None = None
    bring: Placement | None = None
    place: Placement | None = None
    spot: str | None = None
    hand: Literal["left", "right"] | None = None
    with_vision: bool = False
    hold: Name | None = None
    target: Name | None = None
    description: str = ""

    @model_validator(mode="after")
    def _something_to_do(self) -> ScenarioStep:
        if self.motion is None and self.place is None:
            raise ValueError("give a 'motion', a 'place' to carry the object to, or both")
        return self


class Scenario(StrictModel):
    """Manipulations of one environment, planned one after the other.

    Each step starts from the object poses the previous steps left.
    """

    kind: Literal["scenario"] = Field(description="File kind; always 'scenario'.")
    name: Name
    description: str = ""
    environment: Name = Field(description="Name of the environment the steps act in.")
    steps: list[ScenarioStep] = Field(min_length=1)


__all__ = ["Placement", "Scenario", "ScenarioStep"]
