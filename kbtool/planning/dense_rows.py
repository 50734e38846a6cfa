"""The rows a controller plays: the retimed samples resampled densely and smoothly.

A simulator (or a robot's servos) plays ``trajectory.csv`` by interpolating its
rows linearly in time.  With rows 0.2 s apart the velocity is constant between
rows and jumps at each one: the CoM's acceleration is concentrated at the rows,
and the centre of pressure swings much farther than finite differences on the
rows predict.  So the retimed samples are resampled at :data:`ROW_RATE`: every
sample stays a row, and the rows between them lie on a cubic spline in time
through the samples (C2, at rest at both ends), so linear interpolation of the
rows is the spline's motion within a few millimetres and the CoM's acceleration
on the rows is the spline's.

The ZMP of the dense rows (:func:`row_zmp_margins`) is the cart-table model's
on the spline of the samples' CoM (the CoM of the spline of the joints to
second order), against the support polygon of the samples on each side of the
row (the smaller margin of the two).  Between two samples that hold a foot
still, the spline of the joints would move its sole by a millimetre or two:
:func:`hold_feet` puts it back with a few Gauss-Newton steps of that leg.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from kbtool.planning.robot_model import RobotModel
from kbtool.planning.zmp import GRAVITY, SampleSupport, polygon_margins

#: Rows per second of the written trajectory [Hz].
ROW_RATE = 100.0

#: A grid row this close to the last sample is left out (the sample is the row) [s].
MIN_GAP = 2e-3


@dataclass(frozen=True)
class DenseRows:
    """The dense rows of a retimed trajectory.

    Attributes:
        times: (R,) row times [s], ``1 / rate`` apart from the first sample's,
            the last the last sample's.
        q: (R, nq_full) full configurations (free flyer first, quaternion unit).
        sample_times: (T,) the samples' times [s].
        samples: (T, nq_full) the samples.
        interval: (R,) the sample interval each row lies in (its first sample's index).
    """

    times: np.ndarray
    q: np.ndarray
    sample_times: np.ndarray
    samples: np.ndarray
    interval: np.ndarray


def row_times(times: np.ndarray, rate: float = ROW_RATE) -> np.ndarray:
    """(R,) the row times for samples at ``times`` (T,) [s]: an even grid, then the last."""
    times = np.asarray(times, dtype=float)
    grid = times[0] + np.arange(int(np.floor((times[-1] - times[0]) * rate)) + 1) / rate
    grid = grid[grid < times[-1] - MIN_GAP]
    return np.concatenate([grid, times[-1:]])


def _intervals(times: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(R,) the sample interval of each row (its first sample's index)."""
    return np.clip(np.searchsorted(times, rows, side="right") - 1, 0, len(times) - 2)


def _spline(times: np.ndarray, x: np.ndarray) -> Any:
    """C2 cubic spline of ``x`` (T, D) over ``times`` (T,), at rest at both ends."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(times, x, bc_type="clamped", axis=0)


def dense_rows(times: np.ndarray, qs: np.ndarray, rate: float = ROW_RATE) -> DenseRows:
    """The rows at ``rate`` [Hz] of samples ``qs`` (T, nq_full) at ``times`` (T,) [s].

    Joints and the base position are splined; the base quaternion is splined
    (signs made continuous) and normalised.  The first and last rows are the
    first and last samples, exactly.
    """
    times = np.asarray(times, dtype=float)
    qs = np.asarray(qs, dtype=float)
    rows = row_times(times, rate)
    x = qs.copy()
    quat = x[:, 3:7]
    for i in range(1, len(quat)):  # the shorter way round
        if float(quat[i] @ quat[i - 1]) < 0:
            quat[i] = -quat[i]
    q = _spline(times, x)(rows)
    q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    q[0], q[-1] = qs[0], qs[-1]  # the ends themselves, not their round trip
    return DenseRows(rows, q, times, qs, _intervals(times, rows))


def row_zmp_margins(
    times: np.ndarray, support: SampleSupport, rate: float = ROW_RATE
) -> tuple[np.ndarray, np.ndarray]:
    """(R,) the ZMP's margin inside the support at each dense row [m], and (R,) its interval.

    ``times`` (T,) are the samples' times [s]; the CoM is the spline of the
    samples' CoMs (``support.com``), its acceleration the spline's.
    """
    times = np.asarray(times, dtype=float)
    rows = row_times(times, rate)
    spline = _spline(times, support.com)
    com, ddc = spline(rows), spline(rows, 2)
    interval = _intervals(times, rows)
    zmp = (
        com[:, :2]
        - ((com[:, 2] - support.floor[interval]) / (GRAVITY + ddc[:, 2]))[:, None] * ddc[:, :2]
    )
    before = polygon_margins([support.planes[i] for i in interval], zmp)
    after = polygon_margins([support.planes[i + 1] for i in interval], zmp)
    return np.minimum(before, after), interval


def near_samples(values: np.ndarray, interval: np.ndarray, count: int) -> np.ndarray:
    """(count,) the smallest row value (R,) next to each sample (the intervals on both sides)."""
    out = np.full(count, np.inf)
    np.minimum.at(out, interval, values)
    np.minimum.at(out, interval + 1, values)
    return out


@dataclass(frozen=True)
class RowDynamics:
    """The dynamic figures of the dense rows, gathered per sample.

    Attributes:
        zmp_margins: (T,) the smallest ZMP margin of the rows next to each sample [m].
        acceleration_ratios: (T,) the largest |joint acceleration| / limit of those rows.
        velocity_ratios: (T-1,) the largest |joint velocity| / limit of each interval's rows.
        peak_acceleration: the largest |joint acceleration| over the rows [rad/s^2].
    """

    zmp_margins: np.ndarray
    acceleration_ratios: np.ndarray
    velocity_ratios: np.ndarray
    peak_acceleration: float


def row_dynamics(
    times: np.ndarray,
    support: SampleSupport,
    joints: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray],
    rate: float = ROW_RATE,
) -> RowDynamics:
    """The ZMP, acceleration and velocity figures of the dense rows of samples at ``times`` (T,).

    Args:
        times: (T,) the samples' times [s].
        support: the samples' CoM and support polygons.
        joints: (T, J) the joints at the samples (cumulative tangent steps) [rad].
        limits: (J,) velocity and (J,) acceleration limits.
        rate: rows per second [Hz].
    """
    times = np.asarray(times, dtype=float)
    count = len(times)
    zmp, interval = row_zmp_margins(times, support, rate)
    rows = row_times(times, rate)
    spline = _spline(times, joints)
    acc = np.abs(spline(rows, 2))
    ratio = np.max(acc / limits[1][None, :], axis=1)
    vel = np.max(np.abs(spline(rows, 1)) / limits[0][None, :], axis=1)
    v_out = np.zeros(count - 1)
    np.maximum.at(v_out, interval, vel)
    return RowDynamics(
        near_samples(zmp, interval, count),
        -near_samples(-ratio, interval, count),
        v_out,
        float(np.max(acc, initial=0.0)),
    )


__all__ = [
    "MIN_GAP",
    "ROW_RATE",
    "DenseRows",
    "RowDynamics",
    "dense_rows",
    "hold_feet",
    "near_samples",
    "row_dynamics",
    "row_times",
    "row_zmp_margins",
]


#: A foot that moves less than this between two samples stands still between them [m]
#: (its samples hold it within half a millimetre).
STILL = 1e-3


def hold_feet(rm: RobotModel, rows: DenseRows, iterations: int = 3) -> DenseRows:
    """The rows with every standing foot put back where the samples hold it.

    The spline of the joints between two samples moves a sole that stands
    still at both by up to a millimetre or two; a few Gauss-Newton steps of
    that leg's joints (from the base to the foot) put it back on the samples'
    pose (interpolated between them).  The first and last rows are left as they are.

    Args:
        rm: the robot model (the profile's feet).
        rows: the dense rows (:func:`dense_rows`).
        iterations: Gauss-Newton steps per row and foot.
    """
    import pinocchio as pin

    model, data = rm.full, rm.full.createData()
    fids = [model.getFrameId(f.frame) for f in rm.robot.profile.feet]
    legs = []  # per foot: its leg's (q index, v index) pairs
    for fid in fids:
        chain = [j for j in model.supports[model.frames[fid].parentJoint] if j > 1]
        legs.append(
            [
                (model.joints[j].idx_q, model.joints[j].idx_v)
                for j in chain
                if model.joints[j].nq == 1
            ]
        )
    q = rows.q.copy()
    samples, samples_t = rows.samples, rows.sample_times
    poses = []
    for qs in samples:
        pin.framesForwardKinematics(model, data, qs)
        poses.append([data.oMf[fid].copy() for fid in fids])
    for r in range(1, len(q) - 1):
        i = int(rows.interval[r])
        for f, fid in enumerate(fids):
            A, B = poses[i][f], poses[i + 1][f]
            if np.linalg.norm(pin.log6(A.actInv(B)).vector) > STILL:
                continue  # a swing foot
            u = (rows.times[r] - samples_t[i]) / (samples_t[i + 1] - samples_t[i])
            A = pin.SE3.Interpolate(A, B, u)  # continuous from one sample to the next
            iq, iv = (np.array(ix) for ix in zip(*legs[f], strict=True))
            for _ in range(iterations):
                pin.computeJointJacobians(model, data, q[r])
                pin.updateFramePlacements(model, data)
                err = pin.log6(A.actInv(data.oMf[fid])).vector
                if np.linalg.norm(err) < 1e-7:
                    break
                J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)[:, iv]
                q[r, iq] -= np.linalg.lstsq(J, err, rcond=None)[0]
    return replace(rows, q=q)
