"""Checks of a stepped walk from a plan's files alone, by forward kinematics.

Independent of the planner's own report: the support of each foot comes from
``plan.json``'s footsteps (a foot is on the floor except between its lift and
its landing), the posture from ``trajectory.csv``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np


def read_trajectory(out: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(joint names, times (T,), full configurations (T, nq_full)) from trajectory.csv."""
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return header[8:], data[:, 0], data[:, 1:]


def check_walks_by_fk(rm, out: Path, slip_tol: float = 1e-3) -> dict:
    """Every trajectory sample of a plan's walks (from the key posture before each
    walk's to its own): each sole on the floor holds still
    (within ``slip_tol`` of where it stood or landed) and the CoM's floor projection
    lies inside the support polygon of the soles on the floor.

    Returns:
        figures: the largest slip [m], the smallest CoM margin [m] and the number
        of samples checked in single support.
    """
    import pinocchio as pin

    from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon

    plan = json.loads((out / "plan.json").read_text())
    names, times, qs = read_trajectory(out)
    assert names == [rm.full.names[j] for j in range(2, rm.full.njoints)]
    feet = rm.robot.profile.feet
    index = {f.name: i for i, f in enumerate(feet)}
    steps = plan["footsteps"]
    assert steps, "the plan has no footsteps"
    data = rm.full.createData()
    anchor: dict[int, np.ndarray] = {}
    worst_slip, worst_margin, single, where = 0.0, np.inf, 0, (0.0, "")
    # each walk runs from the key posture before its own (e.g. place:lift) to its own
    times_of = [(k["label"], k["t"]) for k in plan["keyframes"]]
    walks = {s["walk"] for s in steps}
    windows = [(times_of[i - 1][1], t) for i, (label, t) in enumerate(times_of) if label in walks]
    for t, q in zip(times, qs, strict=True):
        if not any(a <= t <= b for a, b in windows):
            anchor.clear()
            continue
        pin.framesForwardKinematics(rm.full, data, q)
        pin.centerOfMass(rm.full, data, q)
        poses = [data.oMf[rm.full.getFrameId(f.frame)].homogeneous for f in feet]
        up = {index[s["foot"]] for s in steps if s["t_lift"] < t < s["t_land"]}
        down = [i for i in range(len(feet)) if i not in up]
        for i in up:
            anchor.pop(i, None)  # it lands somewhere new
        for i in down:
            if i not in anchor:
                anchor[i] = poses[i][:3, 3].copy()
            slip = float(np.linalg.norm(poses[i][:3, 3] - anchor[i]))
            if slip > worst_slip:
                worst_slip, where = slip, (float(t), feet[i].name)
        corners = [
            foot_corners(poses[i], tuple(feet[i].size), feet[i].offset.matrix()) for i in down
        ]
        margin = com_margin(support_polygon(np.concatenate(corners)), data.com[0][:2])
        worst_margin = min(worst_margin, margin)
        single += len(down) == 1
    assert worst_slip <= slip_tol, f"a support sole slides {worst_slip * 1000:.2f} mm ({where})"
    assert worst_margin > 0, f"the CoM leaves the support polygon ({worst_margin * 1000:.1f} mm)"
    return {"slip_m": worst_slip, "com_margin_m": worst_margin, "single_support_samples": single}
