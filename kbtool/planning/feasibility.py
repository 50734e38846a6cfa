"""Why a key posture is refused: reach, joint limits, balance; and the error that says so."""

from __future__ import annotations

import numpy as np

from kbtool.errors import KbError
from kbtool.planning.ik import IkSettings
from kbtool.planning.robot_model import RobotModel, grasp_frame

#: A CoM this close to its required margin when the IK stops means balance stopped it [m].
BALANCE_BAND = 2e-3


def check_balance(label: str, margin: float, st: IkSettings) -> None:
    """Refuse a key posture whose CoM is closer to the support polygon's edge than required.

    Raises:
        PlanningError: reason ``balance``.
    """
    if margin >= st.com_margin - BALANCE_BAND:
        return
    raise PlanningError(
        f"key posture {label} is off balance: the centre of mass is {margin * 100:.1f} cm "
        f"inside the support polygon, {st.com_margin * 100:.1f} cm required",
        keyframe=label,
        reason="balance",
        residual=0.0,
        hint="lower the required CoM margin, widen the robot's stance, or choose a closer spot",
    )


class PlanningError(KbError):
    """A key posture cannot be reached.

    Attributes:
        keyframe: the key posture's label.
        reason: ``out of reach``, ``joint limit``, ``balance`` or ``collision``.
        residual: the hand's position error [m] when it stopped.
    """

    def __init__(self, problem: str, *, keyframe: str, reason: str, residual: float, **kw) -> None:
        self.keyframe = keyframe
        self.reason = reason
        self.residual = residual
        super().__init__(problem, **kw)


def at_joint_limit(rm: RobotModel, q: np.ndarray, tol: float = 1e-3) -> bool:
    """Whether a joint of the reduced configuration ``q`` is within ``tol`` of a limit."""
    lo, hi = rm.model.lowerPositionLimit[7:], rm.model.upperPositionLimit[7:]
    return bool(np.any(q[7:] <= lo + tol) or np.any(q[7:] >= hi - tol))


def beyond_arm(
    rm: RobotModel, q: np.ndarray, hand: str, T_target: np.ndarray, whole_body: bool = False
) -> bool:
    """Whether the target lies farther from the shoulder than the arm can stretch.

    With ``whole_body`` the chain runs from the hand down to the base (the
    pelvis): the target is beyond the arm and the torso leaning together, so
    no balance margin would bring it within reach.
    """
    import pinocchio as pin

    model = rm.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    chains: dict[str, list[int]] = {}
    for h in rm.robot.profile.hands:
        j = model.frames[model.getFrameId(grasp_frame(h.name))].parentJoint
        chain = []
        while j > 0:
            chain.append(j)
            j = model.parents[j]
        chains[h.name] = chain
    others = set().union(*(set(c) for n, c in chains.items() if n != hand)) or {1}
    arm = [j for j in chains[hand] if j not in others]  # from the wrist up to the shoulder
    if whole_body:
        arm = chains[hand]  # from the wrist down to the free flyer
    if not arm:
        return False
    points = [data.oMf[model.getFrameId(grasp_frame(hand))].translation]
    points += [data.oMi[j].translation for j in arm]
    length = sum(float(np.linalg.norm(a - b)) for a, b in zip(points, points[1:], strict=False))
    shoulder = data.oMi[arm[-1]].translation
    return float(np.linalg.norm(T_target[:3, 3] - shoulder)) > length
