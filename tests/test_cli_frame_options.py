"""--frames-select, --every and --first: one definition on every command that reads frames."""

from __future__ import annotations

import json

import pytest
import typer
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.cli.ranges import RANGES
from kbtool.sensors.bop import read_scene_gt
from kbtool.sensors.frame_selection import parse_selection

from .conftest import KITCHEN, SAMPLE
from .test_cli_evaluate import _results
from .test_cli_ranges import _int_bounds

runner = CliRunner()

#: Every command that reads an image set, a bag, a BOP dataset or a results folder.
READERS = ["evaluate", "learn-histogram", "plan", "recognize", "view"]
FRAME_OPTIONS = ("--frames-select", "--every", "--first")


def _params(command: str) -> dict[str, typer.core.TyperOption]:
    cmd = typer.main.get_command(app).commands[command]  # type: ignore[attr-defined]
    return {p.opts[0]: p for p in cmd.params if p.opts[0] in FRAME_OPTIONS}


def test_every_reader_has_the_same_three_options():
    reference = _params("recognize")
    assert set(reference) == set(FRAME_OPTIONS)
    for command in READERS:
        got = _params(command)
        assert set(got) == set(FRAME_OPTIONS), command
        for name, p in got.items():
            assert p.help == reference[name].help, (command, name)
            assert p.default == reference[name].default, (command, name)
        assert _int_bounds(got["--every"]) == RANGES["--every"]
        assert _int_bounds(got["--first"]) == RANGES["--first"]
    # commands that read no frames do not take them
    for command in ("validate", "render", "schema", "recognize-scan"):
        assert not _params(command), command


def _args(command: str, tmp_path) -> list[str]:
    return {
        "evaluate": ["evaluate", str(tmp_path / "r.json"), "-g", str(SAMPLE)],
        "learn-histogram": ["learn-histogram", "cup", "--pose-from", str(SAMPLE)],
        "plan": ["plan", "cup", "wash", "--with-vision", str(SAMPLE)],
        "recognize": ["recognize", str(SAMPLE)],
        "view": ["view", "--results", str(tmp_path)],
    }[command]


@pytest.mark.parametrize("command", READERS)
@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--frames-select", "5-2"], "backwards"),
        (["--frames-select", "a,b"], "image ids"),
        (["--first", "0"], "--first"),
        (["--every", "0"], "--every"),
    ],
)
def test_bad_selections_are_the_same_usage_error_everywhere(tmp_path, command, extra, message):
    r = runner.invoke(app, [*_args(command, tmp_path), *extra])
    assert r.exit_code == 2, (command, r.output)
    assert message in r.output and "internal error" not in r.output


@pytest.mark.parametrize(
    ("args", "needs"),
    [
        (["learn-histogram", "cup", "x.png", "--roi", "0,0,4,4"], "--pose-from"),
        (["plan", "cup", "wash"], "--with-vision"),
        (["plan", "--scenario", "s.yaml"], "--images"),
        (["view", "--export", "x.html"], "--results"),
    ],
)
def test_a_selection_without_its_input_is_a_usage_error(args, needs):
    r = runner.invoke(app, [*args, "--first", "2"])
    assert r.exit_code == 2, r.output
    assert needs in r.output


def test_learn_histogram_learns_from_the_selected_frames_only(kitchen_copy):
    r = runner.invoke(
        app,
        ["learn-histogram", "cup", "--kb", str(kitchen_copy), "--pose-from", str(SAMPLE)]
        + ["--frames-select", "1-6", "--every", "2", "--format", "json"],
    )
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["samples"] == 3  # images 1, 3 and 5
    lines = [x.split(" (")[0] for x in r.stderr.splitlines()]
    assert [x for x in lines if x.startswith("kbtool: reading frames")] == [
        f"kbtool: reading frames: {i}/3" for i in range(4)
    ]  # piped: one line per frame


def test_evaluate_scores_the_selected_frames_only(tmp_path):
    res = _results(tmp_path, 0.0)
    base = ["evaluate", str(res), "-g", str(SAMPLE), "--kb", str(KITCHEN)]
    base += ["--objects", "cup,tea_bottle", "--format", "json"]
    r = runner.invoke(app, [*base, "--frames-select", "0,4-9", "--first", "2"])
    assert r.exit_code == 0, r.output
    gt = read_scene_gt(SAMPLE / "scene_gt.json")
    expect = sum(g.instance in ("cup", "tea_bottle") for i in (0, 4) for g in gt[i])
    data = json.loads(r.stdout)
    assert data["overall"]["n_gt"] == expect
    assert {m["im_id"] for m in data["matches"]} == {0, 4}
    assert "kbtool: scoring the estimates: 1/1" in r.stderr  # piped: a line per phase
    r = runner.invoke(app, [*base, "--frames-select", "500"])
    assert r.exit_code == 2 and "no frame matches" in r.output


def _results_folder(tmp_path, ids):
    folder = tmp_path / "results"
    folder.mkdir()
    frames = [{"im_id": i, "objects": []} for i in ids]
    (folder / "results.json").write_text(json.dumps({"frames": frames}))
    return folder


def test_view_shows_the_selected_frames_and_reports_its_phases(tmp_path):
    folder = _results_folder(tmp_path, range(6))
    page = tmp_path / "page.html"
    r = runner.invoke(
        app,
        ["view", "--results", str(folder), "--export", str(page), "--format", "json"]
        + ["--frames-select", "1-5", "--every", "2"],
    )
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["frames"] == 3
    phases = [x.split(":")[1].strip() for x in r.stderr.splitlines() if x.startswith("kbtool: ")]
    assert phases == [
        "building the scene",
        "loading the knowledge",
        "drawing the environment",
        "drawing recognition results",
        "writing the page",
    ]  # piped: one line per phase, and none once the page is ready
    r = runner.invoke(
        app, ["view", "--results", str(folder), "--export", str(page), "--frames-select", "9"]
    )
    assert r.exit_code == 2 and "no frame of the results" in r.output


def test_plan_with_vision_recognises_in_the_selected_frames(kitchen_kb):
    from kbtool.tasks.plan import recognise_before_planning

    found = recognise_before_planning(kitchen_kb, "cup", SAMPLE, frames=parse_selection("2-3"))
    assert found["cup"].frame == 3  # the last selected frame decides


def test_scenario_steps_with_vision_get_the_selection(monkeypatch, kitchen_kb):
    import kbtool.tasks.scenario as scenario

    seen = []

    def fake_plan(kb, rm, request, **kw):
        seen.append(kw["frames"])
        raise scenario.KbError("stop here")

    monkeypatch.setattr(scenario, "plan", fake_plan)
    sc = scenario.read_scenario(next((KITCHEN / "scenarios").glob("*.yaml")))
    selection = parse_selection("0-2")
    report = scenario.run_scenario(kitchen_kb, None, sc, SAMPLE, frames=selection)  # type: ignore[arg-type]
    assert seen == [selection] and not report.ok
