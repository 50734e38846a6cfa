"""Generate the kitchen's mesh files from a few dimensions.

Run from the repository root:  python knowledge/kitchen/meshes/generate_meshes.py
A test rebuilds each mesh and compares it with the committed file.

- kitchen_counter.stl: a cabinet with a sink basin cut into its top.
- tea_bottle.obj: a plastic tea bottle, a surface of revolution.
- kettle.ply: a kettle body, a surface of revolution, with a bail handle over
  its lid: two posts and a bar along y, 26 cm up (the knowledge's handle).

All meshes are in metres, object frame on the floor (or the surface the object
rests on), +z up, and watertight so that the shape cue has a volume.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).parent

# Counter cabinet [m]: x is depth (the robot stands on the -x side), y width.
COUNTER = {"x": (-0.325, 0.325), "y": (-0.8, 0.8), "height": 0.85}
# The sink basin cut into the top.
BASIN = {"x": (-0.22, 0.16), "y": (0.05, 0.55), "depth": 0.18}

BOTTLE_PROFILE = [
    (0, 0),
    (0.034, 0),
    (0.036, 0.01),
    (0.036, 0.13),
    (0.022, 0.165),
    (0.015, 0.18),
    (0.015, 0.205),
    (0, 0.205),
]
KETTLE_PROFILE = [
    (0, 0),
    (0.085, 0),
    (0.095, 0.03),
    (0.09, 0.13),
    (0.06, 0.17),
    (0.025, 0.18),
    (0.025, 0.20),
    (0, 0.20),
]


def counter_with_basin() -> trimesh.Trimesh:
    """A box with a rectangular pocket in its top face: 16 vertices, 28 triangles."""
    (X0, X1), (Y0, Y1), H = COUNTER["x"], COUNTER["y"], COUNTER["height"]
    (x0, x1), (y0, y1), D = BASIN["x"], BASIN["y"], BASIN["depth"]

    def ring(a0: float, a1: float, b0: float, b1: float, z: float) -> list[list[float]]:
        return [[a0, b0, z], [a1, b0, z], [a1, b1, z], [a0, b1, z]]

    v = (
        ring(X0, X1, Y0, Y1, 0.0)
        + ring(X0, X1, Y0, Y1, H)
        + ring(x0, x1, y0, y1, H)
        + ring(x0, x1, y0, y1, H - D)
    )
    f = [[0, 2, 1], [0, 3, 2], [12, 13, 14], [12, 14, 15]]
    for i in range(4):
        j = (i + 1) % 4
        f += [[i, j, 4 + j], [i, 4 + j, 4 + i]]  # outer sides
        f += [[4 + i, 4 + j, 8 + j], [4 + i, 8 + j, 8 + i]]  # top ring
        f += [[8 + i, 8 + j, 12 + j], [8 + i, 12 + j, 12 + i]]  # basin walls
    return trimesh.Trimesh(
        vertices=np.asarray(v, dtype=np.float64), faces=np.asarray(f), process=False
    )


def kettle() -> trimesh.Trimesh:
    """The kettle body with its handle: two 1 cm posts on the lid and a 1.2 cm bar on them.

    The parts touch without overlapping, so the mesh stays watertight part by part.
    """
    parts = [revolved(KETTLE_PROFILE)]
    for y in (-0.02, 0.02):
        post = trimesh.creation.box(extents=[0.01, 0.01, 0.054])
        post.apply_translation([0.0, y, 0.227])
        parts.append(post)
    bar = trimesh.creation.box(extents=[0.012, 0.06, 0.012])
    bar.apply_translation([0.0, 0.0, 0.26])
    parts.append(bar)
    return trimesh.util.concatenate(parts)


def revolved(profile: list[tuple[float, float]], sections: int = 32) -> trimesh.Trimesh:
    """A closed surface of revolution about +z from a (radius, z) profile."""
    return trimesh.creation.revolve(np.asarray(profile, dtype=np.float64), sections=sections)


MESHES = {
    "kitchen_counter.stl": counter_with_basin,
    "tea_bottle.obj": lambda: revolved(BOTTLE_PROFILE),
    "kettle.ply": kettle,
}


if __name__ == "__main__":
    for name, build in MESHES.items():
        mesh = build()
        assert mesh.is_watertight, name
        mesh.export(HERE / name)
        print(f"wrote {HERE / name}: {len(mesh.vertices)} vertices, {len(mesh.faces)} faces")
