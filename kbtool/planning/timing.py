"""Key posture times stretched so no joint moves faster than its velocity limit."""

from __future__ import annotations

import numpy as np

from kbtool.planning.robot_model import RobotModel


def segment_durations(rm: RobotModel, qs: np.ndarray, speed: float = 1.0) -> np.ndarray:
    """The shortest time each segment between consecutive postures may take.

    Args:
        rm: the robot model.
        qs: (K, nq_full) full configurations, in order.
        speed: fraction of the velocity limits to move at, in (0, 1].

    Returns:
        (K-1,) durations [s] at which the fastest joint of each linear segment
        reaches ``speed`` times its limit.
    """
    import pinocchio as pin

    limits = np.maximum(rm.full.velocityLimit[6:], 1e-9) * speed
    return np.array(
        [
            float(np.max(np.abs(pin.difference(rm.full, a, b)[6:]) / limits))
            for a, b in zip(qs, qs[1:], strict=False)
        ]
    )


def retimed(rm: RobotModel, times: np.ndarray, qs: np.ndarray, speed: float = 1.0) -> np.ndarray:
    """Key times with every too-fast segment stretched to its shortest duration.

    Segments that are slow enough keep their planned duration; a stretched
    segment delays every later key by the same amount.

    Args:
        rm: the robot model.
        times: (K,) planned key times [s], non-decreasing.
        qs: (K, nq_full) the key postures.
        speed: fraction of the velocity limits to move at, in (0, 1].

    Returns:
        (K,) new key times [s]; equal to ``times`` when no joint is too fast.
    """
    planned = np.diff(np.asarray(times, dtype=float))
    needed = segment_durations(rm, qs, speed)
    durations = np.maximum(planned, needed)
    return np.concatenate([[float(times[0])], float(times[0]) + np.cumsum(durations)])


def retimed_reference(
    rm: RobotModel, times: np.ndarray, qs: np.ndarray, speed: float = 1.0
) -> np.ndarray:
    """Slow, obvious version of :func:`retimed`, joint by joint (for the tests)."""
    import pinocchio as pin

    out = [float(times[0])]
    for k in range(1, len(times)):
        dq = pin.difference(rm.full, qs[k - 1], qs[k])
        d = times[k] - times[k - 1]
        for j in range(6, rm.full.nv):
            vmax = max(float(rm.full.velocityLimit[j]), 1e-9) * speed
            d = max(d, abs(float(dq[j])) / vmax)
        out.append(out[-1] + d)
    return np.asarray(out)
