"""The planner's walks: carrying the cup to the sink is a footstep sequence, checked by FK."""

from __future__ import annotations

import json

import pytest

from kbtool.knowledge.schema.scenario import Placement
from kbtool.planning.plan_builder import TUCK_KEEP, tucked, walk_legs
from kbtool.planning.plan_output import write_plan
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import plan
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.transport import backed_off

from .walk_checks import check_walks_by_fk


def test_a_long_walk_faces_the_way_and_a_short_one_does_not():
    a, b = (0.5, 0.8, 0.0), (0.5, -0.6, 0.0)
    legs = walk_legs(a, b, backed_off(a), backed_off(b))
    assert [n for n, _ in legs] == ["step_back", "turn", "walk", "turn_back", "step_in"]
    assert legs[1][1][2] == pytest.approx(-1.5707963, abs=1e-6)  # facing -y, the way to b
    sideways = walk_legs(a, b, backed_off(a), backed_off(b), face_the_way=False)
    assert [n for n, _ in sideways] == ["step_back", "walk", "step_in"]
    near = (0.5, 0.6, 0.0)
    assert [n for n, _ in walk_legs(a, near, backed_off(a), backed_off(near))] == [
        "step_back",
        "walk",
        "step_in",
    ]


def test_a_tucked_object_moves_level_towards_the_base_and_never_past_it():
    import numpy as np

    from kbtool.geometry.transforms import make_transform, rpy_to_matrix

    T = make_transform(rpy_to_matrix(np.array([0.1, 0.2, 0.3])), np.array([1.0, 0.5, 0.9]))
    base = np.array([0.5, 0.5])
    near = tucked(T, base, 0.1)
    np.testing.assert_allclose(near[:3, :3], T[:3, :3])  # turned as it was
    np.testing.assert_allclose(near[:3, 3], [0.9, 0.5, 0.9])  # 10 cm nearer, as high
    # never nearer to the base's axis than TUCK_KEEP, however far it is asked to go
    np.testing.assert_allclose(tucked(T, base, 5.0)[:3, 3], [0.5 + TUCK_KEEP, 0.5, 0.9])
    np.testing.assert_allclose(tucked(near, near[:2, 3], 0.1), near)  # already there


@pytest.mark.slow
def test_carrying_the_cup_to_the_sink_walks_in_footsteps(kitchen_kb, humanoid, tmp_path):
    """The paper demo's carry_cup_to_sink: footsteps alternate within the profile's limits,
    and trajectory.csv keeps each support sole within 1 mm and the CoM over the support."""
    rm = load_robot_model(humanoid)
    dest = Placement(
        surface="kitchen_counter/top", xy=[-0.10, 0.30], spot="kitchen_counter/sink_front"
    )
    p = plan(kitchen_kb, rm, PlanRequest(instance="cup", place=dest))
    assert p.end_spot == "kitchen_counter/sink_front"
    write_plan(rm, p, tmp_path, 20.0)
    data = json.loads((tmp_path / "plan.json").read_text())
    steps = data["footsteps"]
    assert len(steps) > 6
    for walk in {s["walk"] for s in steps}:
        feet = [s["foot"] for s in steps if s["walk"] == walk]
        if walk.endswith("walk"):  # walking forward: the feet alternate
            assert all(x != y for x, y in zip(feet, feet[1:], strict=False)), walk
    figures = check_walks_by_fk(rm, tmp_path)
    assert figures["single_support_samples"] > 0
    assert data["trajectory"]["max_velocity_ratio"] <= 0.9 + 1e-6


def _carry_with_walks(kitchen_kb, humanoid, monkeypatch, short_of_balance):
    """Plan kbhumanoid's carry to the sink with the first ``short_of_balance`` walks' CoM
    margins lowered by 5 cm (as a robot whose CoM leaves its feet); the plan's key labels."""
    import dataclasses

    import kbtool.planning.plan_builder as builder

    calls = []

    def walk(*args, **kwargs):
        w = builder_walk(*args, **kwargs)
        calls.append(w)
        if len(calls) <= short_of_balance:
            return dataclasses.replace(w, com_margins=w.com_margins - 0.05)
        return w

    builder_walk = builder.walk_steps
    monkeypatch.setattr(builder, "walk_steps", walk)
    dest = Placement(
        surface="kitchen_counter/top", xy=[-0.10, 0.30], spot="kitchen_counter/sink_front"
    )
    request = PlanRequest(instance="cup", place=dest, spot="bar_counter/front")
    return plan(kitchen_kb, load_robot_model(humanoid), request)


@pytest.mark.slow
def test_a_walk_that_loses_balance_is_retried_with_the_object_drawn_in(
    kitchen_kb, humanoid, monkeypatch
):
    import numpy as np

    p = _carry_with_walks(kitchen_kb, humanoid, monkeypatch, short_of_balance=1)
    labels = [k.label for k in p.keys]
    i = labels.index("place:lift")
    assert labels[i + 1 : i + 3] == ["place:tuck", "place:step_back"]
    lifted, tuck = p.keys[i], p.keys[i + 1]
    base = lifted.q[:2]
    gap = [np.linalg.norm(k.T_world_object[:2, 3] - base) for k in (lifted, tuck)]
    assert gap[1] < gap[0] - 0.05  # drawn in towards the pelvis
    assert tuck.T_world_object[2, 3] == pytest.approx(lifted.T_world_object[2, 3], abs=2e-3)


@pytest.mark.slow
def test_a_walk_whose_com_leaves_the_feet_is_refused(kitchen_kb, humanoid, monkeypatch):
    from kbtool.planning.feasibility import PlanningError

    with pytest.raises(PlanningError, match="cannot keep the centre of mass over its feet") as e:
        _carry_with_walks(kitchen_kb, humanoid, monkeypatch, short_of_balance=1000)
    assert e.value.reason == "balance" and e.value.keyframe == "place:step_back"
