"""The scene to ray cast: world-frame meshes with colour and id, plus a floor.

This module knows meshes, not knowledge files (:mod:`kbtool.knowledge.render_scene`
builds a scene from a knowledge base).  One concatenated mesh is ray cast;
``face_owner`` maps each triangle to the renderable it belongs to, so a hit
gives the object, its colour and its frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import trimesh

#: Half-size of the floor square [m] and its colour (linear RGB).
FLOOR_HALF = 6.0
FLOOR_COLOR = (0.55, 0.55, 0.52)


@dataclass
class Renderable:
    """One thing in the scene.

    Attributes:
        name: instance name ('floor', or 'distractor_N').
        mesh: world-frame mesh [m].
        color: (3,) linear RGB albedo in [0, 1].
        T_world_object: (4, 4) the object frame (texture coordinates follow it).
        obj_id: BOP object id, 0 when none (floor, distractors, objects without bop_id).
        histogram: optional (h, s, v) bins and values to draw texture colours from.
        texture: optional (H, W, 3) linear RGB image projected on the surface.
        texture_size: the surface size [m] one copy of ``texture`` covers.
    """

    name: str
    mesh: trimesh.Trimesh
    color: np.ndarray
    T_world_object: np.ndarray
    obj_id: int = 0
    histogram: tuple[tuple[int, int, int], np.ndarray] | None = None
    texture: np.ndarray | None = None
    texture_size: tuple[float, float] = (0.1, 0.1)
    T_object_world: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.T_object_world = np.linalg.inv(self.T_world_object)


@dataclass
class RenderScene:
    """Renderables merged into one mesh for ray casting.

    Attributes:
        items: the renderables (the floor first, when there is one).
        mesh: all of them concatenated, world frame.
        face_owner: (F,) index into ``items`` of each triangle.
    """

    items: list[Renderable]
    mesh: trimesh.Trimesh
    face_owner: np.ndarray
    _intersector: Any = None

    @property
    def intersector(self) -> Any:
        """Trimesh's ray intersector (Embree when embreex is installed)."""
        if self._intersector is None:
            self._intersector = ray_intersector(self.mesh)
        return self._intersector

    def index(self, name: str) -> int:
        """Index of a renderable by name."""
        return next(i for i, it in enumerate(self.items) if it.name == name)


def floor_renderable() -> Renderable:
    """A large floor square at z = 0."""
    h = FLOOR_HALF
    mesh = trimesh.Trimesh(
        vertices=[[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]],
        faces=[[0, 1, 2], [0, 2, 3]],
        process=False,
    )
    return Renderable("floor", mesh, np.asarray(FLOOR_COLOR), np.eye(4))


def ray_intersector(mesh: trimesh.Trimesh) -> Any:
    """Trimesh's ray intersector of a mesh: Embree when embreex is installed, else plain numpy."""
    try:
        from trimesh.ray import ray_pyembree

        return ray_pyembree.RayMeshIntersector(mesh)
    except ImportError:  # pragma: no cover - embreex missing on this platform
        from trimesh.ray import ray_triangle

        return ray_triangle.RayMeshIntersector(mesh)


def concatenate(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """The meshes as one mesh (an empty one for none)."""
    return cast(trimesh.Trimesh, trimesh.util.concatenate(meshes)) if meshes else trimesh.Trimesh()


def merge(items: list[Renderable]) -> RenderScene:
    """The renderables concatenated into one ray-cast scene (``face_owner`` per triangle)."""
    mesh = concatenate([it.mesh for it in items])
    owner = np.concatenate(
        [np.full(len(it.mesh.faces), i, dtype=np.int32) for i, it in enumerate(items)]
    )
    return RenderScene(items, mesh, owner)
