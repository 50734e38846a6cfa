"""kbtool simulate's command line: usage errors, exit codes, the summary."""

from __future__ import annotations

from typer.testing import CliRunner

from kbtool.cli.app import app

from .conftest import KITCHEN, ROBOTS

runner = CliRunner()


def test_vision_without_a_scenario_is_a_usage_error(tmp_path):
    (tmp_path / "plan.json").write_text("{}")
    r = runner.invoke(
        app,
        [
            "simulate",
            str(tmp_path),
            "--with-vision",
            "--robot",
            str(ROBOTS / "kbhumanoid.yaml"),
            "--kb",
            str(KITCHEN),
        ],
    )
    assert r.exit_code == 2 and "needs --scenario" in r.output


def test_a_folder_without_plans_is_refused(tmp_path):
    r = runner.invoke(
        app,
        [
            "simulate",
            str(tmp_path),
            "--robot",
            str(ROBOTS / "kbhumanoid.yaml"),
            "--kb",
            str(KITCHEN),
        ],
    )
    assert r.exit_code != 0 and "plan.json" in r.output and "Traceback" not in r.output


def test_help_names_the_measures():
    r = runner.invoke(app, ["simulate", "--help"])
    assert r.exit_code == 0 and "upright" in r.output and "--with-vision" in r.output
