"""kbtool.cli.ranges: every numeric option of every command is bounded, by the one table."""

from __future__ import annotations

import math

import pytest
import typer
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.cli.ranges import RANGES, bounds, float_range
from kbtool.errors import UsageError
from kbtool.io.seed import MAX_SEED, check_seed

from .conftest import SAMPLE

runner = CliRunner()


def _kind(p):
    """int or float for a numeric option (from its click type: any typer version), else None."""
    import click

    annotation = getattr(getattr(p, "type_descriptor", None), "annotation", None)
    if annotation is not None:  # typer >= 0.2x keeps the annotation
        return annotation if annotation in (int, float) else None
    t = getattr(p, "type", None)  # older typer: a click parameter type
    if isinstance(t, click.types.IntParamType):  # IntRange too
        return int
    if isinstance(t, click.types.FloatParamType):
        return float
    return None


def _numeric_options():
    group = typer.main.get_command(app)
    for name, command in sorted(group.commands.items()):
        for p in command.params:
            kind = _kind(p)
            if kind in (int, float) and not getattr(p, "count", False):
                yield name, p, kind


NUMERIC = list(_numeric_options())


def _int_bounds(p):
    """An int option's (min, max): on the option (typer >= 0.17) or its click IntRange type."""
    if hasattr(p, "min"):
        return (p.min, p.max)
    return (getattr(p.type, "min", None), getattr(p.type, "max", None))


def test_every_numeric_cli_option_is_bounded_by_the_ranges_table():
    assert len(NUMERIC) >= 29  # every command's int and float options
    for command, p, kind in NUMERIC:
        option = p.opts[0]
        assert option in RANGES, f"{command} {option} has no range in kbtool.cli.ranges"
        if kind is float:  # finite, then in range, in one callback
            got = getattr(p.callback, "bounds", None)
            assert got == RANGES[option], f"{command} {option} does not use bounds()"
        else:
            assert _int_bounds(p) == RANGES[option], f"{command} {option} does not use bounds()"
    used = {p.opts[0] for _, p, _ in NUMERIC}
    assert used == set(RANGES), f"ranges for no option: {set(RANGES) - used}"


def test_every_range_is_sane_and_holds_its_default():
    for command, p, _ in NUMERIC:
        lo, hi = RANGES[p.opts[0]]
        assert math.isfinite(lo) and math.isfinite(hi) and lo < hi
        if p.default is not None:
            assert lo <= p.default <= hi, f"{command} {p.opts[0]} default {p.default}"
    assert bounds("--scale")["callback"].bounds == RANGES["--scale"]
    assert "callback" not in bounds("--seed")
    with pytest.raises(typer.BadParameter, match="finite"):
        float_range(0.0, 1.0)(float("nan"))


def _args(command: str) -> list[str]:
    """Enough arguments for the command to reach option parsing."""
    return {
        "evaluate": ["evaluate", "results.json", "set"],
        "learn-histogram": ["learn-histogram", "cup", "--pose-from", "set"],
        "recognize-scan": ["recognize-scan", "scan.ply", "--model", "m.ply"],
        "recognize": ["recognize", "set"],
        "render": ["render", "--out", "out"],
        "plan": ["plan", "tea_bottle", "pour"],
        "view": ["view"],
        "simulate": ["simulate", "plan_dir"],
    }[command]


@pytest.mark.parametrize("which", ["above", "below", "huge"])
def test_out_of_range_numeric_options_are_usage_errors(tmp_path, which):
    for command, p, kind in NUMERIC:
        lo, hi = RANGES[p.opts[0]]
        value = {"above": hi * 2 + 1, "below": lo - abs(lo) - 1, "huge": 1e308}[which]
        text = f"{value:.17g}" if kind is float else str(int(value))
        r = runner.invoke(app, [*_args(command), p.opts[0], text])
        assert r.exit_code == 2, (command, p.opts[0], text, r.output)
        assert "internal error" not in r.output


def test_recognize_scan_absurd_scale_is_a_usage_error_not_nan():
    for opt in ("--scale", "--model-scale"):
        r = runner.invoke(app, ["recognize-scan", "s.ply", "--model", "m.ply", opt, "1e308"])
        assert r.exit_code == 2 and "cannot convert" not in r.output


@pytest.mark.parametrize(
    ("option", "text"),
    [
        ("--camera-prior-offset", "1e300,0,0,0,0,0"),
        ("--camera-prior-offset", "nan,0,0,0,0,0"),
        ("--camera-prior-offset", "0,0,0,0,0,1e4"),
        ("--sigma", "shape=1e300"),
    ],
)
def test_absurd_numbers_in_list_options_are_usage_errors(option, text):
    r = runner.invoke(app, ["recognize", str(SAMPLE), "--self-localize", option, text])
    assert r.exit_code == 2, r.output


@pytest.mark.parametrize(
    ("option", "text"),
    [("--light-dir", "1e300,0,1"), ("--light-color", "1e9,1,1"), ("--pose", "cup=1e300,0,0")],
)
def test_absurd_numbers_in_render_list_options_are_usage_errors(tmp_path, option, text):
    r = runner.invoke(app, ["render", "--out", str(tmp_path / "o"), option, text])
    assert r.exit_code == 2, r.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("seed", ["-1", str(2**32), str(2**64), "-9999999999999999999999"])
@pytest.mark.parametrize("command", ["recognize", "render", "recognize-scan", "simulate"])
def test_seed_out_of_range_is_refused_by_every_seeded_command(command, seed):
    r = runner.invoke(app, [*_args(command), "--seed", seed])
    assert r.exit_code == 2, r.output
    assert "internal error" not in r.output


def test_seed_is_checked_whole_in_the_library_too():
    from kbtool.tasks.plan_request import PlanRequest
    from kbtool.tasks.recognize_scan import ScanRequest
    from kbtool.tasks.render_set import RenderOptions
    from kbtool.vision.recognition_types import RecognitionOptions

    assert check_seed(0) == 0 and check_seed(MAX_SEED) == MAX_SEED
    for bad in (-1, MAX_SEED + 1, 2**64, 1.5, True, "3"):
        with pytest.raises(UsageError) as e:
            check_seed(bad)
        assert e.value.code == "bad-seed"
    for make in (
        lambda s: RecognitionOptions(seed=s),
        lambda s: RenderOptions(seed=s),
        lambda s: ScanRequest("s.ply", "m.ply", seed=s),
        lambda s: PlanRequest(instance="cup", motion="pour", seed=s),
    ):
        make(2**32 - 1)
        for bad in (-1, 2**32):
            with pytest.raises(UsageError):
                make(bad)


def test_the_user_docs_list_every_range():
    from pathlib import Path

    page = (
        Path(__file__).parents[1] / "docs" / "howto" / "numbers-seeds-and-outputs.md"
    ).read_text()
    for option in RANGES:
        assert f"`{option}`" in page, option
