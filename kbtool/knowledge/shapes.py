"""Turning shape knowledge into trimesh geometry in the object frame.

Primitives become trimesh primitives, mesh files are loaded with trimesh and
URDF objects are assembled from their links' collision geometry (visual
geometry where a link has no collision) at the instance's joint configuration.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from kbtool.errors import KnowledgeError
from kbtool.io.frozen import FrozenDict, read_only
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.mesh_files import load_mesh_file
from kbtool.knowledge.schema.shape import (
    BoxShape,
    CylinderShape,
    MeshShape,
    SphereShape,
    UrdfShape,
)
from kbtool.knowledge.urdf import UrdfInfo
from kbtool.scene.renderables import concatenate

#: Number of sides of a cylinder's triangulation.
CYLINDER_SECTIONS = 48


class FrozenMesh(trimesh.Trimesh):
    """A triangle mesh that belongs to a loaded knowledge base: read-only.

    Its vertex and face arrays refuse in-place writes and ``apply_transform``
    (hence ``apply_scale``, ``apply_translation``) raises; ``copy()`` gives an
    ordinary, changeable :class:`trimesh.Trimesh`.
    """

    def apply_transform(self, matrix: Any) -> Any:  # noqa: D102
        raise TypeError(
            "this mesh belongs to a loaded knowledge base and is read-only; "
            "transform a copy: mesh.copy().apply_transform(T)"
        )

    def __reduce__(self) -> Any:
        return (freeze_mesh, (self.copy(),))


def freeze_mesh(mesh: trimesh.Trimesh) -> FrozenMesh:
    """A read-only copy of ``mesh`` (vertices, faces and visual kept, nothing reprocessed)."""
    if isinstance(mesh, FrozenMesh):
        return mesh
    out = FrozenMesh(
        vertices=np.array(mesh.vertices, dtype=np.float64),
        faces=np.array(mesh.faces, dtype=np.int64),
        visual=mesh.visual.copy() if mesh.visual is not None else None,
        process=False,
        validate=False,
    )
    read_only(out.vertices)
    read_only(out.faces)
    return out


@dataclass(frozen=True, eq=False)
class ObjectGeometry:
    """The geometry of one object at one configuration; immutable.

    Its meshes are :class:`FrozenMesh` copies and its poses read-only arrays,
    so geometry shared by a knowledge base cannot be moved in place.

    Attributes:
        links: link name -> mesh in that link's frame [m] (read-only mapping).
        link_poses: link name -> (4, 4) read-only ``T_object_link``.
        mesh: every link's mesh merged, in the object frame [m].
    """

    links: Mapping[str, trimesh.Trimesh] = field(default_factory=FrozenDict)
    link_poses: Mapping[str, np.ndarray] = field(default_factory=FrozenDict)
    mesh: trimesh.Trimesh = field(default_factory=trimesh.Trimesh)

    def __post_init__(self) -> None:
        frozen = {n: freeze_mesh(m) for n, m in self.links.items()}
        object.__setattr__(self, "links", FrozenDict(frozen))
        object.__setattr__(
            self,
            "link_poses",
            FrozenDict(
                {n: read_only(np.array(T, dtype=np.float64)) for n, T in self.link_poses.items()}
            ),
        )
        object.__setattr__(self, "mesh", freeze_mesh(self.mesh))

    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds in the object frame [m]."""
        if len(self.mesh.vertices) == 0:
            return np.zeros((2, 3))
        return np.asarray(self.mesh.bounds)


def primitive_mesh(shape: BoxShape | CylinderShape | SphereShape) -> trimesh.Trimesh:
    """A primitive as a triangle mesh in the object frame (``origin`` applied)."""
    if isinstance(shape, BoxShape):
        mesh = trimesh.creation.box(extents=shape.size)
    elif isinstance(shape, CylinderShape) and shape.wall is not None:
        mesh = open_cylinder(shape.radius, shape.length, shape.wall, shape.bottom_thickness)
    elif isinstance(shape, CylinderShape):
        mesh = trimesh.creation.cylinder(
            radius=shape.radius, height=shape.length, sections=CYLINDER_SECTIONS
        )
    else:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)
    mesh.apply_transform(shape.origin.matrix())
    return mesh


def open_cylinder(
    radius: float, length: float, wall: float, bottom: float, sections: int = CYLINDER_SECTIONS
) -> trimesh.Trimesh:
    """An open vessel (a cup) as a closed, outward-facing solid, centred on the origin.

    Its axis is z; it is open at ``+length / 2``: the outer side, the rim (a
    ring ``wall`` wide), the inner side and the inner bottom ``bottom`` above
    the outer bottom.  The solid is the vessel's material, so it is watertight
    (its volume is the material's) and its inner faces point into the opening.

    Args:
        radius: outer radius [m].
        length: height [m].
        wall: side wall thickness [m], ``0 < wall < radius``.
        bottom: bottom thickness [m], ``0 < bottom < length``.
        sections: sides of the triangulation.
    """
    h = length / 2.0
    inner = radius - wall
    # the profile (radius, z) from the axis at the outer bottom round to the
    # axis at the inner bottom, revolved about z
    profile = np.array(
        [[0.0, -h], [radius, -h], [radius, h], [inner, h], [inner, bottom - h], [0.0, bottom - h]]
    )
    mesh = trimesh.creation.revolve(profile, sections=sections)
    if mesh.volume < 0:  # the profile's winding decides which way the faces point
        mesh.invert()
    return mesh


def mesh_shape(shape: MeshShape, path: Path, limits: Limits = DEFAULT_LIMITS) -> trimesh.Trimesh:
    """A mesh shape loaded from ``path``, scaled, then placed by ``origin``."""
    mesh = load_mesh_file(path, limits)
    scale = np.broadcast_to(np.asarray(shape.scale, dtype=np.float64), (3,))
    S = np.diag([*scale, 1.0])
    mesh.apply_transform(shape.origin.matrix() @ S)
    return mesh


def _urdf_geometry_mesh(
    geom: Any, resolve: Callable[[str], Path], limits: Limits
) -> trimesh.Trimesh:
    if geom.box is not None:
        return trimesh.creation.box(extents=list(geom.box.size))
    if geom.cylinder is not None:
        return trimesh.creation.cylinder(
            radius=geom.cylinder.radius, height=geom.cylinder.length, sections=CYLINDER_SECTIONS
        )
    if geom.sphere is not None:
        return trimesh.creation.icosphere(subdivisions=3, radius=geom.sphere.radius)
    if geom.mesh is not None:
        if not geom.mesh.filename:
            raise KnowledgeError(
                "<mesh> has no filename attribute",
                code="mesh-no-filename",
                hint='add filename="meshes/part.stl" (relative to the URDF)',
            )
        mesh = load_mesh_file(resolve(geom.mesh.filename), limits)
        if geom.mesh.scale is not None:
            mesh.apply_scale(np.broadcast_to(np.asarray(geom.mesh.scale, dtype=float), (3,)))
        return mesh
    return trimesh.Trimesh()


def urdf_link_meshes(
    info: UrdfInfo, resolve: Callable[[str], Path], limits: Limits = DEFAULT_LIMITS
) -> dict[str, trimesh.Trimesh]:
    """Each link's geometry in its own frame, from collision (or else visual) elements.

    Args:
        info: the parsed URDF.
        resolve: maps a ``<mesh filename>`` to a checked file path.
        limits: size caps.
    """
    out: dict[str, trimesh.Trimesh] = {}
    for link in info.robot().links:
        parts = []
        for elem in link.collisions or link.visuals:
            if elem.geometry is None:
                continue
            mesh = _urdf_geometry_mesh(elem.geometry, resolve, limits)
            if elem.origin is not None:
                mesh.apply_transform(np.asarray(elem.origin))
            parts.append(mesh)
        out[link.name] = concatenate(parts)
    return out


def assemble(links: dict[str, trimesh.Trimesh], poses: dict[str, np.ndarray]) -> ObjectGeometry:
    """Merge link meshes placed at their poses into one object geometry."""
    placed = []
    for name, mesh in links.items():
        if len(mesh.faces):
            m = mesh.copy()
            m.apply_transform(poses[name])
            placed.append(m)
    return ObjectGeometry(links=links, link_poses=poses, mesh=concatenate(placed))


def single_link(mesh: trimesh.Trimesh) -> ObjectGeometry:
    """The geometry of a one-link object (primitive or mesh): its link is ``base``."""
    frozen = freeze_mesh(mesh)
    return ObjectGeometry(links={"base": frozen}, link_poses={"base": np.eye(4)}, mesh=frozen)


def urdf_geometry(
    shape: UrdfShape,
    info: UrdfInfo,
    resolve: Callable[[str], Path],
    configuration: dict[str, float] | None = None,
    limits: Limits = DEFAULT_LIMITS,
) -> ObjectGeometry:
    """An articulated object's geometry at ``configuration`` (over the shape's own)."""
    cfg = dict(shape.configuration)
    cfg.update(configuration or {})
    links = urdf_link_meshes(info, resolve, limits)
    return assemble(links, info.link_transforms(cfg))
