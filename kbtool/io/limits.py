"""Size caps and geometric tolerances, in one place.

Tests may pass their own :class:`Limits` or :class:`Tolerances`; nothing here
is read from the environment.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """Caps on what kbtool agrees to read.

    Attributes:
        max_yaml_bytes: a knowledge YAML file larger than this is refused.
        max_urdf_bytes: a URDF larger than this is refused.
        max_mesh_bytes: a mesh file larger than this is refused.
        max_yaml_nodes: YAML nodes per file (guards against alias bombs).
        max_image_pixels: images with more pixels are refused before decoding.
    """

    max_yaml_bytes: int = 4 * 1024 * 1024
    max_urdf_bytes: int = 8 * 1024 * 1024
    max_mesh_bytes: int = 128 * 1024 * 1024
    max_yaml_nodes: int = 200_000
    max_image_pixels: int = 50_000_000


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


DEFAULT_LIMITS = Limits()
DEFAULT_TOLERANCES = Tolerances()
