"""Rows played in time: the shape-preserving cubic a trajectory controller interpolates.

``kbtool simulate`` drives its servos, and the planner checks its rows, with
the one function here, so what is checked is what is played.
"""

from __future__ import annotations

import numpy as np


def smooth_track(times: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(len(t), D) samples ``values`` (T, D) at ``times`` (T,) [s], interpolated at ``t`` [s].

    A shape-preserving cubic (PCHIP): it passes through every sample, never
    overshoots between two (a monotone stretch stays monotone, a hold stays a
    hold) and its velocity is continuous, as a trajectory controller
    interpolates.  Straight lines between the samples would change every
    joint's velocity in a jump at each sample, kicking the body with
    accelerations, and so ZMP excursions, that the samples' own central
    differences never see.  Outside ``times`` it holds the first or last
    sample.  Repeated times keep their last sample.
    """
    from scipy.interpolate import PchipInterpolator

    times = np.asarray(times, dtype=float)
    t = np.asarray(t, dtype=float)
    keep = np.append(np.diff(times) > 1e-12, True)
    times, values = times[keep], np.asarray(values, dtype=float)[keep]
    if len(times) < 2:
        return np.repeat(values[:1], len(t), axis=0)
    out = PchipInterpolator(times, values, axis=0, extrapolate=False)(t)
    out[t <= times[0]] = values[0]
    out[t >= times[-1]] = values[-1]
    return np.asarray(out)


def played_times(times: np.ndarray, rate: float) -> np.ndarray:
    """(P,) the instants rows at ``times`` (T,) [s] are looked at when played at ``rate`` [Hz].

    An even grid from the first row, then the last row's time (a grid instant
    closer than 2 ms to it is left out).
    """
    times = np.asarray(times, dtype=float)
    n = int(np.floor((times[-1] - times[0]) * rate + 1e-9))
    grid = times[0] + np.arange(n + 1) / rate
    grid = grid[grid < times[-1] - 2e-3]
    return np.concatenate([grid, times[-1:]])


__all__ = ["played_times", "smooth_track"]
