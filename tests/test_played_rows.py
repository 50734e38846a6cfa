"""kbtool.planning.played_rows: the rows resampled as a controller plays them, and measured."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.geometry.interpolation import played_times, smooth_track
from kbtool.planning.played_rows import play_rows, played_figures, row_excess
from kbtool.planning.retiming import acceleration_limits, retime_dynamics
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.zmp import dynamics_figures, sample_support

from .between_checks import played
from .dynamics_checks import RobotDynamics, assert_executable, check_dynamics
from .test_zmp import _arm_swing


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


def _sparse_swing(rm, n=5):
    """Both shoulders swung forward and back in 2 s, sampled by only ``n`` rows."""
    return _arm_swing(rm, n=n, duration=2.0, amplitude=0.6)


def test_play_rows_matches_the_independent_player(rm):
    """The planner's resampling is the checker's (PCHIP at 100 Hz, quaternion normalised)."""
    times, qs = _sparse_swing(rm)
    qs[:, :3] += np.linspace(0, 0.02, len(times))[:, None]  # the base moves too
    mine = play_rows(times, qs)
    grid, theirs = played(times, qs)
    np.testing.assert_allclose(mine.times, grid)
    np.testing.assert_allclose(mine.q, theirs, atol=1e-12)
    assert np.all(mine.rows[:, 0] <= mine.rows[:, 1])


def test_played_times_end_on_the_last_row():
    grid = played_times(np.array([0.0, 0.105]), 100.0)
    assert grid[0] == 0.0 and grid[-1] == 0.105 and np.all(np.diff(grid) > 0)


def test_smooth_track_holds_outside_and_passes_through_rows():
    times = np.array([0.0, 1.0, 1.0, 2.0])
    values = np.array([[0.0], [1.0], [2.0], [2.0]])  # a repeated time keeps its last row
    out = smooth_track(times, values, np.array([-1.0, 0.0, 1.0, 1.5, 3.0]))
    np.testing.assert_allclose(out[:, 0], [0.0, 0.0, 2.0, 2.0, 2.0])


def test_row_excess_reaches_every_row_an_instant_depends_on(rm):
    times, qs = _sparse_swing(rm)
    p = play_rows(times, qs)
    excess = np.zeros(len(p.times))
    k = int(np.searchsorted(p.times, 0.75))  # between rows 1 (0.5 s) and 2 (1.0 s)
    excess[k] = 3.0
    np.testing.assert_allclose(row_excess(p, excess, len(times)), [0, 3, 3, 0, 0])


def test_the_played_check_finds_what_the_rows_miss_and_the_retiming_repairs_it(rm):
    """Five rows of an arm swing: their central differences are well within the limits,
    but played by PCHIP at 100 Hz the arms accelerate beyond theirs and the ZMP leaves
    the soles.  Retimed, the independent player and checker find it within every bound."""
    times, qs = _sparse_swing(rm)
    amax = acceleration_limits(rm)
    rows = dynamics_figures(rm, times, qs, sample_support(rm, times, qs), amax)
    assert rows.peak_acceleration_ratio < 0.5 and rows.zmp_margin > 0.05
    before = played_figures(rm, play_rows(times, qs), (times, times), [], amax)
    assert before.peak_acceleration_ratio > 2.0 and before.zmp_margin < 0.0
    robot = RobotDynamics(rm.robot.path)
    assert check_dynamics(robot, *played(times, qs)).zmp_margin == pytest.approx(
        before.zmp_margin, abs=2e-3
    )
    done = retime_dynamics(rm, times, qs, speed=0.9)
    after = check_dynamics(robot, *played(done.times, qs))
    assert_executable(after)
    assert done.played.zmp_margin == pytest.approx(after.zmp_margin, abs=2e-3)
    assert done.played.peak_acceleration_ratio <= 1.0


def test_the_rows_support_gives_the_same_figures_as_the_instants_own(rm):
    """The fast path (each instant on its nearer row's polygon, a foot lifted between two
    rows included) against the plain one (every instant's own polygon)."""
    from kbtool.planning.plan_types import PlannedStep

    times, qs = _sparse_swing(rm, n=9)
    steps = [PlannedStep("walk", "left", np.eye(4), 0.6, 1.1)]  # lifted between rows
    amax = acceleration_limits(rm)
    p = play_rows(times, qs)
    rows = sample_support(rm, times, qs, steps)
    fast = played_figures(rm, p, (times, times), steps, amax, rows)
    plain = played_figures(rm, p, (times, times), steps, amax)
    np.testing.assert_allclose(fast.zmp_margins, plain.zmp_margins, atol=1e-9)
    np.testing.assert_allclose(fast.static_margins, plain.static_margins, atol=1e-9)
    lifted = (p.times > 0.6) & (p.times < 0.625)  # nearer to a row on both feet
    assert lifted.any()
    assert np.all(fast.static_margins[lifted] < fast.static_margins[p.times < 0.6].min())
