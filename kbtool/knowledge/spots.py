"""Choosing where the robot stands: the knowledge base's spot nearest a target."""

from __future__ import annotations

import numpy as np

from kbtool.errors import LookupKbError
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


def nearest_spot(kb: KnowledgeBase, target: np.ndarray) -> str:
    """The spot closest to ``target`` among those facing it."""
    return facing_spots(kb, target)[0]
