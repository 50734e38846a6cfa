"""Environment (scene) knowledge: the world frame, spots and placed object instances."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from kbtool.knowledge.schema.base import (
    Finite,
    Name,
    Pose,
    RelPath,
    Spot,
    StrictModel,
    SupportSurface,
)
from kbtool.knowledge.schema.object import Mobility


class ParentRef(StrictModel):
    """The frame an instance's pose is written in: another instance, or one of its links."""

    instance: Name
    link: str | None = Field(default=None, description="A link of that instance; default its base.")


class Instance(StrictModel):
    """One object placed in the environment.

    ``pose`` is the object frame in the parent frame (the world, or ``parent``).
    A movable instance's pose is its nominal one: the world state overrides it.
    """

    name: Name
    object: RelPath = Field(description="The object knowledge file.")
    pose: Pose = Field(default_factory=Pose)
    parent: ParentRef | None = None
    mobility: Mobility | None = Field(default=None, description="Override the object's default.")
    rests_on: str | None = Field(
        default=None,
        pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*/[A-Za-z_][A-Za-z0-9_\-]*$",
        description="'instance/surface': the support surface a movable instance rests on.",
    )
    supports: list[SupportSurface] = Field(
        default_factory=list, description="Support surfaces added to the object's own."
    )
    configuration: dict[str, Finite] = Field(
        default_factory=dict, description="Joint positions of an articulated instance."
    )


class Environment(StrictModel):
    """A scene: the world frame, the spots where the robot stands and the object instances."""

    kind: Literal["environment"] = Field(description="File kind; always 'environment'.")
    name: Name
    description: str = ""
    world_frame: Name = "world"
    spots: list[Spot] = Field(default_factory=list, description="Spots in the world frame.")
    instances: list[Instance] = Field(default_factory=list)
    world_state: RelPath = Field(
        default="state/world_state.yaml",
        description="Where recognition writes current poses; kbtool owns this file.",
    )


__all__ = ["Environment", "Instance", "ParentRef"]
