"""The range of every numeric command-line option, in one table.

A value outside its range is a usage error naming the option (exit 2), so a
finite but absurd number (``--scale 1e308``, ``--seed -1``) never reaches the
library, where it would overflow a mesh to infinity or wrap around.  Each
command spells an option as ``typer.Option(**bounds("--scale"), help=...)``;
tests/test_cli_ranges.py checks that every int and float option of every
command has both bounds and that they are this table's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import typer

from kbtool.cli.numbers import finite_option
from kbtool.io.seed import MAX_SEED

#: option -> (smallest, largest) value accepted; floats are also refused NaN and infinity.
RANGES: dict[str, tuple[float, float]] = {
    # recognize
    "--particles": (10, 100_000),
    "--iterations": (1, 1000),
    "--seed": (0, MAX_SEED),
    "--sync-tolerance": (0.0, 10.0),  # [s]
    "--every": (1, 1_000_000),
    "--first": (1, 1_000_000_000),
    "--start": (0.0, 1e7),  # [s] after the bag's first message (about 4 months)
    "--end": (0.0, 1e7),  # [s]
    "--workers": (1, 256),
    "--min-disparity": (0, 4096),  # [px]
    "--max-disparity": (1, 4096),  # [px]
    # recognize-scan
    "--scale": (1e-6, 1e3),  # scan units -> metres: micrometres to kilometres
    "--model-scale": (1e-6, 1e3),
    "--spread": (0.001, 10.0),  # [m]
    # render
    "--frames": (1, 10_000),
    "--distractors": (0, 50),
    "--light-intensity": (0.0, 10.0),
    "--ambient": (0.0, 10.0),
    "--noise": (0.0, 255.0),  # [8-bit levels]
    "--blur": (0.0, 50.0),  # [px]
    "--brightness": (0.0, 10.0),
    "--depth-noise": (0.0, 1.0),  # [m]
    "--texture": (0.0, 1.0),
    # evaluate
    "--te": (0.0, 10.0),  # [m]
    "--re": (0.0, 180.0),  # [deg]
    "--add": (0.0, 10.0),  # fraction of the diameter
    # plan
    "--rate": (1.0, 1000.0),  # [Hz]
    "--com-margin": (0.0, 0.5),  # [m]
    # view
    "--port": (0, 65535),
}


def float_range(lo: float, hi: float) -> Callable[[float | None], float | None]:
    """A typer callback: a float option must be finite and within [lo, hi] (exit 2 otherwise).

    Used instead of typer's ``min``/``max`` for floats, whose check runs first
    and calls NaN "not less than or equal to" the maximum.  The callback's
    ``bounds`` attribute holds ``(lo, hi)``.
    """

    def check(value: float | None) -> float | None:
        finite_option(value)
        if value is not None and not lo <= value <= hi:
            raise typer.BadParameter(f"must be from {lo:g} to {hi:g}, got {value:g}")
        return value

    check.bounds = (lo, hi)  # type: ignore[attr-defined]
    return check


def bounds(option: str) -> dict[str, Any]:
    """``typer.Option`` keyword arguments bounding ``option`` by :data:`RANGES`.

    Int options get typer's ``min`` and ``max``; float options a
    :func:`float_range` callback (finite, then in range), and the range in
    their help text's metavar.
    """
    lo, hi = RANGES[option]
    if isinstance(lo, float) or isinstance(hi, float):
        return {"callback": float_range(lo, hi), "metavar": f"FLOAT[{lo:g}..{hi:g}]"}
    return {"min": lo, "max": hi}


__all__ = ["RANGES", "bounds", "float_range"]
