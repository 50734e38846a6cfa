"""``simulate``: plans executed in MuJoCo physics, from plan folders or a scenario, measured.

:func:`simulate` builds one simulation of the knowledge's scene and the robot,
then runs the steps one after the other from the state the previous step left
(nothing is reset between steps).  Steps come from plan folders (``kbtool plan
--out``) or from a scenario, planned here step by step; with ``with_vision``
each step marked ``with_vision`` first renders the robot's cameras in the
simulation, writes them as an image set and plans through the same
recognition ``kbtool plan --images`` uses (the camera pose is the simulated
one).  Every step is judged by :func:`kbtool.simulation.verdict.judge_step`.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KbError, UsageError
from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.json_file import dumps_json
from kbtool.knowledge.knowledge_base import KnowledgeBase, load_knowledge
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.knowledge.robot_loading import load_robot
from kbtool.knowledge.schema.scenario import ScenarioStep
from kbtool.planning.plan_types import Plan
from kbtool.planning.robot_model import RobotModel, load_robot_model
from kbtool.planning.transition import plan_transition
from kbtool.render.set_writer import SetWriter
from kbtool.sensors.bop import CameraInfo
from kbtool.sensors.calibration import read_calibration
from kbtool.simulation.look import look_at, turn_head
from kbtool.simulation.pictures import Pictures
from kbtool.simulation.replay import write_replay
from kbtool.simulation.sim_model import Simulation, build_simulation
from kbtool.simulation.simulator import simulate_step
from kbtool.simulation.step_plan import StepPlan, step_plan
from kbtool.simulation.verdict import judge_step
from kbtool.simulation.video import VideoWriter
from kbtool.tasks.plan import PlanRequest, plan
from kbtool.tasks.scenario import read_scenario
from kbtool.tasks.simulation_report import (
    SimulateRequest,
    SimulationReport,
    StepOutcome,
    simulation_json,
)
from kbtool.viewer.plan_files import read_plan, read_plan_json


def plan_folders(path: Path) -> list[Path]:
    """The plan folders under ``path``: itself, or its sub-folders with a plan.json, sorted.

    Raises:
        InputFileError: no plan.json there.
    """
    if (path / "plan.json").is_file():
        return [path]
    found = (
        sorted(p for p in path.iterdir() if (p / "plan.json").is_file()) if path.is_dir() else []
    )
    if not found:
        raise InputFileError(
            "no plan.json here or in its sub-folders",
            path=path,
            hint="give the --out folder of kbtool plan (or of kbtool plan --scenario)",
        )
    return found


def _opening(kb: KnowledgeBase, target: str) -> float:
    """Radius of a container's opening [m]: half its narrower horizontal extent."""
    lo, hi = kb.geometry(target).bounds()
    return float(0.5 * min(hi[0] - lo[0], hi[1] - lo[1]))


def _centre(kb: KnowledgeBase, name: str) -> np.ndarray:
    """(3,) world centre [m] of an instance's bounding box (what its cameras look at)."""
    lo, hi = kb.geometry(name).bounds()
    T = kb.instance(name).T_world_object
    return np.asarray(T[:3, :3] @ (0.5 * (lo + hi)) + T[:3, 3])


def _step(sim: Simulation, kb: KnowledgeBase, name: str, folder: Path) -> StepPlan:
    files = read_plan(folder)
    data = read_plan_json(folder / "plan.json")
    free = {n for n, b in sim.scene.items() if b.kind == "free"}
    frame = None
    target = data.get("target")
    if data.get("motion") == "pour" and isinstance(target, str):
        k = kb.instance(files.instance).knowledge
        motion = next(
            (mo for mo in (k.manipulate.motions if k.manipulate else []) if mo.name == "pour"), None
        )
        frame = motion.target.frame if motion is not None and motion.target is not None else None
    starts = {n: sim.instance_pose(n) for n in free}
    return step_plan(name, data, files.joint_names, files.times, files.q, free, starts, frame)


def camera_set(sim: Simulation, pictures: Pictures, robot: LoadedRobot, out: Path) -> Path:
    """Render the robot's cameras now and write them as an image set in ``out``."""
    cams = robot.profile.cameras
    if not cams:
        raise UsageError(
            f"robot '{robot.profile.name}' has no cameras for --with-vision", path=robot.path
        )
    cals = [read_calibration(robot.calibration_path(c.name)) for c in cams[:2]]
    images = [
        pictures.camera(c.name, cal.width, cal.height) for c, cal in zip(cams, cals, strict=False)
    ]
    layout = "stereo" if len(cams) >= 2 else "rgbd"
    writer = SetWriter(out, layout, overwrite=True)
    try:
        writer.calibrations(cals[0], cals[1] if layout == "stereo" else None)
        left = images[0]
        info = CameraInfo(
            np.asarray(cals[0].K),
            0.1 if layout == "rgbd" else None,
            np.linalg.inv(left.T_world_cam),
        )
        writer.frame(
            1,
            left.bgr,
            images[1].bgr if layout == "stereo" else None,
            left.depth if layout == "rgbd" else None,
            info,
            [],
            [],
        )
        return writer.finish({"tool": "kbtool simulate", "robot": robot.profile.name})
    except BaseException:
        writer.abort()
        raise


def _run(
    sim: Simulation,
    kb: KnowledgeBase,
    step: StepPlan,
    outcome: StepOutcome,
    pictures: Pictures | None,
    stem: Path | None,
    replay: Path | None = None,
) -> None:
    writer = VideoWriter(stem, 10.0) if pictures is not None and stem is not None else None

    def frame(s: Simulation, t: float) -> None:
        assert pictures is not None and writer is not None
        writer.add(pictures.overview())

    rec = simulate_step(sim, step, kb, on_frame=frame if writer is not None else None)
    outcome.record = rec
    opening = _opening(kb, step.pour.target) if step.pour is not None else 0.0
    outcome.checks = [*outcome.checks, *judge_step(rec, step, opening)]
    if writer is not None:
        outcome.video = writer.close()
    if replay is not None and outcome.plan_dir is not None and rec.samples:
        data = read_plan_json(outcome.plan_dir / "plan.json")
        outcome.replay = replay
        write_replay(data, step.joint_names, rec, replay)


def _transition(
    sim: Simulation,
    kb: KnowledgeBase,
    rm: RobotModel,
    ends: tuple[Plan, Plan],
    joints: dict[str, dict[str, float]],
    outcome: StepOutcome,
) -> bool:
    """Simulate the planned motion from where one step's plan ends to where the next starts.

    Each step's plan starts at its own stand posture; the robot is where the
    step before left it, so a scenario joins them as ``kbtool plan --scenario``
    does, with :func:`~kbtool.planning.transition.plan_transition`, and the
    servos track that first (never a jump to the next plan's start).  The
    transition's checks are the step's too, named ``transition_*``.

    Returns:
        Whether the step can follow (the transition was planned and the robot did not fall).
    """
    try:
        p = plan_transition(kb, rm, ends, articulation=joints)
    except KbError as e:
        outcome.error = f"no transition planned into the step: {e.format()}"
        return False
    tr = p.trajectory
    assert tr is not None
    times = np.asarray(tr.times, float) - float(tr.times[0])
    step = StepPlan(
        f"transition to {outcome.name}", times, np.asarray(tr.q), p.joint_names, p.hand, "", ""
    )
    rec = simulate_step(sim, step, kb)
    outcome.transition = rec
    outcome.checks = [
        replace(c, name=f"transition_{c.name}", reason=f"before the step: {c.reason}")
        for c in judge_step(rec, step)
    ]
    return not rec.fell


def _planned_step(
    kb: KnowledgeBase,
    rm: RobotModel,
    step: ScenarioStep,
    images: Path | None,
    joints: dict[str, dict[str, float]],
    folder: Path,
    seed: int,
) -> tuple[KnowledgeBase, Any]:
    # the step's request, with the images the robot's own cameras just took
    request = PlanRequest.from_step(step, images, seed=seed)
    done = plan(kb, rm, request, out=folder, pictures=False, articulation=joints)
    for name, seen in done.seen.items():
        kb = kb.with_pose(name, seen.T_world_object)
    return kb, done


def simulate(
    request: SimulateRequest, progress: Callable[[int, int], None] | None = None
) -> SimulationReport:
    """Simulate plan folders or a scenario's steps, one after the other, and judge each.

    Raises:
        UsageError: neither or both of plans and scenario; --with-vision without
            a scenario; a scenario for another environment.
        MissingExtraError: MuJoCo is not installed.
        InputFileError: a plan folder is unreadable.
    """
    if (request.plans is None) == (request.scenario is None):
        raise UsageError("give a PLAN_DIR or --scenario FILE (one of them)")
    if request.with_vision and request.scenario is None:
        raise UsageError(
            "--with-vision plans from what the cameras see: it needs --scenario",
            hint="kbtool simulate --scenario FILE --with-vision",
        )
    kb = load_knowledge(request.kb)
    robot = load_robot(request.robot)
    report = SimulationReport(robot.profile.name)
    out = request.out
    with tempfile.TemporaryDirectory(prefix="kbtool-sim-") as tmp:
        sim = build_simulation(kb, robot, Path(tmp))
        wanted = request.with_vision or (out is not None and request.video)
        pictures = Pictures(sim) if wanted else None
        try:
            if request.plans is not None:
                folders = plan_folders(request.plans)
                for i, folder in enumerate(folders):
                    outcome = StepOutcome(folder.name, plan_dir=folder)
                    report.steps.append(outcome)
                    if any(s.record is not None and s.record.fell for s in report.steps[:-1]):
                        outcome.error = "not simulated: the robot fell in a step before"
                        continue
                    step = _step(sim, kb, folder.name, folder)
                    if i == 0:  # the robot stands where the first plan starts
                        sim.set_configuration(step.joint_names, step.q[0])
                        sim.settle()
                    stem = out / folder.name / "simulation" if out and request.video else None
                    replay = out / folder.name / "replay" if out else None
                    _run(sim, kb, step, outcome, pictures if stem else None, stem, replay)
                    if progress:
                        progress(i + 1, len(folders))
            else:
                assert request.scenario is not None
                _scenario(sim, kb, robot, request, report, pictures, Path(tmp), progress)
        finally:
            if pictures is not None:
                pictures.close()
    for s in report.steps:
        for rec in (s.transition, s.record):
            if rec is not None:
                report.simulated_seconds += rec.t_end
                report.physics_seconds += rec.wall_seconds
    if out is not None:
        js = out / "simulation.json"
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(js, dumps_json(simulation_json(report), indent=1, path=js))
        report.files.append(js)
        report.files += [s.video for s in report.steps if s.video is not None]
    return report


def _scenario(
    sim: Simulation,
    kb: KnowledgeBase,
    robot: LoadedRobot,
    request: SimulateRequest,
    report: SimulationReport,
    pictures: Pictures | None,
    tmp: Path,
    progress: Callable[[int, int], None] | None,
) -> None:
    assert request.scenario is not None
    sc = read_scenario(request.scenario)
    if sc.environment != kb.environment.name:
        raise UsageError(
            f"scenario '{sc.name}' is for environment '{sc.environment}', not "
            f"'{kb.environment.name}'",
            hint="give the knowledge the scenario was written for (--kb)",
        )
    rm = load_robot_model(robot)
    joints: dict[str, dict[str, float]] = {}
    base = request.out if request.out is not None else tmp
    started = False  # whether the robot is in the simulation yet
    previous: Plan | None = None  # the plan the step before simulated
    for i, st in enumerate(sc.steps):
        kb_before, joints_before = kb, {k: dict(v) for k, v in joints.items()}
        name = f"{i + 1:02d}_{st.name}"
        outcome = StepOutcome(st.name, plan_dir=base / name)
        report.steps.append(outcome)
        if i and any(
            r is not None and r.fell for s in report.steps[:-1] for r in (s.record, s.transition)
        ):
            outcome.error = "not simulated: the robot fell in a step before"
            continue
        try:
            if not started:  # the robot stands where the first plan starts, then looks
                kb_seen, done = _planned_step(kb, rm, st, None, joints, base / name, request.seed)
                first = _step(sim, kb_seen, st.name, base / name)
                sim.set_configuration(first.joint_names, first.q[0])
                sim.settle()
            if request.with_vision and st.with_vision:
                assert pictures is not None
                look = [st.object, *(n for n in (st.target, st.hold) if n)]
                before = look_at(sim, np.mean([_centre(kb, n) for n in look], axis=0))
                images = camera_set(sim, pictures, robot, base / name / "camera")
                turn_head(sim, before)  # and back, before the plan
                kb_seen, done = _planned_step(kb, rm, st, images, joints, base / name, request.seed)
            elif started:
                kb_seen, done = _planned_step(kb, rm, st, None, joints, base / name, request.seed)
        except KbError as e:
            outcome.error = f"not planned: {e.format()}"
            continue
        for n, seen in done.seen.items():
            if n in sim.scene and sim.scene[n].body is not None:
                outcome.recognised[n] = float(
                    np.linalg.norm(seen.T_world_object[:3, 3] - sim.instance_pose(n)[:3, 3])
                )
        step = _step(sim, kb_seen, st.name, base / name)
        stem = base / name / "simulation" if request.out is not None and request.video else None
        replay = base / name / "replay" if request.out is not None else None
        if previous is not None and not _transition(
            sim, kb_before, rm, (previous, done.plan), joints_before, outcome
        ):
            continue
        _run(sim, kb_seen, step, outcome, pictures if stem else None, stem, replay)
        started = True
        p = previous = done.plan
        kb = kb_seen
        last = p.keys[-1].T_world_object
        if last is not None and kb.instance(st.object).mobility == "movable":
            kb = kb.with_pose(st.object, last)  # the planner believes its plan, as the robot does
        if p.object_joints:
            joints[st.object] = dict(p.object_joints)
        if progress:
            progress(i + 1, len(sc.steps))
