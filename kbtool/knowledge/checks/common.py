"""Checks shared by several file kinds: duplicate names, unknown names, histograms."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.context import Context
from kbtool.knowledge.names import unknown_name_hint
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
