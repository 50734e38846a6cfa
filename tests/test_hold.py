"""kbtool.planning.hold: from the grasp to the release the object is rigid in the hand (by FK)."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.plan_output import plan_json
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import plan
from kbtool.planning.robot_model import load_robot_model

from .conftest import ROBOTS, erd_available
from .fk_checks import hold_drift

HELD = [  # free-axis grasps whose hand used to turn about the axis while holding
    ("tea_bottle", "pour", {"target": "cup"}),
    ("tea_bottle", "pour", {"hold": "cup"}),
    ("cup", "wash", {}),
]


def _check_rigid(kb, rm, instance, motion, kw):
    p = plan(kb, rm, PlanRequest(instance=instance, motion=motion, **kw))
    assert p.free_axis is not None  # the handle leaves the angle free
    data = plan_json(rm, p, 20.0)
    pos, rot = hold_drift(rm, data)
    assert pos <= 1e-3 and rot <= 1.0, (pos, rot)
    # no joint jumps while holding (the planner's speed is 0.9 of the limits)
    assert data["trajectory"]["max_velocity_ratio"] <= 0.9 + 1e-6
    if kw.get("hold"):  # the held cup: the other hand stays put on it while it holds it
        other = next(h.name for h in rm.robot.profile.hands if h.name != p.hand)
        T = kb.instance(kw["hold"]).T_world_object.tolist()
        still = dict(data, keyframes=[dict(k, T_world_object=T) for k in data["keyframes"]])
        pos, rot = hold_drift(rm, still, other, "hold:close", "hold:release")
        assert pos <= 1e-3 and rot <= 1.0, (pos, rot)


@pytest.mark.parametrize(("instance", "motion", "kw"), HELD, ids=[f"{i}-{m}" for i, m, _ in HELD])
def test_the_object_is_rigid_in_the_hand_kbhumanoid(kitchen_kb, humanoid, instance, motion, kw):
    _check_rigid(kitchen_kb, load_robot_model(humanoid), instance, motion, kw)


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_the_object_is_rigid_in_the_hand_talos_pour(kitchen_kb):
    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    _check_rigid(kitchen_kb, rm, "tea_bottle", "pour", {"target": "cup"})


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_the_cup_is_rigid_in_talos_hand_while_washed(kitchen_kb):
    """Its arm at four joint limits, a key posture used to be solved afresh from the
    reference posture on another branch: a 3 rad jump of arm_right_3 and _5 (31x the speed
    limit) and the cup 4.6 mm off in the hand.  Now the hold tries another grasp angle; and
    with the trajectory's samples tracked to the key postures' tolerances (they stopped at
    1 mm and 1 deg) the cup moves 0.65 mm in the hand, where it moved 1.6 mm."""
    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    _check_rigid(kitchen_kb, rm, "cup", "wash", {})


def test_hold_drift_sees_a_turning_hand(kitchen_kb, humanoid):
    """The check itself: the object's key poses turned about the grasp axis half-way are seen."""
    from kbtool.geometry.transforms import axis_rotation

    rm = load_robot_model(humanoid)
    data = plan_json(rm, plan(kitchen_kb, rm, PlanRequest(instance="cup", motion="wash")), 20.0)
    keys = data["keyframes"]
    i0 = next(i for i, k in enumerate(keys) if k["label"] == "grasp")
    i1 = next(i for i, k in enumerate(keys) if k["label"] == "release")
    mid = (i0 + i1) // 2 + 1
    for k in keys[mid : i1 + 1]:  # the object turned 10 deg about its own z from there on
        T = np.asarray(k["T_world_object"])
        T[:3, :3] = T[:3, :3] @ axis_rotation([0, 0, 1], np.radians(10.0))
        k["T_world_object"] = T.tolist()
    _, rot = hold_drift(rm, data)
    assert 9.0 < rot < 11.0
