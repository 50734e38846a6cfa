"""Pydantic models of every knowledge file kind, and the table from ``kind`` to model."""

from kbtool.io.strict_model import StrictModel
from kbtool.knowledge.schema.base import Pose, Spot, SupportSurface
from kbtool.knowledge.schema.environment import Environment, Instance, ParentRef
from kbtool.knowledge.schema.object import Handle, Manipulate, Motion, ObjectKnowledge
from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.schema.scenario import Scenario
from kbtool.knowledge.schema.state import HistogramFile, WorldState

#: File kind (the ``kind:`` key) -> model.  Sorted; a test keeps it so.
KINDS: dict[str, type[StrictModel]] = {
    "environment": Environment,
    "histogram": HistogramFile,
    "object": ObjectKnowledge,
    "robot": RobotProfile,
    "scenario": Scenario,
    "world_state": WorldState,
}

__all__ = [
    "KINDS",
    "Environment",
    "Handle",
    "HistogramFile",
    "Instance",
    "Manipulate",
    "Motion",
    "ObjectKnowledge",
    "ParentRef",
    "Pose",
    "RobotProfile",
    "Scenario",
    "Spot",
    "SupportSurface",
    "WorldState",
]
