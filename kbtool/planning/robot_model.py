"""The robot as pinocchio sees it: a free-flyer model built from the profile's URDF.

Joints the profile locks (fingers, mimic joints, grippers) are removed from the
model the IK works on and kept at their reference values; configurations can
be mapped back to the full model for output.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.knowledge.robot_files import LoadedRobot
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
        """The full configuration of a reduced one (locked joints at their values)."""
        qf = self.q_ref_full.copy()
        qf[self.reduced_index] = q
        for name, value in (overrides or {}).items():
            jf = self.full.getJointId(name)
            qf[self.full.joints[jf].idx_q] = value
        return qf

    def joint_names(self) -> list[str]:
        """Names of the reduced model's actuated joints, in configuration order."""
        return [self.model.names[j] for j in range(2, self.model.njoints)]


def grasp_frame(hand: str) -> str:
    """Name of the operational frame kbtool adds for a hand's grasp frame."""
    return f"kbtool_grasp_{hand}"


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
    locked_ids = []
    locked = {}
    for name in robot.profile.locked_joints:
        if not full.existJointName(name):
            raise KnowledgeError(
                f"locked joint '{name}' is not in the URDF",
                path=robot.path,
                key="locked_joints",
                hint="fix the name",
            )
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
    return RobotModel(robot, full, model, q, q_red, locked)
