"""kbtool.planning.planner: the bundled pour, checked by forward kinematics, and failures."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.plan_output import interpolate, plan_json, write_plan
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import PlanningError, plan
from kbtool.planning.robot_model import load_robot_model

from .conftest import ROBOTS, erd_available
from .fk_checks import check_plan_by_fk


def test_pour_with_kbhumanoid(kitchen_kb, humanoid, tmp_path):
    rm = load_robot_model(humanoid)
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour"))
    assert p.hand == "left" and p.spot == "bar_counter/front"
    assert [k.label for k in p.keys][:4] == ["stand", "reach:pregrasp", "reach:grasp", "grasp"]
    assert len([k for k in p.keys if k.label.startswith("manipulate")]) == 5
    check_plan_by_fk(rm, p)
    times, qs = interpolate(rm, p, 20.0)
    assert np.all(np.diff(times) >= 0) and qs.shape[1] == rm.full.nq
    files = write_plan(rm, p, tmp_path, 20.0)
    assert [f.name for f in files] == ["plan.json", "trajectory.csv"]
    data = plan_json(rm, p, 20.0)
    assert data["keyframes"][1]["checks"]["within_joint_limits"]
    assert 0 < data["trajectory"]["max_velocity_ratio"] <= 1.0  # joint speeds within limits


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_pour_with_talos(kitchen_kb):
    """From the bar counter's front its left forearm folds into its torso over the
    cup: the planner tries the next spot facing the bottle, a step back."""
    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour"))
    assert p.spot == "bar_counter/back"
    check_plan_by_fk(rm, p)
    # Talos' arm joints are slower than the motion's nominal times: the plan is slowed
    assert plan_json(rm, p, 20.0)["trajectory"]["max_velocity_ratio"] <= 0.9 + 1e-9
    assert p.keys[-1].t > 8.5


def test_target_2m_away_is_out_of_reach(kitchen_copy, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge

    env = kitchen_copy / "environment.yaml"
    env.write_text(
        env.read_text().replace(
            "  - {name: home, xy: [0.0, 0.0], yaw: 0.0}\n",
            "  - {name: home, xy: [0.0, 0.0], yaw: 0.0}\n"
            "  - {name: far, xy: [-1.0, 0.3], yaw: 0.0}\n",
        )
    )
    kb = load_knowledge(kitchen_copy)
    with pytest.raises(PlanningError) as e:
        plan(
            kb,
            load_robot_model(humanoid),
            PlanRequest(instance="tea_bottle", motion="pour", spot="far"),
        )
    err = e.value
    assert err.keyframe == "reach:pregrasp" and err.reason == "out of reach"
    assert err.residual > 0.5 and "cm" in err.problem  # the bottle is 2.1 m from the spot


def test_a_target_beyond_the_leaning_body_is_out_of_reach(kitchen_kb, humanoid):
    """From home the bottle is 1.1 m from the pelvis: the CoM barrier stops the lean
    short of it, and the hand stays beyond the arm's reach even leaning, so the reason
    is reach (move closer), not balance."""
    rm = load_robot_model(humanoid)
    with pytest.raises(PlanningError) as e:
        plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", spot="home"))
    err = e.value
    assert err.keyframe == "reach:pregrasp" and err.reason == "out of reach"
    assert err.residual > 0.05 and "cm" in err.problem and "closer" in err.hint


def test_unknown_motion(kitchen_kb, humanoid):
    from kbtool.errors import LookupKbError

    with pytest.raises(LookupKbError, match="no motion 'juggle'"):
        plan(
            kitchen_kb,
            load_robot_model(humanoid),
            PlanRequest(instance="tea_bottle", motion="juggle"),
        )


def test_motion_through_the_counter_collides(kitchen_copy, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge

    cup = kitchen_copy / "objects" / "cup.yaml"
    cup.write_text(
        cup.read_text().replace(
            "    - name: wash\n",
            "    - name: plunge\n      keyframes:\n"
            "        - {t: 0.0, pose: {xyz: [0.0, 0.0, 0.0]}}\n"
            "        - {t: 1.0, pose: {xyz: [0.0, 0.0, -0.12]}}\n    - name: wash\n",
        )
    )
    kb = load_knowledge(kitchen_copy)
    with pytest.raises(PlanningError) as e:
        plan(kb, load_robot_model(humanoid), PlanRequest(instance="cup", motion="plunge"))
    assert e.value.reason == "collision" and e.value.keyframe == "manipulate[1]"
    assert "bar_counter" in e.value.problem


def test_every_key_posture_is_clear(kitchen_kb, humanoid):
    p = plan(
        kitchen_kb, load_robot_model(humanoid), PlanRequest(instance="tea_bottle", motion="pour")
    )
    assert all(k.clearance > 0 for k in p.keys)


def test_pour_holding_the_cup_with_the_other_hand(kitchen_kb, humanoid):
    rm = load_robot_model(humanoid)
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", hold="cup"))
    labels = [k.label for k in p.keys]
    assert labels[1:4] == ["hold:pregrasp", "hold:grasp", "hold:close"]
    both = [k for k in p.keys if set(k.position_error) == {"left", "right"}]
    assert both == p.keys[4:]  # every key posture after the cup is in hand
    for k in p.keys[1:]:
        assert max(k.position_error.values()) < 1e-3 and k.com_margin >= 0.01
        assert k.clearance > 0
    # the cup's hand stays on the cup while the bottle pours...
    cup_targets = {tuple(np.round(k.targets["right"][:3, 3], 6)) for k in both[:-1]}
    assert len(cup_targets) == 1
    # ...and both are put down: the bottle's hand lets go, then the cup's
    assert labels[-4:] == ["release", "retreat", "hold:release", "hold:retreat"]
    # the cup's gripper closed where its fingers touch the cup, opened only as wide as needed
    gripper = next(h.gripper for h in rm.robot.profile.hands if h.name == "right")
    j = rm.full.joints[rm.full.getJointId(gripper.joint)].idx_q
    fit = p.grasps["right"]
    assert [k.q[j] for k in p.keys[-3:]] == pytest.approx(
        [fit["gripper_closed_at"], fit["gripper_open_at"], fit["gripper_open_at"]]
    )
    assert gripper.closed < fit["gripper_closed_at"] < fit["gripper_open_at"] <= gripper.open
    back = p.keys[-1].targets["right"][:3, 3] - p.keys[-2].targets["right"][:3, 3]
    assert np.linalg.norm(back) == pytest.approx(0.08, abs=1e-6)  # the cup's retreat


def test_the_first_handle_that_plans_is_taken(kitchen_copy, humanoid):
    """The cup's body handle, moved into the counter, cannot be grasped: the rim is tried."""
    from kbtool.knowledge.knowledge_base import load_knowledge

    cup = kitchen_copy / "objects" / "cup.yaml"
    text = cup.read_text()
    assert "    pose: {xyz: [0.0, 0.0, 0.07]}\n    hand: either" in text
    cup.write_text(  # both body grasps, level and from above
        text.replace(
            "    pose: {xyz: [0.0, 0.0, 0.07]}\n    hand: either",
            "    pose: {xyz: [0.0, 0.0, -0.3]}\n    hand: either",
        ).replace("pose: {xyz: [0.0, 0.0, 0.07], rpy:", "pose: {xyz: [0.0, 0.0, -0.3], rpy:")
    )
    rm = load_robot_model(humanoid)
    # the body handle, 30 cm under the cup, has nothing between the fingers: the
    # grasp is refused for it, then the rim is tried (kbhumanoid cannot reach over it)
    with pytest.raises(PlanningError) as e:
        plan(load_knowledge(kitchen_copy), rm, PlanRequest(instance="cup", motion="wash"))
    assert e.value.reason == "grasp" and "cannot grasp cup 'body'" in e.value.problem
    assert "The other handles fail too ('rim': " in e.value.hint
    # a motion that names its handles is held to them; every failure is reported
    cup.write_text(
        cup.read_text().replace("    - name: wash\n", "    - name: wash\n      handles: [body]\n")
    )
    with pytest.raises(PlanningError) as e:
        plan(load_knowledge(kitchen_copy), rm, PlanRequest(instance="cup", motion="wash"))
    assert "other handles" not in (e.value.hint or "")
    rimless = cup.read_text().replace(
        "pose: {xyz: [0.0, 0.0, 0.10], rpy:", "pose: {xyz: [0.0, 0.0, -0.25], rpy:"
    )
    cup.write_text(rimless.replace("      handles: [body]\n", ""))
    with pytest.raises(PlanningError) as e:
        plan(load_knowledge(kitchen_copy), rm, PlanRequest(instance="cup", motion="wash"))
    assert "The other handles fail too ('rim': " in e.value.hint


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_holds_the_cup_away_from_the_bottle_while_pouring(kitchen_kb, tmp_path):
    """Its right hand takes the cup from the side away from the bottle (held between the two
    grippers, as before, they met over the cup as the bottle came to it and tilted); the
    independent checkers then find no hand or object 1 mm into anything, and the plan
    dynamically feasible."""
    import pinocchio as pin

    from .dynamics_checks import RobotDynamics, assert_executable, check_plan_folder
    from .physical_checks import RobotShapes, check_plan_contacts

    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", hold="cup"))
    check_plan_by_fk(rm, p)
    assert p.hand == "left" and p.held == "cup"
    for k in p.keys[4:]:  # both hands on their targets once the cup is held
        assert max(k.position_error.values()) < 1e-3, k.label
    assert all(k.clearance > 0 for k in p.keys)
    # the right hand came to the cup from its right, the bottle from its left
    close = next(k for k in p.keys if k.label == "hold:close")
    cup = kitchen_kb.instance("cup").T_world_object[:3, 3]
    bottle = kitchen_kb.instance("tea_bottle").T_world_object[:3, 3]
    data = rm.full.createData()
    pin.framesForwardKinematics(rm.full, data, close.q)
    hand = data.oMf[rm.full.getFrameId("gripper_right_base_link")].translation
    assert hand[1] < cup[1] - 0.05 and cup[1] < bottle[1], (hand, cup, bottle)
    write_plan(rm, p, tmp_path, 20.0)
    report, _ = check_plan_contacts(RobotShapes(rm.robot), kitchen_kb, tmp_path / "plan.json")
    depth, pair, t = report.worst()
    assert depth <= 1e-3, f"{pair} {depth * 1000:.1f} mm deep at t = {t:.2f} s"
    assert report.pads and max(d.depth for d in report.pads.values()) <= 1e-3
    figures = check_plan_folder(RobotDynamics(rm.robot.path), tmp_path)
    assert_executable(figures)
    assert figures.zmp_margin >= 0.01 and figures.peak_acceleration_ratio <= 1.0


def test_a_stance_against_the_counter_is_refused(humanoid):
    import dataclasses

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.schema.base import Spot

    from .conftest import KITCHEN

    kb = load_knowledge(KITCHEN)  # a value: the extra spot makes a new one
    spots = [*kb.environment.spots, Spot(name="pressed", xy=[0.72, 0.8], yaw=0.0)]
    kb = dataclasses.replace(kb, environment=kb.environment.model_copy(update={"spots": spots}))
    with pytest.raises(PlanningError) as e:
        plan(
            kb,
            load_robot_model(humanoid),
            PlanRequest(instance="tea_bottle", motion="pour", spot="pressed"),
        )
    assert e.value.keyframe == "stand" and e.value.reason == "collision"
    assert "reference posture at 'pressed' touches" in e.value.problem
    assert "bar_counter" in e.value.problem


def test_without_a_spot_the_next_one_facing_the_object_is_tried(humanoid):
    """The nearest spot, pressed against the counter, is refused at 'stand': the plan
    comes from the next spot facing the bottle.  Given as --spot, it is not replaced."""
    import dataclasses

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.schema.base import Spot

    from .conftest import KITCHEN

    kb = load_knowledge(KITCHEN)
    spots = [*kb.environment.spots, Spot(name="pressed", xy=[0.72, 0.8], yaw=0.0)]
    kb = dataclasses.replace(kb, environment=kb.environment.model_copy(update={"spots": spots}))
    rm = load_robot_model(humanoid)
    p = plan(kb, rm, PlanRequest(instance="tea_bottle", motion="pour"))
    assert p.spot == "bar_counter/front"
    check_plan_by_fk(rm, p)
