"""Run ``kbtool recognize`` on the realistic benchmark's sets and write the figures.

    PYTHONPATH=$PWD python benchmarks/realistic/run.py --data out/realistic \\
        --out out/realistic/figures.json

Uses only kbtool's command line, as a user would:

1. copies ``knowledge/kitchen`` (without its world state) to a scratch folder and
   learns the cup's and the tea bottle's colour histograms there with
   ``kbtool learn-histogram --mask`` from the *training* sequence (another scene,
   another camera path), per light: ``normal`` and ``dim_warm`` (the kitchen's names);
2. recognises the cup and the tea bottle in the *test* sequence, frames independent,
   in each column: RGB-D normal / dim, stereo normal / dim (default sparse stereo),
   and self-localisation against the bar counter from the recorded wrong camera
   prior (``camera_prior.json``: 5 cm / 3 deg), RGB-D normal / dim, plus the same
   as a sequence (``--frames sequence``) in normal light.

Figures per column and target: within 2 cm % (3D distance of the object origin),
recognised-and-right %, confident-but-wrong count (recognised while > 2 cm off)
and the worst confident error; for self-localisation: median camera error [m,
deg], worst, the confident share and the worst confident error.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
TARGETS = ("cup", "tea_bottle")
CONDITIONS = {"normal": "normal", "dim": "dim_warm"}


def kbtool(*args: str) -> subprocess.CompletedProcess:
    """Run the kbtool CLI (niced) and return the finished process."""
    cmd = ["nice", "-n", "19", sys.executable, "-m", "kbtool", *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=False)


def learn_histograms(kb: Path, train: Path) -> dict:
    """Learn each target's histogram per light from the training RGB-D sets' masks."""
    out = {}
    for light, condition in CONDITIONS.items():
        d = train / light / "rgbd"
        for k, name in enumerate(TARGETS):
            images = sorted((d / "rgb").glob("*.png"))
            args = [str(p) for p in images]
            for p in images:
                args += ["--mask", str(d / "mask_visib" / f"{p.stem}_{k:06d}.png")]
            r = kbtool(
                "learn-histogram",
                name,
                *args,
                "--condition",
                condition,
                "--kb",
                str(kb),
                "-f",
                "json",
            )
            if r.returncode != 0:
                raise RuntimeError(f"learn-histogram {name} {light}: {r.stderr[-2000:]}")
            out[f"{name}.{condition}"] = json.loads(r.stdout).get("separability")
    return out


def recognize(kb: Path, set_dir: Path, extra: list[str]) -> dict:
    """``kbtool recognize`` on one set (JSON output)."""
    r = kbtool(
        "recognize",
        str(set_dir),
        "--kb",
        str(kb),
        "--objects",
        ",".join(TARGETS),
        "-f",
        "json",
        "--no-pictures",
        *extra,
    )
    if r.returncode not in (0, 1):
        raise RuntimeError(f"recognize {set_dir}: {r.stderr[-2000:]}")
    return json.loads(r.stdout)


def object_figures(result: dict, poses: dict[str, np.ndarray]) -> dict:
    """Per target: within 2 cm, recognised and right, confident but wrong."""
    out = {}
    for name in TARGETS:
        err, ok, why = [], [], []
        for f in result["frames"]:
            o = next(o for o in f["objects"] if o["instance"] == name)
            err.append(
                float(np.linalg.norm(np.array(o["T_world_object"])[:3, 3] - poses[name][:3, 3]))
            )
            ok.append(bool(o["recognized"]))
            why.append(withheld_because(o["reason"]) if not o["recognized"] else None)
        e, c = np.array(err), np.array(ok)
        out[name] = {
            "frames": len(e),
            "within_2cm_pct": round(100 * float(np.mean(e < 0.02)), 1),
            "recognized_and_right_pct": round(100 * float(np.mean(c & (e < 0.02))), 1),
            "confident_but_wrong": int(np.sum(c & (e >= 0.02))),
            "median_error_m": round(float(np.median(e)), 4),
            "worst_confident_error_m": round(float(e[c].max()), 4) if c.any() else None,
            "confident_over_3cm": int(np.sum(c & (e > 0.03))),
            "withheld_because": {k: why.count(k) for k in sorted({w for w in why if w})},
        }
    return out


def withheld_because(reason: str) -> str:
    """The main reason class of a withheld result (from kbtool's ``reason`` text).

    ``rival, every cue within noise``, ``rival, shape missing``, ``rival`` (a
    rival some cue prefers, or without per-cue contrasts), or ``other`` (spread,
    height, camera, depth).
    """
    if "second hypothesis" not in reason:
        return "other"
    per_cue = reason.split("against each cue's noise:", 1)[-1]
    if "missing (no depth" in per_cue:
        return "rival, shape missing"
    if "(within noise)" in per_cue and "(prefers the rival)" not in per_cue:
        return "rival, every cue within noise"
    return "rival"


def localization_figures(result: dict) -> dict:
    """Camera error after self-localisation against the bar counter."""
    pos, rot, ok = [], [], []
    for f in result["frames"]:
        loc = f["localization"][0]
        pos.append(loc["error_position"])
        rot.append(np.degrees(loc["error_rotation"]))
        ok.append(bool(loc["recognized"]))
    p, r, c = np.array(pos), np.array(rot), np.array(ok)
    return {
        "frames": len(p),
        "median_error_m": round(float(np.median(p)), 4),
        "median_error_deg": round(float(np.median(r)), 2),
        "worst_error_m": round(float(p.max()), 4),
        "confident_pct": round(100 * float(c.mean()), 1),
        "worst_confident_error_m": round(float(p[c].max()), 4) if c.any() else None,
        "confident_over_2cm": int(np.sum(c & (p > 0.02))),
    }


def run(data: Path, seed: int, raw: Path | None = None, only_localization: bool = False) -> dict:
    """Learn, recognise every column, return the figures (and keep kbtool's JSON in ``raw``).

    With ``only_localization``, only the self-localisation columns (the others
    do not localise, so a change to self-localisation leaves them as they were).
    """
    t0 = time.perf_counter()
    test = data / "test"
    scene = json.loads((test / "scene.json").read_text())
    poses = {k: np.array(v) for k, v in scene["poses"].items()}
    offset = json.loads((test / "normal" / "rgbd" / "camera_prior.json").read_text())[
        "offset_m_deg"
    ]
    prior = [
        "--self-localize",
        "--localize-with",
        "bar_counter",
        "--camera-prior-offset",
        ",".join(f"{v:.6f}" for v in offset),
    ]
    figures: dict = {
        "data": str(data),
        "seed": seed,
        "camera_prior_offset_m_deg": offset,
        "summary": json.loads((data / "summary.json").read_text()),
    }
    with tempfile.TemporaryDirectory() as tmp:
        kb = Path(tmp) / "kitchen"
        shutil.copytree(REPO / "knowledge" / "kitchen", kb, ignore=shutil.ignore_patterns("state"))
        figures["separability"] = learn_histograms(kb, data / "train")
        seed_args = ["--seed", str(seed), "--frames", "independent"]
        columns: dict = {}
        results: dict = {}
        for light in CONDITIONS:
            for layout in () if only_localization else ("rgbd", "stereo"):
                res = results[f"{layout}/{light}"] = recognize(kb, test / light / layout, seed_args)
                columns[f"{layout}/{light}"] = object_figures(res, poses)
            res = results[f"self_localization/{light}"] = recognize(
                kb, test / light / "rgbd", seed_args + prior
            )
            columns[f"self_localization/{light}"] = {
                "camera": localization_figures(res),
                **object_figures(res, poses),
            }
        res = results["self_localization_sequence/normal"] = recognize(
            kb, test / "normal" / "rgbd", ["--seed", str(seed), "--frames", "sequence", *prior]
        )
        columns["self_localization_sequence/normal"] = {
            "camera": localization_figures(res),
            **object_figures(res, poses),
        }
        figures["columns"] = columns
        if raw is not None:
            raw.mkdir(parents=True, exist_ok=True)
            for name, result in results.items():
                (raw / f"{name.replace('/', '_')}.json").write_text(json.dumps(result, indent=1))
    figures["seconds"] = round(time.perf_counter() - t0, 1)
    return figures


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, default=Path("out/realistic"))
    p.add_argument("--out", type=Path, default=None, help="write the figures here (JSON)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--raw", type=Path, default=None, help="keep kbtool's JSON results here")
    p.add_argument(
        "--only-self-localization",
        action="store_true",
        help="only the self-localisation columns (normal, dim and the sequence)",
    )
    a = p.parse_args(argv)
    figures = run(a.data, a.seed, a.raw, a.only_self_localization)
    text = json.dumps(figures, indent=1)
    if a.out is not None:
        a.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
