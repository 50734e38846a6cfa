"""The legs of a humanoid's reduced model: which joints they are, and a model of them alone.

A walk moves only the free flyer and the legs (the upper body rides on the
base as the walk found it), and a posture can take its legs from another
(:func:`with_legs_of`): the joints between the base and each foot frame of
the profile are the legs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.planning.robot_model import RobotModel


def leg_joints(rm: RobotModel) -> set[int]:
    """Joint ids of the reduced model between the base and a foot."""
    model = rm.model
    legs: set[int] = set()
    for f in rm.robot.profile.feet:
        j = model.frames[model.getFrameId(f.frame)].parentJoint
        while j > 1:
            legs.add(j)
            j = model.parents[j]
    return legs


def with_legs_of(rm: RobotModel, q: np.ndarray, q_legs: np.ndarray) -> np.ndarray:
    """(nq,) ``q`` with the base and the legs as in ``q_legs`` (both (nq,) reduced configurations).

    The arms, the head and the hands keep ``q``'s joint values.
    """
    out = np.array(q, dtype=float)
    out[:7] = q_legs[:7]  # the free flyer
    for j in leg_joints(rm):
        joint = rm.model.joints[j]
        out[joint.idx_q : joint.idx_q + joint.nq] = q_legs[joint.idx_q : joint.idx_q + joint.nq]
    return out


def legs_model(rm: RobotModel, q0: np.ndarray, legs: set[int]) -> tuple[Any, Any, Any]:
    """The model a walk moves: the free flyer and the legs, the rest locked as at ``q0``.

    Returns:
        The pinocchio model, and maps from a configuration of ``rm.model`` (nq,)
        to one of it and back.
    """
    import pinocchio as pin

    model = rm.model
    upper = [j for j in range(2, model.njoints) if j not in legs]
    wm = pin.buildReducedModel(model, upper, q0) if upper else model
    pairs = []  # (index in wm's q, index in model's q, size)
    for j in range(1, wm.njoints):
        jm = model.getJointId(wm.names[j])
        pairs.append((wm.joints[j].idx_q, model.joints[jm].idx_q, wm.joints[j].nq))

    def to_walk(q: np.ndarray) -> np.ndarray:
        out = pin.neutral(wm)
        for a, b, n in pairs:
            out[a : a + n] = q[b : b + n]
        return out

    def from_walk(qw: np.ndarray) -> np.ndarray:
        out = q0.copy()
        for a, b, n in pairs:
            out[b : b + n] = qw[a : a + n]
        return out

    return wm, to_walk, from_walk


__all__ = ["leg_joints", "legs_model", "with_legs_of"]
