"""The CLI's option defaults are the library's: a command and the call it makes agree."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from kbtool.cli.evaluate import evaluate_command
from kbtool.cli.learn_histogram import DEFAULT_CONDITION as CLI_CONDITION
from kbtool.cli.plan import plan_command
from kbtool.cli.recognize import recognize_command
from kbtool.cli.render import render_command
from kbtool.evaluation.evaluate import Thresholds
from kbtool.planning.ik import IkSettings
from kbtool.scene.shading import Lighting, Sensor, Texture
from kbtool.tasks.learn_histogram import DEFAULT_CONDITION
from kbtool.tasks.plan import plan
from kbtool.tasks.plan_request import DEFAULT_COM_MARGIN, PlanRequest
from kbtool.tasks.render_set import RenderOptions
from kbtool.vision.recognition import RecognitionOptions


def _cli_defaults(command) -> dict[str, object]:
    return {n: p.default for n, p in inspect.signature(command).parameters.items()}


def _defaults(cls) -> dict[str, object]:
    if hasattr(cls, "model_fields"):  # a pydantic model
        return {n: f.default for n, f in cls.model_fields.items() if not f.is_required()}
    out = {}
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            out[f.name] = f.default
    return out


def test_plan_defaults():
    cli = _cli_defaults(plan_command)
    assert DEFAULT_COM_MARGIN == IkSettings().com_margin
    assert cli["com_margin"] == _defaults(PlanRequest)["com_margin"] == DEFAULT_COM_MARGIN
    assert cli["rate"] == inspect.signature(plan).parameters["rate"].default
    assert cli["pictures"] == inspect.signature(plan).parameters["pictures"].default
    assert cli["update"] == _defaults(PlanRequest)["update"]


def test_render_defaults():
    cli, opts = _cli_defaults(render_command), _defaults(RenderOptions)
    for name in (
        "layout",
        "frames",
        "seed",
        "randomize",
        "distractors",
        "histogram_colors",
        "image_format",
    ):
        assert cli[name] == opts[name], name
    light, sensor = Lighting(), Sensor()
    assert tuple(float(v) for v in cli["light_dir"].split(",")) == light.direction
    assert tuple(float(v) for v in cli["light_color"].split(",")) == light.color
    assert (cli["light_intensity"], cli["ambient"], cli["shadows"]) == (
        light.intensity,
        light.ambient,
        light.shadows,
    )
    assert (cli["noise"], cli["blur"], cli["brightness"], cli["depth_noise"]) == (
        sensor.noise,
        sensor.blur,
        sensor.brightness,
        sensor.depth_noise,
    )
    assert cli["texture"] == Texture().amplitude


def test_recognize_and_evaluate_and_learn_defaults():
    cli, opts = _cli_defaults(recognize_command), _defaults(RecognitionOptions)
    for name in ("init", "seed", "particles", "iterations", "spot"):
        assert cli[name] == opts[name], name
    cli, th = _cli_defaults(evaluate_command), Thresholds()
    assert (cli["te"], cli["re"], cli["add_threshold"]) == (th.te, th.re_deg, th.add)
    assert CLI_CONDITION == DEFAULT_CONDITION


@pytest.mark.parametrize(
    ("make", "key"),
    [
        (lambda: RecognitionOptions(init="prio"), "init"),  # type: ignore[arg-type]
        (lambda: RenderOptions(layout="holo"), "layout"),  # type: ignore[arg-type]
        (lambda: RenderOptions(image_format="gif"), "image_format"),  # type: ignore[arg-type]
        (lambda: PlanRequest(instance="cup", motion="wash", hand="middle"), "hand"),  # type: ignore[arg-type]
    ],
)
def test_a_typo_in_a_choice_is_a_usage_error(make, key):
    from kbtool.errors import UsageError

    with pytest.raises(UsageError) as e:
        make()
    assert e.value.key == key


def test_localising_without_objects_recognises_none_in_the_library_as_in_the_cli(kitchen_kb):
    from kbtool.vision.recognition import Recognizer

    rec = Recognizer(kitchen_kb, RecognitionOptions(localize=["kitchen_counter"]))
    assert rec.targets == [] and list(rec.models) == ["kitchen_counter"]
    assert "cup" in Recognizer(kitchen_kb, RecognitionOptions()).targets
