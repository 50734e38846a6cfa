"""Benchmark: whole-body IK per key frame, the dense trajectory, and the whole pour plan.

Targets (kbhumanoid, 30 DoF): median IK solve per key frame <= 20 ms, the whole
pour into the cup (key postures, IK, FK checks, collision distances and the
dense trajectory with every sample solved and checked) <= 3 s on one core
(``pour_plan_cpu_s``: process CPU time, which a loaded machine does not inflate
as it does the wall-clock figures).
References, in the same process: the same key frames solved with a plain
damped-least-squares loop on the hand alone (pinocchio Jacobians, no QP, no
feet, no balance), and the joint-space interpolation the dense trajectory
replaces (no IK, no checks) at the same rate.

Against pink, the tool a user would pick (same robot, same key postures' hand
targets, same process): pink's differential IK with the hands, the feet and a
posture as tasks, solving each key posture from the one before
(``pink_keys_s``), and the same plus a dense 20 Hz track between the key
postures, as many samples as kbtool's trajectory, a few IK steps each
(``pink_dense_s``).  Neither checks collisions, balance or dynamics.  Target
for Talos: kbtool's whole pour at most 3 times pink's dense track
(``ratio_vs_pink_dense``).

    python benchmarks/planning_speed.py [--repeat 5] [--robot robots/talos.yaml]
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


#: pink's IK step [s], iterations per key posture at most, and steps per dense sample.
PINK_DT, PINK_KEY_ITERS, PINK_SAMPLE_STEPS = 0.1, 100, 3


def _pink_setup(rm, feet):
    import pink
    import pinocchio as pin
    from pink.tasks import FrameTask, PostureTask

    from kbtool.planning.robot_model import grasp_frame

    config = pink.Configuration(rm.model, rm.model.createData(), rm.q_ref.copy())
    hands = {h.name: FrameTask(grasp_frame(h.name), 1.0, 1.0) for h in rm.robot.profile.hands}
    foot_tasks = []
    for foot, T in zip(rm.robot.profile.feet, feet, strict=True):
        task = FrameTask(foot.frame, position_cost=10.0, orientation_cost=10.0)
        task.set_target(pin.SE3(T[:3, :3], T[:3, 3]))
        foot_tasks.append(task)
    posture = PostureTask(cost=1e-3)
    posture.set_target(rm.q_ref)
    return config, hands, foot_tasks, posture


def _pink_steps(pink_setup, targets, iters, tol=5e-4):
    import pink
    import pinocchio as pin

    config, hands, feet, posture = pink_setup
    for name, T in targets.items():
        hands[name].set_target(pin.SE3(T[:3, :3], T[:3, 3]))
    tasks = [hands[n] for n in targets] + feet + [posture]
    for _ in range(iters):
        if all(np.linalg.norm(hands[n].compute_error(config)[:3]) < tol for n in targets):
            break
        v = pink.solve_ik(config, tasks, PINK_DT, solver="daqp", safety_break=False)
        config.integrate_inplace(v, PINK_DT)


def pink_reference(rm, p, dense: bool) -> float:
    """CPU seconds for pink to solve the plan's key postures (with ``dense``, a 20 Hz track)."""
    from kbtool.planning.stance import foot_poses
    from kbtool.planning.trajectory import interpolate_pose, reduced_configuration

    feet = foot_poses(rm, reduced_configuration(rm, p.keys[0].q))
    t0 = time.process_time()
    setup = _pink_setup(rm, feet)
    setup[0].update(reduced_configuration(rm, p.keys[0].q))
    times = p.trajectory.times
    for a, b in zip(p.keys, p.keys[1:], strict=False):
        if dense and a.targets and b.targets:
            n = max(1, int(np.sum((times >= a.t) & (times < b.t))))
            for i in range(1, n):
                shared = {
                    h: interpolate_pose(a.targets[h], b.targets[h], i / n)
                    for h in b.targets
                    if h in a.targets
                }
                _pink_steps(setup, shared, PINK_SAMPLE_STEPS)
        _pink_steps(setup, b.targets, PINK_KEY_ITERS)
    return time.process_time() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--robot", type=Path, default=REPO / "robots" / "kbhumanoid.yaml")
    args = parser.parse_args(argv)
    import kbtool.planning.key_solver as key_solver_mod
    import kbtool.planning.planner as planner_mod
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.plan_output import interpolate
    from kbtool.planning.plan_request import PlanRequest
    from kbtool.planning.planner import plan
    from kbtool.planning.robot_model import grasp_frame, load_robot_model

    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    rm = load_robot_model(load_robot(args.robot))
    solve_times: list[float] = []
    dense_times: list[float] = []
    real_solve, real_dense = key_solver_mod.solve, planner_mod.dense_trajectory

    def timed(*a, **k):
        t0 = time.perf_counter()
        r = real_solve(*a, **k)
        solve_times.append(time.perf_counter() - t0)
        return r

    def timed_dense(*a, **k):
        t0 = time.perf_counter()
        r = real_dense(*a, **k)
        dense_times.append(time.perf_counter() - t0)
        return r

    key_solver_mod.solve, planner_mod.dense_trajectory = timed, timed_dense
    from kbtool.planning.feasibility import PlanningError

    try:  # warm-up
        plan(kb, rm, PlanRequest(instance="tea_bottle", motion="pour", target="cup"))
    except PlanningError as e:  # nothing to time: say why, as the JSON the figures go in
        failed = {"benchmark": "planning_speed", "robot": rm.robot.profile.name, "error": str(e)}
        print(json.dumps({**failed, "pass": False}, indent=2))
        return 1
    solve_times.clear()
    dense_times.clear()
    plan_times, plan_cpu = [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        p = plan(kb, rm, PlanRequest(instance="tea_bottle", motion="pour", target="cup"))
        plan_times.append(time.perf_counter() - t0)
        plan_cpu.append(time.process_time() - c0)
    key_solver_mod.solve, planner_mod.dense_trajectory = real_solve, real_dense
    interp = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        interpolate(rm, p, p.trajectory.rate)
        interp.append(time.perf_counter() - t0)
    samples = len(p.trajectory.times)
    dense, interp_med = float(np.median(dense_times)), float(np.median(interp))
    ref = []
    for k in p.keys[1:]:
        t0 = time.perf_counter()
        dls_reference(rm, rm.q_ref, k.targets[p.hand], grasp_frame(p.hand))
        ref.append(time.perf_counter() - t0)
    med, ref_med = float(np.median(solve_times)), float(np.median(ref))
    pink_keys = float(np.median([pink_reference(rm, p, False) for _ in range(args.repeat)]))
    pink_dense = float(np.median([pink_reference(rm, p, True) for _ in range(args.repeat)]))
    pour = float(np.median(plan_cpu))  # CPU: a loaded machine inflates wall-clock figures
    result = {
        "benchmark": "planning_speed",
        "robot": rm.robot.profile.name,
        "dof": rm.model.nv - 6,
        "key_postures": len(p.keys),
        "ik_median_s": round(med, 4),
        "ik_target_s": 0.02,
        "reference_dls_median_s": round(ref_med, 4),
        "ratio_vs_reference": round(med / ref_med, 2),
        "dense_trajectory_s": round(dense, 3),
        "trajectory_samples": samples,
        "dense_ms_per_sample": round(1000 * dense / samples, 2),
        "reference_joint_interpolation_s": round(interp_med, 4),
        "dense_ratio_vs_interpolation": round(dense / interp_med, 1),
        "pour_plan_s": round(float(np.median(plan_times)), 3),
        "pour_plan_cpu_s": round(float(np.median(plan_cpu)), 3),
        "plan_target_s": 3.0,
        "pink_keys_s": round(pink_keys, 3),
        "pink_dense_s": round(pink_dense, 3),
        "ratio_vs_pink_keys": round(pour / pink_keys, 1),
        "ratio_vs_pink_dense": round(pour / pink_dense, 2),
        "pink_dense_target_ratio": 3.0,
        "pass": med <= 0.02 and float(np.median(plan_cpu)) <= 3.0 and pour <= 3 * pink_dense,
    }
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
