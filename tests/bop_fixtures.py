"""A small two-scene BOP dataset made from the bundled sample (left images as rgb/)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

#: scene id -> sample frames in it; scene 49's scene_camera.json has no camera pose.
SCENES = {48: (0, 1, 2), 49: (3, 4)}


def make_bop_dataset(dst: Path, sample: Path, models_info: bool = True) -> Path:
    """Write ``dst/{camera.json, models/models_info.json, test/000048, test/000049}``."""
    cams = json.loads((sample / "scene_camera.json").read_text())
    gts = json.loads((sample / "scene_gt.json").read_text())
    k = cams["0"]["cam_K"]
    (dst / "models").mkdir(parents=True)
    (dst / "camera.json").write_text(
        json.dumps(
            {
                "fx": k[0],
                "fy": k[4],
                "cx": k[2],
                "cy": k[5],
                "width": 640,
                "height": 480,
                "depth_scale": cams["0"]["depth_scale"],
            }
        )
    )
    if models_info:
        # the cup and the tea bottle are turned about their z axis (BOP: diameter and offset in mm)
        info = {
            "1": {
                "diameter": 110.0,
                "symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 0]}],
            },
            "2": {
                "diameter": 230.0,
                "symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 0]}],
            },
        }
        (dst / "models" / "models_info.json").write_text(json.dumps(info))
    for scene, frames in SCENES.items():
        d = dst / "test" / f"{scene:06d}"
        (d / "rgb").mkdir(parents=True)
        (d / "depth").mkdir()
        sc, sg = {}, {}
        for new_id, old in enumerate(frames):
            shutil.copy(sample / "left" / f"{old:06d}.jpg", d / "rgb" / f"{new_id:06d}.jpg")
            shutil.copy(sample / "depth" / f"{old:06d}.png", d / "depth" / f"{new_id:06d}.png")
            entry = {k: v for k, v in cams[str(old)].items() if k not in ("cam_K", "depth_scale")}
            if scene == 49:
                entry = {k: v for k, v in entry.items() if not k.startswith("cam_")}
            sc[str(new_id)] = entry
            sg[str(new_id)] = gts[str(old)]
        (d / "scene_camera.json").write_text(json.dumps(sc))
        (d / "scene_gt.json").write_text(json.dumps(sg))
    return dst
