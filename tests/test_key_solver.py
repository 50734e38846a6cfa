"""kbtool.planning.key_solver: the retry policy of one key posture."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from kbtool.planning.feasibility import PlanningError
from kbtool.planning.ik import IkSettings
from kbtool.planning.key_solver import KeySolver


def _failing(reason: str, calls: list):
    def attempt(self, target, q0, stance, avoid, object_clearance):
        calls.append((q0.copy(), avoid))
        raise PlanningError("no", keyframe=target.label, reason=reason, residual=0.0)

    return attempt


@pytest.mark.parametrize(
    ("same_start", "expected"),
    [
        (True, [(0.0, False), (0.0, True)]),  # the stance's posture was the start: not again
        (False, [(1.0, False), (0.0, False), (0.0, True)]),
    ],
)
def test_a_retry_never_repeats_an_attempt(monkeypatch, same_start, expected):
    """A joint-limit failure retries from the stance's posture, unless it started there."""
    calls: list = []
    monkeypatch.setattr(KeySolver, "_attempt", _failing("joint limit", calls))
    solver = KeySolver(None, None, IkSettings(), "pour")  # type: ignore[arg-type]
    target = SimpleNamespace(label="k", T_obj=None, resting=False)
    stance = SimpleNamespace(q=np.zeros(3))
    q0 = np.zeros(3) if same_start else np.ones(3)
    with pytest.raises(PlanningError, match="no"):
        solver.solve_key(target, q0, stance)  # type: ignore[arg-type]
    assert [(float(q[0]), avoid) for q, avoid in calls] == expected


def test_a_collision_retries_with_the_barrier_once(monkeypatch):
    calls: list = []
    monkeypatch.setattr(KeySolver, "_attempt", _failing("collision", calls))
    solver = KeySolver(None, None, IkSettings(), "pour")  # type: ignore[arg-type]
    target = SimpleNamespace(label="k", T_obj=None, resting=False)
    with pytest.raises(PlanningError):
        solver.solve_key(target, np.zeros(3), SimpleNamespace(q=np.zeros(3)))  # type: ignore[arg-type]
    assert [avoid for _, avoid in calls] == [False, True]
