"""kbtool.tasks.simulate: plans run in MuJoCo physics, and the faults they must show.

Every plan here is a real kbhumanoid plan, cut to a few seconds and, for the
failure modes, changed in its trajectory.csv: a hand 2 cm deeper in the cup,
a hand that opens while it carries the cup, ankles that tip the robot over.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.knowledge.robot_loading import load_robot
from kbtool.knowledge.schema.scenario import Placement
from kbtool.planning.robot_model import load_robot_model
from kbtool.tasks.plan import PlanRequest, plan
from kbtool.tasks.simulate import SimulateRequest, simulate
from kbtool.viewer.plan_files import read_plan

from .conftest import KITCHEN, ROBOTS

os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is imported
pytest.importorskip("mujoco")
pytestmark = pytest.mark.slow

ROBOT = ROBOTS / "kbhumanoid.yaml"


@pytest.fixture(scope="module")
def plans(tmp_path_factory) -> dict[str, Any]:
    """Two real plans: pick the cup up and put it down nearby; the pour (for standing).

    ``place`` and ``pour`` are their folders, ``place_done`` and ``pour_done`` what
    ``plan`` returned.
    """
    kb = load_knowledge(KITCHEN)
    rm = load_robot_model(load_robot(ROBOT))
    root = tmp_path_factory.mktemp("plans")
    place = Placement(surface="bar_counter/top", xy=[-0.15, -0.05])
    placed = plan(
        kb, rm, PlanRequest(instance="cup", place=place), out=root / "place", pictures=False
    )
    pour = PlanRequest(instance="tea_bottle", motion="pour", hold="cup")
    poured = plan(kb, rm, pour, out=root / "pour", pictures=False)
    return {
        "place": root / "place",
        "pour": root / "pour",
        "place_done": placed,
        "pour_done": poured,
    }


def cut(src: Path, dst: Path, t_end: float, change=None) -> Path:
    """A copy of a plan up to ``t_end`` [s], its trajectory changed by ``change(header, t, q)``."""
    dst.mkdir(parents=True)
    lines = (src / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    rows = rows[rows[:, 0] <= t_end + 1e-9]
    if change is not None:
        change(header, rows[:, 0], rows[:, 1:])
    text = [",".join(header)] + [",".join(f"{v:.6f}" for v in r) for r in rows]
    (dst / "trajectory.csv").write_text("\n".join(text) + "\n")
    data = json.loads((src / "plan.json").read_text())
    data["keyframes"] = [k for k in data["keyframes"] if k["t"] <= t_end + 1e-9]
    (dst / "plan.json").write_text(json.dumps(data))
    return dst


def key_time(folder: Path, label: str) -> float:
    """When the plan in ``folder`` passes its keyframe ``label`` [s] (plans' timing changes)."""
    keys = json.loads((folder / "plan.json").read_text())["keyframes"]
    return float(next(k["t"] for k in keys if k["label"] == label))


def run(folder: Path, out: Path | None = None):
    return simulate(SimulateRequest(robot=ROBOT, kb=KITCHEN, plans=folder, out=out))


def failed(report) -> dict[str, str]:
    return {c.name: c.reason for c in report.steps[0].checks if not c.ok}


def test_standing_still_the_robot_stays_up_on_its_own_feet(plans, tmp_path):
    def still(header, t, q):
        q[:] = q[0]

    folder = cut(plans["pour"], tmp_path / "stand", 2.0, still)
    folder_json = json.loads((folder / "plan.json").read_text())
    assert [k["label"] for k in folder_json["keyframes"]][0] == "stand"
    report = run(folder, tmp_path / "out")
    step = report.steps[0]
    assert step.ok, step.reasons
    rec = step.record
    assert not rec.fell and rec.t_end >= 2.0
    assert len(rec.samples) >= 40  # 20 Hz over 2.5 s
    assert max(s.base_tilt for s in rec.samples) < np.radians(2.0)
    planned = folder_json["keyframes"][0]["checks"]["com_margin_m"]  # the planner's support
    assert min(s.com_margin for s in rec.samples) == pytest.approx(planned, abs=0.01)
    data = json.loads((tmp_path / "out" / "simulation.json").read_text())
    assert data["steps_ok"] == 1 and data["steps"][0]["samples"][0]["t"] == 0.0
    assert data["steps"][0]["stabiliser"]["enabled"] is True  # the robot's declared control
    assert {c["name"] for c in data["steps"][0]["checks"]} >= {
        "upright",
        "com_over_support",
        "foot_slip",
        "penetration",
        "joint_torques",
    }
    assert step.video is not None and step.video.stat().st_size > 1000
    replay = read_plan(step.replay)  # kbtool view --plan replays what the simulation did
    assert len(replay.times) == len(rec.samples)
    assert np.allclose(replay.q[0, :3], rec.q[0][:3], atol=1e-6)


def hand_moved(folder: Path, distance: float):
    """A trajectory change: the right hand ``distance`` [m] further along its final approach."""
    import pinocchio as pin

    rm = load_robot_model(load_robot(ROBOT))
    model, data = rm.full, rm.full.createData()
    hand = model.getFrameId("r_hand_link")
    arm = [model.getJointId(n) for n in model.names if n.startswith(("r_shoulder", "r_elbow"))]
    cols = [model.joints[j].idx_v for j in arm]
    keys = {k["label"]: k["t"] for k in json.loads((folder / "plan.json").read_text())["keyframes"]}

    def position(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[hand].translation.copy()

    def change(header, t, q):
        i0 = int(np.searchsorted(t, keys["reach:pregrasp"]))
        i1 = int(np.searchsorted(t, keys["reach:grasp"]))
        approach = position(q[i1]) - position(q[i0])
        approach /= np.linalg.norm(approach)
        for i in range(i0, len(t)):
            goal = position(q[i]) + distance * min(1.0, (i - i0) / max(i1 - i0, 1)) * approach
            for _ in range(3):
                pin.computeJointJacobians(model, data, q[i])
                J = pin.getFrameJacobian(model, data, hand, pin.LOCAL_WORLD_ALIGNED)[:3, cols]
                dq = np.linalg.pinv(J) @ (goal - position(q[i]))
                for c, d in zip(cols, dq, strict=True):
                    q[i, c + 1] += d  # q has one more entry (the quaternion) than v

    return change


def test_a_hand_2_cm_too_deep_pushes_the_cup(plans, tmp_path):
    end = key_time(plans["place"], "grasp")  # the approach and the fingers closing
    report = run(cut(plans["place"], tmp_path / "deep", end, hand_moved(plans["place"], 0.02)))
    bad = failed(report)
    assert not report.ok
    pushed = "cup_still_before_grasp" in bad and "right hand" in bad["cup_still_before_grasp"]
    inside = "penetration" in bad and "cup" in bad["penetration"]
    assert pushed or inside, bad


def test_the_parallel_jaw_grasp_holds_the_cup_through_the_lift(plans, tmp_path):
    # the plan closes the fingers until they touch the cup; the simulation squeezes on
    # (the servo aims at the gripper's closed value) and friction alone lifts the cup
    above = key_time(plans["place"], "place:above")
    report = run(cut(plans["place"], tmp_path / "lift", above))
    step = report.steps[0]
    checks = {c.name: c for c in step.checks}
    assert checks["cup_held"].ok and checks["cup_still_before_grasp"].ok, step.reasons
    assert step.record is not None and step.record.grasps == {"right": "fingers"}
    held = [s.held["cup"] for s in step.record.samples if "cup" in s.held]
    assert held and max(d for d, _ in held) < 0.01 and max(a for _, a in held) < np.radians(5)
    lift = step.record.end["cup"][2, 3] - step.record.start["cup"][2, 3]
    assert lift > 0.02  # it went up with the hand, not left on the counter
    assert checks["joint_torques"].ok and checks["penetration"].ok  # pads squeeze, not sink


def test_a_hand_that_opens_drops_the_cup(plans, tmp_path):
    rm = load_robot_model(load_robot(ROBOT))
    gripper = next(h.gripper for h in rm.robot.profile.hands if h.name == "right")
    assert gripper is not None
    mimics = rm.mimics.get(gripper.joint, [])
    fingers = {gripper.joint: gripper.open} | {n: k * gripper.open + b for n, k, b in mimics}
    grasp, lift = key_time(plans["place"], "grasp"), key_time(plans["place"], "place:lift")

    def let_go(header, t, q):
        for name, value in fingers.items():  # open (the mimic finger with it), while lifting
            q[t >= 0.5 * (grasp + lift), header.index(name) - 1] = value

    report = run(
        cut(plans["place"], tmp_path / "drop", key_time(plans["place"], "place:above"), let_go)
    )
    bad = failed(report)
    assert "cup_held" in bad and "right hand" in bad["cup_held"], bad
    held = [s.held["cup"][0] for s in report.steps[0].record.samples if "cup" in s.held]
    assert max(held) > 0.02  # it did not follow the hand


def test_a_plan_whose_com_leaves_the_feet_falls(plans, tmp_path):
    def lean(header, t, q):
        ramp = np.clip(t / 1.5, 0.0, 1.0) * 0.6
        for name in ("l_ankle_pitch", "r_ankle_pitch"):
            q[:, header.index(name) - 1] += ramp

    report = run(cut(plans["pour"], tmp_path / "lean", 2.0, lean))
    bad = failed(report)
    assert "com_over_support" in bad and "upright" in bad, bad
    assert report.steps[0].record.fell


def test_a_scenario_step_starts_with_the_planned_transition_from_where_the_last_ended(
    plans, tmp_path
):
    from kbtool.simulation.sim_model import build_simulation
    from kbtool.tasks.simulate import _transition
    from kbtool.tasks.simulation_report import StepOutcome

    kb, robot = load_knowledge(KITCHEN), load_robot(ROBOT)
    rm = load_robot_model(robot)
    sim = build_simulation(kb, robot, tmp_path)
    # the pour puts the bottle and the cup back where they stood: the place plan's world
    poured, placed = plans["pour_done"].plan, plans["place_done"].plan
    sim.set_configuration(poured.joint_names, poured.trajectory.q[-1])
    sim.settle()
    outcome = StepOutcome("place")
    ok = _transition(sim, kb, rm, (poured, placed), {}, outcome)
    assert ok, outcome.reasons
    rec = outcome.transition
    assert rec is not None and not rec.fell and rec.t_end > 1.0
    names = {c.name for c in outcome.checks}
    assert names >= {"transition_upright", "transition_com_over_support", "transition_penetration"}
    assert all(c.name.startswith("transition_") for c in outcome.checks)
    start = placed.trajectory.q[0]  # pinocchio's order, the plan's joint_names
    q = sim.configuration(placed.joint_names)
    arms = [i for i, n in enumerate(placed.joint_names) if "shoulder" in n or "elbow" in n]
    # the robot ends where the next plan starts, so its servos never jump there
    assert np.max(np.abs(q[7:][arms] - start[7:][arms])) < 0.05


def test_vision_needs_a_scenario(plans):
    with pytest.raises(UsageError, match="needs --scenario"):
        simulate(SimulateRequest(robot=ROBOT, kb=KITCHEN, plans=plans["pour"], with_vision=True))


def test_plans_or_a_scenario_not_both(plans):
    with pytest.raises(UsageError, match="one of them"):
        simulate(SimulateRequest(robot=ROBOT, kb=KITCHEN))


def test_the_robots_own_cameras_see_the_cup_and_the_bottle_where_they_are(plans, tmp_path):
    # the bottle's colour cue used to refuse it in MuJoCo's renders (its colour was
    # multiplied into its texture twice, a saturation bin off its learned histogram)
    from kbtool.simulation.look import look_at
    from kbtool.simulation.pictures import Pictures
    from kbtool.simulation.sim_model import build_simulation
    from kbtool.tasks.plan import recognise_before_planning
    from kbtool.tasks.simulate import camera_set

    kb, robot = load_knowledge(KITCHEN), load_robot(ROBOT)
    sim = build_simulation(kb, robot, tmp_path)
    files = read_plan(plans["pour"])
    sim.set_configuration(files.joint_names, files.q[0])
    sim.settle()
    names = ("cup", "tea_bottle")
    look_at(sim, np.mean([kb.instance(n).T_world_object[:3, 3] for n in names], axis=0))
    pictures = Pictures(sim)
    try:
        images = camera_set(sim, pictures, robot, tmp_path / "camera")
    finally:
        pictures.close()
    assert (images / "left" / "000001.png").is_file() and (images / "right.yaml").is_file()
    seen = recognise_before_planning(kb, "cup", images, also=["tea_bottle"])
    for name in names:
        error = np.linalg.norm(seen[name].T_world_object[:3, 3] - sim.instance_pose(name)[:3, 3])
        assert error < 0.02, name
