"""Footstep sequences: alternating (or closing-up) feet within the profile's step limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.knowledge.schema.robot import Walking
from kbtool.planning.footsteps import (
    floor_transform,
    plan_footsteps,
    relative,
    stance_pairs,
    step_relative_to_stance,
    within_limits,
)

LIMITS = Walking(step_length=0.15, step_width=0.08, step_turn=0.3)
SIDES = [1.0, -1.0]


def _feet(start, width=0.18):
    T = floor_transform(start)
    return [T @ floor_transform((0.0, width / 2, 0.0)), T @ floor_transform((0.0, -width / 2, 0.0))]


def _check(start, end, limits=LIMITS):
    feet = _feet(start)
    steps = plan_footsteps(start, end, feet, SIDES, limits)
    for step, stance, a, b in stance_pairs(steps, feet):
        rel = step_relative_to_stance(step, stance, a, b)
        assert within_limits(rel, limits, SIDES[step.foot]), rel
    # the feet end standing at `end` as they stood at `start`
    last = {s.foot: s.T_world_foot for s in steps}
    for i, T in enumerate(_feet(end)):
        np.testing.assert_allclose(last[i], T, atol=1e-9)
    return steps


def test_forward_walk_alternates_feet_within_the_step_length():
    steps = _check((0.0, 0.0, 0.0), (0.5, 0.0, 0.0))
    feet = [s.foot for s in steps]
    assert all(a != b for a, b in zip(feet, feet[1:], strict=False))  # left, right, left, ...
    assert len(steps) == 5  # 0.5 m in 4 increments of 0.125 m, then the closing step
    fwd = [step_relative_to_stance(*p)[0] for p in stance_pairs(steps, _feet((0, 0, 0)))]
    assert max(fwd) == pytest.approx(0.125)


def test_turn_on_the_spot_respects_the_turn_limit_and_starts_with_the_inner_foot():
    steps = _check((0.0, 0.0, 0.0), (0.0, 0.0, np.pi / 2))
    assert steps[0].foot == 0  # turning left: the left foot first
    assert len(steps) >= int(np.ceil((np.pi / 2) / LIMITS.step_turn)) + 1


def test_sideways_walk_never_brings_the_feet_closer_than_standing():
    start = (0.0, 0.0, 0.0)
    steps = _check(start, (0.0, -0.6, 0.0))
    assert steps[0].foot == 1  # walking right: the right foot leads
    for step, stance, *_ in stance_pairs(steps, _feet(start)):
        gap = abs(
            relative(
                (stance[0, 3], stance[1, 3], 0.0),
                (step.T_world_foot[0, 3], step.T_world_foot[1, 3], 0.0),
            )[1]
        )
        assert gap >= 0.18 - 1e-9


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-np.pi, np.pi), st.floats(-np.pi, np.pi)
)
def test_any_walk_fits_the_limits_and_ends_where_it_should(x, y, yaw0, yaw1):
    _check((0.0, 0.0, yaw0), (x, y, yaw1))
