"""kbtool.planning.timing: key times stretched to the joint velocity limits."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.planning.plan_output import interpolate, velocity_ratio
from kbtool.planning.plan_request import PlanRequest
from kbtool.planning.planner import RETIME_SPEED, plan
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.timing import retimed, retimed_reference, segment_durations


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _postures(rm, n, scale, seed):
    rng = np.random.default_rng(seed)
    qs = np.repeat(rm.q_ref_full[None], n, axis=0)
    qs[:, 7:] += rng.normal(0, scale, (n, rm.full.nq - 7))
    return qs


def test_fast_path_matches_the_reference(rm):
    for seed in range(5):
        qs = _postures(rm, 6, 0.5, seed)
        times = np.cumsum(np.random.default_rng(seed).uniform(0.05, 1.0, 6))
        for speed in (1.0, 0.5):
            np.testing.assert_allclose(
                retimed(rm, times, qs, speed), retimed_reference(rm, times, qs, speed)
            )


def test_slow_segments_keep_their_times(rm):
    qs = _postures(rm, 4, 1e-4, 0)
    times = np.array([0.0, 1.0, 2.5, 3.0])
    np.testing.assert_array_equal(retimed(rm, times, qs), times)


def test_a_too_fast_segment_is_stretched_to_the_limit(rm):
    qs = np.repeat(rm.q_ref_full[None], 3, axis=0)
    j = rm.full.getJointId("l_elbow")
    iq, iv = rm.full.joints[j].idx_q, rm.full.joints[j].idx_v
    qs[1, iq] -= 1.0  # 1 rad in 0.1 s
    t = retimed(rm, np.array([0.0, 0.1, 5.0]), qs)
    d = 1.0 / rm.full.velocityLimit[iv]
    np.testing.assert_allclose(t, [0.0, d, d + 4.9])
    assert segment_durations(rm, qs)[0] == pytest.approx(d)


def test_planned_trajectory_stays_within_velocity_limits(kitchen_kb, rm):
    p = plan(kitchen_kb, rm, PlanRequest(instance="tea_bottle", motion="pour"))
    assert velocity_ratio(rm, *interpolate(rm, p, 50.0)) <= RETIME_SPEED + 1e-9
    assert all(a.t < b.t for a, b in zip(p.keys, p.keys[1:], strict=False))
