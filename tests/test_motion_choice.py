import numpy as np
import pytest

from kbtool.errors import LookupKbError
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.planning.motion_choice import find_motion, handle_of, task_hand
from kbtool.planning.plan_goal import PlanGoal
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.stance import Stance


@pytest.fixture(scope="module")
def kb():
    return load_knowledge("knowledge/kitchen")


def test_find_motion_names_the_closest_when_unknown(kb):
    entry = kb.instance("tea_bottle")
    assert find_motion(entry, "pour").name == "pour"
    with pytest.raises(LookupKbError) as e:
        find_motion(entry, "pur")
    assert "pour" in e.value.format()


def test_handle_of_returns_the_named_handle(kb):
    entry = kb.instance("tea_bottle")
    first = entry.knowledge.handles[0]
    assert handle_of(entry, first.name) is first


def _stance(x, y, yaw):
    q = np.zeros(7)
    q[:3] = (x, y, 0.0)
    q[5], q[6] = np.sin(yaw / 2), np.cos(yaw / 2)
    return Stance.__new__(Stance), q


def test_task_hand_is_the_given_then_the_handles_then_the_objects_side(kb):
    entry = kb.instance("tea_bottle")
    handle = entry.knowledge.handles[0].model_copy(update={"hand": "either"})
    st, q = _stance(0.0, 0.0, np.pi / 2)  # facing +y: +x is to the robot's right
    object.__setattr__(st, "q", q)
    T = np.eye(4)
    T[0, 3] = 0.5
    goal = PlanGoal(PlanRequest(instance="tea_bottle", motion="pour"))
    assert task_hand(None, goal, handle, st, T) == "right"
    T[0, 3] = -0.5
    assert task_hand(None, goal, handle, st, T) == "left"
    right = PlanGoal(PlanRequest(instance="tea_bottle", motion="pour", hand="right"))
    assert task_hand(None, right, handle, st, T) == "right"
    left = handle.model_copy(update={"hand": "left"})
    assert task_hand(None, goal, left, st, T) == "left"
