"""Robot profile: what kbtool needs to know of a humanoid beyond its URDF."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from kbtool.knowledge.schema.base import (
    Finite,
    Name,
    Pose,
    PositiveVec2,
    RelPath,
    StrictModel,
    identity_pose,
)


class ExampleRobotDataModel(StrictModel):
    """A model shipped by the ``example-robot-data`` package (the ``robots`` extra).

    Paths are relative to that package's ``robots/`` folder.
    """

    name: str = Field(description="The package's robot name, e.g. 'talos'.")
    urdf: str = Field(description="e.g. 'talos_data/robots/talos_reduced.urdf'.")
    srdf: str | None = Field(default=None, description="e.g. 'talos_data/srdf/talos.srdf'.")


class Gripper(StrictModel):
    """The joint that closes the hand and its open and closed positions."""

    joint: str
    open: Finite
    closed: Finite


class HandProfile(StrictModel):
    """A hand: its URDF frame and the offset from it to the grasp frame.

    The grasp frame is what handles are matched against: at a grasp it
    coincides with the handle frame.
    """

    name: Literal["left", "right"]
    frame: str = Field(description="URDF link or frame of the hand.")
    grasp_offset: Pose = Field(default_factory=identity_pose, description="Grasp frame in `frame`.")
    gripper: Gripper | None = None


class FootProfile(StrictModel):
    """A foot: its sole frame (origin on the sole, +z up) and the sole rectangle."""

    name: Literal["left", "right"]
    frame: str = Field(description="URDF link or frame on the sole.")
    size: PositiveVec2 = Field(description="Sole length (x) and width (y) [m].")
    offset: Pose = Field(
        default_factory=identity_pose, description="Centre of the sole rectangle in `frame`."
    )


class CameraProfile(StrictModel):
    """A head camera: its optical frame (z forward, x right, y down) and calibration."""

    name: Name
    frame: str = Field(description="URDF link or frame of the camera's optical frame.")
    calibration: RelPath = Field(description="ROS camera_info or OpenCV FileStorage YAML.")


class Posture(StrictModel):
    """A named reference posture (half-sitting): joint positions, or a state of the SRDF."""

    name: Name = "half_sitting"
    joints: dict[str, Finite] = Field(default_factory=dict, description="[rad] or [m].")
    srdf_state: str | None = Field(default=None, description="Group state read from the SRDF.")
    base_height: Finite | None = Field(
        default=None, description="Height of the base above the floor in this posture [m]."
    )


class RobotProfile(StrictModel):
    """A humanoid robot as kbtool uses it for recognition and planning."""

    kind: Literal["robot"] = Field(description="File kind; always 'robot'.")
    name: Name
    description: str = ""
    urdf: RelPath | None = Field(default=None, description="The URDF, relative to this file.")
    example_robot_data: ExampleRobotDataModel | None = None
    base_link: str = Field(description="The floating base link (root of the URDF tree).")
    hands: list[HandProfile] = Field(min_length=1)
    feet: list[FootProfile] = Field(min_length=1)
    cameras: list[CameraProfile] = Field(default_factory=list)
    head_frame: str | None = Field(default=None, description="Frame the cameras are mounted on.")
    reference_posture: Posture = Field(default_factory=Posture)
    posture_weights: dict[str, Annotated[float, Field(gt=0.0, le=1000.0)]] = Field(
        default_factory=dict,
        description=(
            "How much more (or less) the IK's posture task weighs on some joints: "
            "shell-style joint-name pattern -> factor, e.g. {'leg_*': 3.0}. A joint "
            "matched by several patterns takes the last one's factor."
        ),
    )
    locked_joints: list[str] = Field(
        default_factory=list, description="Joints the planner must not move (fingers, mimics)."
    )

    @model_validator(mode="after")
    def _one_model(self) -> RobotProfile:
        if (self.urdf is None) == (self.example_robot_data is None):
            raise ValueError(
                "needs exactly one of 'urdf' or 'example_robot_data'; keep one of them"
            )
        return self


__all__ = [
    "CameraProfile",
    "ExampleRobotDataModel",
    "FootProfile",
    "Gripper",
    "HandProfile",
    "Posture",
    "RobotProfile",
]
