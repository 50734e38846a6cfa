"""Geometric tolerances of the knowledge checks, and the size caps re-exported.

The caps (:class:`Limits`) live in :mod:`kbtool.io.limits`, at the bottom of the
package, so that every reader can use them.  Tests may pass their own
:class:`Limits` or :class:`Tolerances`; nothing here is read from the environment.
"""

from __future__ import annotations

from dataclasses import dataclass

from kbtool.io.limits import DEFAULT_LIMITS, Limits


@dataclass(frozen=True)
class Tolerances:
    """Geometric and numeric tolerances of the knowledge checks.

    Attributes:
        histogram_sum: |sum - 1| allowed for a normalised histogram.
        edge_on_surface: distance [m] an explicit edge may lie off the mesh surface.
        handle_margin: how far [m] beyond the object's bounds a handle may lie
            before it is reported (plus ``handle_margin_rel`` times the diagonal).
        handle_margin_rel: the relative part of that margin.
        spot_footprint_margin: a spot closer than this [m] inside a footprint is reported.
    """

    histogram_sum: float = 1e-3
    edge_on_surface: float = 0.005
    handle_margin: float = 0.05
    handle_margin_rel: float = 0.25
    spot_footprint_margin: float = 0.0


DEFAULT_TOLERANCES = Tolerances()

__all__ = ["DEFAULT_LIMITS", "DEFAULT_TOLERANCES", "Limits", "Tolerances"]
