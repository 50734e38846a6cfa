"""Floor footprints of objects: convex hulls of their geometry projected on the xy plane."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError


def footprint_of(vertices: np.ndarray) -> np.ndarray | None:
    """The footprint's half-planes.

    Args:
        vertices: (V, 3) points in the floor's frame [m].

    Returns:
        (F, 3) half-planes ``a x + b y + c <= 0`` with unit normals, or None
        when the points span no area.
    """
    xy = np.asarray(vertices, dtype=np.float64)[:, :2]
    if len(xy) < 3:
        return None
    try:
        return ConvexHull(xy).equations
    except QhullError:
        return None


def footprint_contains(planes: np.ndarray | None, xy: np.ndarray) -> float:
    """How deep a point lies inside a footprint [m]; negative or zero outside.

    Args:
        planes: half-planes from :func:`footprint_of`.
        xy: (2,) point [m].
    """
    if planes is None:
        return -np.inf
    return float(-np.max(planes[:, :2] @ xy + planes[:, 2]))
