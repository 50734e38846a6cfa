"""The real range scans of the range-scan benchmark: where they are, how they are read.

Debian's ``opencv-doc`` package ships the surface-matching samples' data
(from Mian et al.'s laser-scan dataset): the model ``parasaurolophus_6700.ply``
(a mesh, millimetres) and cluttered scans ``rs1_normals.ply`` and
``rs22_proc2.ply`` (point clouds with normals, millimetres, the scanner at the
origin looking down -z).  They come without ground-truth poses; see
``benchmarks/range_scan_reference.py``.

The model frame used throughout is the PLY's coordinates in metres, moved so
that the mean of the mesh's vertices is the origin (``model_origin`` in the
reference file).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path("/usr/share/doc/opencv-doc/examples/surface_matching/data")
MODEL = "parasaurolophus_6700.ply"
SCANS = ("rs1_normals.ply", "rs22_proc2.ply")
MM = 0.001
REFERENCE = Path(__file__).resolve().parent / "range_scan_reference.json"


def load_model():
    """The model mesh in its frame [m] and the offset removed (3,) [m]."""
    from kbtool.knowledge.mesh_files import load_mesh_file

    mesh = load_mesh_file(DATA / MODEL)
    mesh.apply_scale(MM)
    origin = np.asarray(mesh.vertices).mean(axis=0)
    mesh.apply_translation(-origin)
    return mesh, origin


def load_scan(name: str) -> np.ndarray:
    """(S, 3) scan points [m], scanner frame."""
    from kbtool.sensors.point_cloud import read_point_cloud

    return read_point_cloud(DATA / name, scale=MM).points


def diameter(points: np.ndarray) -> float:
    """Largest distance between two of the points [m] (exact, on the convex hull)."""
    from scipy.spatial import ConvexHull
    from scipy.spatial.distance import pdist

    hull = points[ConvexHull(points).vertices]
    return float(pdist(hull).max())


def add(T_est: np.ndarray, T_ref: np.ndarray, points: np.ndarray) -> float:
    """ADD: mean distance of the model points under the two poses [m]."""
    a = points @ T_est[:3, :3].T + T_est[:3, 3]
    b = points @ T_ref[:3, :3].T + T_ref[:3, 3]
    return float(np.mean(np.linalg.norm(a - b, axis=1)))
