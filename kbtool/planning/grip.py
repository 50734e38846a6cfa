"""A handle turned into a grasp target: where the hand's grasp frame goes, and from where.

A free grasp axis (or an angle range) is turned so the approach comes from
the robot's side; the result is a frozen :class:`Grip`.  Nothing is solved here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from kbtool.geometry.transforms import axis_rotation, make_transform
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
) -> Grip:
    """The grasp target of ``handle`` on an instance at ``T_world_obj`` (4, 4).

    A grasp free about an axis (or within a range) is turned so the approach
    points away from the ``shoulder`` (3,, world frame).  An articulated
    object's links are placed at ``joints`` (default: its configuration).
    """
    geom = kb.geometry(instance, dict(joints) if joints else None)
    T = T_world_obj @ geom.link_poses[handle.link] @ handle.pose.matrix()
    c = handle.constraint
    approach = np.asarray(handle.approach.direction, dtype=float)
    if c.type == "rigid":
        return Grip(handle, T, None, T[:3, :3] @ approach)
    axis = np.asarray(c.axis, dtype=float)
    want = T[:3, 3] - shoulder
    best, best_cos = T, -np.inf
    lo, hi = (-np.pi, np.pi) if c.type == "free_axis" else (c.min, c.max)
    for theta in np.linspace(lo, hi, 73):
        R = T[:3, :3] @ axis_rotation(axis, theta)
        d = R @ approach
        cos = d[:2] @ want[:2] / max(np.linalg.norm(d[:2]) * np.linalg.norm(want[:2]), 1e-9)
        if cos > best_cos:
            best, best_cos = make_transform(R, T[:3, 3]), cos
    free = axis if c.type == "free_axis" else None
    return Grip(handle, best, free, best[:3, :3] @ approach)


__all__ = ["Grip", "grip"]
