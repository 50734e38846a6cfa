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
    Vec2,
    identity_pose,
)

#: A joint's acceleration limit when the profile gives none [rad/s^2] or [m/s^2]:
#: URDFs carry no acceleration limits; this is well within what humanoid arm and
#: leg drives reach (HRP-2's, Talos's), and manipulation needs far less.
DEFAULT_ACCELERATION_LIMIT = 10.0


class ExampleRobotDataModel(StrictModel):
    """A model shipped by the ``example-robot-data`` package (the ``robots`` extra).

    Paths are relative to that package's ``robots/`` folder.
    """

    name: str = Field(description="The package's robot name, e.g. 'talos'.")
    urdf: str = Field(description="e.g. 'talos_data/robots/talos_reduced.urdf'.")
    srdf: str | None = Field(default=None, description="e.g. 'talos_data/srdf/talos.srdf'.")


class Gripper(StrictModel):
    """The joint that closes the hand, its open and closed positions, and the joints that follow.

    URDF ``<mimic>`` joints follow the gripper joint by themselves; a hand whose
    fingers are separate joints (no mimic) lists them in ``follow``: each moves
    linearly from its open to its closed value as the gripper joint does.
    """

    joint: str
    open: Finite
    closed: Finite
    follow: dict[str, Vec2] = Field(
        default_factory=dict,
        description=(
            "Finger joints that close with the gripper joint: joint -> its open and "
            "closed values, in rad or m (for fingers without a URDF <mimic>)."
        ),
    )


class HandProfile(StrictModel):
    """A hand: its URDF frame, the offset from it to the grasp frame, and its gripper.

    The grasp frame is what handles are matched against: at a grasp it
    coincides with the handle frame.  Its x axis is the approach (out of the
    palm, between the fingers), its z axis the axis the fingers close round,
    its y axis the closing direction.  The planner fits each grasp to the
    handle's geometry: it moves the grasp frame along x (and y) until the open
    hand clears the object, and closes the gripper only until the ``contacts``
    touch it.  A hand without a gripper cannot grasp.
    """

    name: Literal["left", "right"]
    frame: str = Field(description="URDF link or frame of the hand.")
    grasp_offset: Pose = Field(default_factory=identity_pose, description="Grasp frame in `frame`.")
    gripper: Gripper | None = None
    contacts: list[str] = Field(
        default_factory=list,
        description=(
            "Links that may touch a grasped object (finger pads): names or shell-style "
            "patterns; default: the links the gripper joint (and its mimic joints) move."
        ),
    )


class FootProfile(StrictModel):
    """A foot: its frame and the sole rectangle, ``offset`` from it.

    The sole frame is ``frame`` times ``offset``: its origin is the centre of
    the sole rectangle, on the sole, +x forward, +z up.  A foot frame that is
    the ankle rather than the sole needs an ``offset`` with the ankle height
    as ``-z``.
    """

    name: Literal["left", "right"]
    frame: str = Field(description="URDF link or frame of the foot.")
    size: PositiveVec2 = Field(description="Sole length (x) and width (y) [m].")
    offset: Pose = Field(
        default_factory=identity_pose,
        description="Centre of the sole rectangle, on the sole, in `frame` (z too).",
    )


class CameraProfile(StrictModel):
    """A head camera: its optical frame (z forward, x right, y down) and calibration.

    ``frame`` must be an optical frame (REP-103: z forward, x right, y down);
    a body-convention camera frame (x forward, z up) needs ``optical_offset``,
    usually ``{rpy: [-1.5708, 0, -1.5708]}``.
    """

    name: Name
    frame: str = Field(description="URDF link or frame of the camera.")
    calibration: RelPath = Field(description="ROS camera_info or OpenCV FileStorage YAML.")
    optical_offset: Pose | None = Field(
        default=None,
        description="The optical frame in `frame`, when `frame` is not an optical frame.",
    )

    def optical_in_frame(self) -> Pose:
        """The optical frame in ``frame`` (identity when ``frame`` is the optical frame)."""
        return self.optical_offset if self.optical_offset is not None else identity_pose()


class Posture(StrictModel):
    """A named reference posture (half-sitting): joint positions, or a state of the SRDF."""

    name: Name = "half_sitting"
    joints: dict[str, Finite] = Field(default_factory=dict, description="[rad] or [m].")
    srdf_state: str | None = Field(default=None, description="Group state read from the SRDF.")
    base_height: Finite | None = Field(
        default=None,
        description=(
            "Height of the base above the floor in this posture [m]; default: the SRDF "
            "state's root_joint, else the height that puts the soles on the floor."
        ),
    )


class Walking(StrictModel):
    """How the robot steps between spots: footstep limits and timing.

    Steps are planned on the floor, each foot's step measured from where the
    other foot stands.
    """

    step_length: Annotated[float, Field(gt=0.0, le=1.0)] = Field(
        default=0.15, description="Longest step forward or back [m]."
    )
    step_width: Annotated[float, Field(gt=0.0, le=1.0)] = Field(
        default=0.10, description="Most a step moves sideways beyond the stance width [m]."
    )
    step_turn: Annotated[float, Field(gt=0.0, le=1.6)] = Field(
        default=0.3, description="Most a step turns the foot [rad]."
    )
    step_height: Annotated[float, Field(gt=0.0, le=0.3)] = Field(
        default=0.03, description="How high the swing foot is lifted [m]."
    )
    step_time: Annotated[float, Field(gt=0.0, le=10.0)] = Field(
        default=1.2, description="Duration of one step: shift, swing, land [s]."
    )


#: Default servo stiffness per N m of a joint's URDF effort limit [1/rad]: kp = 20 * effort.
DEFAULT_KP_PER_EFFORT = 20.0
#: Default servo damping time [s]: kd = 0.05 * kp.
DEFAULT_KD_TIME = 0.05
#: Default rotor inertia reflected to each joint [kg m^2] (URDFs rarely give it).
DEFAULT_ARMATURE = 0.05


class ServoGain(StrictModel):
    """One joint servo's PD gains (torque = kp * error - kd * velocity)."""

    kp: Annotated[float, Field(gt=0.0, le=1e6)] = Field(description="[N m/rad] or [N/m].")
    kd: Annotated[float, Field(ge=0.0, le=1e5)] = Field(description="[N m s/rad] or [N s/m].")


#: Default rate a swing foot is steered to its planned world pose at [1/s].
DEFAULT_FOOT_PLACEMENT_GAIN = 20.0
#: Default time constant of the foot placement offsets' fading [s].
DEFAULT_RELAX_TIME = 0.2
#: Default update rate of the stabiliser [Hz].
DEFAULT_STABILISER_RATE = 200.0


class Stabiliser(StrictModel):
    """The simulated robot's stabiliser: each swing foot steered to its planned world pose.

    Joint servos alone land a swing foot a few millimetres from its footstep
    (the stance leg gives under the body's weight); over a walk the robot
    drifts by decimetres.  At ``rate``, a foot off the floor (its floor force
    under 1 N) gets offsets on its leg joints' servo targets that move it by
    ``foot_placement_gain / rate`` of its pose error against the plan's (world
    frame, damped least squares on the leg's Jacobian); once every foot is
    down, the offsets fade with the time constant ``relax_time``.
    ``enabled: false`` plays the plan open loop.
    """

    enabled: bool = Field(default=True, description="Whether the stabiliser runs.")
    foot_placement_gain: Annotated[float, Field(ge=0.0, le=1000.0)] = Field(
        default=DEFAULT_FOOT_PLACEMENT_GAIN,
        description="How fast a swing foot is steered to its planned world pose [1/s].",
    )
    relax_time: Annotated[float, Field(gt=0.0, le=10.0)] = Field(
        default=DEFAULT_RELAX_TIME,
        description="Time constant the offsets fade with once every foot is down [s].",
    )
    rate: Annotated[float, Field(gt=0.0, le=1000.0)] = Field(
        default=DEFAULT_STABILISER_RATE, description="Update rate [Hz]."
    )


class Servo(StrictModel):
    """How the joints track a trajectory in simulation: position servos at the physics rate.

    A joint without gains here gets ``kp = kp_per_effort * effort`` (its URDF
    effort limit) and ``kd = kd_time * kp``; a servo never gives more than the
    URDF's effort.
    """

    kp_per_effort: Annotated[float, Field(gt=0.0, le=1000.0)] = Field(
        default=DEFAULT_KP_PER_EFFORT, description="Stiffness per N m of effort limit [1/rad]."
    )
    kd_time: Annotated[float, Field(ge=0.0, le=10.0)] = Field(
        default=DEFAULT_KD_TIME, description="Damping as a multiple of the stiffness [s]."
    )
    armature: Annotated[float, Field(ge=0.0, le=100.0)] = Field(
        default=DEFAULT_ARMATURE, description="Rotor inertia added to every joint [kg m^2]."
    )
    gains: dict[str, ServoGain] = Field(
        default_factory=dict,
        description=(
            "Gains of some joints: shell-style joint-name pattern -> {kp, kd}; a joint "
            "matched by several patterns takes the last one's."
        ),
    )
    stabiliser: Stabiliser = Field(
        default_factory=Stabiliser,
        description="Swing-foot placement added to the leg servos' targets.",
    )


#: Default height of the sole band: collision vertices this close to a foot's lowest one
#: are its sole [m].
DEFAULT_SOLE_BAND = 0.003
#: Default thickness of a box sole [m].
DEFAULT_SOLE_THICKNESS = 0.01


class SimulationProfile(StrictModel):
    """How the robot's body is built in simulation beyond its URDF (servos: ``servo``).

    ``soles: box`` gives each foot a flat box sole for the floor: the bounding
    rectangle, in the sole frame, of the foot's collision vertices within
    ``sole_band`` of its lowest one, ``sole_thickness`` thick, its bottom face
    on the sole plane (z = 0 of the sole frame).  The foot's URDF collision
    shapes then touch everything but the floor.  A collision mesh whose sole is
    not flat (a crown of a millimetre or two, common in low-polygon collision
    meshes) otherwise stands on its few lowest vertices, a support much smaller
    than the real sole.  ``urdf`` (the default) keeps the URDF's shapes.
    """

    soles: Literal["urdf", "box"] = Field(
        default="urdf",
        description="Foot-floor contact: the URDF's collision shapes, or a flat box sole.",
    )
    sole_band: Annotated[float, Field(gt=0.0, le=0.1)] = Field(
        default=DEFAULT_SOLE_BAND,
        description="With soles: box, collision vertices this close to the lowest are sole [m].",
    )
    sole_thickness: Annotated[float, Field(gt=0.0, le=0.1)] = Field(
        default=DEFAULT_SOLE_THICKNESS, description="With soles: box, the box's thickness [m]."
    )


class RobotProfile(StrictModel):
    """A humanoid robot as kbtool uses it for recognition and planning."""

    kind: Literal["robot"] = Field(description="File kind; always 'robot'.")
    name: Name
    description: str = ""
    urdf: RelPath | None = Field(default=None, description="The URDF, relative to this file.")
    srdf: RelPath | None = Field(
        default=None, description="The SRDF of an own URDF, relative to this file."
    )
    package_dirs: list[RelPath] = Field(
        default_factory=list,
        description=(
            "Where the own URDF's package:// meshes are, relative to this file: folders "
            "holding ROS packages (each subfolder a package, as ROS_PACKAGE_PATH), or a "
            "package folder itself (its name is the package's)."
        ),
    )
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
    velocity_limits: dict[str, Annotated[float, Field(gt=0.0, le=1000.0)]] = Field(
        default_factory=dict,
        description=(
            "Joint velocity limits over the URDF's [rad/s] or [m/s]: shell-style "
            "joint-name pattern -> limit, e.g. {'?Hand': 1.0} for grippers the URDF "
            "gives velocity='0'. A joint matched by several patterns takes the last one's."
        ),
    )
    acceleration_limit: Annotated[float, Field(gt=0.0, le=1000.0)] = Field(
        default=DEFAULT_ACCELERATION_LIMIT,
        description=(
            "Every joint's acceleration limit [rad/s^2] or [m/s^2] unless "
            "`acceleration_limits` names it; the trajectory is retimed within it."
        ),
    )
    acceleration_limits: dict[str, Annotated[float, Field(gt=0.0, le=1000.0)]] = Field(
        default_factory=dict,
        description=(
            "Joint acceleration limits [rad/s^2] or [m/s^2] over `acceleration_limit`: "
            "shell-style joint-name pattern -> limit, e.g. {'leg_*': 6.0}. A joint "
            "matched by several patterns takes the last one's."
        ),
    )
    locked_joints: list[str] = Field(
        default_factory=list,
        description=(
            "Joints the planner must not move (fingers, mimics): names or shell-style "
            "patterns, e.g. 'LFinger*'."
        ),
    )
    walking: Walking = Field(default_factory=Walking)
    servo: Servo = Field(default_factory=Servo, description="Joint servos in simulation.")
    simulation: SimulationProfile = Field(
        default_factory=SimulationProfile, description="The body in simulation: its soles."
    )

    @model_validator(mode="after")
    def _one_model(self) -> RobotProfile:
        if (self.urdf is None) == (self.example_robot_data is None):
            raise ValueError(
                "needs exactly one of 'urdf' or 'example_robot_data'; keep one of them"
            )
        if self.srdf is not None and self.urdf is None:
            raise ValueError(
                "'srdf' goes with an own 'urdf'; with example_robot_data, "
                "use example_robot_data.srdf"
            )
        return self


__all__ = [
    "DEFAULT_ACCELERATION_LIMIT",
    "CameraProfile",
    "ExampleRobotDataModel",
    "FootProfile",
    "Gripper",
    "HandProfile",
    "Posture",
    "RobotProfile",
    "Servo",
    "ServoGain",
    "Stabiliser",
    "Walking",
]
