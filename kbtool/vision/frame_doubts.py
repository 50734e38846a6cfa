"""Doubts from outside an object's own posterior: the camera's spread, and a lost track.

An estimate can be tight round the camera's view and still not be sure in the
world: the camera it was measured from may itself be uncertain
(:func:`camera_doubt`), or, in a sequence, the posterior carried over from the
last frame may have drifted from what this frame shows (:func:`tracking_lost`).
"""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.schema.visual import Symmetry
from kbtool.vision.global_start import turned_apart


def camera_doubt(
    std_position: float,
    camera_spread: tuple[float, float],
    distance: float,
    max_std_position: float,
) -> str | None:
    """Why an object's world position is not confident given the camera's own spread (None: it is).

    An object is measured from the camera: its world position is no surer than
    the camera's.  When self-localisation could not pin the camera down, the
    camera keeps a spread ``(s_p, s_r)``, and an object at ``distance`` is
    off by up to ``s_p`` plus ``distance * s_r`` with it, however tight its own
    posterior round the camera's view.  The two add in quadrature,
    ``sqrt(std^2 + s_p^2 + (distance s_r)^2)``, against the knowledge's
    ``max_std_position``.

    Args:
        std_position: the object's largest posterior position std [m].
        camera_spread: the camera's (position [m], rotation [rad]) spread.
        distance: the object's distance from the camera [m].
        max_std_position: the knowledge's confident limit [m].
    """
    cam = float(np.hypot(camera_spread[0], distance * camera_spread[1]))
    total = float(np.hypot(std_position, cam))
    if total <= max_std_position:
        return None
    return (
        f"the camera itself is uncertain by {cam * 100:.1f} cm at the object (its "
        f"self-localisation is not confident): position std {total:.3f} m with it "
        f"> {max_std_position} m"
    )


def tracking_lost(
    T_carried: np.ndarray,
    T_fresh: np.ndarray,
    kind: str,
    symmetry: Symmetry | None,
    position_radius: float,
    rotation_radius: float,
) -> str | None:
    """Why a carried posterior is lost (None: a fresh search agrees with it).

    In a sequence the filter starts from the previous frame's particles; each
    frame is also searched afresh, as an independent frame.  The carried
    posterior is lost when the two estimates lie more than
    ``position_radius`` apart, or (``xy_yaw`` and ``6dof``) are turned more
    than ``rotation_radius`` apart in a way the shape's symmetry does not hide.

    Args:
        T_carried: (4, 4) the carried filter's estimate, world frame [m].
        T_fresh: (4, 4) the fresh search's estimate [m].
        kind: the state space (``xy``, ``xy_yaw``, ``6dof``).
        symmetry: the object's symmetry (None: none).
        position_radius: [m].
        rotation_radius: [rad].
    """
    away = float(np.linalg.norm(T_carried[:3, 3] - T_fresh[:3, 3]))
    turned = 0.0 if kind == "xy" else turned_apart(T_carried[:3, :3], T_fresh[:3, :3], symmetry)
    if away <= position_radius and turned <= rotation_radius:
        return None
    return (
        f"tracking lost: the carried pose is {away * 100:.1f} cm and {np.degrees(turned):.0f} deg "
        "from a fresh search's; the fresh search is kept (not confirmed yet)"
    )
