"""Parsing one number from text, finitely and with a length cap; pure Python (no numpy).

:func:`parse_number` and :func:`parse_int` parse CSV fields and command-line
arguments: ``nan``, ``inf``, ``1e999`` and a 5,000-digit integer are refused
with a located :class:`~kbtool.errors.KbError` instead of being accepted or
crashing.  They take ``path``, ``key``, ``line``, ``column`` (where the text was
read) and ``error`` (the :class:`~kbtool.errors.KbError` subclass raised).
This module imports no numpy, so that the command line can use it and stay light.
"""

from __future__ import annotations

import math
from typing import Any

from kbtool.errors import InputFileError, KbError

#: Characters allowed in one number's text by default.
MAX_NUMBER_CHARS = 64


def fail(
    error: type[KbError], problem: str, code: str, hint: str, where: dict[str, Any]
) -> KbError:
    """The ``error`` with its code, hint and location (used by :mod:`kbtool.io.finite` too)."""
    return error(problem, code=code, hint=hint, **where)


def _check_length(
    s: str, what: str, max_chars: int, error: type[KbError], where: dict[str, Any]
) -> None:
    if len(s) > max_chars:
        raise fail(
            error,
            f"{what} is {len(s)} characters long, over the {max_chars}-character cap",
            "too-long",
            "write the number plainly",
            where,
        )


def parse_number(
    text: str,
    *,
    what: str = "number",
    max_chars: int = MAX_NUMBER_CHARS,
    error: type[KbError] = InputFileError,
    **where: Any,
) -> float:
    """Parse one finite float from text (surrounding blanks ignored).

    Args:
        text: the text.
        what: what it is, for the message.
        max_chars: longer text is refused before parsing (``too-long``).
        error: the :class:`KbError` subclass to raise.
        **where: ``path``, ``key``, ``line``, ``column`` of the text.

    Raises:
        KbError: (``error``) too long, not a number (``not-a-number``) or
            NaN/infinite, ``1e999`` included (``not-finite``).
    """
    s = text.strip()
    _check_length(s, what, max_chars, error, where)
    try:
        value = float(s)
    except ValueError as e:
        raise fail(
            error, f"{what} '{s[:20]}' is not a number", "not-a-number", "write a number", where
        ) from e
    if not math.isfinite(value):
        raise fail(
            error,
            f"{what} '{s}' is not finite",
            "not-finite",
            "NaN and infinity are not allowed",
            where,
        )
    return value


def parse_int(
    text: str,
    *,
    what: str = "integer",
    max_chars: int = MAX_NUMBER_CHARS,
    error: type[KbError] = InputFileError,
    **where: Any,
) -> int:
    """Parse one integer from text (surrounding blanks ignored), length-capped.

    Args:
        text: the text.
        what: what it is, for the message.
        max_chars: longer text is refused before parsing (``too-long``).
        error: the :class:`KbError` subclass to raise.
        **where: ``path``, ``key``, ``line``, ``column`` of the text.

    Raises:
        KbError: (``error``) too long (``too-long``) or not an integer (``not-a-number``).
    """
    s = text.strip()
    _check_length(s, what, max_chars, error, where)
    try:
        return int(s)
    except ValueError as e:
        raise fail(
            error, f"{what} '{s[:20]}' is not an integer", "not-a-number", "write an integer", where
        ) from e


__all__ = ["MAX_NUMBER_CHARS", "fail", "parse_int", "parse_number"]
