"""Benchmark: full disks, a poisoned model cache, degenerate stereo, far cameras, absurd numbers.

Each case runs in a fresh subprocess (``python benchmarks/hostile_outputs.py``)
that sets the case up, runs the kbtool command or function a user would, and
reports its outcome (exit code or error code), CPU seconds and peak resident
memory.  A case passes when it ends cleanly (never exit 70, never a hang), as
expected for it, within 5 CPU seconds of work and 500 MB.  The reference line
is the same process loading kbtool's CLI and doing nothing, so "+ref" says what
the case costs on top of the interpreter and imports.

    python benchmarks/hostile_outputs.py [--json] [--only NAME,...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_CHILD = r'''
import errno, json, os, resource, shutil, sys, tempfile, time
from pathlib import Path
import numpy as np
from typer.testing import CliRunner
from kbtool.cli.app import app

case, tmp = sys.argv[1], Path(sys.argv[2])
repo = Path.cwd()
sample = repo / "examples" / "kitchen_sample"
runner = CliRunner()
os.environ["XDG_CACHE_HOME"] = str(tmp / "xdg")


def cli(*args):
    r = runner.invoke(app, [str(a) for a in args])
    return r.exit_code, r.output


def one_frame(dst, shift_m=0.0):
    """The bundled sample with its first frame only, the camera moved ``shift_m`` along x."""
    shutil.copytree(sample, dst)
    for name in ("scene_camera.json", "scene_gt.json", "scene_gt_info.json"):
        data = json.loads((dst / name).read_text())
        data = {"0": data["0"]}
        if name == "scene_camera.json" and shift_m:
            R = np.array(data["0"]["cam_R_w2c"]).reshape(3, 3)
            t = np.array(data["0"]["cam_t_w2c"]) - R @ np.array([shift_m * 1000, 0, 0])
            data["0"]["cam_t_w2c"] = list(t)
        (dst / name).write_text(json.dumps(data))
    for sub in ("left", "right", "depth"):
        for p in (dst / sub).iterdir():
            if not p.name.startswith("000000"):
                p.unlink()
    return dst


def tiny_stereo(dst, h, w):
    from PIL import Image
    dst.mkdir()
    for side, tx in (("left", 0.0), ("right", -31.5)):
        text = (sample / f"{side}.yaml").read_text()
        lines = [l for l in text.splitlines() if not l.startswith(("image_width", "image_height"))]
        size = f"image_width: {w}\nimage_height: {h}\n"
        (dst / f"{side}.yaml").write_text(size + "\n".join(lines) + "\n")
        (dst / side).mkdir()
        img = np.random.default_rng(0).integers(0, 255, (h, w, 3), dtype=np.uint8)
        Image.fromarray(img).save(dst / side / "000000.png")
    return dst


def poison_cache(kind):
    import trimesh
    from kbtool.vision import model_cache
    from kbtool.vision.cue_models import _distance_field
    mesh = trimesh.load(repo / "knowledge" / "kitchen" / "meshes" / "tea_bottle.obj", force="mesh")
    key = model_cache.cache_key("distance_field", mesh, {"margin": 0.02})
    entry = model_cache.cache_dir() / f"{key}.npz"
    good = _distance_field(mesh, 0.02)
    arrays = {"origin": good.origin, "step": np.asarray(good.step), "dist": good.dist,
              "normal": good.normal}
    if kind == "fifo":
        entry.unlink()
        os.mkfifo(entry)
    else:
        arrays.update({
            "wrong_shape": {"dist": good.dist.reshape(-1)[:8].reshape(2, 2, 2)},
            "step_zero": {"step": np.asarray(0.0)},
            "all_nan": {"dist": np.full_like(good.dist, np.nan)},
        }[kind])
        arrays[model_cache.CHECKSUM] = model_cache.checksum(key, {k: v for k, v in arrays.items()})
        np.savez(entry, **arrays)
    t = time.process_time()
    again = _distance_field(mesh, 0.02)
    ok = np.array_equal(again.dist, good.dist) and again.step == good.step
    return ("rebuilt" if ok else "WRONG"), time.process_time() - t


t0 = time.process_time()
outcome = None
if case == "reference":
    outcome = "ok"
elif case == "plan_out_disk_fills_at_snapshots":
    import kbtool.reports.snapshots as snapshots
    def full(path, img, *a, **k):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"half")
        raise OSError(errno.ENOSPC, "No space left on device")
    snapshots.write_color = full
    code, out = cli("plan", "tea_bottle", "pour", "--out", tmp / "plan")
    left = sorted(p.name for p in tmp.iterdir() if p.name != "xdg")
    outcome = f"exit{code}" + ("" if not left else f"+LEFT:{left}")
elif case == "plan_out_read_only":
    import kbtool.io.staged_output as so
    def ro(path):
        raise OSError(errno.EROFS, "Read-only file system")
    so.make_temp_dir = ro
    code, out = cli("plan", "tea_bottle", "pour", "--out", tmp / "plan", "--no-pictures")
    outcome = f"exit{code}" + ("" if not (tmp / "plan").exists() else "+LEFT")
elif case.startswith("cache_"):
    outcome, _ = poison_cache(case[len("cache_"):])
elif case.startswith("stereo_dense_"):
    h, w = (int(v) for v in case[len("stereo_dense_"):].split("x"))
    code, out = cli("recognize", tiny_stereo(tmp / "set", h, w), "--stereo-depth", "dense",
                    "--objects", "cup")
    outcome = f"exit{code}"
elif case.startswith("far_camera_"):
    km = float(case[len("far_camera_"):-2])
    code, out = cli("recognize", one_frame(tmp / "set", km * 1000), "--self-localize",
                    "--objects", "cup", "--format", "json")
    seen = json.loads(out[out.index("{"):]) if code == 0 else {}
    outcome = f"exit{code}"
    if code == 0:
        locs = [l for f in seen.get("frames", []) for l in f.get("localization", [])]
        outcome += "+not-confident" if locs and not any(l["recognized"] for l in locs) else "+?"
elif case.startswith("option_"):
    args = {
        "option_scale_1e308": ["recognize-scan", "s.ply", "--model", "m.ply", "--scale", "1e308"],
        "option_seed_negative": ["render", "--out", tmp / "r", "--seed", "-1"],
        "option_seed_2_32": ["recognize", sample, "--seed", str(2**32)],
    }[case]
    code, out = cli(*args)
    outcome = f"exit{code}"
elif case == "bop_depth_scale_zero":
    sys.path.insert(0, str(repo))
    from tests.bop_fixtures import make_bop_dataset
    ds = make_bop_dataset(tmp / "ds", sample)
    cam = json.loads((ds / "camera.json").read_text())
    cam["depth_scale"] = 0
    (ds / "camera.json").write_text(json.dumps(cam))
    code, out = cli("recognize", ds, "--objects", "cup")
    right = "camera.json" in out and "scene_camera" not in out
    outcome = f"exit{code}" + ("+names-camera.json" if right else "+WRONG-FILE")
cpu = time.process_time() - t0
print(outcome, cpu, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
'''

#: case -> the outcomes that count as clean for it.
CASES = {
    "reference": ("ok",),
    "plan_out_disk_fills_at_snapshots": ("exit1",),
    "plan_out_read_only": ("exit1",),
    "cache_wrong_shape": ("rebuilt",),
    "cache_step_zero": ("rebuilt",),
    "cache_all_nan": ("rebuilt",),
    "cache_fifo": ("rebuilt",),
    "stereo_dense_3x3": ("exit0", "exit1"),
    "stereo_dense_1x100000": ("exit0", "exit1"),
    "far_camera_1km": ("exit0+not-confident",),
    "far_camera_100km": ("exit0+not-confident",),
    "option_scale_1e308": ("exit2",),
    "option_seed_negative": ("exit2",),
    "option_seed_2_32": ("exit2",),
    "bop_depth_scale_zero": ("exit1+names-camera.json",),
}


def _print_table(rows: list[dict]) -> None:
    columns = (("outcome", 28), ("clean", 7), ("cpu_s", 9), ("peak_rss_mb", 10))
    labels = {"cpu_s": "cpu [s]", "peak_rss_mb": "rss [MB]"}
    head = "".join(f"{labels.get(c, c):>{w}}" for c, w in columns)
    print(f"{'case':<36}{head}{'+ref':>7}")
    for r in rows:
        cells = [r.get(c, "") for c, _ in columns]
        cells[1] = "yes" if r.get("clean") else "NO"
        if "cpu_s" not in r:
            print(f"{r['case']:<36} {r['outcome']}")
        else:
            body = "".join(f"{v:>{w}}" for v, (_, w) in zip(cells, columns, strict=True))
            print(f"{r['case']:<36}{body}{r['rss_over_reference_mb']:>7}")
    print("(one subprocess per case; CPU seconds of the case's work, not wall time)")


def main(argv: list[str] | None = None) -> int:
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--only", default="", help="comma-separated cases (default: all)")
    args = parser.parse_args(argv)
    names = [n for n in CASES if not args.only or n in args.only.split(",") or n == "reference"]
    rows = []
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            try:
                out = subprocess.run(
                    [sys.executable, "-c", _CHILD, name, tmp],
                    capture_output=True,
                    text=True,
                    cwd=REPO,
                    timeout=120,
                )
            except subprocess.TimeoutExpired:
                rows.append({"case": name, "outcome": "HANG (killed after 120 s)"})
                continue
        if out.returncode != 0 or not out.stdout.strip():
            rows.append({"case": name, "outcome": "CRASH " + out.stderr[-300:]})
            continue
        outcome, cpu, rss = out.stdout.split()[-3:]
        rows.append(
            {"case": name, "outcome": outcome, "clean": outcome in CASES[name]}
            | {"cpu_s": float(cpu), "peak_rss_mb": round(float(rss))}
        )
    base = next(r["peak_rss_mb"] for r in rows if r["case"] == "reference")
    measured = [r for r in rows if "cpu_s" in r]
    for r in measured:
        r["cpu_s"] = round(r["cpu_s"], 2)
        r["rss_over_reference_mb"] = r["peak_rss_mb"] - base
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        _print_table(rows)
    bad = [
        r
        for r in rows
        if "cpu_s" not in r or not r["clean"] or r["cpu_s"] > 5 or r["peak_rss_mb"] > 500
    ]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
