"""kbtool view through CliRunner: export, JSON output and located errors."""

from __future__ import annotations

import json
import shutil

from typer.testing import CliRunner

from kbtool.cli.app import app

runner = CliRunner()


def test_export_plan_page(cup_wash_plan, tmp_path):
    page = tmp_path / "plan.html"
    r = runner.invoke(
        app, ["view", "knowledge/kitchen", "--plan", str(cup_wash_plan), "--export", str(page)]
    )
    assert r.exit_code == 0, r.output
    assert "trajectory samples" in r.stdout and page.stat().st_size > 100_000
    assert "viser" not in r.stdout.lower()  # viser's own banner does not reach the user


def test_json_format(tmp_path):
    page = tmp_path / "p.html"
    r = runner.invoke(app, ["view", "--export", str(page), "--format", "json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert data["exported"] == str(page) and data["samples"] == 0


def test_a_broken_plan_is_a_located_error(cup_wash_plan, tmp_path):
    bad = tmp_path / "plan"
    shutil.copytree(cup_wash_plan, bad)
    lines = (bad / "trajectory.csv").read_text().splitlines()
    lines[6] = lines[6].replace(",", ",abc,", 1).rsplit(",", 1)[0]
    (bad / "trajectory.csv").write_text("\n".join(lines) + "\n")
    r = runner.invoke(app, ["view", "--plan", str(bad), "--export", str(tmp_path / "x.html")])
    assert r.exit_code == 1
    assert "trajectory.csv:7:" in r.stderr and "'abc' is not a finite number" in r.stderr
    assert "Traceback" not in r.output and not (tmp_path / "x.html").exists()


def test_missing_folder_and_bad_port(tmp_path):
    r = runner.invoke(app, ["view", "--results", str(tmp_path)])
    assert r.exit_code == 1 and "results.json" in r.stderr
    r = runner.invoke(app, ["view", "--port", "99999"])
    assert r.exit_code == 2


def test_cli_defaults_are_the_requests():
    import inspect

    from kbtool.cli.view import view_command
    from kbtool.tasks.view import ViewRequest

    cli = {n: p.default for n, p in inspect.signature(view_command).parameters.items()}
    req = ViewRequest()
    assert (cli["kb_path"], cli["host"], cli["port"]) == (req.kb, req.host, req.port)
    assert cli["plan"] is req.plan is None and cli["export"] is req.export is None
