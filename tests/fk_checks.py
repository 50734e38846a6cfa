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
