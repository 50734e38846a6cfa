"""kbtool.cli.validate: exit codes, stdout/stderr and JSON, through typer's CliRunner."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from kbtool.cli.app import app

from .conftest import DATA, KITCHEN, REPO

runner = CliRunner()


def test_bundled_knowledge_exits_0():
    result = runner.invoke(app, ["validate", str(REPO / "knowledge")])
    assert result.exit_code == 0, result.output
    assert "ok: 0 errors" in result.stdout


def test_errors_exit_1_with_locations():
    result = runner.invoke(app, ["validate", str(DATA / "broken" / "missing_mesh")])
    assert result.exit_code == 1
    assert (
        "bottle.yaml:6:9: error: shape.file: mesh 'meshes/bottle.stl' does not exist"
        in result.stdout
    )
    assert "failed: 1 error" in result.stderr
    assert "Traceback" not in result.output


def test_json_format():
    result = runner.invoke(
        app, ["validate", str(DATA / "broken" / "parent_cycle"), "--format", "json"]
    )
    assert result.exit_code == 1
    data = json.loads(result.stdout)
    assert data["errors"] == 1 and data["exit_code"] == 1
    (d,) = data["diagnostics"]
    assert (d["code"], d["line"], d["column"]) == ("parent-cycle", 6, 24)


def test_warnings_pass_unless_strict():
    folder = str(DATA / "broken" / "handle_far")
    assert runner.invoke(app, ["validate", folder]).exit_code == 0
    assert runner.invoke(app, ["validate", folder, "--strict"]).exit_code == 1


def test_usage_errors_exit_2():
    result = runner.invoke(app, ["validate", "/nonexistent/kb"])
    assert result.exit_code == 2
    assert "does not exist" in result.stderr and "Traceback" not in result.output
    result = runner.invoke(app, ["validate", str(KITCHEN), "--format", "xml"])
    assert result.exit_code == 2


def test_allow_outside_flag(tmp_path):
    (tmp_path / "o.yaml").write_text(
        "kind: object\nname: o\nmobility: fixed\nshape: {type: mesh, file: /etc/hostname.stl}\n"
    )
    result = runner.invoke(app, ["validate", str(tmp_path)])
    assert result.exit_code == 1 and "absolute path" in result.stdout
    result = runner.invoke(app, ["validate", str(tmp_path), "--allow-outside"])
    assert result.exit_code == 1 and "does not exist" in result.stdout


def test_help():
    result = runner.invoke(app, ["validate", "--help"])
    assert result.exit_code == 0 and "--format" in result.stdout
