"""Parsing numbers, names and lists on the command line: finite, bounded, located.

Every option that carries numbers in text (``--roi 1,2,3,4``, ``--sigma
shape=0.005``, ``--light-dir``, ``--pose``) is parsed here through
:func:`kbtool.io.number_text.parse_number`, so ``nan``, ``inf``, ``1e999`` and a
5,000-digit number are a :class:`~kbtool.errors.UsageError` naming the option
(exit 2), never accepted and never a traceback.  :func:`finite_option` is the
typer callback for plain float options (click accepts ``nan`` for them).
"""

from __future__ import annotations

import math
import re

import typer

from kbtool.errors import UsageError
from kbtool.io.number_text import parse_number

#: A condition or other file-name-forming name: the knowledge's Name rule.
NAME_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]{0,63}$")

CUES = ("shape", "color", "edges")

#: The largest ``--sigma`` (a cue's scale: [m] for shape, [px] for edges).
MAX_SIGMA = 1000.0


#: The largest magnitude of a number in a list option unless it says otherwise
#: (1000 km as a position [m], far beyond any room).
MAX_MAGNITUDE = 1e6


def parse_floats(text: str, n: int, option: str, limit: float = MAX_MAGNITUDE) -> tuple[float, ...]:
    """``"1,2,3"`` -> (1.0, 2.0, 3.0), every value finite and within ``±limit``.

    Raises:
        UsageError: not ``n`` comma-separated finite numbers (key ``option``),
            or one of them beyond ``±limit``.
    """
    parts = text.split(",")
    if len(parts) != n:
        raise UsageError(
            f"{option} takes {n} comma-separated numbers, got '{text[:80]}'",
            key=option,
            code="bad-option",
            hint=f"e.g. {option} " + ",".join(["1"] * n),
        )
    values = tuple(
        parse_number(p, what=f"{option} value", key=option, error=UsageError) for p in parts
    )
    if any(abs(v) > limit for v in values):
        raise UsageError(
            f"{option} values must lie within ±{limit:g}, got '{text[:80]}'",
            key=option,
            code="out-of-range",
            expected=f"|value| <= {limit:g}",
        )
    return values


def parse_vec3(text: str, option: str, limit: float = MAX_MAGNITUDE) -> tuple[float, float, float]:
    """``"1,2,3"`` -> (1.0, 2.0, 3.0), every value finite and within ``±limit``.

    Raises:
        UsageError: not three comma-separated finite numbers (key ``option``).
    """
    x, y, z = parse_floats(text, 3, option, limit)
    return x, y, z


def parse_roi(text: str) -> tuple[int, int, int, int]:
    """``"x,y,w,h"`` -> four integers: x, y >= 0 and w, h > 0 [px].

    Raises:
        UsageError: not four finite whole numbers of that kind.
    """
    values = parse_floats(text, 4, "--roi")
    x, y, w, h = values
    if any(v != int(v) for v in values) or x < 0 or y < 0 or w <= 0 or h <= 0:
        raise UsageError(
            f"--roi takes x,y,w,h in whole pixels (x, y >= 0; w, h > 0), got '{text[:80]}'",
            key="--roi",
            code="bad-option",
            hint="e.g. --roi 100,80,40,60",
        )
    return int(x), int(y), int(w), int(h)


def parse_bins(text: str) -> tuple[int, int, int]:
    """``"16,4,1"`` -> (16, 4, 1), each a whole number in 1..256.

    Raises:
        UsageError: otherwise.
    """
    values = parse_floats(text, 3, "--bins")
    if any(v < 1 or v > 256 or v != int(v) for v in values):
        raise UsageError(
            f"--bins takes three whole numbers in 1..256, got '{text[:80]}'",
            key="--bins",
            code="bad-option",
        )
    h, s, v = (int(x) for x in values)
    return h, s, v


def parse_pose(text: str) -> tuple[str, list[float]]:
    """``NAME=x,y,z[,yaw]`` -> (NAME, [x, y, z, yaw]) [m], [rad].

    Raises:
        UsageError: no ``=``, not 3 or 4 finite numbers.
    """
    name, sep, rest = text.partition("=")
    count = len(rest.split(","))
    if not sep or count not in (3, 4):
        raise UsageError(
            f"--pose takes NAME=x,y,z[,yaw], got '{text[:80]}'", key="--pose", code="bad-option"
        )
    values = list(parse_floats(rest, count, "--pose"))
    return name, values + [0.0] * (4 - len(values))


def parse_sigmas(items: list[str] | None) -> dict[str, float]:
    """``["shape=0.005"]`` -> {"shape": 0.005}; each value finite and positive.

    Raises:
        UsageError: not CUE=VALUE, an unknown cue, or a value that is not a
            positive finite number.
    """
    out = {}
    for item in items or []:
        cue, sep, value = item.partition("=")
        if not sep or cue not in CUES:
            raise UsageError(
                f"--sigma takes CUE=VALUE with a positive value, got '{item[:80]}'",
                key="--sigma",
                code="bad-option",
                hint=f"cues: {', '.join(CUES)}",
            )
        v = parse_number(value, what=f"--sigma {cue}", key="--sigma", error=UsageError)
        if not 0 < v <= MAX_SIGMA:
            raise UsageError(
                f"--sigma {cue} must be positive and at most {MAX_SIGMA:g}, got {v:g}",
                key="--sigma",
                code="bad-option",
            )
        out[cue] = v
    return out


def check_name(text: str, option: str) -> str:
    """``text`` if it is a plain name (it becomes part of a file name).

    Raises:
        UsageError: empty, over 64 characters, or with characters other than
            letters, digits, ``_`` and ``-`` (``/``, ``..``, spaces, NUL ...).
    """
    if not NAME_PATTERN.match(text):
        raise UsageError(
            f"{option} '{text[:40]}' is not a plain name",
            key=option,
            code="bad-name",
            hint="use 1-64 letters, digits, '_' or '-', starting with a letter or '_'",
        )
    return text


def finite_option(value: float | None) -> float | None:
    """Typer callback: refuse NaN and infinity for a float option (exit 2)."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter("must be a finite number")
    return value


__all__ = [
    "check_name",
    "finite_option",
    "MAX_MAGNITUDE",
    "parse_bins",
    "parse_floats",
    "parse_pose",
    "parse_roi",
    "parse_sigmas",
    "parse_vec3",
]
