"""kbtool plan through CliRunner."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from kbtool.cli.app import app

runner = CliRunner()


def test_plan_pour_writes_json_and_csv(tmp_path):
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "manipulate[4]" in r.stdout
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["hand"] == "left" and len(data["keyframes"]) == 11
    assert (tmp_path / "trajectory.csv").read_text().startswith("time,base_x")


def test_unreachable_exits_1_with_the_reason():
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--spot", "home"])
    assert r.exit_code == 1
    assert "key posture reach:pregrasp of 'pour' cannot be reached" in r.stderr


def test_json_format():
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--format", "json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["spot"] == "bar_counter/front"
