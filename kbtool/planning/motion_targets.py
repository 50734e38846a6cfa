"""Where a motion's key frames put the object and the hand: start-relative, target-relative, joints.

A key frame moves the manipulate frame relative to its pose when the motion
starts (``frame: start``), or places it in the motion's *target frame*
(``frame: target``): a named frame of another instance (a cup's ``mouth``),
turned about its z axis so its x axis points towards where the manipulate
frame is at the start.  A key frame may instead set joints of the object's own
articulation (a lever): the object stays, and the hand moves with the handle's
link.  This module resolves the target, builds those poses and checks joint
values against the object's URDF limits; it solves nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from kbtool.errors import LookupKbError, UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.names import lookup_named
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema.object import Motion
from kbtool.knowledge.schema.shape import UrdfShape
from kbtool.knowledge.urdf import parse_urdf
from kbtool.planning.feasibility import PlanningError


@dataclass(frozen=True)
class MotionPose:
    """One key frame resolved.

    Attributes:
        t: time from the motion's start [s].
        T_obj: (4, 4) the object's pose, world frame.
        T_hand: (4, 4) the task hand's grasp-frame target, world frame.
        joints: the object's joint values there (empty for a rigid object) [rad] or [m].
    """

    t: float
    T_obj: np.ndarray
    T_hand: np.ndarray
    joints: Mapping[str, float]


def resolve_target(
    kb: KnowledgeBase, instance: str, motion: Motion, target: str | None
) -> str | None:
    """The instance a motion acts on: the one given, or the nearest with the motion's role.

    Raises:
        UsageError: a target for a motion without one, or no instance has the role.
        LookupKbError: the target is unknown or lacks the motion's target frame.
    """
    if motion.target is None:
        if target is not None:
            raise UsageError(
                f"motion '{motion.name}' has no target, so '{target}' cannot be one",
                hint="leave out --target / target:",
            )
        return None
    role, frame = motion.target.role, motion.target.frame
    if target is None:
        here = kb.instance(instance).T_world_object[:3, 3]
        candidates = [
            (float(np.linalg.norm(e.T_world_object[:3, 3] - here)), n)
            for n, e in kb.instances.items()
            if n != instance and role in e.knowledge.roles
        ]
        if not candidates:
            raise UsageError(
                f"motion '{motion.name}' needs a {role} and no instance is one",
                hint=f"give --target INSTANCE (an object with roles: [{role}] and frame '{frame}')",
            )
        target = min(candidates)[1]
    entry = kb.instance(target)
    lookup_named(
        {f.name: f for f in entry.knowledge.frames},
        frame,
        f"'{target}' has no frame '{frame}' for the {role} of '{motion.name}'",
        path=entry.path,
        key="frames",
    )
    return target


def target_frame(kb: KnowledgeBase, target: str, frame: str, toward: np.ndarray) -> np.ndarray:
    """(4, 4) the target frame, world frame: the named frame, x turned towards ``toward`` (3,)."""
    entry = kb.instance(target)
    f = {f.name: f for f in entry.knowledge.frames}[frame]
    T = entry.T_world_object @ kb.geometry(target).link_poses[f.link] @ f.pose.matrix()
    d = T[:3, :3].T @ (np.asarray(toward, dtype=float) - T[:3, 3])
    yaw = float(np.arctan2(d[1], d[0])) if np.hypot(d[0], d[1]) > 1e-9 else 0.0
    c, s = np.cos(yaw), np.sin(yaw)
    out = T.copy()
    out[:3, :3] = T[:3, :3] @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return out


def motion_poses(
    kb: KnowledgeBase,
    instance: str,
    motion: Motion,
    T_obj: np.ndarray,
    T_obj_handle: np.ndarray,
    handle_link: str,
    joints: Mapping[str, float],
    target: str | None = None,
) -> list[MotionPose]:
    """Every key frame of a motion that starts with the object at ``T_obj`` (4, 4).

    Args:
        kb: the knowledge base.
        instance: the manipulated instance.
        motion: its motion.
        T_obj: (4, 4) the object's pose when the motion starts, world frame.
        T_obj_handle: (4, 4) the grasp frame in the object frame at the grasp.
        handle_link: the link the grasped handle is on.
        joints: the object's joint values at the grasp.
        target: the target instance (see :func:`resolve_target`), for key frames
            in the target frame.

    Raises:
        PlanningError: reason ``joint limit``: a key frame drives a joint
            outside its URDF limits.
    """
    k = kb.instance(instance).knowledge
    assert k.manipulate is not None
    L0 = kb.geometry(instance, dict(joints)).link_poses
    T_obj_manip = L0[k.manipulate.link] @ k.manipulate.pose.matrix()
    T_manip0 = T_obj @ T_obj_manip
    inv_manip = np.linalg.inv(T_obj_manip)
    T_target = None
    if target is not None and motion.target is not None:
        T_target = target_frame(kb, target, motion.target.frame, T_manip0[:3, 3])
    limits = joint_limits(kb, instance)
    state = dict(joints)
    out = []
    for i, kf in enumerate(motion.keyframes):
        base = T_target if kf.frame == "target" and T_target is not None else T_manip0
        T = base @ kf.pose.matrix() @ inv_manip
        T_hand = T @ T_obj_handle
        if kf.joints:
            _check_limits(motion, i, kf.joints, limits)
            state.update(kf.joints)
            L = kb.geometry(instance, state).link_poses
            moved = L[handle_link] @ np.linalg.inv(
                L0[handle_link]
            )  # the handle's link, object frame
            T_hand = T @ moved @ T_obj_handle
        out.append(MotionPose(kf.t, T, T_hand, dict(state)))
    return out


def joint_limits(kb: KnowledgeBase, instance: str) -> dict[str, tuple[float, float]]:
    """``joint -> (lower, upper)`` of an articulated instance's URDF (empty for other shapes)."""
    entry = kb.instance(instance)
    shape = entry.knowledge.shape
    if not isinstance(shape, UrdfShape):
        return {}
    info = parse_urdf(resolve_reference(shape.file, entry.path, kb.root, allow_outside=True))
    return {
        n: (
            j.lower if j.lower is not None else -np.inf,
            j.upper if j.upper is not None else np.inf,
        )
        for n, j in info.joints.items()
        if j.type in ("revolute", "prismatic")
    }


def _check_limits(
    motion: Motion, i: int, values: Mapping[str, float], limits: Mapping[str, tuple[float, float]]
) -> None:
    for name, v in values.items():
        if name not in limits:
            raise LookupKbError(
                f"key frame {i} of '{motion.name}' sets '{name}', not a joint of the object",
                key=f"keyframes[{i}].joints",
                hint=f"joints: {', '.join(sorted(limits)) or 'none'}",
            )
        lo, hi = limits[name]
        if not lo <= v <= hi:
            raise PlanningError(
                f"key frame {i} of '{motion.name}' drives {name} to {v} rad, outside its "
                f"limits [{lo}, {hi}]",
                keyframe=f"manipulate[{i}]",
                reason="joint limit",
                residual=0.0,
                hint="keep the motion's joint values within the URDF's limits",
            )


__all__ = ["MotionPose", "joint_limits", "motion_poses", "resolve_target", "target_frame"]
