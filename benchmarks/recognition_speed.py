"""Benchmark: per-frame feature extraction and a whole recognition frame (issue 10 item 8).

The two figures issue 10 asks for, on the bundled sample seen as an RGB-D set
(its registered dense depth image, ``depth_stride`` sampling and voxel thinning,
the default recognition path for depth), on one core (OpenCV, OpenMP and BLAS
limited to one thread):

1. ``features``: :func:`kbtool.vision.features.extract_features` of one frame
   (dense depth points, HSV, Canny and straight lines; target <= 60 ms);
2. ``frame``: features plus every movable object of the knowledge, 1000
   particles, at most 15 iterations, i.e. one :meth:`Recognizer.process`
   (occluder depth map, every filter, the second-mode and confidence checks;
   target <= 1 s).  Also the share of that frame's time each step takes
   (features, occluder depth map, each cue, the second-mode search, the
   filter's bookkeeping), from a profiled run of one frame.

Each is the median over ``--frames`` sample frames (after a warm-up frame that
builds the models), in wall and CPU seconds (``time.process_time``).  The
machine is shared, so each figure is also given as a ratio to a *reference*
timed in the same process: a fixed OpenCV + numpy workload of about the same
kind (colour conversion, blur, Canny, a matrix product), run before and after;
the ratio moves much less with the load than the seconds do.  The targets are
judged on CPU seconds.

Also printed, as before: stereo feature extraction (sparse corners, and dense
SGBM), one particle-filter iteration of the cup with three cues and the plain
per-particle reference loop scaled to N (target >= 20x slower), and peak memory.

    python benchmarks/recognition_speed.py [--frames 5] [--particles 1000] [--iterations 15]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

# before numpy is imported: OpenBLAS reads these once, when it loads
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def _timed(fn: Callable[[], Any], repeat: int) -> tuple[float, float]:
    """Median wall and CPU seconds of ``fn()`` over ``repeat`` calls."""
    walls, cpus = [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus)


def reference_workload(bgr: np.ndarray) -> None:
    """A fixed OpenCV + numpy workload, the yardstick of this machine's speed right now."""
    import cv2

    a = np.random.default_rng(0).standard_normal((300, 300))
    for _ in range(5):
        gray = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
        cv2.Canny(cv2.GaussianBlur(gray, (5, 5), 1.0), 40, 120)
        a = np.tanh(a @ a.T / 300.0)


def _rgbd(frame: Any) -> Any:
    """The stereo sample frame seen as RGB-D: colour plus its registered depth image."""
    return replace(frame, right_bgr=None, stereo=None)


def _iteration_figures(kb: Any, frame: Any, args: argparse.Namespace) -> dict[str, Any]:
    """One filter iteration of the cup, three cues, against the plain reference loop."""
    from kbtool.knowledge.edges import auto_edges_with_normals
    from kbtool.knowledge.schema.visual import EdgeCue
    from kbtool.vision.color_cue import (
        bin_image,
        color_log_likelihood_reference,
        projected_boxes,
        silhouette_bins_reference,
        silhouette_log_likelihood,
    )
    from kbtool.vision.cue_models import CueOverrides, build_models
    from kbtool.vision.edge_cue import edge_log_likelihood_reference, project_pieces
    from kbtool.vision.features import extract_features
    from kbtool.vision.frame_context import FrameContext, cue_log_likelihoods
    from kbtool.vision.particle_filter import StateSpace, diffuse, init_uniform, systematic_resample
    from kbtool.vision.shape_cue import shape_log_likelihood_reference

    # the cup's knowledge leaves its edges off (and --cues only narrows), so the
    # edge cue is added here by hand
    models = build_models(kb, "cup", CueOverrides())
    models.edges = EdgeCue()
    models.segments, models.segment_normals = auto_edges_with_normals(
        kb.geometry("cup").mesh, models.edges.feature_angle
    )
    feats = extract_features(frame)
    ctx = FrameContext(feats, frame.camera, frame.T_world_cam)
    prior = kb.instance("cup").T_world_object
    depth = float(np.linalg.norm(prior[:3, 3] - frame.T_world_cam[:3, 3]))
    tables = _timed(
        lambda: (ctx.integral(models, None), ctx.segments(), ctx.pieces(models, depth)), 1
    )
    rng = np.random.default_rng(0)
    plane, size = kb.support("bar_counter/top")
    space = StateSpace("xy", plane)
    p = init_uniform(prior, space, size, args.particles, rng)
    pts = ctx.points_world()
    pts = pts[np.linalg.norm(pts - plane[:3, 3], axis=1) < 0.8]

    def iteration() -> None:
        lls = cue_log_likelihoods(p.matrices(), models, ctx, depth, pts)
        p.log_weights = np.sum(list(lls.values()), axis=0)
        idx = systematic_resample(p.weights(), rng)
        p.positions, p.quats = p.positions[idx], p.quats[idx]
        diffuse(p, space, 0.01, 0.05, rng)

    it_wall, it_cpu = _timed(iteration, 10)
    k = args.reference_particles
    T = p.matrices()[:k]
    t0 = time.perf_counter()
    shape_log_likelihood_reference(
        T,
        pts,
        frame.T_world_cam[:3, 3],
        kb.geometry("cup").mesh,
        models.shape.sigma,
        models.shape.gate,
    )
    T_cam_obj = np.einsum("ij,njk->nik", ctx.T_cam_world, T)
    bins = bin_image(feats.hsv, models.color)
    if models.color.window == "box":
        corners = (
            np.einsum("nij,kj->nki", T_cam_obj[:, :3, :3], models.box) + T_cam_obj[:, None, :3, 3]
        )
        uv, z, _ = frame.camera.project(corners)
        boxes = projected_boxes(
            uv, z, frame.camera.width, frame.camera.height, models.color.box_scale
        )
        color_log_likelihood_reference(boxes, models.color_model, bins, stride=1)
    else:
        silhouette_log_likelihood(
            silhouette_bins_reference(
                T_cam_obj,
                models.surface_samples,
                models.surface_normals,
                frame.camera.K,
                bins,
                None,
            ),
            models.color_model,
        )
    p0, p1, use = project_pieces(ctx.pieces(models, depth), T_cam_obj, frame.camera)
    e = models.edges
    edge_log_likelihood_reference(
        p0, p1, use, feats.segments, e.sigma, e.d_thr, e.a_thr, e.max_dist
    )
    ref_iter = (time.perf_counter() - t0) * args.particles / k
    return {
        "cues": models.enabled,
        "points": len(pts),
        "iteration_wall_s": round(it_wall, 4),
        "iteration_cpu_s": round(it_cpu, 4),
        "iteration_target_s": 0.05,
        "cue_tables_s": round(tables[0], 4),
        "reference_loop_iteration_s": round(ref_iter, 3),
        "reference_loop_scaled_from_particles": k,
        "iteration_speedup_vs_reference_loop": round(ref_iter / it_wall, 1),
    }


#: What the whole-frame breakdown reports: label -> (module file, function) whose
#: cumulative time counts (the sample projection falls in whichever cue runs first).
BREAKDOWN = {
    "features": [("features.py", "extract_features")],
    "occluder_depth_map": [("raycast.py", "depth_map")],
    "shape_points": [("shape_cue.py", "shape_log_likelihood")],
    "shape_depth_coverage": [("shape_cue.py", "coverage_log_likelihood")],
    "colour": [
        ("color_cue.py", "silhouette_bins"),
        ("color_cue.py", "silhouette_log_likelihood"),
        ("color_cue.py", "color_log_likelihood"),
    ],
    "edges": [("edge_cue.py", "project_pieces"), ("edge_cue.py", "edge_log_likelihood")],
    "second_mode_search": [("confidence.py", "second_mode")],
    "filter_bookkeeping": [
        ("particle_filter.py", "summarize"),
        ("particle_filter.py", "diffuse"),
        ("particle_filter.py", "systematic_resample"),
    ],
}


def _breakdown(rec: Any, frame: Any) -> dict[str, float]:
    """Shares of one whole frame's time by step, from cProfile (which slows every step)."""
    import cProfile
    import pstats

    rec.reset([0, frame.im_id])
    prof = cProfile.Profile()
    prof.enable()
    rec.process(frame)
    prof.disable()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    total = max(ct for (_, _, name), (_, _, _, ct, _) in stats.items() if name == "process")
    out = {}
    for label, funcs in BREAKDOWN.items():
        t = sum(
            v[3]
            for (path, _, name), v in stats.items()
            if any(path.endswith("/" + f) and name == n for f, n in funcs)
        )
        out[label] = round(t / total, 3)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--particles", type=int, default=1000)
    parser.add_argument("--iterations", type=int, default=15)
    parser.add_argument("--repeat", type=int, default=5, help="feature extractions per frame")
    parser.add_argument("--reference-particles", type=int, default=20)
    args = parser.parse_args(argv)
    import cv2

    cv2.setNumThreads(1)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import open_image_set
    from kbtool.vision.features import FeatureParams, extract_features
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    load_before = os.getloadavg()
    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    frames = [f for f in open_image_set(REPO / "examples" / "kitchen_sample")]
    frames = frames[: args.frames + 1]
    stereo = frames[1:]
    rgbd = [_rgbd(f) for f in frames]
    ref_before = _timed(lambda: reference_workload(frames[0].bgr), 5)

    def features(fs: list, params: FeatureParams | None = None) -> tuple[float, float, Any]:
        extract_features(fs[0], params)  # warm-up
        out = [_timed(lambda f=f: extract_features(f, params), args.repeat) for f in fs]
        return (
            statistics.median(o[0] for o in out),
            statistics.median(o[1] for o in out),
            extract_features(fs[0], params),
        )

    f_wall, f_cpu, f_one = features(rgbd[1:])
    s_wall, s_cpu, s_one = features(stereo)
    sg_wall, sg_cpu, _ = features(stereo, FeatureParams(stereo_dense=True))

    rec = Recognizer(
        kb,
        RecognitionOptions(
            particles=args.particles, iterations=args.iterations, seed=0, frames="independent"
        ),
    )
    rec.process(rgbd[0])  # warm-up: occluder scene, caches
    walls, cpus, iters, steps = [], [], [], []
    for f in rgbd[1:]:
        rec.reset([0, f.im_id])
        w, c = time.perf_counter(), time.process_time()
        r = rec.process(f)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
        iters.append({o.instance: o.iterations for o in r.objects})
        steps.append({"features": r.feature_seconds} | {o.instance: o.seconds for o in r.objects})
    fr_wall, fr_cpu = statistics.median(walls), statistics.median(cpus)
    ref_after = _timed(lambda: reference_workload(frames[0].bgr), 5)
    shares = _breakdown(rec, rgbd[1])
    ref_cpu = (ref_before[1] + ref_after[1]) / 2
    ref_wall = (ref_before[0] + ref_after[0]) / 2
    iteration = _iteration_figures(kb, stereo[0], args)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    median_steps = {k: round(statistics.median(s[k] for s in steps), 4) for k in steps[0]}

    def figure(wall: float, cpu: float) -> dict[str, float]:
        return {
            "wall_s": round(wall, 4),
            "cpu_s": round(cpu, 4),
            "cpu_over_reference": round(cpu / ref_cpu, 3),
        }

    result = {
        "benchmark": "recognition_speed",
        "image": f"{frames[0].camera.width}x{frames[0].camera.height}",
        "frames": len(rgbd) - 1,
        "objects": rec.targets,
        "particles": args.particles,
        "max_iterations": args.iterations,
        "reference_workload_wall_s": round(ref_wall, 4),
        "reference_workload_cpu_s": round(ref_cpu, 4),
        "reference_workload_cpu_before_after_s": [round(ref_before[1], 4), round(ref_after[1], 4)],
        "rgbd_features": figure(f_wall, f_cpu)
        | {
            "target_s": 0.06,
            "points_before_thinning": len(f_one.points),
            "steps_s": {k: round(v, 4) for k, v in f_one.timings.items()},
        },
        "rgbd_frame": figure(fr_wall, fr_cpu)
        | {
            "target_s": 1.0,
            "median_seconds_per_step": median_steps,
            "iterations_run": iters,
            "share_of_frame_by_step_cprofile": shares,
        },
        "stereo_features_sparse": figure(s_wall, s_cpu)
        | {
            "points": len(s_one.points),
            "steps_s": {k: round(v, 4) for k, v in s_one.timings.items()},
        },
        "stereo_features_sgbm": figure(sg_wall, sg_cpu),
        "cup_iteration_three_cues": iteration,
        "peak_memory_mb": round(peak_mb, 1),
        "load_average_before": load_before,
        "load_average_after": os.getloadavg(),
    }
    result["pass"] = {
        "features_le_60ms_cpu": f_cpu <= 0.06,
        "frame_le_1s_cpu": fr_cpu <= 1.0,
        "iteration_le_50ms_cpu": iteration["iteration_cpu_s"] <= 0.05,
        "reference_loop_ge_20x": iteration["iteration_speedup_vs_reference_loop"] >= 20,
        "memory_lt_1gb": peak_mb < 1024,
    }
    print(json.dumps(result, indent=1))
    print(
        f"RGB-D (dense depth), one core: features {f_cpu * 1e3:.0f} ms CPU / {f_wall * 1e3:.0f} ms "
        f"wall (target 60 ms; {f_cpu / ref_cpu:.2f}x the reference workload); whole frame "
        f"({len(rec.targets)} objects, {args.particles} particles, <= {args.iterations} "
        f"iterations) {fr_cpu:.2f} s CPU / {fr_wall:.2f} s wall (target 1 s; "
        f"{fr_cpu / ref_cpu:.2f}x the reference); reference workload {ref_cpu * 1e3:.0f} ms CPU; "
        f"load average {load_before[0]:.1f} -> {os.getloadavg()[0]:.1f} (shared machine)"
    )
    return 0 if all(result["pass"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
