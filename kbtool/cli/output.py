"""Rendering results for people (text) or scripts (JSON), and mapping errors to exit codes."""

from __future__ import annotations

import functools
import json
import math
import os
from collections.abc import Callable
from enum import StrEnum
from pathlib import Path
from typing import Any, TypeVar

import typer

from kbtool.errors import KbError
from kbtool.io.json_file import dumps_json

F = TypeVar("F", bound=Callable[..., Any])

#: Exit code of an unexpected failure (a bug in kbtool, not bad input).
INTERNAL_ERROR = 70


class Format(StrEnum):
    """Output format of a command."""

    text = "text"
    json = "json"


def echo_json(data: Any) -> None:
    """Print ``data`` as indented JSON on stdout (never a bare NaN: that is a WriteError)."""
    typer.echo(dumps_json(data, indent=2, default=str), nl=False)


def _json_requested(kwargs: dict[str, Any]) -> bool:
    return kwargs.get("fmt") == Format.json


def _json_safe(value: Any) -> Any:
    """``value`` made strictly JSON-safe, for the error path, which must never raise.

    Non-finite floats become strings (``"nan"``, ``"inf"``); other non-JSON
    leaves become their ``str``.
    """
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if value is None or isinstance(value, str | int | float | bool):
        return value
    return str(value)


def _echo_error_json(error: dict[str, Any], exit_code: int) -> None:
    """Print an error as strict JSON on stdout (no bare NaN, whatever the error holds)."""
    payload = _json_safe({"ok": False, "exit_code": exit_code, "error": error})
    typer.echo(json.dumps(payload, indent=2, allow_nan=False))


def error_line(err: KbError) -> str:
    """The one-line stderr message of an error."""
    return f"kbtool: error: {err.format()}"


def handle_errors(fn: F) -> F:
    """Run a command, turning :class:`KbError` into a stderr message and its exit code.

    Any other exception is a bug: it is reported in one line with exit code 70;
    set ``KBTOOL_DEBUG=1`` to see the traceback.  With ``--format json`` the
    error is also printed on stdout as JSON (``{"ok": false, "error": {...}}``),
    so stdout is always valid JSON.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except typer.Exit:
            raise
        except KbError as e:
            if _json_requested(kwargs):
                _echo_error_json(e.to_dict(), e.exit_code)
            typer.echo(error_line(e), err=True)
            raise typer.Exit(e.exit_code) from None
        except BrokenPipeError:  # the reader went away (e.g. `| head`): nothing to report
            raise typer.Exit(0) from None
        except KeyboardInterrupt:
            typer.echo("kbtool: interrupted", err=True)
            raise typer.Exit(130) from None
        except Exception as e:
            if os.environ.get("KBTOOL_DEBUG"):
                raise
            if _json_requested(kwargs):
                _echo_error_json(
                    {
                        "error": "internal",
                        "code": "internal",
                        "problem": f"{type(e).__name__}: {e}",
                    },
                    INTERNAL_ERROR,
                )
            typer.echo(
                f"kbtool: internal error: {type(e).__name__}: {e}; "
                "rerun with KBTOOL_DEBUG=1 for the traceback and report it",
                err=True,
            )
            raise typer.Exit(INTERNAL_ERROR) from None

    return wrapper  # type: ignore[return-value]


def shown_path(path: Path) -> str:
    """A path relative to the working directory when it lies below it."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)
