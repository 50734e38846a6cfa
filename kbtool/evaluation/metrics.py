"""Pose error metrics: translation and rotation errors (symmetry-aware), ADD and ADD-S.

Symmetries come from the object knowledge: ``continuous`` (any rotation about an
axis through a point) or ``discrete`` (multiples of 2 pi / order).  For a
continuous symmetry the best rotation about the axis is found in closed form,
so a cup turned about its own axis has exactly zero rotation error.
"""

from __future__ import annotations

import numpy as np
import trimesh

from kbtool.geometry.transforms import axis_rotation, make_transform, rotation_angle
from kbtool.knowledge.schema.visual import Symmetry


def symmetry_about(axis: np.ndarray, offset: np.ndarray, theta: float) -> np.ndarray:
    """(4, 4) model-frame transform: rotation by ``theta`` about the axis through ``offset``."""
    R = axis_rotation(axis, theta)
    c = np.asarray(offset, dtype=np.float64)
    return make_transform(R, c - R @ c)


def best_symmetry(T_est: np.ndarray, T_gt: np.ndarray, sym: Symmetry) -> np.ndarray:
    """The model symmetry ``S`` that brings ``T_gt @ S`` closest in rotation to ``T_est``.

    Args:
        T_est: (4, 4) estimated model -> camera.
        T_gt: (4, 4) true model -> camera.
        sym: the object's symmetry.

    Returns:
        (4, 4) symmetry transform in the model frame (identity for none).
    """
    if sym.type == "none":
        return np.eye(4)
    a = np.asarray(sym.axis, dtype=np.float64)
    a /= np.linalg.norm(a)
    M = T_est[:3, :3].T @ T_gt[:3, :3]
    if sym.type == "continuous":
        # maximise trace(M R_a(theta)) = A cos(theta) + B sin(theta) + const
        Kx = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        A = np.trace(M) - a @ M @ a
        B = np.trace(M @ Kx)
        return symmetry_about(a, np.asarray(sym.offset), float(np.arctan2(B, A)))
    best, best_angle = np.eye(4), np.inf
    for k in range(sym.order):
        S = symmetry_about(a, np.asarray(sym.offset), 2 * np.pi * k / sym.order)
        ang = float(rotation_angle(M @ S[:3, :3]))
        if ang < best_angle:
            best, best_angle = S, ang
    return best


def pose_errors(T_est: np.ndarray, T_gt: np.ndarray, sym: Symmetry) -> tuple[float, float]:
    """Translation error [m] and rotation error [rad], the symmetry taken into account."""
    T_sym = T_gt @ best_symmetry(T_est, T_gt, sym)
    te = float(np.linalg.norm(T_est[:3, 3] - T_sym[:3, 3]))
    re = float(rotation_angle(T_est[:3, :3].T @ T_sym[:3, :3]))
    return te, re


def add(points: np.ndarray, T_est: np.ndarray, T_gt: np.ndarray) -> float:
    """ADD: mean distance between model points under the two poses [m].

    Args:
        points: (N, 3) model points [m].
        T_est: (4, 4) estimated model -> camera.
        T_gt: (4, 4) true model -> camera.
    """
    pe = points @ T_est[:3, :3].T + T_est[:3, 3]
    pg = points @ T_gt[:3, :3].T + T_gt[:3, 3]
    return float(np.mean(np.linalg.norm(pe - pg, axis=1)))


def adds(points: np.ndarray, T_est: np.ndarray, T_gt: np.ndarray) -> float:
    """ADD-S: mean distance from each estimated point to the nearest true one [m]."""
    from scipy.spatial import cKDTree

    pe = points @ T_est[:3, :3].T + T_est[:3, 3]
    pg = points @ T_gt[:3, :3].T + T_gt[:3, 3]
    dist, _ = cKDTree(pg).query(pe, k=1)
    return float(np.mean(dist))


def adds_reference(points: np.ndarray, T_est: np.ndarray, T_gt: np.ndarray) -> float:
    """ADD-S the plain way: every pair of points (for testing :func:`adds`)."""
    pe = points @ T_est[:3, :3].T + T_est[:3, 3]
    pg = points @ T_gt[:3, :3].T + T_gt[:3, 3]
    d = np.linalg.norm(pe[:, None, :] - pg[None, :, :], axis=2)
    return float(np.mean(d.min(axis=1)))


def model_points(mesh: trimesh.Trimesh, n: int = 1000, seed: int = 0) -> np.ndarray:
    """``n`` points sampled on a mesh's surface, area-weighted, seeded: (n, 3) [m]."""
    rng = np.random.default_rng(seed)
    tris = np.asarray(mesh.triangles)
    area = np.asarray(mesh.area_faces)
    idx = rng.choice(len(tris), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tris[idx]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])


def diameter(mesh: trimesh.Trimesh) -> float:
    """Largest distance between two points of the mesh [m]."""
    from scipy.spatial import ConvexHull
    from scipy.spatial.distance import pdist

    v = np.asarray(mesh.vertices)
    try:
        v = v[ConvexHull(v).vertices]
    except Exception:  # degenerate (flat) shapes: use every vertex
        pass
    return float(pdist(v).max()) if len(v) > 1 else 0.0
