"""Benchmark: the worst inputs the sensor/result readers accept stay under 5 s and 500 MB.

Each case writes a file just under its cap (or a hostile one) and reads it in a
fresh subprocess, reporting CPU seconds and peak resident memory of that
process.  The reference line is the same process reading a 1 KiB valid file,
so the figures say what the hostile input costs on top of the interpreter.

Bags, BOP datasets and stereo calibrations (:mod:`benchmarks.hostile_sensor_cases`)
are opened as recognition opens them: every frame of a bag decoded, every
scene of a dataset opened; their outcome says how many frames loaded and how
many were reported, or the refusal's code.

    python benchmarks/hostile_inputs.py [--json] [--cases PREFIX ...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_CHILD = r"""
import resource, sys, time
from pathlib import Path
from kbtool.errors import KbError
case, path, kind = sys.argv[1], Path(sys.argv[2]), sys.argv[3]
if kind:
    from benchmarks.hostile_sensor_cases import read_case
    read = lambda p: read_case(kind, p)
elif case.startswith("calibration"):
    from kbtool.sensors.calibration import read_calibration as read
elif case.startswith("scene_camera"):
    from kbtool.sensors.bop import read_scene_camera as read
elif case.startswith("scene_gt"):
    from kbtool.sensors.bop import read_scene_gt as read
elif case.startswith("image"):
    from kbtool.sensors.images import read_color
    read = lambda p: read_color(p, 50_000_000, (640, 480))
else:
    from kbtool.sensors.bop import read_results as read
t = time.process_time()
try:
    got = read(path)
    outcome = got if isinstance(got, str) else "ok"
except KbError as e:
    outcome = e.code
print(outcome, time.process_time() - t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def _write_cases(folder: Path) -> dict[str, Path]:
    """The reader cases of the first hardening round: files at or over their caps."""
    from kbtool.io.limits import DEFAULT_LIMITS as L

    cases: dict[str, Path] = {}

    def put(name: str, suffix: str, data: bytes | str) -> None:
        p = folder / f"{name}{suffix}"
        p.write_bytes(data if isinstance(data, bytes) else data.encode())
        cases[name] = p

    put("results_small", ".json", json.dumps({"frames": [{"im_id": 0, "objects": []}]}))
    gt = '{"obj_id": 1, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [10, 20, 300]},'
    n = L.max_json_bytes // len(gt) - 10
    put("scene_gt_at_cap", ".json", '{"0": [' + gt * n + gt[:-1] + "]}")
    cam = (
        '"{}": {{"cam_K": [572.4, 0, 325.3, 0, 573.6, 242, 0, 0, 1], "depth_scale": 0.1, '
        '"cam_R_w2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_w2c": [0, 0, 1000]}}'
    )
    n = L.max_json_bytes // len(cam.format(100000)) - 10
    put("scene_camera_at_cap", ".json", "{" + ",".join(cam.format(i) for i in range(n)) + "}")
    put("scene_gt_deep", ".json", '{"0": ' + "[" * 1_000_000 + "]" * 1_000_000 + "}")
    put("scene_gt_huge_int", ".json", '{"0": [{"obj_id": ' + "9" * 1_000_000 + "}]}")
    row = "0,1,1,0.5,1 0 0 0 1 0 0 0 1,10 20 300,-1\n"
    head = "scene_id,im_id,obj_id,score,R,t,time\n"
    put("results_csv_at_cap", ".csv", head + row * ((L.max_csv_bytes - len(head)) // len(row)))
    put("results_csv_huge_field", ".csv", head + "0,1,1," + "1" * 5_000_000 + ",x,x,x\n")
    obj = (
        '{"obj_id": 1, "score": 0.5, "R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], '
        '"t_m2c": [0.1, 0.2, 0.3]}'
    )
    frame = '{"im_id": 1, "objects": [' + ",".join([obj] * 10) + "]},"
    n = L.max_json_bytes // len(frame) - 10
    put("results_json_at_cap", ".json", '{"frames": [' + frame * n + frame[:-1] + "]}")
    put(
        "calibration_deep_filestorage",
        ".yaml",
        "%YAML:1.0\na: " + "[" * 400_000 + "]" * 400_000 + "\n",
    )
    put(
        "calibration_huge_matrix",
        ".yaml",
        "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 100000\n  cols: 100000\n"
        "  dt: d\n  data: [1, 2]\nimage_width: 640\nimage_height: 480\n",
    )
    sparse = folder / "calibration_3GB.yaml"
    with sparse.open("wb") as fh:
        fh.seek(3 * 1024**3)
        fh.write(b"\n")
    cases["calibration_3GB_sparse"] = sparse
    import numpy as np
    from PIL import Image

    big = folder / "image_12MP_header_mismatch.png"
    Image.fromarray(np.zeros((3000, 4000, 3), np.uint8)).save(big)
    cases["image_12MP_header_mismatch"] = big
    return cases


def _size(path: Path) -> int:
    """Bytes of a file, or of every file under a folder."""
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    return path.stat().st_size


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument(
        "--cases", nargs="*", default=None, help="run only cases whose name starts with these"
    )
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        from benchmarks.hostile_sensor_cases import write_cases

        cases = {name: ("", path) for name, path in _write_cases(Path(tmp)).items()}
        (Path(tmp) / "sensors").mkdir()
        cases |= write_cases(Path(tmp) / "sensors")
        for name, (kind, path) in cases.items():
            if args.cases and name != "results_small" and not name.startswith(tuple(args.cases)):
                continue
            out = subprocess.run(
                [sys.executable, "-c", _CHILD, name, str(path), kind],
                capture_output=True,
                text=True,
                cwd=REPO,
                timeout=120,
            )
            if out.returncode != 0:
                rows.append({"case": name, "outcome": "CRASH " + out.stderr[-200:]})
                continue
            outcome, cpu, rss = out.stdout.split()
            size = _size(path)
            rows.append(
                {
                    "case": name,
                    "bytes": size,
                    "outcome": outcome,
                    "cpu_s": round(float(cpu), 2),
                    "peak_rss_mb": round(float(rss)),
                }
            )
    ref = next(r for r in rows if r["case"] == "results_small")
    for r in rows:
        if "cpu_s" in r:
            r["rss_over_reference_mb"] = r["peak_rss_mb"] - ref["peak_rss_mb"]
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print(f"{'case':<34}{'MiB':>9}{'outcome':>38}{'cpu [s]':>9}{'rss [MB]':>10}{'+ref':>7}")
        for r in rows:
            if "cpu_s" not in r:
                print(f"{r['case']:<34} {r['outcome']}")
                continue
            print(
                f"{r['case']:<34}{r['bytes'] / 2**20:>9.1f}{r['outcome']:>38}{r['cpu_s']:>9.2f}"
                f"{r['peak_rss_mb']:>10}{r['rss_over_reference_mb']:>7}"
            )
        print("(one subprocess per case; the machine may be loaded: CPU seconds, not wall time)")
    bad = [r for r in rows if "cpu_s" not in r or r["cpu_s"] > 5 or r["peak_rss_mb"] > 500]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
