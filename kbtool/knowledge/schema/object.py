"""Object knowledge: one file describes one kind of object exactly once.

It holds the shape and mobility, the manipulation knowledge (spots, handles,
the manipulate frame and its key-frame motions) and the visual-cue knowledge.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from kbtool.knowledge.schema.base import (
    Finite,
    Name,
    NonNegative,
    Pose,
    Positive,
    RelPath,
    Spot,
    StrictModel,
    SupportSurface,
    UnitVec3,
    identity_pose,
)
from kbtool.knowledge.schema.shape import Shape
from kbtool.knowledge.schema.visual import RecognitionSettings, VisualCues

Mobility = Literal["movable", "fixed"]
Hand = Literal["left", "right", "either"]


class RigidGrasp(StrictModel):
    """The hand must match the handle frame exactly."""

    type: Literal["rigid"] = "rigid"


class FreeAxisGrasp(StrictModel):
    """Any rotation about ``axis`` (handle frame) is allowed: a cup grasped anywhere round."""

    type: Literal["free_axis"]
    axis: UnitVec3 = Field(default_factory=lambda: [0.0, 0.0, 1.0])


class AngleRangeGrasp(StrictModel):
    """Rotations about ``axis`` within ``[min, max]`` [rad] of the handle frame are allowed."""

    type: Literal["angle_range"]
    axis: UnitVec3 = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    min: Finite = Field(ge=-6.2832, le=6.2832)
    max: Finite = Field(ge=-6.2832, le=6.2832)

    @model_validator(mode="after")
    def _ordered(self) -> AngleRangeGrasp:
        if self.min > self.max:
            raise ValueError(f"min ({self.min}) is greater than max ({self.max}); swap them")
        return self


GraspConstraint = Annotated[
    RigidGrasp | FreeAxisGrasp | AngleRangeGrasp, Field(discriminator="type")
]


class Approach(StrictModel):
    """How the hand comes to and leaves the handle.

    ``direction`` is the hand's direction of travel during the final approach,
    in the handle frame; the pre-grasp pose is the grasp pose moved back by
    ``pregrasp`` along it.  After release the hand moves ``retreat`` along
    ``retreat_direction`` (by default the opposite of ``direction``).
    """

    direction: UnitVec3 = Field(default_factory=lambda: [1.0, 0.0, 0.0])
    pregrasp: NonNegative = Field(default=0.08, le=1.0, description="[m]")
    retreat: NonNegative = Field(default=0.08, le=1.0, description="[m]")
    retreat_direction: UnitVec3 | None = None


class Handle(StrictModel):
    """A named grasp frame on a link.

    At the grasp, the robot hand's grasp frame (see the robot profile) coincides
    with the handle frame, up to the freedom the constraint allows.
    """

    name: Name
    link: str = Field(default="base", description="Link the handle is fixed to.")
    pose: Pose = Field(default_factory=identity_pose, description="Handle frame in the link frame.")
    hand: Hand = "either"
    constraint: GraspConstraint = Field(default_factory=RigidGrasp)
    approach: Approach = Field(default_factory=Approach)
    description: str = ""


class Keyframe(StrictModel):
    """Where the manipulate frame is at time ``t``, or the object's joints are.

    ``pose`` is relative to the manipulate frame's pose at the motion's start
    (``frame: start``) or in the motion's target frame (``frame: target``, see
    :class:`MotionTarget`).  ``joints`` gives joint values of the object's own
    articulation (a URDF shape): the handle moves with its link, and a key frame
    without ``joints`` keeps them where they are.
    """

    t: NonNegative = Field(description="Time from the motion's start [s].")
    pose: Pose = Field(default_factory=identity_pose)
    frame: Literal["start", "target"] = Field(
        default="start",
        description="What 'pose' is relative to: the motion's start, or its target's frame.",
    )
    joints: dict[str, Finite] = Field(
        default_factory=dict,
        description="Joint values of the object's articulation at this key frame [rad] or [m].",
    )

    @model_validator(mode="after")
    def _pose_or_joints(self) -> Keyframe:
        if self.joints and (self.frame != "start" or not self.pose.is_identity(1e-9)):
            raise ValueError(
                "a key frame with 'joints' moves the object's joints, not the object: "
                "leave out 'pose' and 'frame'"
            )
        return self


class MotionTarget(StrictModel):
    """What a motion acts on, e.g. a pour into a ``container``.

    The target is another instance (``--target``, a scenario step's ``target:``,
    or by default the nearest instance whose object lists ``role`` in its
    ``roles``).  Key frames with ``frame: target`` are in the target frame: the
    target's named frame ``frame`` (its ``frames:``), turned about its z axis so
    that its x axis points towards where the manipulate frame is when the
    motion starts.
    """

    role: Name = Field(description="What the target is to the motion, e.g. container.")
    frame: Name = Field(description="The target object's named frame, e.g. mouth.")


class NamedFrame(StrictModel):
    """A named frame on a link, an attention point: a cup's mouth, a bottle's spout."""

    name: Name
    link: str = "base"
    pose: Pose = Field(default_factory=identity_pose, description="The frame in the link frame.")
    description: str = ""


class Motion(StrictModel):
    """A named key-frame motion of the manipulate frame (pouring, sweeping, turning a lever)."""

    name: Name
    description: str = ""
    handles: list[str] = Field(
        default_factory=list,
        description=(
            "Handles the motion can be done with, tried in this order; empty means "
            "any of the object's handles, in their order."
        ),
    )
    target: MotionTarget | None = Field(
        default=None, description="What the motion acts on; key frames may be in its frame."
    )
    keyframes: list[Keyframe] = Field(min_length=1)

    @model_validator(mode="after")
    def _increasing_time(self) -> Motion:
        times = [k.t for k in self.keyframes]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError(
                f"keyframe times must increase strictly, got {times}; sort the keyframes by t"
            )
        if self.target is None and any(k.frame == "target" for k in self.keyframes):
            raise ValueError(
                "a key frame has 'frame: target' but the motion has no 'target'; "
                "add target: {role: ..., frame: ...}"
            )
        return self


class Manipulate(StrictModel):
    """The manipulate frame (e.g. a bottle's mouth) and the motions written relative to it."""

    link: str = "base"
    pose: Pose = Field(
        default_factory=identity_pose, description="Manipulate frame in the link frame."
    )
    motions: list[Motion] = Field(default_factory=list)


class Appearance(StrictModel):
    """How the object looks when kbtool renders it."""

    color: list[Annotated[float, Field(ge=0.0, le=1.0)]] = Field(
        default_factory=lambda: [0.7, 0.7, 0.7],
        min_length=3,
        max_length=3,
        description="Base colour, linear RGB in [0, 1].",
    )
    texture: RelPath | None = Field(
        default=None,
        description="Image (PNG or JPEG) projected on the surface, triplanar in the object frame.",
    )
    texture_size: list[Positive] = Field(
        default_factory=lambda: [0.1, 0.1],
        min_length=2,
        max_length=2,
        description="Size on the surface [m] that one copy of the texture image covers.",
    )


#: Density that gives an object's mass from its mesh volume when ``mass`` is not given [kg/m^3].
DEFAULT_DENSITY = 500.0
#: Sliding friction coefficient of an object's surface when ``friction`` is not given.
DEFAULT_FRICTION = 0.8


class ObjectKnowledge(StrictModel):
    """Everything kbtool knows about one kind of object."""

    kind: Literal["object"] = Field(description="File kind; always 'object'.")
    name: Name
    description: str = ""
    bop_id: int | None = Field(default=None, ge=1, description="BOP obj_id of this object.")
    mobility: Mobility = Field(description="Default for instances: movable or fixed.")
    solid: bool = Field(
        default=True,
        description=(
            "Whether the object is an obstacle to the planner and a body in simulation; "
            "false for what a hand or object may pass through (a stream of water: seen "
            "and drawn, never touched, not simulated as a body)."
        ),
    )
    shape: Shape
    appearance: Appearance = Field(default_factory=Appearance)
    mass: Annotated[float, Field(gt=0.0, le=10000.0, allow_inf_nan=False)] | None = Field(
        default=None,
        description=(
            "Mass [kg] for physics simulation; default: the shape's volume times "
            f"{DEFAULT_DENSITY:g} kg/m^3 (inertia from the shape at uniform density)."
        ),
    )
    friction: Annotated[float, Field(gt=0.0, le=5.0, allow_inf_nan=False)] | None = Field(
        default=None,
        description=(f"Sliding friction coefficient of the surface; default {DEFAULT_FRICTION:g}."),
    )
    handles: list[Handle] = Field(default_factory=list)
    frames: list[NamedFrame] = Field(
        default_factory=list, description="Named frames (attention points), e.g. a cup's mouth."
    )
    roles: list[Name] = Field(
        default_factory=list,
        description="What the object can be to another's motion, e.g. container (a pour's target).",
    )
    spots: list[Spot] = Field(default_factory=list, description="Spots in the object frame.")
    supports: list[SupportSurface] = Field(default_factory=list)
    manipulate: Manipulate | None = None
    visual: VisualCues = Field(default_factory=VisualCues)
    recognition: RecognitionSettings = Field(default_factory=RecognitionSettings)


__all__ = [
    "AngleRangeGrasp",
    "Appearance",
    "Approach",
    "DEFAULT_DENSITY",
    "DEFAULT_FRICTION",
    "FreeAxisGrasp",
    "GraspConstraint",
    "Hand",
    "Handle",
    "Keyframe",
    "Manipulate",
    "Mobility",
    "Motion",
    "MotionTarget",
    "NamedFrame",
    "ObjectKnowledge",
    "RigidGrasp",
]
