"""kbtool.planning.plan_goal: a plan request resolved in a knowledge base."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kbtool.errors import LookupKbError, UsageError
from kbtool.knowledge.schema.scenario import Placement
from kbtool.planning.plan_goal import resolve_goal
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.transport import destination

TOP = Placement(surface="kitchen_counter/top", xy=[-0.10, 0.30], spot="kitchen_counter/sink_front")


def test_the_goal_reads_what_was_asked_from_its_request(kitchen_kb):
    request = PlanRequest(instance="tea_bottle", motion="pour", hand="left", hold="cup")
    goal = resolve_goal(kitchen_kb, request)
    assert goal.request is request
    assert (goal.instance, goal.motion, goal.hand, goal.hold, goal.spot) == (
        "tea_bottle",
        "pour",
        "left",
        "cup",
        None,
    )
    assert goal.target == "cup"  # the pour's default target, resolved
    assert (goal.bring, goal.place) == (None, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        goal.target = "kettle"  # type: ignore[misc]


def test_placements_become_world_poses_and_joints_what_earlier_motions_left(kitchen_kb):
    goal = resolve_goal(kitchen_kb, PlanRequest(instance="cup", place=TOP))
    assert goal.place is not None and goal.place.spot == "kitchen_counter/sink_front"
    np.testing.assert_allclose(
        goal.place.T_world_object, destination(kitchen_kb, TOP).T_world_object
    )
    assert goal.target is None and dict(goal.joints) == {}
    lever = PlanRequest(instance="water_outlet", motion="close")
    assert dict(resolve_goal(kitchen_kb, lever).joints) == {}  # its configuration: none given
    opened = resolve_goal(kitchen_kb, lever, {"water_outlet": {"lever_joint": 0.5}})
    assert dict(opened.joints) == {"lever_joint": 0.5}
    assert resolve_goal(kitchen_kb, lever) == resolve_goal(kitchen_kb, lever)  # pure


def test_what_only_the_knowledge_can_refuse(kitchen_kb):
    with pytest.raises(LookupKbError):
        resolve_goal(kitchen_kb, PlanRequest(instance="kettle_x", motion="pour"))
    with pytest.raises(LookupKbError):
        resolve_goal(kitchen_kb, PlanRequest(instance="tea_bottle", motion="juggle"))
    off = Placement(surface="bar_counter/top", xy=[0.4, 0.0])
    with pytest.raises(UsageError, match="off the support surface"):
        resolve_goal(kitchen_kb, PlanRequest(instance="cup", place=off))
