"""kbtool.planning.transport: destinations, walks between spots, and carrying plans."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import LookupKbError, UsageError
from kbtool.knowledge.schema.scenario import Placement
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.plan_output import interpolate
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import plan
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.transport import (
    STEP_BACK,
    WALK_SPEED,
    destination,
    moved_configuration,
    walk_duration,
    walk_transform,
)

from .conftest import ROBOTS, erd_available
from .fk_checks import check_plan_by_fk

TOP = Placement(surface="kitchen_counter/top", xy=[-0.10, 0.30], spot="kitchen_counter/sink_front")


def _feet(rm, q_full):
    import pinocchio as pin

    data = rm.full.createData()
    pin.framesForwardKinematics(rm.full, data, q_full)
    return np.array(
        [data.oMf[rm.full.getFrameId(f.frame)].translation for f in rm.robot.profile.feet]
    )


def test_destination_on_a_surface_and_relative_to_an_instance(kitchen_kb):
    d = destination(kitchen_kb, TOP)
    T_top, _ = kitchen_kb.support("kitchen_counter/top")
    assert np.allclose(d.T_world_object[:3, 3], T_top[:3, :3] @ [-0.1, 0.3, 0] + T_top[:3, 3])
    assert d.spot == "kitchen_counter/sink_front" and "kitchen_counter/top" in d.label
    turned = destination(kitchen_kb, Placement(surface="bar_counter/top", yaw=np.pi / 2))
    assert np.allclose(turned.T_world_object[:3, 0], [0, 1, 0], atol=1e-12)
    under = destination(
        kitchen_kb, Placement(relative_to="water_flow", pose={"xyz": [0.0, 0.0, -0.2]})
    )
    flow = kitchen_kb.instance("water_flow").T_world_object
    assert np.allclose(under.T_world_object[:3, 3], flow[:3, 3] - [0, 0, 0.2])


def test_destination_errors(kitchen_kb):
    with pytest.raises(UsageError, match="off the support surface") as e:
        destination(kitchen_kb, Placement(surface="bar_counter/top", xy=[0.4, 0.0]))
    assert e.value.key == "xy" and "0.25" in e.value.expected
    with pytest.raises(LookupKbError, match="no support surface 'shelf'"):
        destination(kitchen_kb, Placement(surface="bar_counter/shelf"))
    with pytest.raises(LookupKbError):
        destination(kitchen_kb, Placement(surface="bar_counter/top", spot="nowhere"))
    with pytest.raises(ValueError, match="exactly one of"):
        Placement(surface="bar_counter/top", relative_to="cup", pose={"xyz": [0, 0, 0]})
    with pytest.raises(ValueError, match="needs a 'pose'"):
        Placement(relative_to="cup")


def test_walk_moves_the_whole_posture_rigidly(kitchen_kb, humanoid):
    from kbtool.planning.planner import stand_configuration

    rm = load_robot_model(humanoid)
    a, b = kitchen_kb.spot("bar_counter/front"), (0.3, -0.4, 0.7)
    qa, qb = stand_configuration(rm, a), stand_configuration(rm, b)
    moved = moved_configuration(rm.full_configuration(qa), walk_transform(a, b))
    assert np.allclose(_feet(rm, moved), _feet(rm, rm.full_configuration(qb)), atol=1e-9)
    assert np.allclose(moved[7:], rm.full_configuration(qa)[7:])  # the joints do not move
    dist = np.hypot(b[0] - a[0], b[1] - a[1])
    assert walk_duration(a, b) == pytest.approx(dist / WALK_SPEED)
    assert walk_duration(a, (a[0], a[1], a[2] + 1.0)) == pytest.approx(2.0)  # turning on the spot


def test_carry_the_cup_to_the_sink(kitchen_kb, humanoid):
    rm = load_robot_model(humanoid)
    dest = destination(kitchen_kb, TOP)
    p = plan(kitchen_kb, rm, PlanRequest(instance="cup", place=TOP))
    labels = [k.label for k in p.keys]
    assert labels == [
        "stand",
        "reach:pregrasp",
        "reach:grasp",
        "grasp",
        "place:lift",
        "place:step_back",
        "place:turn",
        "place:walk",
        "place:turn_back",
        "place:step_in",
        "place:above",
        "place:down",
        "release",
        "retreat",
    ]
    assert (p.spot, p.end_spot, p.motion) == (
        "bar_counter/front",
        "kitchen_counter/sink_front",
        "place",
    )
    check_plan_by_fk(rm, p)
    assert np.allclose(p.keys[-1].T_world_object, dest.T_world_object)
    # lifted 5 cm before walking, set down exactly on the surface
    byl = {k.label: k for k in p.keys}
    assert byl["place:lift"].T_world_object[2, 3] == pytest.approx(0.90 + 0.05)
    # the feet stand on the second spot after the walk
    from kbtool.planning.planner import stand_configuration

    there = rm.full_configuration(stand_configuration(rm, kitchen_kb.spot(TOP.spot)))
    for k in p.keys[p.keys.index(byl["place:step_in"]) :]:  # held there within 0.2 mm
        assert np.abs(_feet(rm, k.q) - _feet(rm, there)).max() < 2e-4, k.label
    # a step back, 1.4 m along the counters, a step in, at the walking speed
    assert byl["place:step_in"].t - byl["place:lift"].t >= (1.4 + 2 * STEP_BACK) / WALK_SPEED
    back = _feet(rm, byl["place:step_back"].q) - _feet(rm, byl["place:lift"].q)
    np.testing.assert_allclose(back[..., 0], -STEP_BACK, atol=2e-4)  # both feet stepped back
    start, end = byl["place:turn"], byl["place:walk"]  # facing the way, then walking
    times, qs = interpolate(rm, p, 20.0)
    mid = qs[np.argmin(np.abs(times - (start.t + end.t) / 2))]
    assert mid[1] == pytest.approx(0.1, abs=0.1)  # half way between y = 0.8 and y = -0.6


def test_bring_then_wash_then_put_back(kitchen_kb, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.schema.base import Pose

    kb = load_knowledge(kitchen_kb.root)
    rm = load_robot_model(humanoid)
    kb = kb.with_pose("cup", destination(kb, TOP).T_world_object)
    below = Placement(relative_to="water_flow", pose=Pose(xyz=[0, 0, -0.2]))
    under = destination(kb, below)
    p = plan(
        kb,
        rm,
        PlanRequest(
            instance="cup", motion="wash", spot="kitchen_counter/sink_front", bring=below, place=TOP
        ),
    )
    labels = [k.label for k in p.keys]
    assert labels[4:7] == ["bring:lift", "bring", "manipulate[0]"]
    assert "place:walk" not in labels  # the same spot: no walk
    check_plan_by_fk(rm, p)
    byl = {k.label: k for k in p.keys}
    # the wash's key frames are relative to where the cup was brought
    assert np.allclose(byl["manipulate[0]"].T_world_object, under.T_world_object)
    assert np.allclose(
        byl["manipulate[1]"].T_world_object[:3, 3], under.T_world_object[:3, 3] + [0.02, 0, 0.03]
    )


def test_walk_through_the_counter_is_a_collision(kitchen_copy, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge

    env = kitchen_copy / "environment.yaml"
    env.write_text(
        env.read_text().replace(
            "  - {name: home, xy: [0.0, 0.0], yaw: 0.0}\n",
            "  - {name: home, xy: [0.0, 0.0], yaw: 0.0}\n"
            "  - {name: behind, xy: [1.6, 0.8], yaw: 3.14159}\n",
        )
    )
    kb = load_knowledge(kitchen_copy)
    dest = Placement(surface="bar_counter/top", xy=[0.15, 0.0], spot="behind")
    with pytest.raises(PlanningError) as e:
        plan(kb, load_robot_model(humanoid), PlanRequest(instance="cup", place=dest))
    assert e.value.reason == "collision" and e.value.keyframe == "place:walk"  # after the turn
    assert "bar_counter" in e.value.problem and "m along the" in e.value.problem


def test_no_walk_while_holding_in_place(kitchen_kb, humanoid):
    with pytest.raises(UsageError, match="cannot walk"):
        plan(
            kitchen_kb,
            load_robot_model(humanoid),
            PlanRequest(instance="tea_bottle", hold="cup", place=TOP),
        )
    with pytest.raises(UsageError, match="nothing to plan"):
        PlanRequest(instance="cup")


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_carries_the_cup_to_the_sink(kitchen_kb, tmp_path):
    """Reaching level for the cup, as high as its hips, Talos's thigh meets the bar
    counter: it takes the cup by its body from the front and above."""
    from kbtool.knowledge.robot_loading import load_robot

    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    p = plan(kitchen_kb, rm, PlanRequest(instance="cup", place=TOP))
    assert p.end_spot == "kitchen_counter/sink_front" and p.handle == "body_above"
    check_plan_by_fk(rm, p)
    from kbtool.planning.plan_output import write_plan

    from .dynamics_checks import RobotDynamics, assert_executable, check_plan_folder

    write_plan(rm, p, tmp_path, 20.0)  # and dynamically feasible, by pinocchio alone
    assert_executable(check_plan_folder(RobotDynamics(rm.robot.path), tmp_path))
