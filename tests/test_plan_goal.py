"""kbtool.planning.plan_goal: the frozen request a plan attempt works on."""

from __future__ import annotations

import dataclasses

import pytest

from kbtool.planning.plan_goal import PlanGoal
from kbtool.planning.planner import PlanGoal as FromPlanner


def test_plan_goal_is_frozen_and_defaults_to_nothing_extra():
    g = PlanGoal("tea_bottle", "pour")
    assert FromPlanner is PlanGoal
    assert (g.spot, g.hand, g.hold, g.bring, g.place, g.target) == (None,) * 6
    assert dict(g.joints) == {}
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.motion = "wash"  # type: ignore[misc]
