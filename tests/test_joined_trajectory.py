"""kbtool.planning.joined_trajectory: plans end to end as one motion, and its files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.planning.joined_trajectory import join_plans, trajectory_csv, write_joined
from kbtool.planning.plan_types import Plan, PlannedStep
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.trajectory import Trajectory

from .dynamics_checks import read_csv
from .test_zmp import _arm_swing


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _plan(times, qs, steps=()):
    p = Plan("r", "o", "m", "left", "s", [])
    p.trajectory = Trajectory(np.asarray(times), np.asarray(qs), 20.0, 0.0, 0.1, 1.0)
    p.footsteps = list(steps)
    return p


def test_plans_follow_each_other_and_share_their_joint_posture(rm):
    times, qs = _arm_swing(rm, n=5)
    back = qs[::-1]
    step = PlannedStep("walk", "left", np.eye(4), 0.5, 1.0)
    joined = join_plans([("a", _plan(times, qs)), ("b", _plan(times + 3.0, back, [step]))])
    assert len(joined.times) == 9  # the shared posture once
    np.testing.assert_allclose(joined.times, np.concatenate([times, times[1:] + times[-1]]))
    assert joined.spans == [("a", 0.0, 2.0), ("b", 2.0, 4.0)]
    assert (joined.footsteps[0].t_lift, joined.footsteps[0].t_land) == (-0.5, 0.0)


def test_a_gap_between_plans_is_refused(rm):
    times, qs = _arm_swing(rm, n=5)
    with pytest.raises(ValueError, match="does not start where"):
        other = qs.copy()
        other[:, 7:] += 0.1  # b starts elsewhere
        join_plans([("a", _plan(times, qs)), ("b", _plan(times, other))])
    with pytest.raises(ValueError, match="no trajectory"):
        join_plans([("a", Plan("r", "o", "m", "left", "s", []))])


def test_the_files_read_back(rm, tmp_path):
    times, qs = _arm_swing(rm, n=5, amplitude=0.01, duration=8.0)
    names = [rm.full.names[j] for j in range(2, rm.full.njoints)]
    write_joined(rm, join_plans([("a", _plan(times, qs))]), names, tmp_path, "scenario")
    t, q, header = read_csv(tmp_path / "trajectory.csv")
    assert header == names
    np.testing.assert_allclose(t, times, atol=1e-4)
    np.testing.assert_allclose(q, qs, atol=1e-6)
    data = json.loads((tmp_path / "scenario.json").read_text())
    assert data["spans"] == [{"plan": "a", "t_start": 0.0, "t_end": 8.0}]
    assert data["min_zmp_margin_m"] > 0.01 and data["max_acceleration_ratio"] < 1.0
    assert trajectory_csv(names, times[:1], qs[:1]).count("\n") == 2
