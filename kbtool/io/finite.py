"""Finite-number checks: NaN and infinity never enter kbtool silently, nor leave it.

Readers call :func:`finite_array` / :func:`finite_float` on every float they
read.  :func:`parse_number` and :func:`parse_int` (one number from text, with a
length cap) live in :mod:`kbtool.io.number_text` and are re-exported here.

Every function takes the same keyword arguments saying where the value was
read: ``path``, ``key``, ``line``, ``column`` (all optional) and ``error``, the
:class:`~kbtool.errors.KbError` subclass raised (default
:class:`~kbtool.errors.InputFileError`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KbError
from kbtool.io.number_text import MAX_NUMBER_CHARS, fail, parse_int, parse_number


def finite_array(
    values: Any,
    *,
    what: str = "value",
    shape: tuple[int, ...] | None = None,
    size: int | None = None,
    hint: str | None = None,
    error: type[KbError] = InputFileError,
    **where: Any,
) -> np.ndarray:
    """``values`` as a float64 array, refused unless every entry is a finite number.

    Args:
        values: numbers, nested lists or an array.
        what: what they are, for the message ("camera matrix").
        shape: the required shape, if any.
        size: the required number of entries (any shape), if any.
        hint: how to fix the file, added to each refusal's own hint.
        error: the :class:`KbError` subclass to raise.
        **where: ``path``, ``key``, ``line``, ``column`` (and ``expected``, which
            otherwise says what the check wanted) of the values.

    Returns:
        A new float64 array (of ``shape``, when given).

    Raises:
        KbError: (``error``) not numbers (``not-a-number``), wrong shape
            (``bad-shape``) or NaN/infinite (``not-finite``).
    """

    def refuse(problem: str, code: str, own_hint: str, expected: str) -> KbError:
        full_hint = f"{own_hint}; {hint}" if hint else own_hint
        return fail(error, problem, code, full_hint, {"expected": expected, **where})

    try:
        arr = np.array(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise refuse(
            f"{what} must be numbers", "not-a-number", "write plain numbers", "numbers"
        ) from e
    if shape is not None and arr.shape != shape:
        raise refuse(
            f"{what} has shape {arr.shape}, expected {shape}",
            "bad-shape",
            f"give {math.prod(shape)} numbers",
            f"shape {shape}",
        )
    if size is not None and arr.size != size:
        raise refuse(
            f"{what} has {arr.size} values, expected {size}",
            "bad-shape",
            f"give {size} numbers",
            f"{size} numbers",
        )
    finite = np.isfinite(arr)
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        raise refuse(
            f"{what} is not finite ({float(arr.ravel()[bad])!r} at index {bad})",
            "not-finite",
            "NaN and infinity are not allowed",
            "finite numbers",
        )
    return arr


def finite_float(
    value: Any, *, what: str = "value", error: type[KbError] = InputFileError, **where: Any
) -> float:
    """One finite float (bools and strings are refused; ints are converted).

    Args:
        value: the number.
        what: what it is, for the message.
        error: the :class:`KbError` subclass to raise.
        **where: ``path``, ``key``, ``line``, ``column`` of the value.

    Raises:
        KbError: (``error``) not a number (``not-a-number``) or not finite (``not-finite``).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise fail(
            error,
            f"{what} must be a number, not {type(value).__name__}",
            "not-a-number",
            "write a plain number",
            where,
        )
    try:
        out = float(value)
    except OverflowError as e:
        raise fail(error, f"{what} is too large", "not-finite", "", where) from e
    if not math.isfinite(out):
        raise fail(
            error,
            f"{what} is not finite ({out!r})",
            "not-finite",
            "NaN and infinity are not allowed",
            where,
        )
    return out


__all__ = ["MAX_NUMBER_CHARS", "finite_array", "finite_float", "parse_int", "parse_number"]
