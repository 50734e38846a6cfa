"""Size caps and geometric tolerances, in one place.

Every reader takes a :class:`Limits` (default :data:`DEFAULT_LIMITS`); the
knowledge checks take :class:`Tolerances`; tests pass their own.  Nothing here
is read from the environment.  The README section
"Safety of inputs" lists these caps; keep the two in step.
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
        max_yaml_nodes: YAML nodes per file, keys and alias expansions included
            (guards against alias bombs).
        max_image_pixels: images with more pixels are refused before decoding.
        max_calibration_bytes: a camera calibration file (camera_info YAML,
            OpenCV FileStorage) larger than this is refused.
        max_json_bytes: a JSON input (``scene_camera.json``, ``scene_gt.json``,
            results) larger than this is refused.
        max_json_depth: arrays and objects nested deeper than this are refused.
        max_csv_bytes: a BOP results CSV larger than this is refused.
        max_csv_field: characters in one CSV field.
        max_number_chars: characters of one number in JSON or CSV (a 5,000-digit
            integer is refused, not parsed).
        max_yaml_depth: nesting depth of YAML mappings and sequences.
        max_urdf_links: links per URDF (or SRDF).
        max_urdf_joints: joints per URDF.
        max_urdf_geometries: collision and visual elements per URDF.
        max_mesh_faces: triangles per mesh file (read from the header first).
        max_mesh_vertices: vertices per mesh file (read from the header first).
    """

    max_yaml_bytes: int = 4 * 1024 * 1024
    max_urdf_bytes: int = 8 * 1024 * 1024
    max_mesh_bytes: int = 128 * 1024 * 1024
    max_yaml_nodes: int = 200_000
    max_image_pixels: int = 50_000_000
    max_calibration_bytes: int = 1024 * 1024
    max_json_bytes: int = 8 * 1024 * 1024
    max_json_depth: int = 32
    max_csv_bytes: int = 8 * 1024 * 1024
    max_csv_field: int = 4096
    max_number_chars: int = 64
    max_yaml_depth: int = 64
    max_urdf_links: int = 1000
    max_urdf_joints: int = 1000
    max_urdf_geometries: int = 5000
    max_mesh_faces: int = 1_000_000
    max_mesh_vertices: int = 1_000_000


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
