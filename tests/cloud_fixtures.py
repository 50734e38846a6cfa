"""A tiny synthetic range scan: an asymmetric model under a known pose among clutter."""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.transforms import make_transform, rpy_to_matrix


def l_shape() -> trimesh.Trimesh:
    """An asymmetric 'L' with a peg: no rotation maps it onto itself [m]."""
    parts = [
        trimesh.creation.box([0.12, 0.03, 0.03]),
        trimesh.creation.box([0.03, 0.08, 0.03]),
        trimesh.creation.cylinder(0.01, 0.05),
    ]
    parts[1].apply_translation([-0.045, 0.055, 0.0])
    parts[2].apply_translation([0.04, 0.0, 0.04])
    mesh = trimesh.util.concatenate(parts)
    mesh.apply_translation(-mesh.vertices.mean(axis=0))
    return mesh


#: The model's pose in the scene.
T_TRUE = make_transform(rpy_to_matrix([0.7, -1.1, 2.3]), [0.05, -0.02, 0.6])


def scene(mesh: trimesh.Trimesh, seed: int = 0) -> np.ndarray:
    """(S, 3) the model's surface under ``T_TRUE`` plus a table plane and clutter boxes [m]."""
    rng = np.random.default_rng(seed)
    pts, _ = trimesh.sample.sample_surface(mesh, 6000, seed=seed)
    obj = pts @ T_TRUE[:3, :3].T + T_TRUE[:3, 3]
    table = np.column_stack(
        [rng.uniform(-0.2, 0.3, 6000), rng.uniform(-0.25, 0.2, 6000), np.full(6000, 0.7)]
    )
    clutter = []
    for k in range(3):
        box = trimesh.creation.box(rng.uniform(0.03, 0.08, 3))
        c, _ = trimesh.sample.sample_surface(box, 2000, seed=seed + k)
        clutter.append(c + [rng.uniform(-0.15, 0.25), rng.uniform(-0.2, 0.15), 0.65])
    noise = rng.normal(0.0, 0.0005, obj.shape)
    return np.concatenate([obj + noise, table, *clutter])
