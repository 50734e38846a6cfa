"""What one plan is asked for, resolved: :class:`PlanGoal` (see ``planner.plan``).

A :class:`~kbtool.planning.plan_request.PlanRequest` is what users write; the
planner resolves it (placements to world poses, the object's joints) into this.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from kbtool.planning.transport import Destination


@dataclass(frozen=True)
class PlanGoal:
    """What to plan (see :func:`~kbtool.planning.planner.plan` for each field)."""

    instance: str
    motion: str | None
    spot: str | None = None
    hand: str | None = None
    hold: str | None = None
    bring: Destination | None = None
    place: Destination | None = None
    target: str | None = None
    joints: Mapping[str, float] = field(default_factory=dict)


__all__ = ["PlanGoal"]
