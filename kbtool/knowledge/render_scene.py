"""A knowledge base as a ray-cast scene: each instance's world-frame mesh, colour and id.

Shared by rendering and recognition (depth maps); the scene types themselves
live in :mod:`kbtool.scene.renderables`.
"""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.scene.renderables import Renderable, RenderScene, floor_renderable, merge


def build_scene(
    kb: KnowledgeBase,
    poses: dict[str, np.ndarray] | None = None,
    extra: list[Renderable] | None = None,
    histogram_colors: bool = False,
    floor: bool = True,
) -> RenderScene:
    """The render scene of a knowledge base.

    Args:
        kb: the knowledge base.
        poses: instance name -> (4, 4) world pose; when given, only these
            instances are rendered.
        extra: more renderables (distractors).
        histogram_colors: texture objects with colours drawn from their first
            colour histogram instead of their plain colour.
        floor: add the floor (item 0).
    """
    items = [floor_renderable()] if floor else []
    for name, entry in kb.instances.items():
        if poses is not None and name not in poses:
            continue
        T = entry.T_world_object if poses is None else poses[name]
        geom = kb.geometry(name)
        mesh = geom.mesh.copy()
        mesh.apply_transform(T)
        k = entry.knowledge
        hist = None
        cue = k.visual.color
        if histogram_colors and cue.conditions:
            values = entry.histogram(cue.conditions[0].name)
            hist = ((cue.bins.h, cue.bins.s, cue.bins.v), values)
        image = None
        if entry.texture is not None:
            image = np.power(entry.texture[..., ::-1].astype(np.float64) / 255.0, 2.2)
        color = np.asarray(k.appearance.color, dtype=float)
        size = (k.appearance.texture_size[0], k.appearance.texture_size[1])
        items.append(Renderable(name, mesh, color, T, k.bop_id or 0, hist, image, size))
    items += extra or []
    return merge(items)
