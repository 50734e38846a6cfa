"""The trajectory's rows as they are played: resampled in time as a controller plays them.

``kbtool simulate`` (and a trajectory controller) plays ``trajectory.csv`` by
a shape-preserving cubic in time (:func:`~kbtool.geometry.interpolation.smooth_track`),
and between two rows that motion is not the rows': its accelerations near a
row where a joint turns can be three times the rows' central differences, and
a long interval's cubic can swing a finger off the rows' path.  This module
resamples the timed rows at :data:`PLAYED_RATE` with that same function
(kinematics only: no IK) and measures the ZMP and accelerations there
(:func:`~kbtool.planning.zmp.dynamics_figures` on the resampled grid), for
:mod:`kbtool.planning.retiming` to slow the rows until what is played holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kbtool.geometry.interpolation import played_times, smooth_track
from kbtool.planning.plan_types import PlannedStep
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.zmp import DynamicsFigures, dynamics_figures, sample_support

#: The rate the rows are looked at between them [Hz] (a controller's cycle is faster;
#: the figures are finite differences at this step).
PLAYED_RATE = 100.0


@dataclass(frozen=True)
class PlayedRows:
    """Timed rows resampled as played.

    Attributes:
        times: (P,) the played instants [s].
        q: (P, nq_full) the full configurations played there (free flyer first,
            its quaternion normalised).
        rows: (P, 2) for each instant, the first and last row whose timing its
            finite differences depend on (the rows of every interval the
            instants one step before and after it fall in).
    """

    times: np.ndarray
    q: np.ndarray
    rows: np.ndarray


def play_rows(times: np.ndarray, qs: np.ndarray, rate: float = PLAYED_RATE) -> PlayedRows:
    """The rows ``qs`` (T, nq_full) at ``times`` (T,) [s] played at ``rate`` [Hz].

    Every column is interpolated by :func:`~kbtool.geometry.interpolation.smooth_track`
    (the base quaternion with its sign made continuous first, then normalised),
    as ``kbtool simulate`` plays the joints.
    """
    times = np.asarray(times, dtype=float)
    qs = np.array(qs, dtype=float)
    for i in range(1, len(qs)):  # the shorter way round, as slerp would
        if float(qs[i, 3:7] @ qs[i - 1, 3:7]) < 0:
            qs[i, 3:7] = -qs[i, 3:7]
    grid = played_times(times, rate)
    out = smooth_track(times, qs, grid)
    out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    step = 1.0 / rate
    lo = np.clip(np.searchsorted(times, grid - step, side="right") - 1, 0, len(times) - 1)
    hi = np.clip(np.searchsorted(times, grid + step, side="left"), 0, len(times) - 1)
    return PlayedRows(grid, out, np.stack([lo, hi], axis=1))


def played_figures(
    rm: RobotModel,
    played: PlayedRows,
    clock: tuple[np.ndarray, np.ndarray],
    footsteps: Sequence[PlannedStep],
    acceleration_limits: np.ndarray,
) -> DynamicsFigures:
    """The ZMP, acceleration and velocity figures of the played instants.

    Args:
        rm: the robot model.
        played: :func:`play_rows` of the timed rows.
        clock: (T,) the rows' timed and (T,) their planned times [s]: the
            footsteps are at the planned times.
        footsteps: the plan's footsteps (a foot is off the floor between its
            lift and landing).
        acceleration_limits: (nv_full - 6,) joint acceleration limits.
    """
    planned = np.interp(played.times, clock[0], clock[1])
    support = sample_support(rm, planned, played.q, footsteps)
    return dynamics_figures(rm, played.times, played.q, support, acceleration_limits)


def row_excess(played: PlayedRows, excess: np.ndarray, rows: int) -> np.ndarray:
    """(rows,) for each row the largest ``excess`` (P,) of an instant whose figures it moves."""
    out = np.zeros(rows)
    for (lo, hi), e in zip(played.rows, excess, strict=True):
        out[lo : hi + 1] = np.maximum(out[lo : hi + 1], e)
    return out


__all__ = ["PLAYED_RATE", "PlayedRows", "play_rows", "played_figures", "row_excess"]
