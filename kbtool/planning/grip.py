"""A handle turned into a grasp target: where the hand's grasp frame goes, and from where.

A free grasp axis (or an angle range) is turned so the approach comes from
the robot's side; the result is a frozen :class:`Grip`.  Once the hand has
reached the handle, :func:`turned_grip` fixes the angle about the free axis to the
one the hand took: from then on the object is rigid in the hand.  Nothing is
solved here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from kbtool.geometry.transforms import axis_rotation, make_transform, matrix_to_quat
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.object import Handle


@dataclass(frozen=True)
class Grip:
    """A handle turned into a grasp target.

    Attributes:
        handle: the handle.
        T_grasp: (4, 4) the grasp-frame target, world frame.
        free_axis: (3,) the free axis in the grasp frame, or None.
        approach: (3,) the approach direction, world frame.
    """

    handle: Handle
    T_grasp: np.ndarray
    free_axis: np.ndarray | None
    approach: np.ndarray


def grip(
    kb: KnowledgeBase,
    instance: str,
    handle: Handle,
    T_world_obj: np.ndarray,
    shoulder: np.ndarray,
    joints: Mapping[str, float] | None = None,
    far_from: np.ndarray | None = None,
) -> Grip:
    """The grasp target of ``handle`` on an instance at ``T_world_obj`` (4, 4).

    A grasp free about an axis (or within a range) is turned so the approach
    points away from the ``shoulder`` (3,, world frame).  With ``far_from``
    (3,, world frame: where the other hand brings an object to this one, as a
    bottle to the cup held for a pour) the hand takes the object's far side
    from that point instead: the approach points most towards it among the
    angles whose approach still points away from the shoulder (within 90
    degrees, seen from above), so the object, not the hand, faces what comes.
    An articulated object's links are placed at ``joints`` (default: its
    configuration).
    """
    geom = kb.geometry(instance, dict(joints) if joints else None)
    T = T_world_obj @ geom.link_poses[handle.link] @ handle.pose.matrix()
    c = handle.constraint
    approach = np.asarray(handle.approach.direction, dtype=float)
    if c.type == "rigid":
        return Grip(handle, T, None, T[:3, :3] @ approach)
    axis = np.asarray(c.axis, dtype=float)
    best, best_score = T, (-np.inf, -np.inf)
    lo, hi = (-np.pi, np.pi) if c.type == "free_axis" else (c.min, c.max)
    for theta in np.linspace(lo, hi, 73):
        R = T[:3, :3] @ axis_rotation(axis, theta)
        d = R @ approach
        away = _cos_xy(d, T[:3, 3] - shoulder)
        score = (away, away)
        if far_from is not None:  # first away from the shoulder at all, then far side
            score = (float(away >= 0.0), _cos_xy(d, np.asarray(far_from) - T[:3, 3]))
        if score > best_score:
            best, best_score = make_transform(R, T[:3, 3]), score
    free = axis if c.type == "free_axis" else None
    return Grip(handle, best, free, best[:3, :3] @ approach)


def turned_over(handle: Handle) -> Handle | None:
    """``handle`` with the hand rolled half a turn about the approach: the free axis reversed.

    A hand round a free axis (a bottle's body) may hold it either way up: thumb
    up or thumb down.  The knowledge gives one; the other is the handle frame
    turned by pi about the approach direction, which keeps the approach and
    reverses the free axis.  The retreat direction turns with it.  Only a
    ``free_axis`` handle whose approach is square to its axis is turned (else the
    turn would tilt the axis, not reverse it); the hand's fit to the object is
    checked as for any grasp (:mod:`kbtool.planning.hand_fit`).

    Returns:
        the turned handle, or None when it cannot be turned.
    """
    c = handle.constraint
    if c.type != "free_axis":
        return None
    a = np.asarray(handle.approach.direction, dtype=float)
    if abs(float(a @ np.asarray(c.axis, dtype=float))) > 1e-6:
        return None
    R_flip = axis_rotation(a, np.pi)
    T = handle.pose.matrix() @ make_transform(R_flip)
    pose = handle.pose.model_copy(
        update={
            "xyz": [float(v) for v in T[:3, 3]],
            "rpy": None,
            "quat": [float(v) for v in matrix_to_quat(T[:3, :3])],
        }
    )
    r = handle.approach.retreat_direction
    approach = handle.approach.model_copy(
        update={"retreat_direction": None if r is None else [float(v) for v in R_flip.T @ r]}
    )
    return handle.model_copy(update={"pose": pose, "approach": approach})


def _cos_xy(a: np.ndarray, b: np.ndarray) -> float:
    """The cosine of the angle between two (3,) vectors seen from above (0 for a vertical one)."""
    return float(a[:2] @ b[:2] / max(np.linalg.norm(a[:2]) * np.linalg.norm(b[:2]), 1e-9))


def twist_angle(R: np.ndarray, axis: np.ndarray) -> float:
    """The angle [rad] of a rotation (3, 3) about a unit ``axis`` (3,) (its twist part).

    ``R`` is written as a twist about ``axis`` followed by a swing that tilts
    the axis; the twist's angle is returned, in (-pi, pi].
    """
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    v = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    v /= np.linalg.norm(v)
    w = R @ v
    w = w - (w @ a) * a  # the turned perpendicular, projected back onto the plane
    return float(np.arctan2(a @ np.cross(v, w), v @ w))


def turned_grip(g: Grip, angle: float) -> Grip:
    """A rigid grip: ``g`` turned by ``angle`` [rad] about its free axis and held there.

    The grasp frame's position is unchanged; the approach turns with it.  A grip
    without a free axis is returned unchanged.
    """
    if g.free_axis is None:
        return g
    return replace(spun_grip(g, angle), free_axis=None)


def spun_grip(g: Grip, angle: float) -> Grip:
    """``g`` turned by ``angle`` [rad] about its free axis, still free about it.

    The grasp frame's position is unchanged; the approach turns with it.  A grip
    without a free axis is returned unchanged.
    """
    if g.free_axis is None:
        return g
    R = g.T_grasp[:3, :3]
    R_turned = R @ axis_rotation(g.free_axis, angle)
    T = make_transform(R_turned, g.T_grasp[:3, 3])
    return replace(g, T_grasp=T, approach=R_turned @ R.T @ g.approach)


#: Angles about a free axis tried by :func:`hold_angles` are at least this far apart [rad].
ANGLE_STEP = np.radians(10.0)


def hold_angles(
    g: Grip, T_obj0: np.ndarray, T_objs: list[np.ndarray], shoulder: np.ndarray
) -> list[float]:
    """Angles [rad] about ``g``'s free axis to hold the object at over a hold, best first.

    :func:`grip` turns the grasp so the approach points away from the shoulder
    at the grasp; held rigidly, the hand turns with the object, so an angle is
    as good as its approach points away from the ``shoulder`` (3,, world frame)
    in the *worst* of the object's poses ``T_objs`` ((4, 4) each, world frame;
    the grasp is ``g.T_grasp`` with the object at ``T_obj0``).  The angles are
    5 degrees apart, those within :data:`ANGLE_STEP` of a better one left out;
    ties go to the smaller turn.
    """
    assert g.free_axis is not None
    X = np.linalg.inv(T_obj0) @ g.T_grasp  # the grasp in the object frame
    local = g.T_grasp[:3, :3].T @ g.approach
    R_objs = np.array([T[:3, :3] for T in T_objs])
    points = R_objs @ X[:3, 3] + np.array([T[:3, 3] for T in T_objs])
    away = points - shoulder
    away /= np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-9)
    thetas = np.linspace(-np.pi, np.pi, 73)[:-1]
    worst = np.array(
        [
            np.min(np.sum((R_objs @ (X[:3, :3] @ axis_rotation(g.free_axis, t) @ local)) * away, 1))
            for t in thetas
        ]
    )
    order = np.lexsort((np.abs(thetas), -np.round(worst, 9)))
    out: list[float] = []
    for t in thetas[order]:
        if all(abs(np.angle(np.exp(1j * (t - o)))) >= ANGLE_STEP - 1e-9 for o in out):
            out.append(float(t))
    return out


def reached_angle(g: Grip, T_reached: np.ndarray) -> float:
    """The angle [rad] about ``g``'s free axis of a grasp frame (4, 4) that reached the handle."""
    assert g.free_axis is not None
    return twist_angle(g.T_grasp[:3, :3].T @ T_reached[:3, :3], g.free_axis)


__all__ = [
    "Grip",
    "grip",
    "hold_angles",
    "reached_angle",
    "spun_grip",
    "turned_grip",
    "turned_over",
    "twist_angle",
]
