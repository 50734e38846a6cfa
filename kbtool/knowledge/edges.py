"""Visible-edge knowledge extracted automatically from a mesh.

The seed paper modelled visible edges by hand.  Here a mesh's *sharp feature
edges* (where the dihedral angle between adjacent faces exceeds a threshold)
and its open boundary edges are taken as the object's visible edges, and
chains of collinear pieces are merged into single straight segments.
"""

from __future__ import annotations

import numpy as np
import trimesh


def feature_edges(mesh: trimesh.Trimesh, feature_angle: float) -> np.ndarray:
    """Sharp and boundary edges of a mesh, as vertex index pairs.

    Args:
        mesh: the mesh.
        feature_angle: minimum dihedral angle (angle between face normals) [rad].

    Returns:
        (E, 2) int64 vertex indices, each edge once.
    """
    if len(mesh.faces) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    sharp = mesh.face_adjacency_edges[mesh.face_adjacency_angles > feature_angle]
    edges_sorted = np.sort(mesh.edges, axis=1)
    uniq, counts = np.unique(edges_sorted, axis=0, return_counts=True)
    boundary = uniq[counts == 1]
    out = np.concatenate([np.sort(sharp, axis=1), boundary], axis=0)
    return np.unique(out, axis=0).astype(np.int64)


def merge_collinear(
    vertices: np.ndarray, edges: np.ndarray, angle_tol: float = 0.01, return_seeds: bool = False
):
    """Merge chains of collinear edges into single segments.

    Args:
        vertices: (V, 3) float64 [m].
        edges: (E, 2) vertex indices.
        angle_tol: two edges meeting at a vertex of degree 2 merge if their
            directions differ by less than this [rad].
        return_seeds: also return, per segment, the index of an edge it was built from.

    Returns:
        (S, 6) float64 segments ``[x1, y1, z1, x2, y2, z2]`` [m] (and (S,) seed indices).
    """
    if len(edges) == 0:
        return (np.zeros((0, 6)), np.zeros(0, dtype=int)) if return_seeds else np.zeros((0, 6))
    incident: dict[int, list[int]] = {}
    for i, (a, b) in enumerate(edges):
        incident.setdefault(int(a), []).append(i)
        incident.setdefault(int(b), []).append(i)

    def direction(i: int) -> np.ndarray:
        d = vertices[edges[i, 1]] - vertices[edges[i, 0]]
        return d / max(np.linalg.norm(d), 1e-12)

    def continues(v: int, e: int) -> int | None:
        inc = incident[v]
        if len(inc) != 2:
            return None
        other = inc[0] if inc[1] == e else inc[1]
        cos = abs(float(direction(e) @ direction(other)))
        return other if cos > np.cos(angle_tol) else None

    used = np.zeros(len(edges), dtype=bool)
    segments = []
    seeds = []
    for start in range(len(edges)):
        if used[start]:
            continue
        used[start] = True
        ends = []
        for v in (int(edges[start, 0]), int(edges[start, 1])):
            e, cur = start, v
            while True:
                nxt = continues(cur, e)
                if nxt is None or used[nxt]:
                    break
                used[nxt] = True
                a, b = int(edges[nxt, 0]), int(edges[nxt, 1])
                cur = b if a == cur else a
                e = nxt
            ends.append(cur)
        segments.append(np.concatenate([vertices[ends[0]], vertices[ends[1]]]))
        seeds.append(start)
    out = np.asarray(segments, dtype=np.float64)
    return (out, np.asarray(seeds, dtype=int)) if return_seeds else out


def auto_edges_with_normals(
    mesh: trimesh.Trimesh, feature_angle: float
) -> tuple[np.ndarray, np.ndarray]:
    """Visible straight edges and the normals of the two faces beside each.

    Args:
        mesh: the object's mesh in the object frame.
        feature_angle: minimum dihedral angle of a feature edge [rad].

    Returns:
        (S, 6) segments [m] and (S, 2, 3) face normals (equal for boundary edges).
    """
    m = mesh.copy()
    m.merge_vertices()
    edges = feature_edges(m, feature_angle)
    if len(edges) == 0:
        return np.zeros((0, 6)), np.zeros((0, 2, 3))
    faces_of: dict[tuple[int, int], list[int]] = {}
    for f, (a, b, c) in enumerate(m.faces):
        for u, v in ((a, b), (b, c), (c, a)):
            faces_of.setdefault((min(u, v), max(u, v)), []).append(f)
    normals = np.empty((len(edges), 2, 3))
    for k, (u, v) in enumerate(edges):
        fs = faces_of[(int(u), int(v))]
        normals[k, 0] = m.face_normals[fs[0]]
        normals[k, 1] = m.face_normals[fs[-1]]
    segments, seeds = merge_collinear(np.asarray(m.vertices), edges, return_seeds=True)
    return segments, normals[seeds]


def auto_edges(mesh: trimesh.Trimesh, feature_angle: float) -> np.ndarray:
    """The visible straight edges of a mesh, extracted from its sharp features.

    Args:
        mesh: the object's mesh in the object frame.
        feature_angle: minimum dihedral angle of a feature edge [rad].

    Returns:
        (S, 6) float64 segments in the object frame [m].
    """
    m = mesh.copy()
    m.merge_vertices()
    return merge_collinear(np.asarray(m.vertices), feature_edges(m, feature_angle))
