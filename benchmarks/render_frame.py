"""Benchmark: rendering one 640x480 RGB-D frame of the kitchen (target: under 1 s).

The reference, in the same process, casts the frame's rays (every 16th pixel,
scaled by 16: the plain path cannot hold all rays in memory) with trimesh's
plain numpy intersector instead of Embree, ray casting alone, so the ratio
says what the accelerated path buys on this machine.

    python benchmarks/render_frame.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--target", type=float, default=1.0)
    args = parser.parse_args(argv)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.render_scene import build_scene
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.knowledge.spots import nearest_spot
    from kbtool.knowledge.viewpoints import stereo_views
    from kbtool.scene.raycast import render_view
    from kbtool.scene.shading import Lighting, Sensor, Texture
    from kbtool.sensors.calibration import read_calibration
    from kbtool.sensors.camera import PinholeCamera
    from kbtool.tasks.render_set import default_targets

    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    robot = load_robot(REPO / "robots" / "kbhumanoid.yaml")
    camera = PinholeCamera.from_calibration(read_calibration(robot.calibration_path("left")))
    target = np.mean([kb.instance(n).T_world_object[:3, 3] for n in default_targets(kb)], axis=0)
    rng = np.random.default_rng(0)
    (T,) = stereo_views(robot, kb.spot(nearest_spot(kb, target)), target, 0.07, rng, 1)
    scene = build_scene(kb)
    lighting, sensor, texture = Lighting(), Sensor(), Texture()
    render_view(scene, camera, T, lighting, sensor, texture, rng)  # warm-up
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        s = build_scene(kb)
        render_view(s, camera, T, lighting, sensor, texture, rng)
        times.append(time.perf_counter() - t0)
    from trimesh.ray.ray_triangle import RayMeshIntersector

    # The plain intersector needs too much memory for 307,200 rays at once: time every
    # 16th pixel and scale up by 16 (reported as such).
    rays = camera.pixel_rays()[::4, ::4].reshape(-1, 3) @ T[:3, :3].T
    origins = np.broadcast_to(T[:3, 3], rays.shape).copy()
    t0 = time.perf_counter()
    RayMeshIntersector(scene.mesh).intersects_first(origins, rays)
    ref = (time.perf_counter() - t0) * 16
    best = min(times)
    result = {"benchmark": "render_frame", "image": "640x480 RGB-D",
              "frame_s": round(best, 4), "frame_median_s": round(float(np.median(times)), 4),
              "reference_numpy_raycast_only_s (1/16 of the rays, x16)": round(ref, 4),
              "ratio_vs_reference": round(best / ref, 3), "target_s": args.target,
              "pass": best < args.target}
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
