"""Looking names up: the item called so, or an error that suggests the closest name.

Shared by the loaders (a knowledge base's instances, spots) and the checks
(unknown links, joints, handles); it reports nothing itself.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TypeVar

from kbtool.errors import LookupKbError


def unknown_name_hint(name: str, known: Iterable[str]) -> str:
    """'did you mean X?' (up to three close names), or the list of known names.

    Closeness ignores case, and a known name that contains the wanted one or
    shares its words (``left_foot`` and ``left_sole_link``) counts as close
    too, so a frame named the way another robot names it still finds a match.
    """
    known = sorted(known)
    close = _close_names(name, known)
    if close:
        return "did you mean " + " or ".join(f"'{c}'" for c in close) + "?"
    if len(known) <= 12:
        return f"known: {', '.join(known) or '(none)'}"
    return f"{len(known)} names are known; check the spelling"


def _close_names(name: str, known: list[str], n: int = 3) -> list[str]:
    """The known names closest to ``name``, best first (at most ``n``)."""
    lower = {k.lower(): k for k in known}
    close = [lower[c] for c in difflib.get_close_matches(name.lower(), list(lower), n=n)]
    if close:
        return close
    words = {w for w in re.split(r"[^a-z0-9]+", name.lower()) if len(w) > 1}
    scored = []
    for k in known:
        kw = {w for w in re.split(r"[^a-z0-9]+", k.lower()) if len(w) > 1}
        shared = len(words & kw)
        if name.lower() in k.lower() or shared:
            scored.append((-shared, -difflib.SequenceMatcher(None, name, k).ratio(), k))
    return [k for *_, k in sorted(scored)[:n]]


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
