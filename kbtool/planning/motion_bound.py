"""How far any point of the robot can move between two configurations: a cheap upper bound.

A revolute joint turned by ``dq`` [rad] moves a point at most ``r dq`` [m],
``r`` its distance from the joint's axis, which is at most the sum of the link
lengths from the joint down to the point's body plus the point's distance from
that body's joint.  So with each joint's *reach* (that bound over the
collision shapes it carries), ``sum_j reach_j |dq_j|`` plus the base's
translation bounds every point's displacement, whatever the posture.  A
configuration whose clearance at a nearby one exceeds the bound cannot touch
(:mod:`kbtool.planning.played_contacts` skips it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.planning.robot_model import RobotModel


def joint_reaches(
    rm: RobotModel, geom: Any, box_centres: np.ndarray, box_halves: np.ndarray
) -> np.ndarray:
    """(nv_full,) each velocity coordinate's reach [m per unit] (see the module doc).

    Args:
        rm: the robot model (its full model: the shapes' joints).
        geom: the robot's pinocchio collision model.
        box_centres: (G, 3) each shape's bounding box centre, its own frame [m].
        box_halves: (G, 3) the boxes' half extents [m].
    """
    model = rm.full
    reach = np.zeros(model.njoints)
    for g, obj in enumerate(geom.geometryObjects):
        extent = float(
            np.linalg.norm(obj.placement.translation)
            + np.linalg.norm(box_centres[g])
            + np.linalg.norm(box_halves[g])
        )
        chain, k = 0.0, int(obj.parentJoint)
        while k > 0:
            reach[k] = max(reach[k], chain + extent)
            chain += float(np.linalg.norm(model.jointPlacements[k].translation))
            k = int(model.parents[k])
    out = np.zeros(model.nv)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        r = reach[j]
        if "Prismatic" in joint.shortname():
            r = 1.0  # a slide moves its points by its own change
        out[joint.idx_v : joint.idx_v + joint.nv] = r
    if model.joints[1].nv == 6:  # a free flyer: its translation moves every point by itself
        out[:3] = 1.0
    return out


def displacement_bound(
    rm: RobotModel, reaches: np.ndarray, qa: np.ndarray, qb: np.ndarray
) -> float:
    """An upper bound of how far any robot shape's point moves from ``qa`` to ``qb`` [m].

    ``reaches``: :func:`joint_reaches`; ``qa``, ``qb``: (nq_full,) full configurations.
    """
    import pinocchio as pin

    dv = np.abs(pin.difference(rm.full, qa, qb))
    base = 0.0
    if rm.full.joints[1].nv == 6:  # the base's origin moves by its world translation
        base = float(np.linalg.norm(qb[:3] - qa[:3]))
        dv[:3] = 0.0
    return base + float(reaches @ dv)


__all__ = ["displacement_bound", "joint_reaches"]
