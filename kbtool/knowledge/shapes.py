"""Turning shape knowledge into trimesh geometry in the object frame.

Primitives become trimesh primitives, mesh files are loaded with trimesh and
URDF objects are assembled from their links' collision geometry (visual
geometry where a link has no collision) at the instance's joint configuration.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from kbtool.errors import KnowledgeError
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


@dataclass
class ObjectGeometry:
    """The geometry of one object at one configuration.

    Attributes:
        links: link name -> mesh in that link's frame [m].
        link_poses: link name -> (4, 4) ``T_object_link``.
        mesh: every link's mesh merged, in the object frame [m].
    """

    links: dict[str, trimesh.Trimesh] = field(default_factory=dict)
    link_poses: dict[str, np.ndarray] = field(default_factory=dict)
    mesh: trimesh.Trimesh = field(default_factory=trimesh.Trimesh)

    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds in the object frame [m]."""
        if len(self.mesh.vertices) == 0:
            return np.zeros((2, 3))
        return np.asarray(self.mesh.bounds)


def primitive_mesh(shape: BoxShape | CylinderShape | SphereShape) -> trimesh.Trimesh:
    """A primitive as a triangle mesh in the object frame (``origin`` applied)."""
    if isinstance(shape, BoxShape):
        mesh = trimesh.creation.box(extents=shape.size)
    elif isinstance(shape, CylinderShape):
        mesh = trimesh.creation.cylinder(
            radius=shape.radius, height=shape.length, sections=CYLINDER_SECTIONS
        )
    else:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)
    mesh.apply_transform(shape.origin.matrix())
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
    return ObjectGeometry(links=links, link_poses=_read_only(poses), mesh=concatenate(placed))


def _read_only(poses: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    for T in poses.values():
        T.flags.writeable = False
    return poses


def single_link(mesh: trimesh.Trimesh) -> ObjectGeometry:
    """The geometry of a one-link object (primitive or mesh): its link is ``base``."""
    return ObjectGeometry(
        links={"base": mesh}, link_poses=_read_only({"base": np.eye(4)}), mesh=mesh
    )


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
