"""Reference poses for the range-scan benchmark, by a consensus registration.

The scans ship without ground truth, so a reference pose is established here
by a procedure independent of what the benchmark tests (kbtool's global start
+ particle filter):

1. Both clouds thinned to 3 mm (the method under test: 5 mm); FPFH over
   15 mm; Open3D RANSAC on feature matches, with the mutual filter on odd
   seeds and off on even ones, 500,000 iterations (under test: 20,000),
   from ``--seeds`` seeds (16).
2. Every RANSAC answer is refined by coarse-to-fine point-to-plane ICP
   (6, 3, 1.5 mm) against the full-resolution scan and model.
3. The refined poses are clustered (within 2 mm and 1 deg).  The candidate is
   the cluster whose best member explains the most of the model (fitness: the
   share of model vertices within 1.5 mm of the scan).
4. ICP from many starts: 24 starts perturbed from the candidate (up to 20 deg
   and 2 cm) are refined the same way; the share that returns to it (within
   2 mm and 1 deg) measures its basin.
5. Accepted only if: inlier RMSE under 1.2 mm; fitness at least 0.25 (a full
   model seen from one side explains at most about half); at least half of
   the perturbed starts return; and its fitness is at least 1.3 times that of
   the best cluster lying more than 10 % of the diameter away (ADD).
6. A picture of the scan with the points the model explains (red), and the
   model's scanner-facing vertices (blue), is written beside the JSON for a
   person to check; ``confirmed_by_eye`` in the JSON records that check.

This is a consensus registration, not a surveyed ground truth: a reference
can be wrong in the same way for every start (a symmetric object, a model
that does not match the scan).  A scan whose best cluster fails the
thresholds gets ``"contains_model": false``, with the figures that failed.

    python benchmarks/range_scan_reference.py [--seeds 24]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.range_scan_data import (
    DATA,
    MODEL,
    REFERENCE,
    SCANS,
    add,
    diameter,
    load_model,
    load_scan,
)

VOXEL = 0.003
RANSAC_ITERATIONS = 500_000
PERTURBATIONS = 24
MIN_RETURN = 0.5
MIN_MARGIN = 1.3
MAX_RMSE = 0.0012
MIN_FITNESS = 0.25


def _cloud(o3d, pts: np.ndarray, voxel: float | None):
    c = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    if voxel:
        c = c.voxel_down_sample(voxel)
    c.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.006, max_nn=30))
    return c


def _icp(o3d, src, dst, T):
    reg = o3d.pipelines.registration
    for d in (0.006, 0.003, 0.0015):
        T = reg.registration_icp(
            src,
            dst,
            d,
            T,
            reg.TransformationEstimationPointToPlane(),
            reg.ICPConvergenceCriteria(max_iteration=60),
        ).transformation
    e = reg.evaluate_registration(src, dst, 0.0015, T)
    return np.asarray(T).copy(), float(e.fitness), float(e.inlier_rmse)


def _perturb(rng, T):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    ang = np.radians(rng.uniform(0, 20))
    from kbtool.geometry.transforms import axis_rotation

    P = np.eye(4)
    P[:3, :3] = axis_rotation(axis, ang)
    out = T.copy()
    c = T[:3, 3]
    out[:3, :3] = P[:3, :3] @ T[:3, :3]
    out[:3, 3] = c + rng.uniform(-0.02, 0.02, 3)
    return out


def reference_for(scan: str, mesh, seeds: int) -> dict:
    import open3d as o3d

    from kbtool.geometry.transforms import rotation_angle

    reg = o3d.pipelines.registration
    model_pts = np.asarray(mesh.vertices)
    scene = load_scan(scan)
    src_full = _cloud(o3d, model_pts, None)
    dst_full = _cloud(o3d, scene, None)
    src, dst = _cloud(o3d, model_pts, VOXEL), _cloud(o3d, scene, VOXEL)
    param = o3d.geometry.KDTreeSearchParamHybrid(radius=5 * VOXEL, max_nn=100)
    fs, fd = reg.compute_fpfh_feature(src, param), reg.compute_fpfh_feature(dst, param)
    rng = np.random.default_rng(12345)
    results = []
    for seed in range(seeds):
        o3d.utility.random.seed(1000 + seed)
        r = reg.registration_ransac_based_on_feature_matching(
            src,
            dst,
            fs,
            fd,
            seed % 2 == 1,
            1.5 * VOXEL,
            reg.TransformationEstimationPointToPoint(False),
            3,
            [
                reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
                reg.CorrespondenceCheckerBasedOnDistance(1.5 * VOXEL),
            ],
            reg.RANSACConvergenceCriteria(RANSAC_ITERATIONS, 0.9999),
        )
        results.append(_icp(o3d, src_full, dst_full, np.asarray(r.transformation)))

    def same(A, B):
        return (
            np.linalg.norm(A[:3, 3] - B[:3, 3]) < 0.002
            and np.degrees(rotation_angle(A[:3, :3].T @ B[:3, :3])) < 1.0
        )

    clusters: list[list[int]] = []
    for i, (T, _, _) in enumerate(results):
        for c in clusters:
            if same(T, results[c[0]][0]):
                c.append(i)
                break
        else:
            clusters.append([i])
    best = max(range(len(results)), key=lambda i: results[i][1])
    T, fit, rmse = results[best]
    back = [
        same(_icp(o3d, src_full, dst_full, _perturb(rng, T))[0], T) for _ in range(PERTURBATIONS)
    ]
    diam = diameter(model_pts)
    others = [f for (Ti, f, _) in results if add(Ti, T, model_pts) > 0.1 * diam]
    rival = max(others, default=0.0)
    margin = fit / rival if rival > 0 else float("inf")
    share = float(np.mean(back))
    ok = rmse < MAX_RMSE and fit >= MIN_FITNESS and share >= MIN_RETURN and margin >= MIN_MARGIN
    return {
        "scan": scan,
        "contains_model": bool(ok),
        "T_scan_model": np.round(T, 7).tolist(),
        "fitness_at_1.5mm": round(fit, 4),
        "inlier_rmse_m": round(rmse, 6),
        "ransac_seeds": seeds,
        "seeds_in_cluster": len(next(c for c in clusters if best in c)),
        "clusters": len(clusters),
        "perturbed_starts_returning": round(share, 3),
        "best_rival_fitness": round(rival, 4),
        "fitness_margin_over_rival": round(margin, 2) if np.isfinite(margin) else None,
    }


def picture(scan: str, mesh, T: np.ndarray, out: Path) -> None:
    """Left: scan points within 2 mm of the posed model in red.  Right: the model's
    vertices that face the scanner, in blue, over the scan."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.spatial import cKDTree

    pts = load_scan(scan)
    m = np.asarray(mesh.vertices) @ T[:3, :3].T + T[:3, 3]
    n = np.asarray(mesh.vertex_normals) @ T[:3, :3].T
    near = cKDTree(m).query(pts, distance_upper_bound=0.002)[0] < 0.002
    front = np.einsum("ij,ij->i", n, -m) > 0  # the scanner is at the origin
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.5))
    axes[0].scatter(pts[~near, 0], pts[~near, 1], s=0.2, c="0.65")
    axes[0].scatter(pts[near, 0], pts[near, 1], s=0.2, c="red")
    axes[0].set_title(f"{Path(scan).stem}: scan points within 2 mm of the model (red)")
    axes[1].scatter(pts[::2, 0], pts[::2, 1], s=0.2, c="0.65")
    axes[1].scatter(m[front, 0], m[front, 1], s=0.4, c="blue")
    axes[1].set_title("model vertices facing the scanner (blue) over the scan")
    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("x [m] (scanner frame)")
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=16)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    mesh, origin = load_model()
    out = {
        "what": "consensus registration (RANSAC + ICP from many starts), not surveyed ground truth",
        "procedure": "benchmarks/range_scan_reference.py (see its docstring)",
        "data": str(DATA),
        "package": "Debian opencv-doc (OpenCV surface_matching sample data)",
        "model": MODEL,
        "units": "metres; scans and model scaled from millimetres by 0.001",
        "model_origin": np.round(origin, 7).tolist(),
        "model_frame": "PLY coordinates in metres minus model_origin (mean of the mesh vertices)",
        "model_diameter_m": round(diameter(np.asarray(mesh.vertices)), 6),
        "thresholds": {
            "max_inlier_rmse_m": MAX_RMSE,
            "min_fitness": MIN_FITNESS,
            "min_share_returning": MIN_RETURN,
            "min_margin_over_rival": MIN_MARGIN,
        },
        "confirmed_by_eye": {},
        "scans": [],
    }
    for scan in SCANS:
        r = reference_for(scan, mesh, args.seeds)
        png = REFERENCE.with_name(f"range_scan_reference_{Path(scan).stem}.png")
        picture(scan, mesh, np.asarray(r["T_scan_model"]), png)
        r["picture"] = png.name
        out["scans"].append(r)
    out["seconds"] = round(time.perf_counter() - t0, 1)
    if REFERENCE.exists():  # keep the person's record of the pictures
        out["confirmed_by_eye"] = json.loads(REFERENCE.read_text()).get("confirmed_by_eye", {})
    REFERENCE.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
