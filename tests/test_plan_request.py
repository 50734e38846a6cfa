"""kbtool.planning.plan_request: the one plan request type, what it accepts and refuses.

A scenario step, ``kbtool plan``'s options and a library call build the same
request and get the same plan; no public planning function takes the request's
fields loose.
"""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

import kbtool
from kbtool.errors import UsageError
from kbtool.knowledge.schema.scenario import Placement, Scenario, ScenarioStep
from kbtool.planning.plan_request import PlanRequest
from kbtool.tasks.plan_request import DEFAULT_COM_MARGIN
from kbtool.tasks.plan_request import PlanRequest as FromTasks

#: kbtool plan's options for :data:`CARRY`'s request.
CARRY_ARGS = [
    "cup",
    "--place",
    "kitchen_counter/top:-0.1,0.3,0.5",
    "--place-spot",
    "kitchen_counter/sink_front",
    "--hand",
    "right",
    "--com-margin",
    "0.02",
]
CARRY = PlanRequest(
    instance="cup",
    hand="right",
    com_margin=0.02,
    place=Placement(
        surface="kitchen_counter/top", xy=[-0.1, 0.3], yaw=0.5, spot="kitchen_counter/sink_front"
    ),
)


def test_a_motion_or_a_place_is_enough():
    assert PlanRequest(instance="tea_bottle", motion="pour").com_margin == DEFAULT_COM_MARGIN
    place = Placement(surface="kitchen_counter/top", xy=[0.1, 0.2])
    assert PlanRequest(instance="cup", place=place).motion is None
    assert kbtool.PlanRequest is PlanRequest is FromTasks  # one type, wherever it is imported


def test_nothing_to_do_is_a_usage_error():
    with pytest.raises(UsageError, match="nothing to plan"):
        PlanRequest(instance="cup")


def test_update_without_images_is_a_usage_error():
    with pytest.raises(UsageError) as e:
        PlanRequest(instance="cup", motion="wash", update=True)
    assert e.value.key == "update"
    assert PlanRequest(instance="cup", motion="wash", images=Path("set"), update=True).update


def test_requests_are_frozen_values():
    r = PlanRequest(instance="cup", motion="wash")
    with pytest.raises(ValidationError):
        r.motion = "pour"  # type: ignore[misc]
    assert r == PlanRequest(instance="cup", motion="wash") and hash(r) == hash(
        PlanRequest(instance="cup", motion="wash")
    )
    changed = r.updated(hand="left")
    assert (changed.hand, r.hand) == ("left", None)
    with pytest.raises(UsageError) as e:
        r.updated(hand="middle")  # checked again
    assert e.value.key == "hand"


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"com_margin": math.nan}, "com_margin"),
        ({"com_margin": math.inf}, "com_margin"),
        ({"com_margin": -0.01}, "com_margin"),
        ({"com_margin": 0.6}, "com_margin"),
        ({"hand": "middle"}, "hand"),
        ({"seed": -1}, "seed"),
        ({"seed": 2**32}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"update": "yes"}, "update"),
        ({"instance": "no such/name"}, "instance"),
        ({"spot": ""}, "spot"),
        ({"colour": "red"}, "colour"),  # unknown field
        ({"place": {"surface": "bar_counter/top", "xy": [0.0, math.nan]}}, "place.xy[1]"),
        ({"bring": {"relative_to": "water_flow"}}, "bring"),
        ({"target": "cup", "motion": None, "place": {"surface": "a/b"}}, "target"),
        ({"hold": "tea_bottle"}, "hold"),  # the object itself
    ],
)
def test_bad_values_are_located_usage_errors(changes, key):
    with pytest.raises(UsageError) as e:
        PlanRequest(**{"instance": "tea_bottle", "motion": "pour", **changes})
    assert e.value.key == key, e.value.format()
    assert e.value.exit_code == 2


@settings(max_examples=200, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(
            ["instance", "motion", "spot", "hand", "hold", "seed", "com_margin", "update", "xyz"]
        ),
        st.one_of(
            st.none(),
            st.booleans(),
            st.integers(),
            st.floats(allow_nan=True),
            st.text(max_size=8),
            st.lists(st.floats(), max_size=3),
        ),
    )
)
def test_any_input_is_a_request_or_a_usage_error(data):
    try:
        r = PlanRequest(**data)
    except UsageError as e:
        assert e.key or "nothing" in e.problem
    else:
        assert math.isfinite(r.com_margin) and 0 <= r.com_margin <= 0.5


def test_the_cli_bounds_the_com_margin_as_the_request_does():
    from kbtool.cli.ranges import RANGES
    from kbtool.planning.plan_defaults import MAX_COM_MARGIN

    assert RANGES["--com-margin"] == (0.0, MAX_COM_MARGIN)
    field = PlanRequest.model_fields["com_margin"]
    bounds = {type(m).__name__: m for m in field.metadata}
    assert (bounds["Ge"].ge, bounds["Le"].le) == (0.0, MAX_COM_MARGIN)


def test_a_scenario_step_is_a_constructor_of_the_request():
    step = ScenarioStep(
        name="pour_tea", object="tea_bottle", motion="pour", target="cup", hold="cup"
    )
    r = PlanRequest.from_step(step, "images")
    assert r == PlanRequest(instance="tea_bottle", motion="pour", target="cup", hold="cup")
    seen = PlanRequest.from_step(step.model_copy(update={"with_vision": True}), "images", seed=3)
    assert (seen.images, seen.seed) == (Path("images"), 3)


def test_no_public_planning_function_takes_the_request_loose():
    from kbtool.planning import planner
    from kbtool.tasks import plan as plan_task

    fields = set(PlanRequest.model_fields)
    for fn in (planner.plan, plan_task.plan, kbtool.plan):
        params = inspect.signature(fn).parameters
        positional = [n for n, p in params.items() if p.kind is not p.KEYWORD_ONLY]
        assert positional == ["kb", "rm", "request"], fn
        assert not fields & set(params), (fn, fields & set(params))
        assert len(params) - 3 <= 7, fn  # a handful of context keywords (6 and 7 now)
    assert not hasattr(planner, "plan_request")  # the old second entry point is gone
    assert "PlanGoal" not in planner.__all__  # internal: resolved from a request


def test_the_com_margin_is_asked_for_once(kitchen_kb, humanoid):
    from kbtool.planning import planner
    from kbtool.planning.ik import IkSettings
    from kbtool.planning.robot_model import load_robot_model

    request = PlanRequest(instance="cup", motion="wash", com_margin=0.02)
    with pytest.raises(UsageError) as e:
        planner.plan(
            kitchen_kb, load_robot_model(humanoid), request, settings=IkSettings(com_margin=0.1)
        )
    assert e.value.key == "settings.com_margin"
    with pytest.raises(UsageError):
        planner.plan(
            kitchen_kb, load_robot_model(humanoid), request, settings=IkSettings(com_margin=0.03)
        )


def _capture(monkeypatch, module):
    """Record the request ``module.plan`` is called with, then plan it for real."""
    seen = []
    real = module.plan

    def spy(kb, rm, request, **kw):
        seen.append(request)
        return real(kb, rm, request, **kw)

    monkeypatch.setattr(module, "plan", spy)
    return seen


def test_cli_options_and_a_scenario_step_build_the_library_request(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    import kbtool.tasks.plan as plan_task
    from kbtool.cli.app import app

    seen = []

    def fake(kb, rm, request, **kw):
        seen.append(request)
        raise UsageError("stop here")

    monkeypatch.setattr(plan_task, "plan", fake)
    r = CliRunner().invoke(app, ["plan", *CARRY_ARGS])
    assert r.exit_code == 2 and "stop here" in r.output, r.output
    assert seen == [CARRY]
    step = ScenarioStep(
        name="carry",
        object="cup",
        hand="right",
        place={
            "surface": "kitchen_counter/top",
            "xy": [-0.1, 0.3],
            "yaw": 0.5,
            "spot": "kitchen_counter/sink_front",
        },
    )
    # a step has no CoM margin of its own: the request's default
    assert PlanRequest.from_step(step) == CARRY.updated(com_margin=DEFAULT_COM_MARGIN)


def test_the_cli_a_scenario_and_the_library_plan_the_same(
    monkeypatch, kitchen_kb, humanoid, tmp_path
):
    """``kbtool plan cup wash --hand right --spot ...``, the same scenario step and
    ``kbtool.plan`` ask the same and get the same key postures."""
    from typer.testing import CliRunner

    import kbtool.tasks.plan as plan_task
    import kbtool.tasks.scenario as scenario_task
    from kbtool.cli.app import app
    from kbtool.planning.plan_output import plan_json
    from kbtool.planning.robot_model import load_robot_model

    rm = load_robot_model(humanoid)
    want = PlanRequest(instance="cup", motion="wash", hand="right", spot="bar_counter/front")
    library = plan_json(rm, kbtool.plan(kitchen_kb, rm, want).plan, 20.0)

    from_cli = _capture(monkeypatch, plan_task)
    args = ["plan", "cup", "wash", "--hand", "right", "--spot", "bar_counter/front"]
    r = CliRunner().invoke(app, [*args, "--format", "json"])
    assert r.exit_code == 0, r.output
    assert from_cli == [want]
    cli = json.loads(r.stdout)

    from_step = _capture(monkeypatch, scenario_task)
    step = ScenarioStep(
        name="wash", object="cup", motion="wash", hand="right", spot="bar_counter/front"
    )
    scenario = Scenario(kind="scenario", name="one", environment="kitchen", steps=[step])
    report = scenario_task.run_scenario(kitchen_kb, rm, scenario)
    assert from_step == [want]
    scenario_plan = plan_json(rm, report.steps[0].plan, 20.0)

    for other in (cli, scenario_plan):
        assert [k["label"] for k in other["keyframes"]] == [
            k["label"] for k in library["keyframes"]
        ]
        for a, b in zip(other["keyframes"], library["keyframes"], strict=True):
            np.testing.assert_allclose(a["base"]["xyz"], b["base"]["xyz"], atol=1e-9)
            np.testing.assert_allclose(list(a["joints"].values()), list(b["joints"].values()))
            assert a["t"] == pytest.approx(b["t"])
