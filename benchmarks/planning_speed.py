"""Benchmark: whole-body IK per key frame and the whole pour plan with its checks.

Targets (kbhumanoid, 30 DoF): median IK solve per key frame <= 20 ms, the whole
pour plan (IK, FK checks and collision distances) <= 3 s.  The reference, in
the same process, solves the same key frames with a plain damped-least-squares
loop on the hand alone (pinocchio Jacobians, no QP, no feet, no balance).

    python benchmarks/planning_speed.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def dls_reference(rm, q0, T_target, frame, iters=200, damping=1e-3):
    import pinocchio as pin

    model, data = rm.model, rm.model.createData()
    fid = model.getFrameId(frame)
    q = q0.copy()
    target = pin.SE3(T_target[:3, :3], T_target[:3, 3])
    for _ in range(iters):
        pin.framesForwardKinematics(model, data, q)
        err = pin.log6(data.oMf[fid].actInv(target)).vector
        if np.linalg.norm(err[:3]) < 5e-4 and np.linalg.norm(err[3:]) < 1e-2:
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
        v = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
        q = pin.integrate(model, q, v)
    return q


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    import kbtool.planning.planner as planner_mod
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.planner import plan
    from kbtool.planning.robot_model import grasp_frame, load_robot_model

    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    rm = load_robot_model(load_robot(REPO / "robots" / "kbhumanoid.yaml"))
    solve_times: list[float] = []
    real_solve = planner_mod.solve

    def timed(*a, **k):
        t0 = time.perf_counter()
        r = real_solve(*a, **k)
        solve_times.append(time.perf_counter() - t0)
        return r

    planner_mod.solve = timed
    plan(kb, rm, "tea_bottle", "pour")  # warm-up
    solve_times.clear()
    plan_times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        p = plan(kb, rm, "tea_bottle", "pour")
        plan_times.append(time.perf_counter() - t0)
    planner_mod.solve = real_solve
    ref = []
    for k in p.keys[1:]:
        t0 = time.perf_counter()
        dls_reference(rm, rm.q_ref, k.targets[p.hand], grasp_frame(p.hand))
        ref.append(time.perf_counter() - t0)
    med, ref_med = float(np.median(solve_times)), float(np.median(ref))
    result = {"benchmark": "planning_speed", "robot": "kbhumanoid", "dof": rm.model.nv - 6,
              "key_postures": len(p.keys), "ik_median_s": round(med, 4), "ik_target_s": 0.02,
              "pour_plan_s": round(float(np.median(plan_times)), 3), "plan_target_s": 3.0,
              "reference_dls_median_s": round(ref_med, 4),
              "ratio_vs_reference": round(med / ref_med, 2),
              "pass": med <= 0.02 and float(np.median(plan_times)) <= 3.0}
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
