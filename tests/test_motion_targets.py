"""kbtool.planning.motion_targets: the pour goes into the cup, joints stay in their limits."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import LookupKbError, UsageError
from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.motion_targets import resolve_target, target_frame
from kbtool.planning.plan_output import plan_json
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import find_motion, plan
from kbtool.planning.robot_model import load_robot_model

from .conftest import ROBOTS, erd_available
from .fk_checks import check_plan_by_fk, pour_geometry


def _frame(kb, instance, name):
    f = next(f for f in kb.instance(instance).knowledge.frames if f.name == name)
    return kb.geometry(instance).link_poses[f.link] @ f.pose.matrix()


def check_pour_into_cup(kb, rm, p, T_bottle0=None, T_cup=None):
    """The issue's acceptance check, by FK on the plan's output."""
    data = plan_json(rm, p, 20.0)
    T_bottle0 = kb.instance("tea_bottle").T_world_object if T_bottle0 is None else T_bottle0
    T_cup = kb.instance("cup").T_world_object if T_cup is None else T_cup
    tilt, off, above = pour_geometry(
        rm, data, T_bottle0, _frame(kb, "tea_bottle", "mouth"), T_cup, _frame(kb, "cup", "mouth")
    )
    full = int(np.argmax(tilt))
    assert tilt[full] >= 60.0, tilt[full]
    assert off[full] <= 0.03, off[full]
    assert 0.01 <= above[full] <= 0.12, above[full]
    pouring = tilt >= 45.0  # tipped far enough to pour: only over the opening (4 cm radius)
    assert pouring.any() and off[pouring].max() <= 0.04 and above[pouring].min() >= 0.01
    return tilt, off, above


def test_kbhumanoid_pours_into_the_cup(kitchen_kb, humanoid):
    rm = load_robot_model(humanoid)
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", target="cup"))
    assert p.target == "cup"
    labels = [k.label for k in p.keys]
    assert labels[4] == "bring:lift" and labels[-4:] == [
        "return:above",
        "return:down",
        "release",
        "retreat",
    ]
    check_plan_by_fk(rm, p)
    check_pour_into_cup(kitchen_kb, rm, p)
    # the bottle is put back where it stood
    np.testing.assert_allclose(
        p.keys[-3].T_world_object, kitchen_kb.instance("tea_bottle").T_world_object, atol=1e-9
    )


def test_the_default_target_is_the_nearest_container(kitchen_kb):
    m = find_motion(kitchen_kb.instance("tea_bottle"), "pour")
    assert resolve_target(kitchen_kb, "tea_bottle", m, None) == "cup"
    with pytest.raises(LookupKbError, match="no frame 'mouth'"):
        resolve_target(kitchen_kb, "tea_bottle", m, "kettle")
    wash = find_motion(kitchen_kb.instance("cup"), "wash")
    with pytest.raises(UsageError, match="has no target"):
        resolve_target(kitchen_kb, "cup", wash, "tea_bottle")


def test_the_target_frame_faces_the_object(kitchen_kb):
    T = target_frame(kitchen_kb, "cup", "mouth", np.array([2.0, 0.66, 1.0]))
    cup = kitchen_kb.instance("cup").T_world_object
    np.testing.assert_allclose(T[:3, 3], cup[:3, 3] + cup[:3, 2] * 0.10, atol=1e-12)
    towards = np.array([2.0, 0.66, 1.0]) - T[:3, 3]
    towards[2] = 0
    assert T[:3, 0] @ towards / np.linalg.norm(towards) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-9)


def test_pour_into_the_held_cup(kitchen_kb, humanoid):
    rm = load_robot_model(humanoid)
    p = plan(
        kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", target="cup", hold="cup")
    )
    check_plan_by_fk(rm, p)
    check_pour_into_cup(kitchen_kb, rm, p)


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_pours_into_the_cup(kitchen_kb):
    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", target="cup"))
    check_plan_by_fk(rm, p)
    check_pour_into_cup(kitchen_kb, rm, p)


def test_close_grasps_the_lever_where_open_left_it(kitchen_kb, humanoid):
    rm = load_robot_model(humanoid)
    opened = plan(kitchen_kb, rm, PlanRequest(instance="water_outlet", motion="open"))
    assert opened.object_joints == {"lever_joint": pytest.approx(0.5)}
    lever_open = next(k for k in opened.keys if k.label == "manipulate[2]").targets["right"]
    closed = plan(
        kitchen_kb,
        rm,
        PlanRequest(instance="water_outlet", motion="close"),
        articulation={"water_outlet": opened.object_joints},
    )
    assert closed.object_joints == {"lever_joint": pytest.approx(0.0)}
    at_grasp = next(k for k in closed.keys if k.label == "grasp").targets["right"]
    np.testing.assert_allclose(at_grasp, lever_open, atol=1e-9)
    # closing from the open lever moves the grip back to where the closed lever has it
    lever_closed = next(k for k in closed.keys if k.label == "manipulate[1]").targets["right"]
    first = next(k for k in opened.keys if k.label == "grasp").targets["right"]
    np.testing.assert_allclose(lever_closed, first, atol=1e-9)
    check_plan_by_fk(rm, closed)


def test_a_motion_past_the_joint_limit_is_refused_and_flagged_by_validate(kitchen_copy, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.validate import validate

    f = kitchen_copy / "objects" / "water_outlet.yaml"
    f.write_text(
        f.read_text().replace(
            "{t: 1.5, joints: {lever_joint: 0.0}}", "{t: 1.5, joints: {lever_joint: -0.5}}"
        )
    )
    report = validate(kitchen_copy)
    d = next(d for d in report.diagnostics if d.code == "joint-limit")
    assert d.path.name == "water_outlet.yaml" and "outside its URDF limits [0.0, 0.7]" in d.problem
    assert (
        d.line
        == f.read_text()
        .splitlines()
        .index(next(x for x in f.read_text().splitlines() if "-0.5" in x))
        + 1
    )
    from kbtool.errors import KnowledgeError

    with pytest.raises(KnowledgeError, match="joint-limit"):
        load_knowledge(kitchen_copy)
    # the planner refuses it too, should such a motion reach it
    from kbtool.knowledge.knowledge_base import knowledge_from_models

    from .conftest import KITCHEN

    kb = load_knowledge(KITCHEN)  # a frozen value: the bad motion goes into a new one
    outlet = kb.instance("water_outlet").knowledge
    assert outlet.manipulate is not None
    motions = []
    for m in outlet.manipulate.motions:
        if m.name == "close":
            keys = list(m.keyframes)
            keys[1] = keys[1].model_copy(update={"joints": {**keys[1].joints, "lever_joint": -0.5}})
            m = m.model_copy(update={"keyframes": keys})
        motions.append(m)
    bad = outlet.model_copy(
        update={"manipulate": outlet.manipulate.model_copy(update={"motions": motions})}
    )
    objects = {i.object: kb.instance(i.name).knowledge for i in kb.environment.instances}
    objects[kb.instance("water_outlet").instance.object] = bad
    kb = knowledge_from_models(kb.environment, objects, root=KITCHEN, path=kb.path)
    assert find_motion(kb.instance("water_outlet"), "close").keyframes[1].joints["lever_joint"] < 0
    with pytest.raises(PlanningError) as e:
        plan(kb, load_robot_model(humanoid), PlanRequest(instance="water_outlet", motion="close"))
    assert e.value.reason == "joint limit" and e.value.keyframe == "manipulate[1]"
    assert "outside its limits [0.0, 0.7]" in e.value.problem
