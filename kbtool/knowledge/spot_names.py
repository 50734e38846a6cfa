"""Names of spots stepped in along their heading: ``SPOT+METRES``.

A knowledge spot is where a robot of one build stands; a robot that can come
nearer is planned from the spot stepped forward along its heading, named
``spot+D`` (names in the knowledge cannot hold ``+``, so the two never clash).
:meth:`~kbtool.knowledge.knowledge_base.KnowledgeBase.spot` reads such a name.
"""

from __future__ import annotations

import numpy as np

from kbtool.errors import UsageError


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


__all__ = ["split_stepped", "stepped_in"]
