"""Error rendering of the CLI (kbtool/cli/output.py): stdout stays strict JSON."""

from __future__ import annotations

import json

import pytest
import typer

from kbtool.cli.output import Format, handle_errors
from kbtool.errors import KbError


def _raise(err: Exception):
    @handle_errors
    def command(fmt: Format = Format.json) -> None:
        raise err

    return command


def test_error_json_with_non_finite_expected_is_strict_json(
    capsys: pytest.CaptureFixture[str],
) -> None:
    err = KbError("bad value", key="fx", expected=float("nan"), hint="give a number")
    with pytest.raises(typer.Exit) as exc:
        _raise(err)(fmt=Format.json)
    assert exc.value.exit_code == err.exit_code
    out = capsys.readouterr().out
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"bare {c} in {out}"))
    assert data["ok"] is False
    assert data["error"]["expected"] == "nan"


def test_internal_error_json_names_the_exception(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(typer.Exit) as exc:
        _raise(ZeroDivisionError("boom"))(fmt=Format.json)
    assert exc.value.exit_code == 70
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["error"]["code"] == "internal"
    assert "ZeroDivisionError: boom" in data["error"]["problem"]
    assert "internal error" in captured.err
