"""Seeded random scenes: movable objects placed on their support surfaces, and distractors."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.scene.renderables import Renderable


def _radius(kb: KnowledgeBase, name: str) -> float:
    lo, hi = kb.geometry(name).bounds()
    return float(np.linalg.norm(np.maximum(np.abs(lo[:2]), np.abs(hi[:2]))))


def random_placements(
    kb: KnowledgeBase,
    rng: np.random.Generator,
    names: list[str] | None = None,
    margin: float = 0.01,
    taken: list[tuple[np.ndarray, float]] | None = None,
) -> dict[str, np.ndarray]:
    """World poses of movable instances drawn uniformly on the surfaces they rest on.

    Args:
        kb: the knowledge base.
        rng: randomness.
        names: the instances to place (default: every movable one with ``rests_on``).
        margin: clearance from the surface edge and between objects [m].
        taken: (xy, radius) discs already occupied (filled in as objects are placed).

    Returns:
        instance name -> (4, 4) world pose; an instance that cannot be placed
        without overlap after 200 tries keeps its knowledge pose.
    """
    taken = [] if taken is None else taken
    out = {}
    if names is None:
        names = [
            n for n, e in kb.instances.items() if e.mobility == "movable" and e.instance.rests_on
        ]
    for name in names:
        entry = kb.instance(name)
        if not entry.instance.rests_on:
            continue
        T_surf, size = kb.support(entry.instance.rests_on)
        r = _radius(kb, name)
        half = size / 2 - r - margin
        if np.any(half <= 0):
            continue
        for _ in range(200):
            local = rng.uniform(-half, half)
            T = T_surf @ make_transform(
                rpy_to_matrix([0, 0, rng.uniform(-np.pi, np.pi)]), [local[0], local[1], 0.0]
            )
            xy = T[:2, 3]
            if all(np.linalg.norm(xy - c) > r + rc + margin for c, rc in taken):
                taken.append((xy, r))
                out[name] = T
                break
    return out


def distractors(
    kb: KnowledgeBase,
    rng: np.random.Generator,
    n: int,
    surfaces: list[str],
    taken: list[tuple[np.ndarray, float]] | None = None,
) -> list[Renderable]:
    """``n`` cup-sized distractor objects of random shape and colour on the given surfaces.

    Args:
        kb: the knowledge base.
        rng: randomness.
        n: how many.
        surfaces: ``instance/surface`` references to place them on.
        taken: discs already occupied (extended in place).
    """
    taken = [] if taken is None else taken
    out: list[Renderable] = []
    for i in range(n):
        T_surf, size = kb.support(surfaces[i % len(surfaces)])
        if rng.uniform() < 0.6:
            r, h = rng.uniform(0.025, 0.045), rng.uniform(0.07, 0.2)
            mesh = trimesh.creation.cylinder(radius=r, height=h, sections=40)
        else:
            ext = rng.uniform([0.04, 0.04, 0.05], [0.09, 0.09, 0.2])
            mesh = trimesh.creation.box(extents=ext)
            r, h = float(np.linalg.norm(ext[:2]) / 2), float(ext[2])
        mesh.apply_translation([0, 0, h / 2])
        half = size / 2 - r - 0.01
        for _ in range(200):
            local = rng.uniform(-half, half)
            T = T_surf @ make_transform(
                rpy_to_matrix([0, 0, rng.uniform(-np.pi, np.pi)]), [local[0], local[1], 0.0]
            )
            if all(np.linalg.norm(T[:2, 3] - c) > r + rc + 0.01 for c, rc in taken):
                taken.append((T[:2, 3], r))
                break
        else:
            continue
        mesh.apply_transform(T)
        color = rng.uniform(0.05, 0.9, 3)
        out.append(Renderable(f"distractor_{i}", mesh, color, T))
    return out
