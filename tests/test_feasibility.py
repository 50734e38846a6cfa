"""kbtool.planning.feasibility: why key postures are refused (balance, limits, reach)."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.geometry.transforms import make_transform
from kbtool.planning.feasibility import (
    BALANCE_BAND,
    PlanningError,
    at_joint_limit,
    beyond_arm,
    check_balance,
)
from kbtool.planning.ik import IkSettings
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import plan
from kbtool.planning.robot_model import load_robot_model


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def test_check_balance_accepts_the_margin_within_its_band():
    st = IkSettings(com_margin=0.015)
    assert check_balance("k", 0.0145, st) is None  # inside the band below the margin: accepted
    assert check_balance("k", st.com_margin - BALANCE_BAND, st) is None  # the band's edge
    with pytest.raises(PlanningError):
        check_balance("k", st.com_margin - BALANCE_BAND - 1e-6, st)  # just past it


def test_check_balance_refuses_below_the_margin():
    with pytest.raises(PlanningError) as e:
        check_balance("manipulate[2]", 0.004, IkSettings(com_margin=0.015))
    assert e.value.reason == "balance" and e.value.keyframe == "manipulate[2]"
    assert "0.4 cm inside the support polygon, 1.5 cm required" in e.value.problem
    assert e.value.hint


def test_at_joint_limit(rm):
    q = rm.q_ref.copy()
    assert not at_joint_limit(rm, q)
    q[7] = rm.model.upperPositionLimit[7]
    assert at_joint_limit(rm, q)


def test_beyond_arm(rm):
    from kbtool.planning.ik import grasp_frames

    hand = grasp_frames(rm, rm.q_ref)["right"]
    assert not beyond_arm(rm, rm.q_ref, "right", hand)
    far = make_transform(None, hand[:3, 3] + np.array([1.5, 0.0, 0.0]))
    assert beyond_arm(rm, rm.q_ref, "right", far)


def test_stance_that_cannot_keep_the_required_margin_is_off_balance(kitchen_kb, rm):
    with pytest.raises(PlanningError) as e:
        plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", com_margin=0.2))
    assert e.value.keyframe == "stand" and e.value.reason == "balance"
    assert "20.0 cm required" in e.value.problem


def test_reach_stopped_by_the_com_barrier_is_balance(kitchen_kb, rm):
    """The stance keeps 10.63 cm; reaching forward needs the CoM to move towards the toes
    (with 0.1 mm to spare it cannot)."""
    with pytest.raises(PlanningError) as e:
        plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour", com_margin=0.1062))
    # (the bottle held 13 cm up, the reach itself keeps the margin; the pour's first
    # key frame, further forward, does not)
    assert e.value.keyframe.startswith(("reach", "manipulate[0]")) and e.value.reason == "balance"
