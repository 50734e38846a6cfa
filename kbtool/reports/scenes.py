"""3D scenes for people: a render scene as a glTF binary (GLB) any viewer opens."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from kbtool.io.atomic_write import write_bytes_atomic
from kbtool.scene.renderables import RenderScene


def scene_glb(scene: RenderScene) -> bytes:
    """The scene's meshes as GLB bytes, one node per renderable, coloured by its albedo (sRGB)."""
    tm = trimesh.Scene()
    for k, item in enumerate(scene.items):
        m = item.mesh.copy()
        rgba = np.append(np.clip(np.power(item.color, 1 / 2.2), 0, 1), 1.0)
        m.visual = trimesh.visual.ColorVisuals(m, face_colors=(rgba * 255).astype(np.uint8))
        tm.add_geometry(m, node_name=f"{item.name}_{k}")
    return bytes(tm.export(file_type="glb"))


def write_glb(path: Path, scene: RenderScene) -> None:
    """Write :func:`scene_glb` to ``path`` (atomically, creating its folder)."""
    write_bytes_atomic(path, scene_glb(scene))
