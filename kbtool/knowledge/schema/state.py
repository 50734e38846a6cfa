"""Files kbtool writes itself: the world state and learned colour histograms.

They are kept apart from the hand-written knowledge so that those files are
never rewritten.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from kbtool.knowledge.schema.base import Finite, Name, NonNegative, Pose, StrictModel
from kbtool.knowledge.schema.visual import HistogramLayout


class InstanceState(StrictModel):
    """The current pose of one instance and where it came from."""

    pose: Pose
    source: str = Field(default="manual", description="'recognize', 'manual', ...")
    stamp: str = Field(default="", description="ISO 8601 time of the estimate.")
    std: list[NonNegative] | None = Field(default=None, description="Posterior std per state axis.")
    top_weight: NonNegative | None = None


class RobotState(StrictModel):
    """The robot's current base pose in the world."""

    base: Pose
    source: str = "manual"
    stamp: str = ""


class WorldState(StrictModel):
    """Current poses of movable instances (and the robot), owned by kbtool."""

    kind: Literal["world_state"] = Field(description="File kind; always 'world_state'.")
    environment: Name = Field(description="Name of the environment this state belongs to.")
    instances: dict[str, InstanceState] = Field(default_factory=dict)
    robot: RobotState | None = None


class SourceImage(StrictModel):
    """One sample image a histogram was learned from."""

    path: str
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    pixels: int = Field(ge=0, description="Object pixels taken from this image.")


class Provenance(StrictModel):
    """Where a learned histogram came from."""

    tool: str = "kbtool learn-histogram"
    date: str = Field(description="ISO 8601 time of learning.")
    images: list[SourceImage] = Field(default_factory=list)
    region: str = Field(default="", description="mask, roi or pose-from, with its argument.")


class HistogramFile(HistogramLayout):
    """A colour histogram learned for one object under one lighting condition."""

    kind: Literal["histogram"] = Field(description="File kind; always 'histogram'.")
    object: Name
    condition: Name
    values: list[NonNegative]
    separability: Finite | None = Field(
        default=None, description="Bhattacharyya distance object vs background."
    )
    provenance: Provenance | None = None


__all__ = [
    "HistogramFile",
    "InstanceState",
    "Provenance",
    "RobotState",
    "SourceImage",
    "WorldState",
]
