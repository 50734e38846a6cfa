"""Benchmark: a real range scan as an RGB-D frame, 6-DoF from a wide prior through ``recognize``.

The scan ``rs1_normals.ply`` and the model ``parasaurolophus_6700.ply`` are
OpenCV's surface-matching sample data from Debian's ``opencv-doc`` (see
``benchmarks/range_scan_data.py``; its consensus reference pose is the
ground truth, ``benchmarks/range_scan_reference.json``).  The scan is turned
into one RGB-D frame in BOP layout: a pinhole camera at the scanner (OpenCV
axes: the scanner's -z is the camera's +z), each scan point written into the
pixel it projects to (the nearest wins), one pass of filling a pixel without
depth from its nearest neighbour in a 3 x 3 window, and a grey image shaded
by depth (the scan has no colour).  The model becomes a ``6dof`` object in a
throw-away knowledge base (colour and edge cues off: there is no colour and
the scan's outline is not the object's), prior spread 5 cm and pi rad.

For each of ``--seeds`` seeds the prior written to the world state is a
uniformly random rotation and a position 5 cm from the reference in a random
direction, and ``recognize_set`` (the task behind ``kbtool recognize``) runs
once per ``--init`` mode.  Reported per seed: ADD as a percentage of the
model's diameter, recognised or not and why, CPU seconds of the whole call
(knowledge loading and model preparation included; the one-off Open3D
import excluded).

    python benchmarks/scan_as_rgbd.py [--seeds 10] [--init auto global prior] [--keep DIR]

``--keep DIR`` keeps the set (``DIR/set``) and the knowledge (``DIR/kb``, its
world state holding the last seed's prior) for ``kbtool recognize DIR/set --kb
DIR/kb --objects dino``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.range_scan_data import DATA, MM, MODEL, REFERENCE, add, load_model, load_scan

#: Image size [px] and focal length [px] of the made-up camera (the scan fits inside).
WIDTH, HEIGHT, FOCAL = 640, 480, 900.0
#: Depth PNG unit: 0.1 mm (BOP depth_scale 0.1).
DEPTH_SCALE = 0.1

#: The scanner looks down its -z, the camera down its +z: a half turn about x.
T_CAM_SCAN = np.diag([1.0, -1.0, -1.0, 1.0])


def scan_to_rgbd(points_scan: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A depth image [m] (H, W), a BGR image (H, W, 3) and K (3, 3) from scan points (S, 3) [m]."""
    p = points_scan @ T_CAM_SCAN[:3, :3].T
    K = np.array([[FOCAL, 0, WIDTH / 2], [0, FOCAL, HEIGHT / 2], [0, 0, 1.0]])
    u = np.rint(K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2]).astype(int)
    v = np.rint(K[1, 1] * p[:, 1] / p[:, 2] + K[1, 2]).astype(int)
    ok = (p[:, 2] > 0) & (u >= 0) & (u < WIDTH) & (v >= 0) & (v < HEIGHT)
    depth = np.full((HEIGHT, WIDTH), np.inf)
    np.minimum.at(depth, (v[ok], u[ok]), p[ok, 2])
    # one pass of hole filling: an empty pixel takes its nearest neighbour's depth
    padded = np.pad(depth, 1, constant_values=np.inf)
    shifted = [
        padded[1 + dy : 1 + dy + HEIGHT, 1 + dx : 1 + dx + WIDTH]
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
    ]
    nearest = np.min(shifted, axis=0)
    depth = np.where(np.isfinite(depth), depth, nearest)
    depth[~np.isfinite(depth)] = 0.0
    valid = depth > 0
    z0, z1 = depth[valid].min(), depth[valid].max()
    grey = np.where(valid, 200 - 140 * (depth - z0) / max(z1 - z0, 1e-6), 20).astype(np.uint8)
    return depth, np.repeat(grey[..., None], 3, axis=2), K


def write_set(root: Path, depth: np.ndarray, bgr: np.ndarray, K: np.ndarray) -> None:
    """One-frame BOP-layout RGB-D set; the camera frame is the world frame."""
    from kbtool.sensors.images import write_color, write_depth

    write_color(root / "rgb" / "000000.png", bgr)
    write_depth(root / "depth" / "000000.png", np.rint(depth * 1000 / DEPTH_SCALE))
    cam = {
        "cam_K": K.ravel().tolist(),
        "depth_scale": DEPTH_SCALE,
        "cam_R_w2c": np.eye(3).ravel().tolist(),
        "cam_t_w2c": [0.0, 0.0, 0.0],
    }
    (root / "scene_camera.json").write_text(json.dumps({"0": cam}))


OBJECT_YAML = """kind: object
name: parasaurolophus
description: OpenCV's surface-matching sample model, 31 cm long (a laser-scanned toy).
mobility: movable
shape:
  type: mesh
  file: ../meshes/{model}
  scale: {scale}
  origin: {{xyz: {origin}}}
appearance:
  color: [0.6, 0.6, 0.6]
visual:
  shape: {{enabled: true, sigma: 0.003, gate: 0.01}}
  color: {{enabled: false}}
  edges: {{enabled: false}}
recognition:
  state: 6dof
  particles: 200
  iterations: 10
  spread: {{position: 0.05, rotation: 3.1416}}
  confidence: {{max_std_position: 0.01, max_std_rotation: 0.1, min_top_weight: 0.0}}
"""

ENVIRONMENT_YAML = """kind: environment
name: scan
description: The rs1 range scan seen as one RGB-D frame.
world_frame: world
instances:
  - name: dino
    object: objects/parasaurolophus.yaml
    pose: {xyz: [0.0, 0.0, 0.65]}
world_state: state/world_state.yaml
"""


def write_knowledge(root: Path, origin: np.ndarray) -> None:
    """A knowledge base holding the model as a 6dof object (its frame at the vertices' mean)."""
    import shutil

    (root / "objects").mkdir(parents=True)
    (root / "meshes").mkdir()
    shutil.copy(DATA / MODEL, root / "meshes" / MODEL)
    # the object frame is the mean of the vertices: the mesh sits at -origin in it
    (root / "objects" / "parasaurolophus.yaml").write_text(
        OBJECT_YAML.format(model=MODEL, scale=MM, origin=np.round(-origin, 7).tolist())
    )
    (root / "environment.yaml").write_text(ENVIRONMENT_YAML)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    from kbtool.geometry.transforms import quat_to_matrix

    q = rng.normal(size=4)
    return quat_to_matrix(q / np.linalg.norm(q))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--offset", type=float, default=0.05, help="prior position error [m]")
    parser.add_argument("--init", nargs="+", default=["auto"], help="--init modes to run")
    parser.add_argument(
        "--keep", type=Path, default=None, help="copy the set and knowledge (last prior) here"
    )
    args = parser.parse_args(argv)
    from kbtool import RecognitionOptions, load_knowledge, open_image_set, recognize_set
    from kbtool.knowledge.schema import Pose
    from kbtool.knowledge.schema.state import InstanceState
    from kbtool.knowledge.world_state import update_world_state
    from kbtool.vision.global_start import load_open3d

    load_open3d()  # the one-off import, kept out of the per-frame time
    ref = json.loads(REFERENCE.read_text())
    entry = next(s for s in ref["scans"] if s["scan"] == "rs1_normals.ply")
    T_true = T_CAM_SCAN @ np.asarray(entry["T_scan_model"])  # camera = world frame
    mesh, origin = load_model()
    verts = np.asarray(mesh.vertices)
    diameter = ref["model_diameter_m"]
    out: dict = {
        "experiment": "scan_as_rgbd",
        "scan": "rs1_normals.ply as one 640x480 RGB-D frame",
        "prior": f"uniformly random rotation, position {args.offset} m off in a random direction",
        "machine": "shared by several jobs (2 cores); wall time is unreliable, see cpu_s",
        "modes": {},
    }
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        depth, bgr, K = scan_to_rgbd(load_scan("rs1_normals.ply"))
        write_set(tmp_path / "set", depth, bgr, K)
        out["depth_pixels"] = int(np.count_nonzero(depth))
        kb_dir = tmp_path / "kb"
        write_knowledge(kb_dir, origin)
        for mode in args.init:
            rows = []
            for seed in range(args.seeds):
                rng = np.random.default_rng(seed)
                direction = rng.normal(size=3)
                direction /= np.linalg.norm(direction)
                prior = np.eye(4)
                prior[:3, :3] = _random_rotation(rng)
                prior[:3, 3] = T_true[:3, 3] + args.offset * direction
                kb = load_knowledge(kb_dir)
                update_world_state(
                    kb.world_state_path,
                    "scan",
                    {"dino": InstanceState(pose=Pose.from_matrix(prior))},
                )
                t, c = time.perf_counter(), time.process_time()
                kb = load_knowledge(kb_dir)
                opts = RecognitionOptions(objects=["dino"], init=mode, seed=seed)
                report = recognize_set(kb, open_image_set(tmp_path / "set"), opts, overlays=False)
                wall, cpu = time.perf_counter() - t, time.process_time() - c
                obj = report.frames[0].objects[0]
                rows.append(
                    {
                        "seed": seed,
                        "add_percent_of_diameter": round(
                            100 * add(obj.T_world_object, T_true, verts) / diameter, 2
                        ),
                        "prior_add_percent": round(100 * add(prior, T_true, verts) / diameter, 1),
                        "recognized": obj.recognized,
                        "reason": obj.reason,
                        "wall_s": round(wall, 2),
                        "cpu_s": round(cpu, 2),
                    }
                )
            adds = np.array([r["add_percent_of_diameter"] for r in rows])
            ok = adds < 10.0
            conf = np.array([r["recognized"] for r in rows])
            out["modes"][mode] = {
                "seeds": args.seeds,
                "add_under_10_percent": int(ok.sum()),
                "recognized": int(conf.sum()),
                "recognized_but_add_over_10_percent": int(np.sum(conf & ~ok)),
                "median_add_percent": round(float(np.median(adds)), 2),
                "cpu_s_median": round(float(np.median([r["cpu_s"] for r in rows])), 2),
                "cpu_s_max": round(float(max(r["cpu_s"] for r in rows)), 2),
                "per_seed": rows,
            }
        if args.keep is not None:
            import shutil

            shutil.copytree(tmp_path, args.keep, dirs_exist_ok=True)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
