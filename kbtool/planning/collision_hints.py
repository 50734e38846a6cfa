"""Hints for collisions that the robot profile, not the task, can fix.

A robot part that touches the furniture in the reference posture, or two parts
that touch each other, usually mean the profile's reference posture holds a
limb too close: the hint names the profile file and the joints of that limb
(nearest the trunk first) to turn in ``reference_posture.joints`` or to
stiffen with ``posture_weights``.
"""

from __future__ import annotations

import re

from kbtool.planning.robot_model import RobotModel

#: How many limb joints a hint names.
HINT_JOINTS = 3


def limb_joints(rm: RobotModel, part: str) -> list[str]:
    """The IK joints between the trunk and a collision geometry, nearest the trunk first.

    Args:
        rm: the robot model.
        part: a collision geometry name, e.g. ``left_hand_index_1_link_0``
            (pinocchio names a link's geometries ``<link>_<k>``).

    Returns:
        Joint names of the reduced model; the trunk's joints (those above
        both hands) are left out.  Empty when the part is unknown.
    """
    model = rm.model
    link = re.sub(r"_\d+$", "", part)
    if not model.existFrame(link):
        return []
    chain = _ancestors(rm, model.frames[model.getFrameId(link)].parentJoint)
    trunk: set[int] | None = None
    for frame in [h.frame for h in rm.robot.profile.hands]:
        if model.existFrame(frame):
            up = set(_ancestors(rm, model.frames[model.getFrameId(frame)].parentJoint))
            trunk = up if trunk is None else trunk & up
    limb = [j for j in reversed(chain) if j not in (trunk or set())]
    return [model.names[j] for j in limb]


def _ancestors(rm: RobotModel, joint: int) -> list[int]:
    """Joint ids from ``joint`` up to (not including) the free flyer."""
    out = []
    while joint > 1:
        out.append(joint)
        joint = rm.model.parents[joint]
    return out


def _on_arm(rm: RobotModel, part: str) -> bool:
    """Whether a collision geometry hangs on a hand's limb."""
    model = rm.model
    link = re.sub(r"_\d+$", "", part)
    if not model.existFrame(link):
        return False
    mine = set(_ancestors(rm, model.frames[model.getFrameId(link)].parentJoint))
    for hand in rm.robot.profile.hands:
        if model.existFrame(hand.frame):
            arm = _ancestors(rm, model.frames[model.getFrameId(hand.frame)].parentJoint)
            if mine & set(arm[:-2] or arm):  # below the trunk
                return True
    return False


def profile_fix_hint(
    rm: RobotModel, part: str, self_collision: bool = False, other: str = ""
) -> str:
    """The profile fix for a collision of ``part`` (with ``other``, for a self-collision).

    Of two robot parts that touch, the hint names the one on an arm: the
    reference posture usually holds an arm too close to the body.
    """
    if self_collision and other and not _on_arm(rm, part) and _on_arm(rm, other):
        part = other
    joints = limb_joints(rm, part)[:HINT_JOINTS]
    profile = rm.robot.path.name
    if not joints:
        return f"or change the reference posture in {profile}"
    names = ", ".join(joints)
    away = "away from the body" if self_collision else "clear of the furniture"
    return (
        f"or, in {profile}, turn {re.sub(r'_[0-9]+$', '', part)} {away} with "
        f"reference_posture.joints ({names}), or stiffen it with posture_weights "
        f"(e.g. {{'{joints[0]}': 3.0}})"
    )


__all__ = ["HINT_JOINTS", "limb_joints", "profile_fix_hint"]
