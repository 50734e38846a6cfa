"""kbtool.cli.app and kbtool.cli.output: the command itself and error mapping."""

from __future__ import annotations

import subprocess
import sys

import typer
from typer.testing import CliRunner

from kbtool import __version__
from kbtool.cli.app import app
from kbtool.cli.output import INTERNAL_ERROR, handle_errors
from kbtool.errors import MissingExtraError

runner = CliRunner()


def test_version_and_help():
    assert runner.invoke(app, ["--version"]).stdout.strip() == f"kbtool {__version__}"
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0 and "validate" in result.stdout


def test_error_mapping():
    probe = typer.Typer()

    @probe.command()
    @handle_errors
    def fail(kind: str) -> None:
        if kind == "kb":
            raise MissingExtraError("example-robot-data is not installed", hint="pip install x")
        raise RuntimeError("boom")

    r = runner.invoke(probe, ["kb"])
    assert r.exit_code == 3
    assert r.stderr.strip() == (
        "kbtool: error: example-robot-data is not installed; hint: pip install x"
    )
    r = runner.invoke(probe, ["other"])
    assert r.exit_code == INTERNAL_ERROR and "internal error: RuntimeError: boom" in r.stderr
    assert "Traceback" not in r.output


def test_help_does_not_import_heavy_modules():
    code = (
        "import sys; from kbtool.cli.app import app; "
        "bad = [m for m in ('cv2', 'pinocchio', 'trimesh') if m in sys.modules]; print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
