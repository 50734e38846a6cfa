"""What a failed plan's hint says about its other attempts (spots, handles, grasps).

:func:`~kbtool.planning.planner.plan` tries the spots facing the object, each
handle from each, and last each free-axis handle turned over; when all fail,
the first failure's hint lists the others, grouped by spot.  Nothing is solved
here.
"""

from __future__ import annotations

from kbtool.planning.feasibility import PlanningError

#: The mark of an attempt with the handle turned over (thumb down).
TURNED = " (turned over)"


def _listed(failures: list[tuple[str, PlanningError]]) -> str:
    return "; ".join(f"'{n}': {e.reason} at {e.keyframe}" for n, e in failures)


def failed_elsewhere(failures: list[tuple[str, str, PlanningError]], at: str, first: bool) -> str:
    """What the hint adds for the attempts from spot ``at`` (the first one's first left out).

    ``failures`` are ``(spot, attempt, error)`` in the order tried; from the first
    spot the other handles are listed apart from the turned-over attempts.
    """
    here = [(n, e) for s, n, e in failures if s == at][1 if first else 0 :]
    if not here:
        return ""
    if not first:
        return f". From {at} too ({_listed(here)})"
    others = [(n, e) for n, e in here if not n.endswith(TURNED)]
    turned = [(n, e) for n, e in here if n.endswith(TURNED)]
    return (f". The other handles fail too ({_listed(others)})" if others else "") + (
        f". Turned over too ({_listed(turned)})" if turned else ""
    )


def held_grips(held: list[str | None]) -> list[tuple[str | None, bool]]:
    """(held handle, taken on its far side) in the order tried, for each handle of ``held``.

    A held object is first taken from the robot's side, as one grasp alone; when
    that fails, on its far side from what the task hand brings (:func:`~kbtool.planning.grip.grip`'s
    ``far_from``): there the two hands no longer meet over it.
    """
    return [(h, far) for h in held for far in ((False,) if h is None else (False, True))]


__all__ = ["TURNED", "failed_elsewhere", "held_grips"]
