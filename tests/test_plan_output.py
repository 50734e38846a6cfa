"""kbtool.planning.plan_output: what a plan's rows miss as played is said, never hidden."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from kbtool.planning.plan_output import dynamics_json, played_misses
from kbtool.planning.trajectory import Trajectory

_TR = Trajectory(
    np.array([0.0, 1.0]),
    np.zeros((2, 8)),
    20.0,
    0.0,
    0.05,
    0.1,
    zmp_margin=0.02,
    zmp_required=0.01,
    peak_acceleration=1.0,
    peak_acceleration_ratio=0.5,
    played_zmp_margin=0.012,
    played_acceleration_ratio=0.97,
    played_depth=0.0005,
)


def test_a_plan_within_every_bound_as_played_is_executable():
    assert played_misses(_TR) == []
    played = dynamics_json(_TR)["played"]
    assert played["executable"] is True and played["misses"] == []
    assert played["deepest_contact_m"] == 0.0005


def test_each_bound_missed_as_played_is_listed():
    tr = replace(_TR, played_zmp_margin=-0.2, played_acceleration_ratio=2.7, played_depth=0.004)
    misses = played_misses(tr)
    assert len(misses) == 3
    assert "-20.00 cm inside" in misses[0] and "2.70 of its limit" in misses[1]
    assert "4.0 mm deep" in misses[2]
    assert dynamics_json(tr)["played"]["executable"] is False


def test_a_plan_not_retimed_has_no_played_figures():
    tr = replace(_TR, played_zmp_margin=float("nan"), played_acceleration_ratio=float("nan"))
    assert played_misses(tr) == [] and played_misses(None) == []
    assert dynamics_json(None)["played"]["executable"] is None
