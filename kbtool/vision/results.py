"""Recognition results as data: one frame as JSON-ready records, all frames as BOP estimates."""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.sensors.bop import Estimate
from kbtool.vision.recognition import FrameResult


def _mat(T: np.ndarray) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.asarray(T)]


def frame_json(r: FrameResult) -> dict[str, Any]:
    """One frame's results as JSON-ready data."""
    objs = []
    for o in r.objects:
        objs.append(
            {
                "instance": o.instance,
                "object": o.object,
                "obj_id": o.obj_id,
                "recognized": o.recognized,
                "reason": o.reason,
                "score": o.score,
                "top_weight": o.top_weight,
                "std": [float(x) for x in o.std],
                "likelihoods": o.likelihoods,
                "iterations": o.iterations,
                "seconds": o.seconds,
                "T_world_object": _mat(o.T_world_object),
                "R_m2c": [float(x) for x in o.T_cam_object[:3, :3].ravel()],
                "t_m2c": [float(x) for x in o.T_cam_object[:3, 3]],
            }
        )
    locs = []
    for loc in r.localization:
        locs.append(
            {
                "instance": loc.instance,
                "recognized": loc.recognized,
                "T_world_cam": _mat(loc.T_world_cam),
                "T_world_base": _mat(loc.T_world_base) if loc.T_world_base is not None else None,
                "error_position": loc.error_position,
                "error_rotation": loc.error_rotation,
                "correction_position": loc.correction_position,
                "correction_rotation": loc.correction_rotation,
                "reason": loc.reason,
                "std": [float(x) for x in loc.std],
            }
        )
    out: dict[str, Any] = {"im_id": r.im_id}
    if r.scene_id is not None:
        out["scene_id"] = r.scene_id
    if r.stamp is not None:
        out["stamp"] = r.stamp
    out |= {
        "time": r.seconds,
        "feature_time": r.feature_seconds,
        "objects": objs,
        "localization": locs,
    }
    if r.T_world_cam is not None and r.camera is not None:
        # the camera the frame was scored with (the 3D viewer draws it)
        cam = r.camera
        out["camera"] = {
            "T_world_cam": _mat(r.T_world_cam),
            "K": _mat(cam.K),
            "width": int(cam.width),
            "height": int(cam.height),
        }
    return out


def particle_arrays(r: FrameResult) -> dict[str, np.ndarray]:
    """A frame's final particles and 3D feature points, as arrays to save (``kbtool view``).

    Keys: ``<instance>/positions`` (N, 3) float32 world [m], ``<instance>/quats``
    (N, 4) xyzw, ``<instance>/weights`` (N,) normalised, and ``feature_points``
    (P, 3) world [m].
    """
    arrays: dict[str, np.ndarray] = {}
    for name, p in r.particles.items():
        arrays[f"{name}/positions"] = np.asarray(p.positions, dtype=np.float32)
        arrays[f"{name}/quats"] = np.asarray(p.quats, dtype=np.float32)
        arrays[f"{name}/weights"] = np.asarray(p.weights(), dtype=np.float32)
    if r.context is not None:
        arrays["feature_points"] = np.asarray(r.context.points_world(), dtype=np.float32)
    return arrays


def estimates(results: list[FrameResult]) -> list[Estimate]:
    """The BOP estimates of recognised objects with an object id."""
    out = []
    for r in results:
        for o in r.objects:
            if o.obj_id is None:
                continue
            out.append(
                Estimate(
                    r.im_id,
                    o.obj_id,
                    o.score if o.recognized else 0.0,
                    o.T_cam_object[:3, :3],
                    o.T_cam_object[:3, 3],
                    r.seconds,
                    o.instance,
                    r.scene_id or 0,
                )
            )
    return out
