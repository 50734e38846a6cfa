"""Choosing where the robot stands: the knowledge base's spot nearest a target."""

from __future__ import annotations

import numpy as np

from kbtool.errors import LookupKbError
from kbtool.knowledge.knowledge_base import KnowledgeBase


def nearest_spot(kb: KnowledgeBase, target: np.ndarray) -> str:
    """The spot closest to ``target`` among those facing it."""
    names = [s.name for s in kb.environment.spots]
    names += [f"{i}/{s.name}" for i, e in kb.instances.items() for s in e.knowledge.spots]
    best, best_d = None, np.inf
    for name in names:
        x, y, yaw = kb.spot(name)
        to = target[:2] - [x, y]
        d = float(np.linalg.norm(to))
        if d > 0 and np.dot(to / d, [np.cos(yaw), np.sin(yaw)]) > 0.5 and d < best_d:
            best, best_d = name, d
    if best is None:
        raise LookupKbError(
            "no spot faces the target",
            path=kb.path,
            hint="add a spot in front of it, or pass --spot",
        )
    return best
