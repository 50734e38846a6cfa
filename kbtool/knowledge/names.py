"""Looking names up: the item called so, or an error that suggests the closest name.

Shared by the loaders (a knowledge base's instances, spots) and the checks
(unknown links, joints, handles); it reports nothing itself.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TypeVar

from kbtool.errors import LookupKbError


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


__all__ = ["lookup_named", "unknown_name_hint"]
