"""Time to simulate the paper demo in MuJoCo, as a ratio to real (simulated) time.

Plans the paper scenario's five steps once (without vision, so that every step
has a plan), then simulates each step's plan on its own with
``kbtool.tasks.simulate`` without video, the robot starting where the plan
starts (a robot that fell in one step would otherwise leave the later steps
unsimulated), and reports the physics wall time against the simulated time.  Run it on the
machine whose speed you want (the figures in the docs are for 2 cores):

    MUJOCO_GL=egl python benchmarks/simulate_speed.py --robot robots/kbhumanoid.yaml
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.robot_model import load_robot_model
from kbtool.tasks.scenario import read_scenario, run_scenario, write_scenario_files
from kbtool.tasks.simulate import SimulateRequest, simulate

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", type=Path, default=REPO / "robots" / "kbhumanoid.yaml")
    ap.add_argument("--kb", type=Path, default=REPO / "knowledge" / "kitchen")
    ap.add_argument(
        "--scenario",
        type=Path,
        default=REPO / "knowledge" / "kitchen" / "scenarios" / "paper_demo.yaml",
    )
    args = ap.parse_args()
    kb = load_knowledge(args.kb)
    rm = load_robot_model(load_robot(args.robot))
    sc = read_scenario(args.scenario)
    blind = [s.model_copy(update={"with_vision": False}) for s in sc.steps]
    report = run_scenario(kb, rm, sc.model_copy(update={"steps": blind}))
    with tempfile.TemporaryDirectory() as tmp:
        write_scenario_files(kb, rm, report, Path(tmp), pictures=False)
        t0 = time.perf_counter()
        runs = [
            simulate(SimulateRequest(robot=args.robot, kb=args.kb, plans=folder))
            for folder in sorted(Path(tmp).iterdir())
            if (folder / "plan.json").is_file()  # the step folders, not scenario.json
        ]
        total = time.perf_counter() - t0
    simulated = sum(r.simulated_seconds for r in runs)
    physics = sum(r.physics_seconds for r in runs)
    out = {
        "robot": runs[0].robot if runs else None,
        "cores": os.cpu_count(),
        "steps_planned": sum(s.plan is not None for s in report.steps),
        "steps_ok": sum(r.steps[0].ok for r in runs),
        "steps": {r.steps[0].name: r.steps[0].reasons or "ok" for r in runs},
        "simulated_s": round(simulated, 2),
        "physics_wall_s": round(physics, 2),
        "ratio_to_real_time": round(physics / max(simulated, 1e-9), 3),
        "total_wall_s_with_model_builds": round(total, 2),
        "note": "wall time / simulated time: below 1 is faster than real time; a step that "
        "falls ends early",
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
