"""JSON in and out, safely: bounded size, depth and numbers on reading, never NaN on writing.

:func:`read_json` refuses, each with a located :class:`~kbtool.errors.InputFileError`:
a file over the size cap (before reading it), bytes that are not UTF-8 (line
and column of the bad byte), syntax errors (line and column), ``NaN`` /
``Infinity`` / ``1e999``, numbers longer than the cap (a 5,000-digit integer)
and nesting deeper than the cap.  :func:`dumps_json` writes with
``allow_nan=False``: a NaN that reaches an output is an error, never a bare
``NaN`` in a file other tools cannot parse.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from kbtool.errors import InputFileError, WriteError
from kbtool.io.bounded_read import read_text_bounded
from kbtool.io.limits import DEFAULT_LIMITS, Limits


class _Refused(ValueError):
    """A value json.loads met that kbtool refuses (raised from the parse hooks)."""

    def __init__(self, problem: str, code: str) -> None:
        super().__init__(problem)
        self.problem = problem
        self.code = code


def _hooks(limits: Limits) -> dict[str, Callable[[str], Any]]:
    cap = limits.max_number_chars

    def number(text: str) -> float:
        if len(text) > cap:
            raise _Refused(f"a number of {len(text)} characters (cap {cap})", "too-long")
        value = float(text)
        if not math.isfinite(value):
            raise _Refused(f"number {text[:20]} overflows to infinity", "not-finite")
        return value

    def integer(text: str) -> int:
        if len(text) > cap:
            raise _Refused(f"an integer of {len(text)} digits (cap {cap})", "too-long")
        return int(text)

    def constant(text: str) -> Any:
        raise _Refused(f"{text} is not allowed (not standard JSON)", "not-finite")

    return {"parse_float": number, "parse_int": integer, "parse_constant": constant}


def _depth(data: Any, cap: int) -> int:
    """The nesting depth of parsed JSON, stopping as soon as it passes ``cap``."""
    deepest = 0
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict):
            children: Any = node.values()
        elif isinstance(node, list):
            children = node
        else:
            continue
        deepest = max(deepest, d)
        if deepest > cap:
            return deepest
        stack.extend((c, d + 1) for c in children if isinstance(c, (dict, list)))
    return deepest


def loads_json(text: str, path: Path | None = None, limits: Limits = DEFAULT_LIMITS) -> Any:
    """Parse JSON text with kbtool's number and depth rules (see the module docstring).

    Raises:
        InputFileError: syntax (``json-syntax``), refused numbers (``not-finite``,
            ``too-long``) or nesting over ``limits.max_json_depth`` (``too-deep``).
    """
    depth_error = InputFileError(
        f"JSON nested deeper than {limits.max_json_depth} levels",
        path=path,
        code="too-deep",
        expected=f"<= {limits.max_json_depth} levels",
        hint="is it the right file? its arrays and objects nest too deeply",
    )
    try:
        data = json.loads(text, **_hooks(limits))  # type: ignore[arg-type]
    except json.JSONDecodeError as e:
        raise InputFileError(
            f"invalid JSON: {e.msg}",
            path=path,
            line=e.lineno,
            column=e.colno,
            code="json-syntax",
            hint="the file may be truncated or not JSON",
        ) from e
    except _Refused as e:
        raise InputFileError(
            f"invalid JSON: {e.problem}", path=path, code=e.code, hint="write finite, plain numbers"
        ) from e
    except RecursionError as e:
        raise depth_error from e
    if _depth(data, limits.max_json_depth) > limits.max_json_depth:
        raise depth_error
    return data


def read_json(path: Path, limits: Limits = DEFAULT_LIMITS, *, what: str = "JSON file") -> Any:
    """Read and parse a JSON file within the caps of ``limits``.

    Raises:
        InputFileError: missing, not a regular file, not UTF-8, not JSON,
            refused numbers or too deep (all located, each with a code).
        FileTooLargeError: over ``limits.max_json_bytes`` (nothing is read).
    """
    text = read_text_bounded(Path(path), limits.max_json_bytes, what=what)
    return loads_json(text, Path(path), limits)


def dumps_json(
    data: Any,
    *,
    indent: int | None = 1,
    default: Callable[[Any], Any] | None = None,
    path: Path | None = None,
) -> str:
    """JSON text of ``data`` with ``allow_nan=False``, ending in a newline.

    Raises:
        WriteError: ``data`` holds NaN or infinity (``not-finite``), or cannot
            be written as JSON (``not-json``); nothing is written.
    """
    try:
        return json.dumps(data, indent=indent, allow_nan=False, default=default) + "\n"
    except ValueError as e:
        raise WriteError(
            f"refusing to write a non-finite number: {e}",
            path=path,
            code="not-finite",
            hint="this is a bug in kbtool: a NaN or infinity reached an output; please report it",
        ) from e
    except TypeError as e:
        raise WriteError(f"cannot write as JSON: {e}", path=path, code="not-json") from e


__all__ = ["dumps_json", "loads_json", "read_json"]
