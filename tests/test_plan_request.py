"""kbtool.tasks.plan_request: what a plan request accepts, and what it refuses before planning."""

from __future__ import annotations

from pathlib import Path

import pytest

from kbtool.errors import UsageError
from kbtool.knowledge.schema.scenario import Placement
from kbtool.tasks.plan_request import DEFAULT_COM_MARGIN, PlanRequest


def test_a_motion_or_a_place_is_enough():
    assert PlanRequest("tea_bottle", "pour").com_margin == DEFAULT_COM_MARGIN
    place = Placement(surface="kitchen_counter/top", xy=[0.1, 0.2])
    assert PlanRequest("cup", place=place).motion is None


def test_nothing_to_do_is_a_usage_error():
    with pytest.raises(UsageError, match="nothing to plan"):
        PlanRequest("cup")


def test_update_without_images_is_a_usage_error():
    with pytest.raises(UsageError) as e:
        PlanRequest("cup", "wash", update=True)
    assert e.value.key == "update"
    assert PlanRequest("cup", "wash", images=Path("set"), update=True).update


def test_requests_are_frozen():
    r = PlanRequest("cup", "wash")
    with pytest.raises(AttributeError):
        r.motion = "pour"  # type: ignore[misc]
