"""BOP-form ground truth and kbtool image-set folders of the realistic benchmark.

Writes, for one camera sequence under one light, two sets kbtool reads:

- ``rgbd/``: ``rgb/NNNNNN.png``, ``depth/NNNNNN.png`` (uint16, ``depth_scale`` 0.1:
  units of 0.1 mm), ``scene_camera.json``, ``scene_gt.json``, ``mask_visib/``.
- ``stereo/``: ``left/``, ``right/`` (a rectified pair), ``left.yaml``, ``right.yaml``
  (ROS camera_info, the right projection carries ``-f * baseline``),
  ``scene_camera.json`` (poses), ``scene_gt.json``, ``mask_visib/``.

Both carry ``camera_prior.json``: the wrong camera prior (the true pose moved by the
recorded offset) beside the truth, so self-localisation can be scored.
BOP convention: ``cam_R_w2c``/``cam_t_w2c`` and ``cam_R_m2c``/``cam_t_m2c``, translations
in mm, rotations row-major.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

DEPTH_SCALE = 0.1  # [mm per depth unit]


def scene_camera_entry(K: np.ndarray, T_world_cam: np.ndarray, depth: bool) -> dict:
    """One ``scene_camera.json`` entry: ``K`` (3, 3) [px], ``T_world_cam`` (4, 4) [m]."""
    T_cw = np.linalg.inv(T_world_cam)
    entry = {
        "cam_K": K.reshape(-1).tolist(),
        "cam_R_w2c": T_cw[:3, :3].reshape(-1).tolist(),
        "cam_t_w2c": (T_cw[:3, 3] * 1000.0).tolist(),
    }
    if depth:
        entry["depth_scale"] = DEPTH_SCALE
    return entry


def scene_gt_entries(
    T_world_cam: np.ndarray, poses: dict[str, np.ndarray], ids: dict[str, int]
) -> list:
    """``scene_gt.json`` entries of one image: the objects in ``ids`` (instance -> obj_id)."""
    T_cw = np.linalg.inv(T_world_cam)
    out = []
    for name, oid in ids.items():
        T = T_cw @ poses[name]
        out.append(
            {
                "cam_R_m2c": T[:3, :3].reshape(-1).tolist(),
                "cam_t_m2c": (T[:3, 3] * 1000.0).tolist(),
                "obj_id": oid,
                "instance": name,
            }
        )
    return out


def offset_pose(T_world_cam: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """(4, 4) the camera pose moved by ``offset`` (6,): world dx, dy, dz [m], then
    roll, pitch, yaw [deg] applied in the world frame about the camera's centre."""
    from scipy.spatial.transform import Rotation

    T = T_world_cam.copy()
    T[:3, :3] = Rotation.from_euler("xyz", offset[3:], degrees=True).as_matrix() @ T[:3, :3]
    T[:3, 3] = T[:3, 3] + offset[:3]
    return T


def depth_png(depth: np.ndarray) -> np.ndarray:
    """(H, W) uint16 BOP depth image from depth [m] at DEPTH_SCALE (0 stays 0)."""
    units = np.round(depth * 1000.0 / DEPTH_SCALE)
    return np.clip(units, 0, 65535).astype(np.uint16)


def calibration_yaml(name: str, K: np.ndarray, width: int, height: int, tx: float) -> str:
    """ROS camera_info YAML of a rectified camera; ``tx`` = -f * baseline [px m]."""
    P = np.hstack([K, [[tx], [0.0], [0.0]]])

    def mat(rows: int, cols: int, data: np.ndarray) -> str:
        vals = ", ".join(repr(float(v)) for v in np.asarray(data).reshape(-1))
        return f"  rows: {rows}\n  cols: {cols}\n  data: [{vals}]\n"

    return (
        f"image_width: {width}\nimage_height: {height}\ncamera_name: {name}\n"
        f"camera_matrix:\n{mat(3, 3, K)}distortion_model: plumb_bob\n"
        f"distortion_coefficients:\n{mat(1, 5, np.zeros(5))}"
        f"rectification_matrix:\n{mat(3, 3, np.eye(3))}projection_matrix:\n{mat(3, 4, P)}"
    )


def write_sets(
    root: Path,
    frames: list[dict],
    K: np.ndarray,
    baseline: float,
    poses: dict[str, np.ndarray],
    ids: dict[str, int],
    offset: np.ndarray,
    info: dict,
) -> dict[str, Path]:
    """Write the ``rgbd`` and ``stereo`` sets of one sequence under ``root``.

    ``frames``: per image a dict with ``left``, ``right`` (H, W, 3) uint8 BGR,
    ``depth`` (H, W) [m] (noisy, 0 = none), ``labels`` (H, W) int (obj_id, 0 = other)
    and ``T_world_cam`` (4, 4).  Returns layout -> folder.
    """
    import cv2

    H, W = frames[0]["left"].shape[:2]
    sets = {}
    for layout in ("rgbd", "stereo"):
        d = root / layout
        color_dirs = ["rgb"] if layout == "rgbd" else ["left", "right"]
        for sub in [*color_dirs, "mask_visib", *(["depth"] if layout == "rgbd" else [])]:
            (d / sub).mkdir(parents=True, exist_ok=True)
        cams, gts, priors = {}, {}, {}
        for i, f in enumerate(frames):
            name = f"{i:06d}.png"
            if layout == "rgbd":
                cv2.imwrite(str(d / "rgb" / name), f["left"])
                cv2.imwrite(str(d / "depth" / name), depth_png(f["depth"]))
            else:
                cv2.imwrite(str(d / "left" / name), f["left"])
                cv2.imwrite(str(d / "right" / name), f["right"])
            for k, oid in enumerate(ids.values()):
                mask = (f["labels"] == oid).astype(np.uint8) * 255
                cv2.imwrite(str(d / "mask_visib" / f"{i:06d}_{k:06d}.png"), mask)
            cams[str(i)] = scene_camera_entry(K, f["T_world_cam"], layout == "rgbd")
            gts[str(i)] = scene_gt_entries(f["T_world_cam"], poses, ids)
            priors[str(i)] = scene_camera_entry(K, offset_pose(f["T_world_cam"], offset), False)
        (d / "scene_camera.json").write_text(json.dumps(cams, indent=1))
        (d / "scene_gt.json").write_text(json.dumps(gts, indent=1))
        (d / "camera_prior.json").write_text(
            json.dumps({"offset_m_deg": [float(v) for v in offset], "cameras": priors}, indent=1)
        )
        if layout == "stereo":
            (d / "left.yaml").write_text(calibration_yaml("left", K, W, H, 0.0))
            (d / "right.yaml").write_text(calibration_yaml("right", K, W, H, -K[0, 0] * baseline))
        (d / "render_info.json").write_text(json.dumps({**info, "layout": layout}, indent=1))
        sets[layout] = d
    return sets
