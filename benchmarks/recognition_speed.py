"""Benchmark: one particle-filter iteration and per-frame feature extraction (issue targets).

On a 640x480 stereo frame of the sample set, with N = 1000 particles of the cup
and all three cues (shape, colour, edges), this times:

- one iteration: every cue's vectorised log-likelihood for all particles, then
  resampling and diffusion (target <= 50 ms, goal 30 ms, on one core);
- feature extraction: KLT corners, stereo matching, Canny, straight lines, HSV
  (target <= 60 ms), and the per-frame cue tables (integral histogram, segment map);
- the plain per-particle reference loop (brute-force point-to-face distances,
  ``cv2.calcHist`` per box, every image segment for every piece), on a subset of
  particles and scaled to N, in the same process; both must be >= 20x faster.

Peak memory (``ru_maxrss``) must stay under 1 GB.

    python benchmarks/recognition_speed.py [--particles 1000] [--repeat 10]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=10)
    parser.add_argument("--reference-particles", type=int, default=20)
    args = parser.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import cv2

    cv2.setNumThreads(1)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import open_image_set
    from kbtool.vision.color_cue import color_log_likelihood_reference, projected_boxes
    from kbtool.vision.cue_models import CueOverrides, build_models
    from kbtool.vision.edge_cue import edge_log_likelihood_reference, project_pieces
    from kbtool.vision.features import extract_features
    from kbtool.vision.frame_context import FrameContext, cue_log_likelihoods
    from kbtool.vision.particle_filter import (
        StateSpace,
        diffuse,
        init_uniform,
        systematic_resample,
    )
    from kbtool.vision.shape_cue import shape_log_likelihood_reference

    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    frame = next(iter(open_image_set(REPO / "examples" / "kitchen_sample")))
    # three cues: the cup's knowledge leaves its edges off (and --cues only narrows),
    # so the edge cue is added here by hand
    from kbtool.knowledge.edges import auto_edges_with_normals
    from kbtool.knowledge.schema.visual import EdgeCue

    models = build_models(kb, "cup", CueOverrides())
    models.edges = EdgeCue()
    models.segments, models.segment_normals = auto_edges_with_normals(
        kb.geometry("cup").mesh, models.edges.feature_angle)
    extract_features(frame)  # warm-up
    feat_times, prep_times = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        feats = extract_features(frame)
        feat_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ctx = FrameContext(feats, frame.camera, frame.T_world_cam)
        prior = kb.instance("cup").T_world_object
        depth = float(np.linalg.norm(prior[:3, 3] - frame.T_world_cam[:3, 3]))
        ctx.integral(models, None)
        ctx.segments()
        ctx.pieces(models, depth)
        prep_times.append(time.perf_counter() - t0)
    rng = np.random.default_rng(0)
    plane, size = kb.support("bar_counter/top")
    space = StateSpace("xy", plane)
    p = init_uniform(prior, space, size, args.particles, rng)
    pts = ctx.points_world()
    pts = pts[np.linalg.norm(pts - plane[:3, 3], axis=1) < 0.8]
    iter_times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        lls = cue_log_likelihoods(p.matrices(), models, ctx, depth, pts)
        p.log_weights = np.sum(list(lls.values()), axis=0)
        idx = systematic_resample(p.weights(), rng)
        p.positions, p.quats = p.positions[idx], p.quats[idx]
        diffuse(p, space, 0.01, 0.05, rng)
        iter_times.append(time.perf_counter() - t0)
    # the plain way, on a subset of particles, scaled to N
    k = args.reference_particles
    T = p.matrices()[:k]
    t0 = time.perf_counter()
    shape_log_likelihood_reference(T, pts, frame.T_world_cam[:3, 3], kb.geometry("cup").mesh,
                                   models.shape.sigma, models.shape.gate)
    T_cam_obj = np.einsum("ij,njk->nik", ctx.T_cam_world, T)
    corners = np.einsum("nij,kj->nki", T_cam_obj[:, :3, :3], models.box) + T_cam_obj[:, None, :3, 3]
    uv, z, _ = frame.camera.project(corners)
    from kbtool.vision.color_cue import (
        bin_image,
        silhouette_bins_reference,
        silhouette_log_likelihood,
    )

    if models.color.window == "box":
        boxes = projected_boxes(uv, z, frame.camera.width, frame.camera.height,
                                models.color.box_scale)
        color_log_likelihood_reference(boxes, models.color_model,
                                       bin_image(feats.hsv, models.color), stride=1)
    else:
        silhouette_log_likelihood(silhouette_bins_reference(
            T_cam_obj, models.surface_samples, models.surface_normals, frame.camera.K,
            bin_image(feats.hsv, models.color), None), models.color_model)
    p0, p1, use = project_pieces(ctx.pieces(models, depth), T_cam_obj, frame.camera)
    e = models.edges
    edge_log_likelihood_reference(p0, p1, use, feats.segments, e.sigma, e.d_thr, e.a_thr,
                                  e.max_dist)
    ref_iter = (time.perf_counter() - t0) * args.particles / k
    it, ft = float(np.median(iter_times)), float(np.median(feat_times))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    result = {
        "benchmark": "recognition_speed", "image": f"{frame.camera.width}x{frame.camera.height}",
        "particles": args.particles, "cues": models.enabled, "points": len(pts),
        "edge_pieces": int(ctx.pieces(models, depth).pieces.shape[0]),
        "iteration_s": round(it, 4), "iteration_target_s": 0.05,
        "feature_extraction_s": round(ft, 4), "feature_target_s": 0.06,
        "feature_steps_s": {k2: round(v, 4) for k2, v in feats.timings.items()},
        "cue_tables_s": round(float(np.median(prep_times)), 4),
        "reference_iteration_s": round(ref_iter, 3),
        "reference_scaled_from_particles": k,
        "iteration_speedup_vs_reference": round(ref_iter / it, 1),
        "peak_memory_mb": round(peak_mb, 1),
        "pass": it <= 0.05 and ft <= 0.06 and ref_iter / it >= 20 and peak_mb < 1024,
    }
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
