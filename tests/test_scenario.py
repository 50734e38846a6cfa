"""kbtool.tasks.scenario: the bundled paper demo, and bad scenarios."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.errors import KnowledgeError, UsageError
from kbtool.planning.robot_model import load_robot_model
from kbtool.tasks.scenario import read_scenario, run_scenario

from .conftest import KITCHEN, ROBOTS, SAMPLE, erd_available
from .dynamics_checks import RobotDynamics, assert_executable, check_plan_folder
from .fk_checks import check_plan_by_fk, read_trajectory_csv, sole_drift
from .walk_checks import check_walks_by_fk

DEMO = KITCHEN / "scenarios" / "paper_demo.yaml"


def true_poses(image_set):
    """instance -> (4, 4) world pose the images were rendered with (``render_info.json``)."""
    import json

    info = json.loads((image_set / "render_info.json").read_text())
    return {n: np.asarray(T) for n, T in info["options"]["poses"].items()}


def check_demo_physics(kb0, rm, report, tmp_path):
    """The paper demo's issue-11 checks, by FK on each step's output files.

    The pour goes into the cup where the images show it (both recognised), the
    lever is closed from where it was opened, and every trajectory sample of
    every step keeps the soles within 1 mm (standing; a walk's base transfer
    keeps them on the floor).
    """
    from kbtool.planning.plan_output import velocity_ratio, write_plan

    from .test_motion_targets import check_pour_into_cup

    robot = RobotDynamics(rm.robot.path)
    steps = {s.name: s.plan for s in report.steps}
    pour = steps["pour_tea"]
    assert pour.target == "cup" and pour.held == "cup"
    truth = true_poses(SAMPLE)  # where the sample's renderer put them: not what vision said
    check_pour_into_cup(kb0, rm, pour, T_bottle0=truth["tea_bottle"], T_cup=truth["cup"])
    assert steps["open_water"].object_joints == {"lever_joint": pytest.approx(0.5)}
    assert steps["close_water"].object_joints == {"lever_joint": pytest.approx(0.0)}
    opened = next(k for k in steps["open_water"].keys if k.label == "manipulate[2]")
    grasped = next(k for k in steps["close_water"].keys if k.label == "grasp")
    np.testing.assert_allclose(grasped.targets["right"], opened.targets["right"], atol=1e-9)
    for step in report.steps:
        folder = tmp_path / step.name
        write_plan(rm, step.plan, folder, 20.0)
        times, qs, _ = read_trajectory_csv(folder / "trajectory.csv")
        standing, height = sole_drift(rm, times, qs, [k.t for k in step.plan.keys])
        assert standing <= 1e-3 and height <= 1e-3, (step.name, standing, height)
        # within the planner's speed, 0.9 of the velocity limits (Talos's steps ran at
        # up to 7.5x where a sample jumped to the next key posture); 1 % for the
        # file's times, written to 0.1 ms
        assert velocity_ratio(rm, times, qs) <= 0.9 * 1.01, step.name
        if step.plan.footsteps:  # a walk: its support soles and CoM, by FK
            check_walks_by_fk(rm, folder)
        # ZMP 1 cm inside the soles, accelerations within limits (pinocchio alone)
        assert_executable(check_plan_folder(robot, folder))
    check_joined_scenario(rm, report, tmp_path / "whole", robot)


def check_joined_scenario(rm, report, out, robot):
    """The scenario's whole motion, the steps and their transitions, as one trajectory file:
    each transition starts where its step before ends and ends where its step starts, and the
    whole is continuous and dynamically feasible by the independent checker."""
    import json

    from kbtool.planning.joined_trajectory import write_joined

    from .dynamics_checks import check_dynamics, read_csv

    names = report.steps[0].plan.joint_names
    out.mkdir()
    write_joined(rm, report.joined(), names, out, "scenario")
    for before, after in zip(report.steps, report.steps[1:], strict=False):
        tr = after.transition.trajectory
        np.testing.assert_allclose(tr.q[0], before.plan.keys[-1].q, atol=1e-9)
        np.testing.assert_allclose(tr.q[-1], after.plan.keys[0].q, atol=1e-9)
        assert tr.clearance > 0 and tr.com_margin >= 0.015 - 2e-3, after.name
        # no interval stalls (toppra's solver once slowed the sample before a rest end
        # that was a jump to nothing: one transition took 29 minutes)
        assert np.max(np.diff(tr.times)) < 10.0 and tr.times[-1] - tr.times[0] < 60, after.name
    times, qs, _ = read_csv(out / "trajectory.csv")
    data = json.loads((out / "scenario.json").read_text())
    assert [s["plan"] for s in data["spans"]][:3] == [
        report.steps[0].name,
        f"transition to {report.steps[1].name}",
        report.steps[1].name,
    ]
    figures = check_dynamics(robot, times, qs, data["footsteps"])
    assert_executable(figures)  # continuous: no joint beyond its speed limit between samples
    assert data["min_zmp_margin_m"] == pytest.approx(figures.zmp_margin, abs=5e-4)


def test_paper_demo_plans_every_step(kitchen_kb, humanoid, tmp_path):
    from kbtool.knowledge.knowledge_base import load_knowledge

    kb = load_knowledge(KITCHEN)
    report = run_scenario(kb, load_robot_model(humanoid), read_scenario(DEMO), SAMPLE)
    assert report.ok, [s.error for s in report.steps]
    check_demo_physics(kitchen_kb, load_robot_model(humanoid), report, tmp_path)
    assert [s.name for s in report.steps] == [
        "pour_tea",
        "carry_cup_to_sink",
        "open_water",
        "wash_cup",
        "close_water",
    ]
    rm = load_robot_model(humanoid)
    for step in report.steps:
        check_plan_by_fk(rm, step.plan)
    steps = {s.name: s.plan for s in report.steps}
    # 3) both put down: the cup's hand lets go last
    assert [k.label for k in steps["pour_tea"].keys[-2:]] == ["hold:release", "hold:retreat"]
    # 4) the cup is carried from the bar counter to the kitchen counter
    carry = steps["carry_cup_to_sink"]
    assert (carry.spot, carry.end_spot) == ("bar_counter/front", "kitchen_counter/sink_front")
    # 5) washed under the water flow, then put back on the work top, where it stays
    wash = steps["wash_cup"]
    flow = kb.instance("water_flow").T_world_object[:3, 3]
    under = next(k for k in wash.keys if k.label == "manipulate[0]").T_world_object[:3, 3]
    assert np.allclose(under, flow - [0, 0, 0.2])
    top, size = kb.support("kitchen_counter/top")
    assert report.poses is not None
    cup = report.poses["cup"]
    assert np.allclose(cup[:3, 3], top[:3, 3] + [-0.10, 0.30, 0])
    # the knowledge base passed in is a value: the run did not move its cup
    assert not np.allclose(kb.instance("cup").T_world_object, cup)
    check_step_worlds(kb, rm, report, tmp_path / "files")


def check_step_worlds(kb, rm, report, out):
    """Each step records (and its files draw) the world it was planned in, not the load-time one."""
    import json

    from kbtool.tasks.scenario import write_scenario_files
    from kbtool.viewer.plan_files import read_plan

    worlds = {s.name: s.world for s in report.steps}
    pour, carry = worlds["pour_tea"], worlds["carry_cup_to_sink"]
    assert pour.sources["cup"] == pour.sources["tea_bottle"] == "vision"
    assert pour.sources["kettle"] == "knowledge"
    carried = next(s for s in report.steps if s.name == "carry_cup_to_sink").plan
    wash = worlds["wash_cup"]
    assert wash.sources["cup"] == "earlier_step"  # at the sink, where step 2 left it
    np.testing.assert_allclose(wash.poses["cup"], carried.keys[-1].T_world_object, atol=1e-9)
    assert not np.allclose(wash.poses["cup"], kb.instance("cup").T_world_object)
    assert worlds["close_water"].configurations["water_outlet"]["lever_joint"] == pytest.approx(0.5)
    write_scenario_files(kb, rm, report, out, pictures=False)
    folder = out / "04_wash_cup"
    data = json.loads((folder / "plan.json").read_text())
    np.testing.assert_allclose(
        data["world"]["instances"]["cup"]["T_world_object"], wash.poses["cup"]
    )
    read = read_plan(folder).world
    assert read is not None and read.sources == wash.sources
    np.testing.assert_allclose(read.poses["cup"], wash.poses["cup"])
    assert carry.sources["cup"] == "vision"  # the carry step looks again


def test_scenario_names_are_checked_by_validate(kitchen_copy):
    (kitchen_copy / "scenarios" / "bad.yaml").write_text(
        "kind: scenario\nname: bad\nenvironment: kitchen\nsteps:\n"
        "  - name: a\n    object: cup\n    motion: wassh\n"
        "  - name: b\n    object: cup\n    hold: kettel\n"
        "    place: {surface: bar_counter/tpo, spot: bar_counter/frnt}\n"
        "  - name: c\n    object: cup\n    motion: wash\n"
        "    bring: {relative_to: water_flwo, pose: {xyz: [0, 0, 0]}}\n"
        "  - name: d\n    object: cup\n"
        "    place: {surface: bar_counter/top, xy: [0.3, 0.0]}\n"
    )
    r = CliRunner().invoke(app, ["validate", str(kitchen_copy)])
    assert r.exit_code == 1
    for where, hint in [
        ("bad.yaml:7:13", "'wash'"),
        ("bad.yaml:10:11", "'kettle'"),
        ("bad.yaml:11:22", "'bar_counter/top'"),
        ("bad.yaml:11:45", "'bar_counter/front'"),
        ("bad.yaml:15:26", "'water_flow'"),
        ("bad.yaml:18:43", "|x| <= 0.25"),
    ]:
        line = next((ln for ln in r.output.splitlines() if where in ln), None)
        assert line is not None and hint in line, (where, r.output)
    bad = kitchen_copy / "scenarios" / "bad.yaml"
    bad.write_text(
        "kind: scenario\nname: bad\nenvironment: kitchen\nsteps: [{name: a, object: cup}]\n"
    )
    with pytest.raises(KnowledgeError, match="give a 'motion', a 'place'"):
        read_scenario(bad)


def test_scenario_errors(kitchen_kb, humanoid, tmp_path):
    with pytest.raises(UsageError, match="no --images"):
        run_scenario(kitchen_kb, load_robot_model(humanoid), read_scenario(DEMO), None)
    bad = tmp_path / "s.yaml"
    bad.write_text("kind: scenario\nname: x\nenvironment: kitchen\nsteps: []\n")
    with pytest.raises(KnowledgeError) as e:
        read_scenario(bad)
    assert e.value.line == 4 and e.value.key == "steps"
    bad.write_text(
        "kind: scenario\nname: x\nenvironment: bathroom\n"
        "steps: [{name: a, object: cup, motion: wash}]\n"
    )
    with pytest.raises(UsageError, match="not 'kitchen'"):
        run_scenario(kitchen_kb, load_robot_model(humanoid), read_scenario(bad), None)


def test_cli_scenario(tmp_path):
    r = CliRunner().invoke(
        app,
        [
            "plan",
            "--scenario",
            str(DEMO),
            "--images",
            str(SAMPLE),
            "--out",
            str(tmp_path),
            "--no-pictures",
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "01_pour_tea" / "plan.json").is_file()
    motion = json.loads(r.stdout)["motion"]  # the steps joined, as in scenario.json
    assert motion["spans"][1]["plan"] == "transition to carry_cup_to_sink"
    saved = json.loads((tmp_path / "scenario.json").read_text())
    assert motion == {k: v for k, v in saved.items() if k != "footsteps"}
    assert motion["min_zmp_margin_m"] >= 0.01 and motion["max_velocity_ratio"] <= 0.9 * 1.01
    # what a step's rows miss as played is said per step, as in its plan.json
    for i, step in enumerate(json.loads(r.stdout)["steps"], 1):
        data = json.loads((tmp_path / f"{i:02d}_{step['step']}" / "plan.json").read_text())
        assert step["not_executable_as_played"] == data["trajectory"]["played"]["misses"]
    r = CliRunner().invoke(app, ["plan"])
    assert r.exit_code == 2 and "OBJECT and MOTION (or --place), or --scenario" in r.stderr


@pytest.mark.robots
@pytest.mark.slow
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.xfail(
    strict=True,
    reason="Talos's first step, the pour while its right hand holds the cup, plans on the "
    "knowledge's poses (test_planner) but not where the sample images show the cup, 14 cm to "
    "the robot's right and 31 cm from the bottle: from both bar-counter spots the left hand, "
    "bringing the bottle over the cup, stops 6 cm short at the balance margin (manipulate[0]) "
    "or touches the counter or the right arm, and with the hands swapped (--hand right) the "
    "right hand stops 1.1 cm short of the bottle at a joint limit; on the knowledge's poses "
    "(no vision) the scenario plans 4 of 5 steps (each passing the physical and dynamics "
    "checkers): the lever's close, from the raised lever, collides at manipulate[1] "
    "(arm_right_7_link touches the water outlet; with the barrier it stops 1.8 cm short at a "
    "joint limit): open",
)
def test_paper_demo_with_talos(kitchen_kb, tmp_path):
    """The same scenario with Talos, from its profile alone: every step plans."""
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot

    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    kb = load_knowledge(KITCHEN)
    report = run_scenario(kb, rm, read_scenario(DEMO), SAMPLE)
    assert report.ok, [s.error for s in report.steps]
    for step in report.steps:
        check_plan_by_fk(rm, step.plan)
    check_demo_physics(kitchen_kb, rm, report, tmp_path)
    steps = {s.name: s.plan for s in report.steps}
    assert steps["carry_cup_to_sink"].end_spot == "kitchen_counter/sink_front"
    top, _ = kb.support("kitchen_counter/top")
    assert report.poses is not None
    assert np.allclose(report.poses["cup"][:3, 3], top[:3, 3] + [-0.10, 0.30, 0])


# pinned: at the lower bounds (pin 4.0, pin-pink 4.0, qpsolvers 4.3, daqp 0.9) the wash's
# retreat misses the balance margin by 0.1 cm; this plan is at the edge of that margin
@pytest.mark.pinned
@pytest.mark.robots
@pytest.mark.slow
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_washes_the_cup_it_carried_to_the_sink(kitchen_kb, tmp_path):
    """Without vision, Talos carries the cup to the sink, opens the water and washes the cup.

    The wash's reach starts with the hand hanging below the counter's edge and ends over
    the top: on straight lines the wrist meets its limit, and the body, straining after the
    hand, went off balance; the hands' other paths (:mod:`kbtool.planning.hand_paths`)
    get it there.  The wash is checked by FK and by the independent dynamics checker.
    """
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.plan_output import write_plan

    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    demo = read_scenario(DEMO)
    steps = [s.model_copy(update={"with_vision": False}) for s in demo.steps[1:4]]
    report = run_scenario(kitchen_kb, rm, demo.model_copy(update={"steps": steps}))
    assert report.ok, [s.error for s in report.steps]
    wash = report.steps[-1]
    assert wash.name == "wash_cup" and wash.plan is not None
    folder = tmp_path / "wash"
    write_plan(rm, wash.plan, folder, 20.0)
    times, qs, _ = read_trajectory_csv(folder / "trajectory.csv")
    standing, height = sole_drift(rm, times, qs, [k.t for k in wash.plan.keys])
    assert standing <= 1e-3 and height <= 1e-3
    assert_executable(check_plan_folder(RobotDynamics(rm.robot.path), folder))
