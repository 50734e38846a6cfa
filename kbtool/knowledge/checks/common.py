"""Checks shared by several file kinds: duplicate names, unknown names, histograms."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from kbtool.errors import LookupKbError
from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.context import Context
from kbtool.knowledge.schema.visual import HistogramLayout


def check_unique_names(
    ctx: Context, doc: SourceDoc, field: tuple[Any, ...], items: Iterable[Any], what: str
) -> None:
    """Report every item of a list whose ``name`` was already used."""
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        if item.name in seen:
            first = doc.mark(field + (seen[item.name],)).line
            ctx.add(
                "duplicate-name",
                doc,
                field + (i, "name"),
                f"duplicate {what} name '{item.name}' (first at line {first})",
                f"give each {what} a unique name",
            )
        else:
            seen[item.name] = i


def unknown_name_hint(name: str, known: Iterable[str]) -> str:
    """'did you mean X?' or the list of known names."""
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=1)
    if close:
        return f"did you mean '{close[0]}'?"
    if len(known) <= 12:
        return f"known: {', '.join(known) or '(none)'}"
    return f"{len(known)} names are known; check the spelling"


T = TypeVar("T")


def lookup_named(
    named: Mapping[str, T],
    name: str,
    problem: str,
    *,
    path: Path | None,
    key: str | None = None,
    known: Iterable[str] | None = None,
) -> T:
    """``named[name]``, or a :class:`LookupKbError` whose hint suggests the closest name.

    Args:
        named: the items by name.
        name: the one wanted.
        problem: the error message when it is missing.
        path: the file the names come from.
        key: the key in that file that lists them.
        known: the names to suggest from (default: ``named``'s).
    """
    if name in named:
        return named[name]
    raise LookupKbError(
        problem,
        path=path,
        key=key,
        hint=unknown_name_hint(name, named if known is None else known),
    )


def check_known(
    ctx: Context,
    doc: SourceDoc,
    loc: tuple[Any, ...],
    name: str,
    known: Iterable[str],
    what: str,
    code: str = "unknown-name",
) -> bool:
    """Report ``name`` at ``loc`` if it is not among ``known``; True if it is known."""
    known = set(known)
    if name in known:
        return True
    ctx.add(code, doc, loc, f"unknown {what} '{name}'", unknown_name_hint(name, known))
    return False


def check_histogram(
    ctx: Context, doc: SourceDoc, loc: tuple[Any, ...], layout: HistogramLayout, values: list[float]
) -> None:
    """Report a histogram whose length disagrees with its bins or that is not normalised."""
    need = layout.size()
    b = layout.bins
    if len(values) != need:
        extra = " + 2 achromatic" if layout.achromatic.enabled else ""
        ctx.add(
            "histogram-shape",
            doc,
            loc,
            f"histogram has {len(values)} values, but bins {b.h}x{b.s}x{b.v}{extra} need {need}",
            "relearn it with kbtool learn-histogram, or fix 'bins'",
        )
        return
    total = float(np.sum(values))
    if abs(total - 1.0) > ctx.tol.histogram_sum:
        ctx.add(
            "histogram-norm",
            doc,
            loc,
            f"histogram sums to {total:.6g}, not 1",
            "divide every value by the sum, or relearn it with kbtool learn-histogram",
        )
