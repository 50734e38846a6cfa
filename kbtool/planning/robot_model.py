"""The robot as pinocchio sees it: a free-flyer model built from the profile's URDF.

Joints the profile locks (fingers, mimic joints, grippers) are removed from the
model the IK works on and kept at their reference values; configurations can
be mapped back to the full model for output.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.knowledge.robot_files import LoadedRobot, expand_patterns
from kbtool.knowledge.urdf import parse_urdf
from kbtool.planning.collision import robot_collision_model


@dataclass
class RobotModel:
    """A robot ready for kinematics.

    Attributes:
        robot: the loaded profile.
        full: the full pinocchio model (free flyer first).
        model: the model without the locked joints (what IK moves).
        q_ref_full: (nq_full,) reference posture of the full model.
        q_ref: (nq,) reference posture of the reduced model.
        locked: locked joint name -> value.
    """

    robot: LoadedRobot
    full: Any
    model: Any
    q_ref_full: np.ndarray
    q_ref: np.ndarray
    locked: dict[str, float] = field(default_factory=dict)
    mimics: dict[str, list[tuple[str, float, float]]] = field(default_factory=dict)
    """Joint -> the joints that mimic it, ``(name, multiplier, offset)`` (URDF ``<mimic>``)."""

    @cached_property
    def collision_model(self) -> Any:
        """The robot's collision geometry and self-collision pairs, built on first use.

        A :class:`~kbtool.planning.collision.RobotCollisionModel`; choosing the
        pairs measures every pair in the reference posture, so it is done once.
        """
        return robot_collision_model(self)

    @cached_property
    def reduced_index(self) -> np.ndarray:
        """(nq,) where each entry of a reduced configuration sits in the full one."""
        idx = list(range(7))
        for j in range(2, self.model.njoints):
            jf = self.full.getJointId(self.model.names[j])
            i = self.full.joints[jf].idx_q
            idx += range(i, i + self.model.joints[j].nq)
        return np.asarray(idx)

    def data(self) -> Any:
        """A fresh pinocchio data for the reduced model."""
        return self.model.createData()

    def full_configuration(
        self, q: np.ndarray, overrides: dict[str, float] | None = None
    ) -> np.ndarray:
        """The full configuration of a reduced one (locked joints at their values).

        An overridden joint's mimic joints follow it (``multiplier * value + offset``).
        """
        qf = self.q_ref_full.copy()
        qf[self.reduced_index] = q
        for name, value in (overrides or {}).items():
            jf = self.full.getJointId(name)
            qf[self.full.joints[jf].idx_q] = value
            for follower, k, b in self.mimics.get(name, []):
                jm = self.full.getJointId(follower)
                qf[self.full.joints[jm].idx_q] = k * value + b
        return qf

    @contextmanager
    def grasp_shift(self, shifts: Mapping[str, np.ndarray]) -> Iterator[None]:
        """Move hands' grasp frames by (3,) shifts in their own axes [m] while inside.

        A grasp fitted to a handle (:mod:`kbtool.planning.hand_fit`) holds the
        object off the profile's grasp frame; inside this context the IK, the
        grasp frames and the trajectory all use the fitted frames.
        """
        import pinocchio as pin

        saved = {}
        for hand, shift in shifts.items():
            fid = self.model.getFrameId(grasp_frame(hand))
            saved[fid] = self.model.frames[fid].placement.copy()
            frame = self.model.frames[fid]
            frame.placement = saved[fid] * pin.SE3(np.eye(3), np.asarray(shift, dtype=float))
            self.model.frames[fid] = frame
        try:
            yield
        finally:
            for fid, placement in saved.items():
                frame = self.model.frames[fid]
                frame.placement = placement
                self.model.frames[fid] = frame

    def joint_names(self) -> list[str]:
        """Names of the reduced model's actuated joints, in configuration order."""
        return [self.model.names[j] for j in range(2, self.model.njoints)]


def grasp_frame(hand: str) -> str:
    """Name of the operational frame kbtool adds for a hand's grasp frame."""
    return f"kbtool_grasp_{hand}"


def _apply_velocity_limits(full: Any, robot: LoadedRobot) -> None:
    """Set the profile's ``velocity_limits`` on the model (the last matching pattern wins)."""
    limits = full.velocityLimit.copy()
    for j in range(2, full.njoints):
        for pattern, value in robot.profile.velocity_limits.items():
            if fnmatch.fnmatchcase(full.names[j], pattern):
                iv = full.joints[j].idx_v
                limits[iv : iv + full.joints[j].nv] = value
    full.velocityLimit = limits


def load_robot_model(robot: LoadedRobot) -> RobotModel:
    """Build the pinocchio models of a robot profile.

    Raises:
        KnowledgeError: pinocchio cannot build the URDF, or a profile joint is not in it.
    """
    import pinocchio as pin

    try:
        full = pin.buildModelFromUrdf(str(robot.files.urdf), pin.JointModelFreeFlyer())
    except Exception as e:  # pinocchio raises RuntimeError/ValueError for bad URDFs
        raise KnowledgeError(
            f"pinocchio cannot build the URDF: {e}",
            path=robot.files.urdf,
            hint="check the URDF with kbtool validate",
        ) from e
    q = pin.neutral(full)
    q[2] = robot.base_height()
    for name, value in robot.reference_joints().items():
        if not full.existJointName(name):
            continue  # passive or fixed joints of the SRDF
        j = full.getJointId(name)
        if full.joints[j].nq == 1:
            q[full.joints[j].idx_q] = value
    mimics = _mimics(robot, full)
    for name, followers in mimics.items():  # mimic joints follow, unless the posture sets them
        primary = float(q[full.joints[full.getJointId(name)].idx_q])
        for follower, k, b in followers:
            if follower not in robot.reference_joints():
                q[full.joints[full.getJointId(follower)].idx_q] = k * primary + b
    _apply_velocity_limits(full, robot)
    locked_ids = []
    locked = {}
    names = [full.names[j] for j in range(2, full.njoints)]
    for i, pattern in enumerate(robot.profile.locked_joints):
        if not expand_patterns([pattern], names):
            raise KnowledgeError(
                f"locked joint '{pattern}' matches no joint of the URDF",
                path=robot.path,
                key=f"locked_joints[{i}]",
                hint="fix the name or pattern (kbtool validate lists the closest names)",
            )
    for name in robot.locked_joints(names):
        j = full.getJointId(name)
        locked_ids.append(j)
        locked[name] = float(q[full.joints[j].idx_q])
    model = pin.buildReducedModel(full, locked_ids, q) if locked_ids else full
    for hand in robot.profile.hands:  # the grasp frames, as operational frames of the hands
        fid = model.getFrameId(hand.frame)
        parent = model.frames[fid]
        T = hand.grasp_offset.matrix()
        placement = parent.placement * pin.SE3(T[:3, :3], T[:3, 3])
        model.addFrame(
            pin.Frame(
                grasp_frame(hand.name), parent.parentJoint, fid, placement, pin.FrameType.OP_FRAME
            )
        )
    q_red = np.concatenate(
        [
            q[:7],
            [
                q[full.joints[full.getJointId(model.names[j])].idx_q]
                for j in range(2, model.njoints)
            ],
        ]
    )
    return RobotModel(robot, full, model, q, q_red, locked, mimics)


def _mimics(robot: LoadedRobot, full: Any) -> dict[str, list[tuple[str, float, float]]]:
    """Joint -> its mimic joints ``(name, multiplier, offset)`` that are in the model.

    The URDF's ``<mimic>`` joints, and a gripper's ``follow`` joints (linear
    from their open to their closed value as the gripper joint moves).
    """
    out: dict[str, list[tuple[str, float, float]]] = {}
    for j in parse_urdf(robot.files.urdf).joints.values():
        if j.mimic is not None and full.existJointName(j.name) and j.type != "fixed":
            name, k, b = j.mimic
            out.setdefault(name, []).append((j.name, float(k), float(b)))
    for hand in robot.profile.hands:
        g = hand.gripper
        if g is None or g.closed == g.open:
            continue
        for follower, (lo, hi) in g.follow.items():
            k = (hi - lo) / (g.closed - g.open)
            out.setdefault(g.joint, []).append((follower, k, lo - k * g.open))
    return out
