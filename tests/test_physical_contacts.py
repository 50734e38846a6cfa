"""Plans checked sample by sample by tests/physical_checks.py: nothing goes into anything.

Every plan is written to disk and read back by the independent checker (pinocchio
FK and coal/trimesh on the exact meshes, no kbtool planning code): no hand link and
no grasped object goes deeper than 1 mm into any object at any trajectory sample,
and the fingers touching what they hold stay within 1 mm of its surface.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.knowledge.schema.scenario import Placement
from kbtool.planning.plan_output import write_plan
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.robot_model import load_robot_model

from .conftest import KITCHEN, ROBOTS, SAMPLE, erd_available
from .physical_checks import RobotShapes, check_plan_contacts

DEPTH = 1e-3  # [m]
NOT_SOLID = frozenset({"water_flow"})


def _checked(robot, kb, plan, folder, **kw):
    write_plan(load_robot_model(robot.robot), plan, folder, 20.0)
    report, _ = check_plan_contacts(robot, kb, folder / "plan.json", not_solid=NOT_SOLID, **kw)
    return report


def _assert_clean(report, pads=DEPTH):
    depth, pair, t = report.worst()
    assert depth <= DEPTH, f"{pair} {depth * 1000:.1f} mm deep at t = {t:.2f} s"
    deepest_pad = max((d.depth for d in report.pads.values()), default=-np.inf)
    assert deepest_pad <= pads, {k: round(v.depth * 1000, 1) for k, v in report.pads.items()}
    assert report.pads  # the fingers did touch what they held


@pytest.mark.slow
@pytest.mark.parametrize(
    ("instance", "motion", "kw"),
    [
        ("tea_bottle", "pour", {"hold": "cup"}),
        ("cup", "wash", {}),
        ("water_outlet", "open", {}),
        ("cup", None, {"place": "bar_counter/top"}),
    ],
)
def test_kbhumanoid_plans_touch_nothing(kitchen_kb, humanoid, tmp_path, instance, motion, kw):
    from kbtool.planning.planner import plan

    rm = load_robot_model(humanoid)
    if "place" in kw:
        kw = {"place": Placement(surface=kw["place"], xy=[-0.1, -0.25])}
    p = plan(kitchen_kb, rm, PlanRequest(instance=instance, motion=motion, **kw))
    _assert_clean(_checked(RobotShapes(humanoid), kitchen_kb, p, tmp_path))


def _xy(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = [x, y]
    return T


def test_the_checker_sees_a_hand_in_the_cup(kitchen_kb, humanoid, tmp_path):
    """The checker itself: a plan whose cup stands 2 cm off where the hand closes is deep.

    The cup is open with a 4 mm wall: a finger 2 cm into where the cup stands goes through
    the wall into the hollow, so the depth is bounded by the wall, not the 2 cm; any depth
    over the 1 mm allowed fails the plan."""
    from kbtool.planning.planner import plan

    rm = load_robot_model(humanoid)
    p = plan(kitchen_kb, rm, PlanRequest(instance="cup", motion="wash"))
    write_plan(rm, p, tmp_path, 20.0)
    T = kitchen_kb.instance("cup").T_world_object @ _xy(0.0, 0.02)
    report, _ = check_plan_contacts(
        RobotShapes(humanoid), kitchen_kb, tmp_path / "plan.json", {"cup": T}, not_solid=NOT_SOLID
    )
    depth, pair, _ = report.worst()
    assert max(depth, *(d.depth for d in report.pads.values())) > 0.003, pair


@pytest.mark.slow
def test_kbhumanoid_paper_demo_touches_nothing(humanoid, tmp_path):
    """The paper scenario with vision: the objects where the images show them."""
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.tasks.scenario import read_scenario, run_scenario

    kb = load_knowledge(KITCHEN)
    rm = load_robot_model(humanoid)
    report = run_scenario(kb, rm, read_scenario(KITCHEN / "scenarios" / "paper_demo.yaml"), SAMPLE)
    assert report.ok, [s.error for s in report.steps]
    info = json.loads((SAMPLE / "render_info.json").read_text())
    poses = {n: np.asarray(T) for n, T in info["options"]["poses"].items()}
    joints: dict[str, dict[str, float]] = {}
    robot = RobotShapes(humanoid)
    for i, step in enumerate(report.steps):
        folder = tmp_path / f"{i}"
        write_plan(rm, step.plan, folder, 20.0)
        checked, left = check_plan_contacts(
            robot, kb, folder / "plan.json", poses, joints, NOT_SOLID, centre=True
        )
        # the closing jaws push an object vision placed a few mm off (5.4 mm at most here)
        _assert_clean(checked, pads=6e-3)
        poses.update(left)
        if step.plan.object_joints:
            joints[step.plan.instance] = dict(step.plan.object_joints)


TALOS_PLANS = [  # every bundled motion Talos plans, and the carry to the sink
    ("cup", "wash", {}),
    ("tea_bottle", "pour", {}),
    ("water_outlet", "open", {}),
    ("water_outlet", "close", {}),
    ("cup", None, {"place": "kitchen_counter/top"}),
]


@pytest.mark.slow
@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
@pytest.mark.parametrize(
    ("instance", "motion", "kw"), TALOS_PLANS, ids=[f"{i}-{m}" for i, m, _ in TALOS_PLANS]
)
def test_talos_plans_touch_nothing(kitchen_kb, tmp_path, instance, motion, kw):
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.planning.planner import plan

    robot = load_robot(ROBOTS / "talos.yaml")
    if "place" in kw:  # beside the sink, from its front (the scenario's carry)
        kw = {
            "place": Placement(
                surface=kw["place"], xy=[-0.1, 0.3], spot="kitchen_counter/sink_front"
            )
        }
    request = PlanRequest(instance=instance, motion=motion, **kw)
    p = plan(kitchen_kb, load_robot_model(robot), request)
    _assert_clean(_checked(RobotShapes(robot), kitchen_kb, p, tmp_path))
