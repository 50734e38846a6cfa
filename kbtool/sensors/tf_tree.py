"""A ``/tf`` + ``/tf_static`` transform tree, looked up at a time.

Each edge is the transform of a child frame in its parent frame (``T_parent_child``,
as ``geometry_msgs/TransformStamped`` gives it).  Static edges hold for every
time; dynamic edges are interpolated between their two nearest samples (linear in
translation, spherical-linear in rotation) and refused more than ``tolerance``
outside their recorded span.  Lookups compose edges from a frame up to the root,
so ``T_world_cam`` exists only when the world frame is an ancestor of the camera
frame (or the camera frame itself).
"""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass, field

import numpy as np

from kbtool.geometry.transforms import make_transform, matrix_to_quat, quat_to_matrix


@dataclass
class _Edge:
    parent: str
    stamps: list[float] = field(default_factory=list)
    transforms: list[np.ndarray] = field(default_factory=list)
    static: bool = False


def _slerp(q0: np.ndarray, q1: np.ndarray, a: float) -> np.ndarray:
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + a * (q1 - q0)
        return q / np.linalg.norm(q)
    th = np.arccos(d)
    return (np.sin((1 - a) * th) * q0 + np.sin(a * th) * q1) / np.sin(th)


@dataclass
class TfTree:
    """Frames and their parent transforms.

    Attributes:
        tolerance: how far outside a dynamic edge's samples a lookup may be [s].
    """

    tolerance: float = 0.05
    edges: dict[str, _Edge] = field(default_factory=dict)

    def add(self, parent: str, child: str, stamp: float, T: np.ndarray, static: bool) -> None:
        """Record ``T_parent_child`` (4, 4) [m] at ``stamp`` [s]."""
        parent, child = parent.lstrip("/"), child.lstrip("/")
        edge = self.edges.get(child)
        if edge is None or edge.parent != parent or static:
            edge = self.edges[child] = _Edge(parent, static=static)
        k = bisect_left(edge.stamps, stamp)
        edge.stamps.insert(k, stamp)
        edge.transforms.insert(k, np.asarray(T, dtype=np.float64))

    def _edge_at(self, edge: _Edge, t: float) -> np.ndarray | None:
        if edge.static or len(edge.stamps) == 1:
            if edge.static or abs(edge.stamps[0] - t) <= self.tolerance:
                return edge.transforms[-1]
            return None
        s = edge.stamps
        if t < s[0] - self.tolerance or t > s[-1] + self.tolerance:
            return None
        k = min(max(bisect_left(s, t), 1), len(s) - 1)
        t0, t1 = s[k - 1], s[k]
        a = float(np.clip((t - t0) / (t1 - t0), 0.0, 1.0)) if t1 > t0 else 0.0
        A, B = edge.transforms[k - 1], edge.transforms[k]
        q = _slerp(matrix_to_quat(A[:3, :3]), matrix_to_quat(B[:3, :3]), a)
        return make_transform(quat_to_matrix(q), (1 - a) * A[:3, 3] + a * B[:3, 3])

    def lookup(self, target: str, frame: str, t: float) -> np.ndarray | None:
        """``T_target_frame`` (4, 4) at time ``t`` [s], or None if not connected then.

        ``target`` must be ``frame`` or one of its ancestors.
        """
        target, frame = target.lstrip("/"), frame.lstrip("/")
        T = np.eye(4)
        cur, seen = frame, set()
        while cur != target:
            edge = self.edges.get(cur)
            if edge is None or cur in seen:
                return None
            seen.add(cur)
            E = self._edge_at(edge, t)
            if E is None:
                return None
            T = E @ T
            cur = edge.parent
        return T

    def frames(self) -> set[str]:
        """Every frame named in the tree."""
        return set(self.edges) | {e.parent for e in self.edges.values()}


def transform_from_msg(tr: object) -> np.ndarray:
    """(4, 4) from a ``geometry_msgs/Transform`` (translation, rotation x y z w)."""
    t, r = tr.translation, tr.rotation  # type: ignore[attr-defined]
    q = np.array([r.x, r.y, r.z, r.w], dtype=np.float64)
    return make_transform(quat_to_matrix(q), np.array([t.x, t.y, t.z], dtype=np.float64))
