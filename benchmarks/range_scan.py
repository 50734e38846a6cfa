"""Benchmark: 6-DoF recognition in real cluttered range scans from a wide prior.

The scans and the model are OpenCV's surface-matching sample data, shipped by
Debian's ``opencv-doc`` (see ``benchmarks/range_scan_data.py``).  For every
scan that the reference file says contains the model, and for each of
``--seeds`` seeds, the prior is a uniformly random rotation and a position
5 cm from the reference position in a random direction; kbtool's library path
for scans (:func:`kbtool.vision.cloud_recognition.recognize_cloud`: the
global start, Open3D FPFH + RANSAC, then the particle filter with the shape
cue, then a last ICP polish) estimates the pose; the ADD of the global start's
best hypothesis alone and of the prior are reported beside it.  Reported per
seed: ADD as a percentage of the model's diameter, wall and CPU seconds for
the frame (model preparation and the one-off Open3D import excluded, reported
apart), the confidence flag and reason.  Scans without an accepted reference
are not scored; kbtool's verdict on them (searching the whole scan) is
listed.  Speed is also given as a ratio to a fixed numpy workload timed in
the same process (the brute-force inlier count), since the machine is shared.

The reference poses are a consensus registration
(``benchmarks/range_scan_reference.py``), not surveyed ground truth.  The
figures are reported as measured; the speed defaults were cut once after a
first run (README, "Global 6-DoF start"), nothing was tuned for accuracy.

    python benchmarks/range_scan.py [--seeds 10] [--offset 0.05]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.range_scan_data import REFERENCE, add, load_model, load_scan


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    from kbtool.geometry.transforms import quat_to_matrix

    q = rng.normal(size=4)
    return quat_to_matrix(q / np.linalg.norm(q))


def _reference_workload() -> float:
    """Seconds of a fixed numpy job (the brute-force inlier count), best of three."""
    from kbtool.vision.global_start import score_poses_reference

    rng = np.random.default_rng(0)
    model, scan = rng.uniform(-0.1, 0.1, (1000, 3)), rng.uniform(-0.2, 0.2, (2000, 3))
    poses = np.repeat(np.eye(4)[None], 10, axis=0)
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        score_poses_reference(poses, model, scan, 0.003)
        best = min(best, time.perf_counter() - t)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--offset", type=float, default=0.05, help="prior position error [m]")
    parser.add_argument(
        "--unscored-seeds", type=int, default=3, help="runs on scans without a reference"
    )
    args = parser.parse_args(argv)
    from kbtool.vision.cloud_recognition import CloudModel, CloudOptions, recognize_cloud
    from kbtool.vision.global_start import load_open3d

    ref = json.loads(REFERENCE.read_text())
    t = time.perf_counter()
    load_open3d()  # the one-off import, kept out of the per-frame time
    import_s = time.perf_counter() - t
    t = time.perf_counter()
    mesh, _ = load_model()
    options = CloudOptions()
    model = CloudModel.build(mesh, options.gate)
    model_s = time.perf_counter() - t
    verts = np.asarray(mesh.vertices)
    diameter = ref["model_diameter_m"]
    ref_before = _reference_workload()
    out: dict = {
        "experiment": "range_scan",
        "reference_poses": ref["what"],
        "model": ref["model"],
        "model_diameter_m": diameter,
        "prior": f"uniformly random rotation, position {args.offset} m off in a random direction",
        "open3d_import_s": round(import_s, 2),
        "model_preparation_s": round(model_s, 2),
        "machine": "shared by several jobs (2 cores); wall time is unreliable, see cpu_s",
        "scans": [],
    }
    for entry in ref["scans"]:
        if not entry["contains_model"]:
            # not scored (no reference): only what kbtool says, searching the whole scan
            scan = load_scan(entry["scan"])
            verdicts = []
            for seed in range(args.unscored_seeds):
                r = recognize_cloud(model, scan, None, 0.0, options, np.random.default_rng(seed))
                verdicts.append({"seed": seed, "recognized": r.recognized, "reason": r.reason})
            out["scans"].append(
                {
                    "scan": entry["scan"],
                    "not_scored": "the reference procedure found no accepted pose of the model",
                    "recognized": sum(v["recognized"] for v in verdicts),
                    "seeds": args.unscored_seeds,
                    "verdicts": verdicts,
                }
            )
            continue
        T_ref = np.asarray(entry["T_scan_model"])
        scan = load_scan(entry["scan"])
        rows = []
        for seed in range(args.seeds):
            rng = np.random.default_rng(seed)
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            prior = np.eye(4)
            prior[:3, :3] = _random_rotation(rng)
            prior[:3, 3] = T_ref[:3, 3] + args.offset * direction
            t, c = time.perf_counter(), time.process_time()
            r = recognize_cloud(model, scan, prior[:3, 3], args.offset, options, rng)
            wall, cpu = time.perf_counter() - t, time.process_time() - c
            top = r.hypotheses[0].T_scene_model
            rows.append(
                {
                    "seed": seed,
                    "add_percent_of_diameter": round(
                        100 * add(r.T_scene_model, T_ref, verts) / diameter, 2
                    ),
                    "global_start_only_add_percent": round(
                        100 * add(top, T_ref, verts) / diameter, 2
                    ),
                    "prior_add_percent": round(100 * add(prior, T_ref, verts) / diameter, 1),
                    "wall_s": round(wall, 2),
                    "cpu_s": round(cpu, 2),
                    "recognized": r.recognized,
                    "reason": r.reason,
                    "fitness": round(r.fitness, 3),
                }
            )
        adds = np.array([x["add_percent_of_diameter"] for x in rows])
        ok = adds < 10.0
        conf = np.array([x["recognized"] for x in rows])
        walls = np.array([x["wall_s"] for x in rows])
        out["scans"].append(
            {
                "scan": entry["scan"],
                "seeds": args.seeds,
                "add_under_10_percent": int(ok.sum()),
                "recognized": int(conf.sum()),
                "recognized_but_add_over_10_percent": int(np.sum(conf & ~ok)),
                "median_add_percent": round(float(np.median(adds)), 2),
                "wall_s_median": round(float(np.median(walls)), 2),
                "wall_s_max": round(float(walls.max()), 2),
                "cpu_s_median": round(float(np.median([x["cpu_s"] for x in rows])), 2),
                "per_seed": rows,
            }
        )
    ref_after = _reference_workload()
    ref_s = min(ref_before, ref_after)
    out["reference_workload_s"] = round(ref_s, 4)
    for s in out["scans"]:
        if "wall_s_median" in s:
            s["wall_median_over_reference"] = round(s["wall_s_median"] / ref_s, 1)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
