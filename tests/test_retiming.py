"""kbtool.planning.retiming: samples retimed for the ZMP, joint accelerations and speeds."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from kbtool.knowledge.schema.robot import DEFAULT_ACCELERATION_LIMIT, RobotProfile
from kbtool.planning import retiming
from kbtool.planning.feasibility import PlanningError
from kbtool.planning.retiming import acceleration_limits, retime_dynamics
from kbtool.planning.robot_model import load_robot_model

from .dynamics_checks import RobotDynamics, assert_executable, check_dynamics
from .test_zmp import _arm_swing


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def test_acceleration_limits_default_and_patterns(humanoid, rm):
    assert np.all(acceleration_limits(rm) == DEFAULT_ACCELERATION_LIMIT)
    data = humanoid.profile.model_dump()
    data.update(acceleration_limit=5.0, acceleration_limits={"l_*": 2.0, "l_knee": 3.0})
    profile = RobotProfile.model_validate(data)
    robot = type(humanoid)(profile, humanoid.path, humanoid.files)
    limits = acceleration_limits(load_robot_model(robot))
    names = [rm.full.names[j] for j in range(2, rm.full.njoints)]
    for name, value in zip(names, limits, strict=True):
        expected = 3.0 if name == "l_knee" else 2.0 if name.startswith("l_") else 5.0
        assert value == expected, name


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan")])
def test_acceleration_limits_must_be_positive(humanoid, bad):
    data = humanoid.profile.model_dump()
    data["acceleration_limit"] = bad
    with pytest.raises(ValidationError):
        RobotProfile.model_validate(data)


def test_a_fast_swing_is_slowed_until_it_is_feasible(rm):
    """A 1.2 rad arm swing in 1 s: the ZMP leaves the feet and the arms accelerate at
    ~14 rad/s^2; retimed, the independent checker finds it within every bound."""
    times, qs = _arm_swing(rm, amplitude=1.2, duration=1.0)
    robot = RobotDynamics(rm.robot.path)
    before = check_dynamics(robot, times, qs)
    assert before.peak_acceleration_ratio > 1.0
    done = retime_dynamics(rm, times, qs, speed=0.9)
    assert np.all(np.diff(done.times) >= np.diff(times) - 1e-9)  # never faster than planned
    after = check_dynamics(robot, done.times, qs)
    assert_executable(after)
    assert after.velocity_ratio <= 0.9 * 1.01
    assert done.figures.zmp_margin == pytest.approx(after.zmp_margin, abs=1e-9)
    assert done.zmp_required == pytest.approx(0.01)


def test_a_slow_motion_keeps_its_times(rm):
    times, qs = _arm_swing(rm, amplitude=0.01, duration=4.0)
    done = retime_dynamics(rm, times, qs)
    # at rest at both ends: only the first and last intervals may be longer
    np.testing.assert_allclose(np.diff(done.times)[3:-3], np.diff(times)[3:-3], rtol=0.05)


def test_no_time_law_is_a_planning_error(rm, monkeypatch):
    times, qs = _arm_swing(rm)
    monkeypatch.setattr(retiming, "fastest_time_law", lambda *a: None)
    with pytest.raises(PlanningError) as e:
        retime_dynamics(rm, times, qs)
    assert e.value.reason == "dynamics" and "acceleration" in e.value.hint
