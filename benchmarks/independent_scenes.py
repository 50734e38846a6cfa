"""Benchmark: recognition on scenes kbtool did not make (MuJoCo renders, a real mug mesh).

Scenes come from :mod:`independent.mujoco_scenes`: MuJoCo draws a speckled
table with pybullet_data's handled mug (zlib licence), a green bottle of the
mug's radius (the silhouette distractor) and a red box of the mug's colour (the
colour distractor, unknown to kbtool), under normal and dim warm light, from
random camera poses; every frame is drawn on its own.  Each frame is written
both as an RGB-D set (noisy depth) and as a stereo set (6 cm baseline).

The knowledge is ``benchmarks/independent/knowledge`` (copied to a temporary
folder); its colour histograms are learned anew from separate training frames
(other seeds, both lights) through the engine's own object masks.  Then the mug
and the bottle are recognised with the knowledge's own cues (shape + colour,
state ``xy``, uniform start over the table top), frames independent.

Figures per (RGB-D | stereo) x (normal | dim): the rate of frames with the mug
within 2 cm (xy), the rate recognised *and* within 2 cm, and the number marked
recognised while more than 2 cm off (confident but wrong).  With
``--localize``, the camera prior is also moved 3-5 cm and 2-3 degrees and the
table's edges correct it; the worst errors and the frames flagged are reported.

``--prior`` sets how far off (``--prior 0.05 0.05 3 3``: 5 cm and 3 degrees), and
``--objects-after`` (with ``--localize --reuse``) recognises the mug and the
bottle with the true camera and after localising the wrong prior, so the two
can be compared; ``--detail`` gives the table what the knowledge does not model (an undercut top
slab over an apron, legs, a groove, a wall behind it, floor tiles).

    MUJOCO_GL=egl python benchmarks/independent_scenes.py [--frames 30] [--localize]
        [--detail] [--prior MIN_M MAX_M MIN_DEG MAX_DEG]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "independent"))

import mujoco_scenes as ms  # noqa: E402

OBJ_IDS = {"mug": 11, "bottle": 12}
MIN_VISIBLE = 0.6  # the mug must be at least this visible (engine masks)


def _in_view(scene: ms.Scene, name: str, margin: float = 30) -> bool:
    K = ms.intrinsics()
    p = np.linalg.inv(scene.T_world_cam) @ scene.poses[name] @ [0, 0, 0.05, 1]
    if p[2] < 0.1:
        return False
    u, v = (K @ p[:3])[:2] / p[2]
    return margin < u < ms.W - margin and margin < v < ms.H - margin


def render_frames(light: str, n: int, seed: int, detail: bool = False):
    """n accepted scenes under a light: (scene, left, right, depth, masks) each.

    ``detail``: the table with unmodelled detail (:func:`mujoco_scenes.table_xml`).
    """
    rng = np.random.default_rng(seed)
    r = ms.Renderer(light, detail)
    out = []
    try:
        while len(out) < n:
            scene = ms.draw_scene(rng)
            if not (_in_view(scene, "mug") and _in_view(scene, "bottle")):
                continue
            left, right, depth, masks, frac = r.render(scene, rng)
            if frac["mug"] < MIN_VISIBLE or masks["mug"].sum() < 300:
                continue
            out.append((scene, left, right, depth, masks))
    finally:
        r.close()
    return out


def learn_histograms(kb_dir: Path, seed: int, n_train: int) -> dict[str, float]:
    """Learn each object's histogram per light from training frames; its separability."""
    from kbtool.knowledge.histogram_store import store_condition
    from kbtool.knowledge.schema.state import Provenance
    from kbtool.knowledge.schema.visual import Achromatic, HistogramBins, HistogramLayout
    from kbtool.vision.histogram_learning import Sample, learn

    # the knowledge models are frozen: the layout is built whole
    layout = HistogramLayout(
        bins=HistogramBins(h=16, s=4, v=1), achromatic=Achromatic(s_min=40, v_min=20)
    )
    sep = {}
    for k, light in enumerate(ms.LIGHTS):
        frames = render_frames(light, n_train, seed + 100 * k)
        for name in OBJ_IDS:
            samples = [Sample(f[1], f[4][name], f"train-{light}-{i}") for i, f in enumerate(frames)]
            learned = learn(samples, layout)
            prov = Provenance(date="2026-01-01T00:00:00Z", region="mask (MuJoCo segmentation)")
            store_condition(
                kb_dir / "objects" / f"{name}.yaml",
                light,
                layout,
                learned.values,
                prov,
                round(learned.separability, 4),
                kb_dir,
            )
            sep[f"{name}.{light}"] = round(float(learned.separability), 3)
    return sep


def write_sets(frames, root: Path) -> dict[str, Path]:
    """The frames as an RGB-D set and a stereo set, with camera poses and ground truth."""
    from kbtool.render.set_writer import DEPTH_SCALE, SetWriter
    from kbtool.sensors.bop import CameraInfo, GtPose
    from kbtool.sensors.calibration import CameraCalibration

    K = ms.intrinsics()
    P = np.hstack([K, np.zeros((3, 1))])
    left = CameraCalibration("left", ms.W, ms.H, K, np.zeros(5), np.eye(3), P)
    Pr = P.copy()
    Pr[0, 3] = -K[0, 0] * ms.BASELINE
    right = CameraCalibration("right", ms.W, ms.H, K, np.zeros(5), np.eye(3), Pr)
    sets = {}
    for layout in ("rgbd", "stereo"):
        w = SetWriter(root / layout, layout)
        w.calibrations(left, right if layout == "stereo" else None)
        for im_id, (scene, lbgr, rbgr, depth, masks) in enumerate(frames):
            T_cw = np.linalg.inv(scene.T_world_cam)
            gt = []
            for name, oid in OBJ_IDS.items():
                T = T_cw @ scene.poses[name]
                gt.append(GtPose(oid, T[:3, :3], T[:3, 3], name))
            w.frame(
                im_id,
                lbgr,
                rbgr if layout == "stereo" else None,
                depth if layout == "rgbd" else None,
                CameraInfo(K, DEPTH_SCALE if layout == "rgbd" else None, T_cw),
                gt,
                [(masks[n], masks[n]) for n in OBJ_IDS],
            )
        sets[layout] = w.finish({"renderer": "mujoco", "layout": layout})
    return sets


def evaluate_set(
    kb_dir: Path, set_dir: Path, seed: int, options: dict, sequence: bool = False
) -> dict:
    """Recognise the mug and the bottle in every frame of a set; the figures.

    Stereo sets use dense SGBM depth (as ``kbtool recognize --stereo-depth dense``).
    ``sequence``: the particles carry over from frame to frame (``--frames
    sequence``) although the scenes are independent: every frame is a tracking
    loss, the hardest case for carry-over's honesty.
    """
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.vision.features import FeatureParams
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    kb = load_knowledge(kb_dir)
    options = {"features": FeatureParams(stereo_dense=True), **options}
    rec = Recognizer(kb, RecognitionOptions(objects=list(OBJ_IDS), seed=seed, **options))
    rows: dict[str, list] = {n: [] for n in OBJ_IDS}
    seconds, feature_seconds = [], []
    for f in open_image_set(set_dir):
        if not isinstance(f, Frame):
            continue
        if not sequence:
            rec.particles.clear()  # independent frames
        gt = {g.instance: f.T_world_cam @ g.T_m2c for g in f.gt}
        result = rec.process(f)
        seconds.append(result.seconds)
        feature_seconds.append(result.feature_seconds)
        for o in result.objects:
            err = float(np.linalg.norm(o.T_world_object[:2, 3] - gt[o.instance][:2, 3]))
            rows[o.instance].append((err, o.recognized, o.reason))
    out = {}
    for name, r in rows.items():
        err = np.array([e for e, _, _ in r])
        ok = np.array([c for _, c, _ in r])
        out[name] = {
            "frames": len(r),
            "within_2cm": round(float(np.mean(err < 0.02)), 3),
            "recognized_within_2cm": round(float(np.mean(ok & (err < 0.02))), 3),
            "confident_but_wrong": int(np.sum(ok & (err >= 0.02))),
            "not_confident_but_right": int(np.sum(~ok & (err < 0.02))),
            "median_error_m": round(float(np.median(err)), 4),
            "worst_confident_error_m": round(float(err[ok].max()), 3) if ok.any() else None,
        }
    out["seconds_per_frame"] = round(float(np.median(seconds)), 3)
    out["feature_seconds"] = round(float(np.median(feature_seconds)), 3)
    return out


def evaluate_localization(
    kb_dir: Path,
    set_dir: Path,
    seed: int,
    prior: tuple[float, float, float, float] = (0.03, 0.05, 2.0, 3.0),
) -> dict:
    """Self-localisation against the table from a wrong camera prior.

    ``prior``: the camera prior is moved ``prior[0]``-``prior[1]`` [m] in a random
    direction and turned ``prior[2]``-``prior[3]`` [deg] about a random axis.
    """
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    kb = load_knowledge(kb_dir)
    rng = np.random.default_rng(seed)
    rows = []
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for f in open_image_set(set_dir):
        if not isinstance(f, Frame):
            continue
        d = rng.normal(size=3)
        a = rng.normal(size=3)
        error = (
            *(d / np.linalg.norm(d) * rng.uniform(prior[0], prior[1])),
            *(a / np.linalg.norm(a) * np.radians(rng.uniform(prior[2], prior[3]))),
        )
        rec = Recognizer(
            kb,
            RecognitionOptions(
                objects=[],
                localize=["table"],
                seed=int(rng.integers(1 << 30)),
                camera_prior_error=error,
            ),
        )
        r = rec.process(f)
        loc, obj = r.localization[0], r.objects[0]
        rows.append(
            {
                "im_id": f.im_id,
                "error_m": round(float(loc.error_position), 4),
                "error_deg": round(float(np.degrees(loc.error_rotation)), 3),
                "prior_m": round(float(np.linalg.norm(error[:3])), 4),
                "prior_deg": round(float(np.degrees(np.linalg.norm(error[3:]))), 2),
                "confident": bool(loc.recognized),
                "reason": obj.reason,
            }
        )
        print(f"{set_dir.parent.name} frame {f.im_id}: {rows[-1]}", file=sys.stderr, flush=True)
    pos = np.array([r["error_m"] for r in rows])
    rot = np.array([r["error_deg"] for r in rows])
    ok = np.array([r["confident"] for r in rows])
    bad = (pos > 0.02) | (rot > 1.0)
    return {
        "frames": len(rows),
        "median_error_m": round(float(np.median(pos)), 4),
        "median_error_deg": round(float(np.median(rot)), 3),
        "worst_error_m": round(float(pos.max()), 4),
        "worst_error_deg": round(float(rot.max()), 2),
        "worst_confident_error_m": round(float(pos[ok].max()), 4) if ok.any() else None,
        "worst_confident_error_deg": round(float(rot[ok].max()), 2) if ok.any() else None,
        "confident": int(ok.sum()),
        "not_confident": int((~ok).sum()),
        "confident_but_off": int(np.sum(ok & bad)),
        "off_flagged": int(np.sum(~ok & bad)),
        "cpu_seconds_per_frame": round((time.process_time() - cpu0) / max(len(rows), 1), 2),
        "wall_seconds_per_frame": round((time.perf_counter() - wall0) / max(len(rows), 1), 2),
        "rows": rows,
    }


def evaluate_objects_after_localization(
    kb_dir: Path, set_dir: Path, seed: int, prior: tuple[float, float, float, float]
) -> dict:
    """The mug and bottle with the true camera, and after localising a wrong prior.

    Per frame: once with the set's camera pose; once with the camera prior moved
    as in :func:`evaluate_localization` (same draws) and ``--localize table``
    before the objects.  Figures: each object's rate within 2 cm (world xy) and
    the number marked recognised while 2 cm off, both ways.
    """
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    kb = load_knowledge(kb_dir)
    rng = np.random.default_rng(seed)
    rows: dict[str, list] = {f"{n}/{w}": [] for n in OBJ_IDS for w in ("true", "localized")}
    for f in open_image_set(set_dir):
        if not isinstance(f, Frame):
            continue
        d, a = rng.normal(size=3), rng.normal(size=3)
        error = (
            *(d / np.linalg.norm(d) * rng.uniform(prior[0], prior[1])),
            *(a / np.linalg.norm(a) * np.radians(rng.uniform(prior[2], prior[3]))),
        )
        obj_seed = int(rng.integers(1 << 30))
        gt = {g.instance: f.T_world_cam @ g.T_m2c for g in f.gt}
        for way, opts in (
            ("true", {}),
            ("localized", {"localize": ["table"], "camera_prior_error": error}),
        ):
            rec = Recognizer(kb, RecognitionOptions(objects=list(OBJ_IDS), seed=obj_seed, **opts))
            for o in rec.process(f).objects:
                if o.instance in OBJ_IDS:
                    err = float(np.linalg.norm(o.T_world_object[:2, 3] - gt[o.instance][:2, 3]))
                    rows[f"{o.instance}/{way}"].append((err, o.recognized))
        print(
            f"{set_dir.parent.name} frame {f.im_id}: { {k: v[-1] for k, v in rows.items()} }",
            file=sys.stderr,
            flush=True,
        )
    out = {}
    for k, r in rows.items():
        err = np.array([e for e, _ in r])
        ok = np.array([c for _, c in r])
        out[k] = {
            "within_2cm": round(float(np.mean(err < 0.02)), 3),
            "recognized_within_2cm": round(float(np.mean(ok & (err < 0.02))), 3),
            "confident_but_wrong": int(np.sum(ok & (err >= 0.02))),
            "median_error_m": round(float(np.median(err)), 4),
        }
    return out


def _copy_knowledge(root: Path) -> Path:
    """The benchmark's knowledge copied under ``root`` (without any world state)."""
    kb_dir = root / "knowledge"
    shutil.copytree(
        HERE / "independent" / "knowledge", kb_dir, ignore=shutil.ignore_patterns("state")
    )
    return kb_dir


def localize_only(args: argparse.Namespace) -> dict:
    """Render RGB-D sets under both lights (no histograms, no object recognition); localise."""
    result: dict = {
        "experiment": "independent_scenes/localize",
        "frames": args.frames,
        "seed": args.seed,
        "detail": args.detail,
        "prior": args.prior,
        "renderer": "mujoco " + __import__("mujoco").__version__,
    }
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        kb_dir = _copy_knowledge(root)
        figures = {}
        for k, light in enumerate(ms.LIGHTS):
            frames = render_frames(light, args.frames, args.seed + 1000 * k, args.detail)
            sets = write_sets(frames, root / light)
            figures[light] = evaluate_localization(kb_dir, sets["rgbd"], args.seed, args.prior)
        result["figures"] = figures
        if args.keep is not None:
            shutil.copytree(root, args.keep, dirs_exist_ok=True)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--train", type=int, default=6, help="training frames per light")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--keep", type=Path, default=None, help="copy the sets and knowledge here")
    parser.add_argument(
        "--reuse",
        type=Path,
        default=None,
        help="recognise the sets and knowledge kept by an earlier --keep",
    )
    parser.add_argument("--layouts", default="rgbd,stereo", help="with --reuse: which sets")
    parser.add_argument(
        "--sequence",
        action="store_true",
        help="with --reuse: particles carry over from frame to frame (--frames sequence)",
    )
    parser.add_argument(
        "--localize",
        action="store_true",
        help="only self-localisation against the table (RGB-D sets; renders "
        "without learning histograms unless --reuse)",
    )
    parser.add_argument(
        "--detail",
        action="store_true",
        help="with --localize: the table with unmodelled detail (an undercut top "
        "slab, legs, a groove, a wall, floor tiles)",
    )
    parser.add_argument(
        "--prior",
        type=float,
        nargs=4,
        default=(0.03, 0.05, 2.0, 3.0),
        metavar=("MIN_M", "MAX_M", "MIN_DEG", "MAX_DEG"),
        help="with --localize: how far the camera prior is off",
    )
    parser.add_argument(
        "--objects-after",
        action="store_true",
        help="with --localize --reuse: also the mug and bottle, with the true "
        "camera and after localising the wrong prior",
    )
    args = parser.parse_args(argv)
    if args.reuse is not None and args.localize and args.objects_after:
        figures = {
            light: evaluate_objects_after_localization(
                args.reuse / "knowledge", args.reuse / light / "rgbd", args.seed, args.prior
            )
            for light in ms.LIGHTS
        }
        print(
            json.dumps(
                {
                    "experiment": "independent_scenes/objects_after_localize",
                    "reused": str(args.reuse),
                    "prior": args.prior,
                    "figures": figures,
                },
                indent=1,
            )
        )
        return 0
    if args.reuse is not None and args.localize:
        figures = {
            light: evaluate_localization(
                args.reuse / "knowledge", args.reuse / light / "rgbd", args.seed, args.prior
            )
            for light in ms.LIGHTS
        }
        print(
            json.dumps(
                {
                    "experiment": "independent_scenes/localize",
                    "reused": str(args.reuse),
                    "figures": figures,
                },
                indent=1,
            )
        )
        return 0
    if args.localize:
        print(json.dumps(localize_only(args), indent=1))
        return 0
    if args.reuse is not None:
        figures = {
            f"{layout}/{light}": evaluate_set(
                args.reuse / "knowledge", args.reuse / light / layout, args.seed, {}, args.sequence
            )
            for light in ms.LIGHTS
            for layout in args.layouts.split(",")
        }
        print(
            json.dumps(
                {"experiment": "independent_scenes", "reused": str(args.reuse), "figures": figures},
                indent=1,
            )
        )
        return 0
    t0 = time.perf_counter()
    result: dict = {
        "experiment": "independent_scenes",
        "frames": args.frames,
        "seed": args.seed,
        "renderer": "mujoco " + __import__("mujoco").__version__,
    }
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        kb_dir = _copy_knowledge(tmp)
        result["separability"] = learn_histograms(kb_dir, args.seed + 50_000, args.train)
        figures = {}
        for k, light in enumerate(ms.LIGHTS):
            frames = render_frames(light, args.frames, args.seed + 1000 * k)
            sets = write_sets(frames, tmp / light)
            for layout, set_dir in sets.items():
                figures[f"{layout}/{light}"] = evaluate_set(kb_dir, set_dir, args.seed, {})
        result["figures"] = figures
        if args.keep is not None:
            shutil.copytree(tmp, args.keep, dirs_exist_ok=True)
    result["seconds"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
