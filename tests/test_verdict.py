"""kbtool.simulation.verdict: which grasps are judged as carried, from synthetic records."""

from __future__ import annotations

import numpy as np

from kbtool.simulation.measures import Sample
from kbtool.simulation.simulator import StepRecord
from kbtool.simulation.step_plan import Grasp, StepPlan
from kbtool.simulation.verdict import judge_step


def _plan(instance: str, targets: dict[str, dict[str, float]]) -> StepPlan:
    times = np.linspace(0.0, 2.0, 5)
    return StepPlan(
        "step",
        times,
        np.zeros((5, 8)),
        ["j"],
        "right",
        instance,
        "close",
        grasps=[Grasp("right", instance, 0.5, 1.5)],
        joint_targets=targets,
    )


def _samples(held: dict[str, tuple[float, float]]) -> list[Sample]:
    out = []
    for t in np.arange(0.0, 2.0, 0.05):
        s = Sample(float(t))
        s.com_margin = 0.05
        if 0.7 <= t <= 1.5:
            s.held = dict(held)
        out.append(s)
    return out


def test_a_lever_is_judged_by_its_joint_not_as_a_carried_object():
    plan = _plan("water_outlet", {"water_outlet": {"lever_joint": 0.0}})
    rec = StepRecord("step", _samples({}), t_end=2.0)  # the lever is no free body: no start
    rec.end_joints = {"water_outlet": {"lever_joint": 0.01}}
    checks = {c.name: c for c in judge_step(rec, plan)}
    assert "water_outlet_held" not in checks
    assert checks["water_outlet_lever_joint"].ok


def test_a_free_object_that_left_the_hand_is_dropped():
    plan = _plan("cup", {})
    rec = StepRecord("step", _samples({"cup": (0.08, 0.5)}), t_end=2.0)
    rec.start = {"cup": np.eye(4)}
    rec.end = {"cup": np.eye(4)}
    checks = {c.name: c for c in judge_step(rec, plan)}
    assert not checks["cup_held"].ok and "dropped" in checks["cup_held"].reason
    assert checks["cup_held"].value == 8.0


def test_a_free_object_never_seen_in_the_hand_after_the_grasp_fails():
    plan = _plan("cup", {})
    rec = StepRecord("step", _samples({}), t_end=2.0)
    rec.start = {"cup": np.eye(4)}
    rec.end = {"cup": np.eye(4)}
    checks = {c.name: c for c in judge_step(rec, plan)}
    assert not checks["cup_held"].ok
