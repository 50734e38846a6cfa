"""What a plan that fails says about the attempts that failed too."""

from __future__ import annotations

from kbtool.planning.feasibility import PlanningError


def failed_elsewhere(failures: list[tuple[str, str, PlanningError]], at: str, first: bool) -> str:
    """What the hint adds for the attempts from spot ``at`` (the first one's first left out).

    ``failures`` holds (spot, handles tried, error) in the order tried.
    """
    here = [(n, e) for s, n, e in failures if s == at][1 if first else 0 :]
    if not here:
        return ""
    listed = "; ".join(f"'{n}': {e.reason} at {e.keyframe}" for n, e in here)
    return f". The other handles fail too ({listed})" if first else f". From {at} too ({listed})"


__all__ = ["failed_elsewhere"]
