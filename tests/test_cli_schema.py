"""kbtool.cli.schema: writing and checking the JSON Schemas."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app

from .conftest import REPO

runner = CliRunner()


@pytest.mark.pinned  # another pydantic writes the same schema with other details
def test_check_passes_on_committed_schemas():
    result = runner.invoke(app, ["schema", "--check", "--out", str(REPO / "schemas")])
    assert result.exit_code == 0, result.output


def test_write_then_check(tmp_path):
    result = runner.invoke(app, ["schema", "--check", "--out", str(tmp_path)])
    assert result.exit_code == 1 and "stale" in result.stderr
    result = runner.invoke(app, ["schema", "--out", str(tmp_path)])
    assert result.exit_code == 0
    assert (tmp_path / "object.schema.json").is_file()
    assert runner.invoke(app, ["schema", "--check", "--out", str(tmp_path)]).exit_code == 0
