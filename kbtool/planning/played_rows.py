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
from kbtool.planning.zmp import DynamicsFigures, SampleSupport, dynamics_figures, sample_support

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
    rows: SampleSupport | None = None,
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
        rows: the rows' own support (:func:`~kbtool.planning.zmp.sample_support`
            at their planned times), when known: an instant on the same feet as
            its nearer row stands on that row's polygon (the soles on the floor
            are held still between two rows), and only its CoM is computed.
    """
    planned = np.interp(played.times, clock[0], clock[1])
    if rows is None:
        support = sample_support(rm, planned, played.q, footsteps)
    else:
        support = _support_from_rows(rm, played, clock, planned, footsteps, rows)
    return dynamics_figures(rm, played.times, played.q, support, acceleration_limits)


def _support_from_rows(
    rm: RobotModel,
    played: PlayedRows,
    clock: tuple[np.ndarray, np.ndarray],
    planned: np.ndarray,
    footsteps: Sequence[PlannedStep],
    rows: SampleSupport,
) -> SampleSupport:
    """The played instants' support, from the rows where it can be.

    Their own CoM, and the nearer row's polygon where the same feet are down
    (else their own, by :func:`~kbtool.planning.zmp.sample_support`).
    """
    import pinocchio as pin

    def up(t: float) -> frozenset[str]:
        return frozenset(s.foot for s in footsteps if s.t_lift < t < s.t_land)

    times = clock[0]
    data = rm.full.createData()
    planes, floor, com = [], [], []
    for t, tp, q in zip(played.times, planned, played.q, strict=True):
        i = int(np.clip(np.searchsorted(times, t), 1, len(times) - 1))
        k = i if times[i] - t <= t - times[i - 1] else i - 1
        if up(float(tp)) == up(float(clock[1][k])):
            planes.append(rows.planes[k])
            floor.append(float(rows.floor[k]))
            com.append(pin.centerOfMass(rm.full, data, q).copy())
        else:
            own = sample_support(rm, np.array([tp]), q[None], footsteps)
            planes.append(own.planes[0])
            floor.append(float(own.floor[0]))
            com.append(own.com[0])
    return SampleSupport(planes, np.asarray(floor), np.asarray(com))


def row_excess(played: PlayedRows, excess: np.ndarray, rows: int) -> np.ndarray:
    """(rows,) for each row the largest ``excess`` (P,) of an instant whose figures it moves."""
    out = np.zeros(rows)
    for (lo, hi), e in zip(played.rows, excess, strict=True):
        out[lo : hi + 1] = np.maximum(out[lo : hi + 1], e)
    return out


__all__ = ["PLAYED_RATE", "PlayedRows", "play_rows", "played_figures", "row_excess"]
