"""Building blocks shared by every knowledge file kind: names, vectors, poses.

Vectors are lists with length bounds (not tuples), so the generated JSON Schema
stays draft-07 compatible for editors.  Units are SI (m, rad), frames REP-103.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import AfterValidator, Field, field_validator, model_validator

from kbtool.geometry.transforms import (
    make_transform,
    matrix_to_quat,
    matrix_to_rpy,
    quat_to_matrix,
    rpy_to_matrix,
)
from kbtool.io.strict_model import Finite, StrictModel

Name = Annotated[
    str,
    Field(
        pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$",
        min_length=1,
        max_length=64,
        description="Identifier: letters, digits, '_' and '-', starting with a letter or '_'.",
    ),
]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec2 = Annotated[list[Finite], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[Finite], Field(min_length=3, max_length=3)]
PositiveVec2 = Annotated[list[Positive], Field(min_length=2, max_length=2)]
PositiveVec3 = Annotated[list[Positive], Field(min_length=3, max_length=3)]
Quat = Annotated[list[Finite], Field(min_length=4, max_length=4)]
RelPath = Annotated[
    str,
    Field(
        min_length=1,
        description="Path relative to this file; it must stay inside the knowledge root.",
    ),
]


def _unit_axis(v: list[float]) -> list[float]:
    n = math.sqrt(sum(x * x for x in v))
    if n < 1e-9:
        raise ValueError("axis has zero length; give a direction such as [0, 0, 1]")
    return v


UnitVec3 = Annotated[Vec3, AfterValidator(_unit_axis)]


class Pose(StrictModel):
    """A 6-DoF pose: position ``xyz`` [m] plus either ``rpy`` [rad] or ``quat`` [x, y, z, w].

    With neither rotation the pose is a pure translation.  ``rpy`` follows URDF
    (fixed-axis roll, pitch, yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``).
    """

    xyz: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="Position [m].")
    rpy: Vec3 | None = Field(default=None, description="Roll, pitch, yaw [rad].")
    quat: Quat | None = Field(
        default=None, description="Unit quaternion [x, y, z, w] (ROS order); |q| must be 1."
    )

    @field_validator("quat")
    @classmethod
    def _unit_quaternion(cls, q: list[float] | None) -> list[float] | None:
        if q is None:
            return q
        n = math.sqrt(sum(x * x for x in q))
        if abs(n - 1.0) > 1e-3:
            raise ValueError(
                f"quaternion norm is {n:.4g}, not 1; write a unit quaternion [x, y, z, w]"
            )
        return q

    @model_validator(mode="after")
    def _one_rotation(self) -> Pose:
        if self.rpy is not None and self.quat is not None:
            raise ValueError("both rpy and quat are given; keep one of them")
        return self

    def rotation(self) -> np.ndarray:
        """(3, 3) float64 rotation matrix."""
        if self.quat is not None:
            return quat_to_matrix(np.asarray(self.quat))
        if self.rpy is not None:
            return rpy_to_matrix(np.asarray(self.rpy))
        return np.eye(3)

    def matrix(self) -> np.ndarray:
        """(4, 4) float64 homogeneous transform (parent <- this frame)."""
        return make_transform(self.rotation(), np.asarray(self.xyz, dtype=np.float64))

    def is_identity(self, tol: float = 1e-9) -> bool:
        """Whether the pose is the identity within ``tol``."""
        return bool(np.allclose(self.matrix(), np.eye(4), atol=tol))

    @classmethod
    def from_matrix(cls, T: np.ndarray, use_quat: bool = False) -> Pose:
        """Build a pose from a (4, 4) transform, written as rpy (default) or quat."""
        T = np.asarray(T, dtype=np.float64)
        xyz = [float(v) for v in T[:3, 3]]
        if use_quat:
            return cls(xyz=xyz, quat=[float(v) for v in matrix_to_quat(T[:3, :3])])
        return cls(xyz=xyz, rpy=[float(v) for v in matrix_to_rpy(T[:3, :3])])


def identity_pose() -> Pose:
    """A fresh identity pose (default factory)."""
    return Pose()


class Spot(StrictModel):
    """Where the robot stands to act: floor coordinates in the parent frame (x, y, yaw).

    The robot's base frame is placed so that the midpoint between its soles sits
    at ``xy`` and its forward axis (+x) points along ``yaw``.
    """

    name: Name
    xy: Vec2 = Field(description="Floor position [m] in the parent frame.")
    yaw: Finite = Field(default=0.0, description="Heading of the robot's +x axis [rad].")
    description: str = ""


class SupportSurface(StrictModel):
    """A rectangle on which movable objects rest, e.g. the top of a counter.

    ``pose`` places the surface frame (origin at the rectangle centre, +z up out
    of the surface) in the frame of ``link``.
    """

    name: Name
    link: str = Field(default="base", description="Link of the object the surface is fixed to.")
    pose: Pose = Field(default_factory=identity_pose)
    size: PositiveVec2 = Field(description="Extent along the surface frame's x and y [m].")
