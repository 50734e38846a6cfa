"""The issue's check of a plan, by forward kinematics on its output joint angles."""

from __future__ import annotations

import numpy as np

from kbtool.planning.ik import grasp_error
from kbtool.planning.plan_output import within_limits


def check_plan_by_fk(rm, p):
    """Every key posture: each hand with a target within 1 mm and 1 deg of it (free
    axes exempt), the CoM at least 1 cm inside the support polygon, every joint
    within its limits and a positive clearance."""
    import pinocchio as pin

    data = rm.full.createData()
    hands = {h.name: h for h in rm.robot.profile.hands}
    axes = {p.hand: p.free_axis}
    for k in p.keys:
        assert within_limits(rm, k.q), k.label
        assert k.com_margin >= 0.01, (k.label, k.com_margin)
        assert k.clearance > 0, (k.label, k.clearance)
        pin.framesForwardKinematics(rm.full, data, k.q)
        for name, target in k.targets.items():
            h = hands[name]
            T = data.oMf[rm.full.getFrameId(h.frame)].homogeneous @ h.grasp_offset.matrix()
            axis = axes[name] if name == p.hand else p.held_free_axis
            pos, rot = grasp_error(T, target, axis)
            assert pos < 1e-3 and np.degrees(rot) < 1.0, (k.label, name, pos, np.degrees(rot))


def pour_geometry(rm, data, T_bottle0, T_bottle_mouth, T_cup, T_cup_mouth):
    """The pour as forward kinematics sees it in a plan's output (``plan.json`` data).

    The bottle is taken rigidly in the hand at the ``grasp`` key posture, where it
    stands at ``T_bottle0``; at every trajectory sample after that its mouth
    (``T_bottle_mouth`` in the bottle frame) is compared with the cup's axis and
    rim (``T_cup_mouth`` in the cup frame at ``T_cup``).  Nothing of the
    planner's own report is used.

    Returns:
        (S,) tilt of the bottle's axis from vertical [deg], (S,) horizontal
        distance of its mouth from the cup's axis [m], (S,) height of its mouth
        above the rim [m], for the samples after the grasp.
    """
    import pinocchio as pin

    hand = next(h for h in rm.robot.profile.hands if h.name == data["hand"])
    fid = rm.full.getFrameId(hand.frame)
    fdata = rm.full.createData()

    def hand_pose(q):
        pin.framesForwardKinematics(rm.full, fdata, np.asarray(q))
        return fdata.oMf[fid].homogeneous

    grasp = next(k for k in data["keyframes"] if k["label"] == "grasp")
    q_grasp = np.array(grasp["base"]["xyz"] + grasp["base"]["quat"] + list(grasp["joints"].values()))
    T_hand_bottle = np.linalg.inv(hand_pose(q_grasp)) @ T_bottle0
    rim = T_cup @ T_cup_mouth
    times = np.asarray(data["trajectory"]["times"])
    tilt, off, above = [], [], []
    for t, q in zip(times, data["trajectory"]["q"], strict=True):
        if t < grasp["t"]:
            continue
        T_b = hand_pose(q) @ T_hand_bottle
        mouth = (T_b @ T_bottle_mouth)[:3, 3]
        tilt.append(np.degrees(np.arccos(np.clip(T_b[2, 2], -1, 1))))
        d = mouth - rim[:3, 3]
        axis = rim[:3, 2]
        off.append(float(np.linalg.norm(d - (d @ axis) * axis)))
        above.append(float(d @ axis))
    return np.array(tilt), np.array(off), np.array(above)
