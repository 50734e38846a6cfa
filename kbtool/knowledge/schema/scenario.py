"""A scenario: a sequence of manipulations that ``kbtool plan --scenario`` runs end to end."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from kbtool.knowledge.schema.base import Name, StrictModel


class ScenarioStep(StrictModel):
    """One manipulation: an object, one of its motions, and how to do it.

    Attributes:
        name: the step's name.
        object: the instance to manipulate.
        motion: one of its motions.
        spot: where to stand (default: the nearest spot facing the object).
        hand: which hand (default: the handle's, or the nearer one).
        with_vision: recognise the object in the scenario's images first.
        hold: an instance the other hand holds throughout the step.
    """

    name: Name
    object: Name
    motion: Name
    spot: str | None = None
    hand: Literal["left", "right"] | None = None
    with_vision: bool = False
    hold: Name | None = None
    description: str = ""


class Scenario(StrictModel):
    """Manipulations of one environment, planned one after the other.

    Each step starts from the object poses the previous steps left.
    """

    kind: Literal["scenario"] = Field(description="File kind; always 'scenario'.")
    name: Name
    description: str = ""
    environment: Name = Field(description="Name of the environment the steps act in.")
    steps: list[ScenarioStep] = Field(min_length=1)


__all__ = ["Scenario", "ScenarioStep"]
