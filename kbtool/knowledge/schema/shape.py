"""Shape knowledge: a primitive, a mesh file or an articulated URDF.

The object frame is the frame the rest of the object's knowledge is written in.
For primitives and meshes the object has one link, ``base``, equal to the
object frame, and ``origin`` places the geometry in it (a cup's cylinder is
centred half its height above the object frame, so the frame sits on the
surface the cup rests on).  For a URDF, each URDF link is a link of the object
and the object frame is the URDF's root link.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from kbtool.knowledge.schema.base import (
    Finite,
    Pose,
    Positive,
    PositiveVec3,
    RelPath,
    StrictModel,
    identity_pose,
)


class BoxShape(StrictModel):
    """An axis-aligned box centred on ``origin``."""

    type: Literal["box"]
    size: PositiveVec3 = Field(description="Edge lengths along x, y, z [m].")
    origin: Pose = Field(
        default_factory=identity_pose, description="Box centre in the object frame."
    )


class CylinderShape(StrictModel):
    """A cylinder along its local z axis, centred on ``origin``; solid, or an open vessel.

    With ``wall`` it is a cup or a glass: open at its +z end, its side a wall
    ``wall`` thick and its bottom ``bottom`` thick, so a camera looking into
    the opening sees the inner wall and the inner bottom, not a lid.
    """

    type: Literal["cylinder"]
    radius: Positive = Field(description="[m]")
    length: Positive = Field(description="Height along the local z axis [m].")
    origin: Pose = Field(default_factory=identity_pose)
    wall: Positive | None = Field(
        default=None,
        description="An open vessel's wall thickness [m]: the cylinder is open at its +z end "
        "and hollow down to its bottom. Unset: a solid cylinder.",
    )
    bottom: Positive | None = Field(
        default=None,
        description="An open vessel's bottom thickness [m] (unset: the wall's); needs wall.",
    )

    @model_validator(mode="after")
    def _vessel_fits(self) -> CylinderShape:
        if self.wall is None:
            if self.bottom is not None:
                raise ValueError("bottom is only for an open vessel; give its wall thickness too")
            return self
        if self.wall >= self.radius:
            raise ValueError(
                f"wall ({self.wall}) must be thinner than the radius ({self.radius}); "
                "leave wall out for a solid cylinder"
            )
        if self.bottom_thickness >= self.length:
            raise ValueError(
                f"bottom ({self.bottom_thickness}) must be thinner than the length ({self.length})"
            )
        return self

    @property
    def bottom_thickness(self) -> float:
        """An open vessel's bottom thickness [m] (``bottom``, else ``wall``; 0 for a solid one)."""
        if self.wall is None:
            return 0.0
        return float(self.bottom if self.bottom is not None else self.wall)


class SphereShape(StrictModel):
    """A sphere centred on ``origin``."""

    type: Literal["sphere"]
    radius: Positive = Field(description="[m]")
    origin: Pose = Field(default_factory=identity_pose)


class MeshShape(StrictModel):
    """A triangle mesh file (STL, OBJ, PLY or GLB), loaded with trimesh.

    The file's units must be metres unless ``scale`` converts them.
    """

    type: Literal["mesh"]
    file: RelPath
    scale: Positive | PositiveVec3 = Field(default=1.0, description="Scale applied to vertices.")
    origin: Pose = Field(
        default_factory=identity_pose, description="Mesh frame in the object frame."
    )


class UrdfShape(StrictModel):
    """An articulated object described by a URDF, loaded with yourdfpy.

    ``configuration`` sets the joint positions [rad or m] of the nominal shape;
    joints not listed are at zero.
    """

    type: Literal["urdf"]
    file: RelPath
    configuration: dict[str, Finite] = Field(default_factory=dict)


Shape = Annotated[
    BoxShape | CylinderShape | SphereShape | MeshShape | UrdfShape,
    Field(discriminator="type"),
]

__all__ = ["BoxShape", "CylinderShape", "MeshShape", "Shape", "SphereShape", "UrdfShape"]
