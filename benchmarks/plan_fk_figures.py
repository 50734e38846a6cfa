"""Figures of issue 11 by forward kinematics: sole drift and hold drift of the bundled plans.

For each bundled plan (the README's and the paper scenario's single motions) on
one robot: the largest sole displacement while standing and sole height off the
floor over every ``trajectory.csv`` sample, and how far the grasped object
moves in the hand from the grasp to the release (its key-frame motion against
the hand's grasp frame by FK); for the pour into the cup, at full tilt, the
bottle's tilt and its mouth's distance from the cup's axis and height above
its rim (issue 11's acceptance figures).  Uses the checks of ``tests/fk_checks.py``.
A plan that does not plan on the robot is a row with its error (the other
humanoids plan the pour and the wash, not the whole scenario: README).

    python benchmarks/plan_fk_figures.py [--robot robots/talos.yaml]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

PLANS = [
    ("tea_bottle", "pour", {"target": "cup"}),
    ("tea_bottle", "pour", {"hold": "cup"}),
    ("cup", "wash", {}),
    ("water_outlet", "open", {}),
    ("water_outlet", "close", {}),
]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", type=Path, default=REPO / "robots" / "kbhumanoid.yaml")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(REPO))
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.feasibility import PlanningError
    from kbtool.planning.plan_output import plan_json, write_plan
    from kbtool.planning.plan_request import PlanRequest
    from kbtool.planning.planner import plan
    from kbtool.planning.robot_model import load_robot_model
    from tests.fk_checks import hold_drift, pour_geometry, read_trajectory_csv, sole_drift

    def frame(instance: str, name: str) -> np.ndarray:
        f = next(f for f in kb.instance(instance).knowledge.frames if f.name == name)
        return kb.geometry(instance).link_poses[f.link] @ f.pose.matrix()

    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    rm = load_robot_model(load_robot(args.robot))
    rows = []
    for instance, motion, kw in PLANS:
        try:
            p = plan(kb, rm, PlanRequest(instance=instance, motion=motion, **kw))
        except PlanningError as e:
            rows.append({"plan": f"{instance} {motion} {kw}", "error": f"{e.keyframe}: {e.reason}"})
            continue
        with tempfile.TemporaryDirectory() as d:
            write_plan(rm, p, Path(d), 20.0)
            times, qs, _ = read_trajectory_csv(Path(d) / "trajectory.csv")
        standing, height = sole_drift(rm, times, qs, [k.t for k in p.keys])
        row = {
            "plan": f"{instance} {motion} {kw}",
            "sole_drift_mm": round(standing * 1e3, 3),
            "sole_height_mm": round(height * 1e3, 3),
        }
        if p.free_axis is not None:
            pos, rot = hold_drift(rm, plan_json(rm, p, 20.0))
            row |= {"hold_drift_mm": round(pos * 1e3, 2), "hold_drift_deg": round(rot, 2)}
        if kw.get("target") == "cup":
            tilt, off, above = pour_geometry(
                rm,
                plan_json(rm, p, 20.0),
                kb.instance(instance).T_world_object,
                frame(instance, "mouth"),
                kb.instance("cup").T_world_object,
                frame("cup", "mouth"),
            )
            full = int(np.argmax(tilt))
            row |= {
                "pour_tilt_deg": round(float(tilt[full]), 1),
                "pour_mouth_off_axis_cm": round(float(off[full]) * 100, 2),
                "pour_mouth_above_rim_cm": round(float(above[full]) * 100, 2),
            }
        rows.append(row)
    print(json.dumps({"robot": rm.robot.profile.name, "plans": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
