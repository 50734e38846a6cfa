"""Evenly spread (blue-noise) surface samples, with trimesh's shortfall message sent to the log.

:func:`trimesh.sample.sample_surface_even` rejects candidates closer than a
spacing it derives from the mesh's area; on a small, thin or odd mesh it keeps
fewer samples than asked and logs "only got N/300 samples!" as a warning,
which Python prints on the terminal of a program that configured no logging.
That is expected and harmless (the cues use the samples there are), so
:func:`even_surface_samples` catches it and logs it on kbtool's own logger at
INFO level with what it means: visible with ``kbtool -v``, never on every
recognition.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

#: The loggers trimesh's sampler writes to (``trimesh`` itself before trimesh 4.5).
TRIMESH_SAMPLE_LOGGERS = ("trimesh.sample", "trimesh")


class _Catch(logging.Filter):
    """Keeps the records of one logger and stops them there."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def filter(self, record: logging.LogRecord) -> bool:
        self.records.append(record)
        return False


def even_surface_samples(mesh: Any, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``count`` evenly spread samples of a mesh's surface (seeded: the same every run).

    Args:
        mesh: a trimesh mesh, its own frame [m].
        count: samples wanted.
        seed: seed of the draw.

    Returns:
        (S, 3) points [m] and (S,) the index of the face of each, S <= ``count``.
    """
    import trimesh

    catch = _Catch()
    loggers = [logging.getLogger(name) for name in TRIMESH_SAMPLE_LOGGERS]
    for logger in loggers:
        logger.addFilter(catch)
    try:
        points, face = trimesh.sample.sample_surface_even(mesh, count, seed=seed)
    finally:
        for logger in loggers:
            logger.removeFilter(catch)
    got = len(points)
    if got < count:  # said here, whether or not this trimesh version logs it itself
        log.info(
            "surface sampling: only got %d/%d samples (trimesh keeps samples apart, so a "
            "small or thin mesh gets fewer than asked; the cues use those)",
            got,
            count,
        )
    for record in catch.records:
        log.debug("trimesh: %s", record.getMessage())
    return np.asarray(points, dtype=np.float64), np.asarray(face)


__all__ = ["even_surface_samples"]
