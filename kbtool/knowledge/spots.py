"""Choosing where the robot stands: the knowledge base's spot nearest a target."""

from __future__ import annotations

import numpy as np

from kbtool.errors import LookupKbError, UsageError
from kbtool.knowledge.knowledge_base import KnowledgeBase


def facing_spots(kb: KnowledgeBase, target: np.ndarray) -> list[str]:
    """The spots facing ``target`` (3,) (within 60 deg of their heading), nearest first.

    Raises:
        LookupKbError: no spot faces it.
    """
    names = [s.name for s in kb.environment.spots]
    names += [f"{i}/{s.name}" for i, e in kb.instances.items() for s in e.knowledge.spots]
    found = []
    for name in names:
        x, y, yaw = kb.spot(name)
        to = target[:2] - [x, y]
        d = float(np.linalg.norm(to))
        if d > 0 and np.dot(to / d, [np.cos(yaw), np.sin(yaw)]) > 0.5:
            found.append((d, name))
    if not found:
        raise LookupKbError(
            "no spot faces the target",
            path=kb.path,
            hint="add a spot in front of it, or pass --spot",
        )
    return [name for _, name in sorted(found, key=lambda f: f[0])]


def stepped_in(name: str, distance: float) -> str:
    """The name of spot ``name`` stepped ``distance`` [m] forward along its heading.

    :meth:`~kbtool.knowledge.knowledge_base.KnowledgeBase.spot` reads it back;
    names cannot hold ``+`` (the schema's ``Name``), so it is unambiguous.
    """
    return f"{name}+{distance:.3f}"


def split_stepped(name: str) -> tuple[str, float]:
    """``(spot, distance [m])`` of a name made by :func:`stepped_in` (``spot+D``).

    Raises:
        UsageError: ``D`` is not a finite number.
    """
    base, _, ahead = name.rpartition("+")
    try:
        d = float(ahead)
    except ValueError as e:
        raise UsageError(
            f"spot '{name}': '{ahead}' is not a distance [m]",
            key="spot",
            expected="SPOT or SPOT+METRES",
        ) from e
    if not np.isfinite(d):
        raise UsageError(f"spot '{name}': the distance is not finite", key="spot")
    return base, d


def nearest_spot(kb: KnowledgeBase, target: np.ndarray) -> str:
    """The spot closest to ``target`` among those facing it."""
    return facing_spots(kb, target)[0]
