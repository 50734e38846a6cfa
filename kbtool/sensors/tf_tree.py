"""A ``/tf`` + ``/tf_static`` transform tree, looked up at a time.

Each edge is the transform of a child frame in its parent frame (``T_parent_child``,
as ``geometry_msgs/TransformStamped`` gives it).  Static edges hold for every
time; dynamic edges are interpolated between their two nearest samples (linear in
translation, spherical-linear in rotation) and refused more than ``tolerance``
outside their recorded span.  Lookups compose edges from a frame up to the root,
so ``T_world_cam`` exists only when the world frame is an ancestor of the camera
frame (or the camera frame itself).  A transform that cannot be trusted (not
a unit quaternion, a translation not finite or out of range) is refused by
:func:`transform_from_msg` and recorded with :meth:`TfTree.refuse`; a frame
whose chain meets a refused transform near its stamp is reported, not posed.
"""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass, field

import numpy as np

from kbtool.errors import InputFileError, KbError
from kbtool.geometry.transforms import make_transform, matrix_to_quat, quat_to_matrix
from kbtool.sensors.calibration_checks import MAX_TRANSLATION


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


@dataclass(frozen=True)
class TfRefusal:
    """A transform refused on reading: ``T_parent_child`` at ``stamp`` [s], and the error."""

    parent: str
    child: str
    stamp: float
    error: KbError
    static: bool = False


@dataclass
class _Refused:
    """Refused transforms of one child frame: the static one, and dynamic ones by stamp."""

    parent: str
    static: TfRefusal | None = None
    stamps: list[float] = field(default_factory=list)
    rows: list[TfRefusal] = field(default_factory=list)


@dataclass
class TfTree:
    """Frames and their parent transforms.

    Attributes:
        tolerance: how far outside a dynamic edge's samples a lookup may be [s].
    """

    tolerance: float = 0.05
    edges: dict[str, _Edge] = field(default_factory=dict)
    refused: dict[str, _Refused] = field(default_factory=dict)

    def refuse(self, parent: str, child: str, stamp: float, error: KbError, static: bool) -> None:
        """Record a transform refused on reading (its frames and stamp, and why)."""
        r = TfRefusal(parent.lstrip("/"), child.lstrip("/"), stamp, error, static)
        rows = self.refused.setdefault(r.child, _Refused(r.parent))
        if static:
            rows.static = rows.static or r
            return
        k = bisect_left(rows.stamps, stamp)
        rows.stamps.insert(k, stamp)
        rows.rows.insert(k, r)

    def refusal_at(self, frame: str, t: float) -> KbError | None:
        """The error of a refused transform on ``frame``'s chain near ``t`` [s], if any.

        A refused transform counts when it is static, or stamped within
        ``tolerance`` of ``t``, and its child frame is ``frame`` or an ancestor.
        """
        cur, seen = frame.lstrip("/"), set()
        while cur not in seen:
            seen.add(cur)
            rows = self.refused.get(cur)
            if rows is not None:
                if rows.static is not None:
                    return rows.static.error
                k = bisect_left(rows.stamps, t - self.tolerance)
                if k < len(rows.stamps) and rows.stamps[k] <= t + self.tolerance:
                    return rows.rows[k].error
            edge = self.edges.get(cur)
            if edge is not None:
                cur = edge.parent
            elif rows is not None:
                cur = rows.parent
            else:
                break
        return None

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
        """Every frame named in the tree (refused transforms' frames included)."""
        named = set(self.edges) | {e.parent for e in self.edges.values()}
        return named | set(self.refused) | {r.parent for r in self.refused.values()}


#: |q|^2 may differ from 1 by this much; the quaternion is then normalised (tf2's tolerance).
QUATERNION_NORM_TOLERANCE = 0.01


def transform_from_msg(tr: object, topic: str = "/tf", child: str = "") -> np.ndarray:
    """(4, 4) ``T_parent_child`` [m] from a ``geometry_msgs/Transform`` (x y z w rotation).

    Refused as tf2 refuses them: a quaternion whose squared norm is more than
    :data:`QUATERNION_NORM_TOLERANCE` from 1 (NaN, all-zero, denormal); also a
    translation that is not finite or longer than ``MAX_TRANSLATION`` [m] per axis.

    Args:
        tr: the message.
        topic: its topic, for the error.
        child: the transform's child frame, for the error.

    Raises:
        InputFileError: ``bad-transform``, keyed by the topic.
    """
    t, r = tr.translation, tr.rotation  # type: ignore[attr-defined]
    q = np.array([r.x, r.y, r.z, r.w], dtype=np.float64)
    p = np.array([t.x, t.y, t.z], dtype=np.float64)
    with np.errstate(all="ignore"):
        n2 = float(np.dot(q, q))
    what = f"the transform of frame '{child}'" if child else "a transform"
    if not (np.isfinite(n2) and abs(n2 - 1.0) <= QUATERNION_NORM_TOLERANCE):
        raise InputFileError(
            f"{what} has the rotation {q.tolist()} (x y z w), not a unit quaternion",
            key=topic,
            code="bad-transform",
            expected=f"|q|^2 within {QUATERNION_NORM_TOLERANCE} of 1",
            hint="the publisher sent an uninitialised or corrupt rotation",
        )
    if not (np.all(np.isfinite(p)) and np.abs(p).max() <= MAX_TRANSLATION):
        raise InputFileError(
            f"{what} has the translation {p.tolist()} m",
            key=topic,
            code="bad-transform",
            expected=f"finite, at most {MAX_TRANSLATION:g} m per axis",
            hint="the publisher sent an uninitialised or corrupt translation",
        )
    return make_transform(quat_to_matrix(q), p)
