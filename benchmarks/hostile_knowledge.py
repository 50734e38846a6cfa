"""Benchmark: validating hostile knowledge inputs stays under 5 s and 500 MB on one core.

Each case of issue 12 (knowledge side) is written to a scratch folder and
validated in a fresh ``python`` process under ``/usr/bin/time -v``; the table
gives the validate call's own time, the whole process's wall time (Python and
import start-up included) and its peak resident memory.  The reference is the same run on
the bundled kitchen, so ``ratio`` is the case's time over a clean validate on
this (shared, loaded) machine.

    python benchmarks/hostile_knowledge.py [--cases NAME ...] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
KITCHEN = REPO / "knowledge" / "kitchen"
OBJECT = "kind: object\nname: o\nmobility: fixed\n"


def _bomb_keys(d: Path) -> Path:
    text = "a: &a [" + ", ".join(["x"] * 10) + "]\n"
    prev = "a"
    for i in range(9):
        text += f"n{i}: &n{i} [" + ", ".join([f"*{prev}"] * 10) + "]\n"
        prev = f"n{i}"
    (d / "bomb.yaml").write_text(text + f"? *{prev}\n: 1\n")
    return d / "bomb.yaml"


def _deep(d: Path) -> Path:
    (d / "deep.yaml").write_text("kind: object\nv: " + "[" * 999 + "]" * 999 + "\n")
    return d / "deep.yaml"


def _huge_yaml(d: Path) -> Path:
    with (d / "huge.yaml").open("wb") as fh:
        fh.write(b"kind: object\nname: x\n" + b"#" * 100)
        fh.truncate(1536 * 1024**2)  # 1.5 GB, sparse
    return d / "huge.yaml"


def _chain(d: Path, n: int = 300) -> Path:
    links = "".join(
        f'<link name="l{i}"><collision><geometry><box size="0.1 0.1 0.1"/></geometry>'
        "</collision></link>\n"
        for i in range(n)
    )
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>\n'
        for i in range(n - 1)
    )
    (d / "chain.urdf").write_text(f'<robot name="c">\n{links}{joints}</robot>\n')
    (d / "chain.yaml").write_text(
        OBJECT + "shape: {type: urdf, file: chain.urdf}\n"
        "visual: {shape: {enabled: false}, color: {enabled: false}}\n"
    )
    return d / "chain.yaml"


def _degenerate_mesh(d: Path) -> Path:
    with (d / "deg.obj").open("wb") as fh:
        fh.write(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 1 1\n" * 16_700_000)  # 128 MiB
    (d / "deg.yaml").write_text(
        OBJECT + "shape: {type: mesh, file: deg.obj}\n"
        "visual: {shape: {enabled: false}, color: {enabled: false}}\n"
    )
    return d / "deg.yaml"


def _degenerate_ply(d: Path) -> Path:
    header = (
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        b"property float y\nproperty float z\nelement face 9000000\n"
        b"property list uchar int vertex_indices\nend_header\n"
    )
    face = b"\x03" + struct.pack("<3i", 0, 0, 0)
    (d / "deg.ply").write_bytes(header + struct.pack("<9f", *range(9)) + face * 9_000_000)
    (d / "ply.yaml").write_text(
        OBJECT + "shape: {type: mesh, file: deg.ply}\n"
        "visual: {shape: {enabled: false}, color: {enabled: false}}\n"
    )
    return d / "ply.yaml"


def _symlinks(d: Path) -> Path:
    k = d / "k"
    shutil.copytree(KITCHEN, k, ignore=shutil.ignore_patterns("state"))
    (k / "passwd.yaml").symlink_to("/etc/passwd")
    (k / "loop.yaml").symlink_to("loop.yaml")
    os.mkfifo(k / "pipe.yaml")
    return k


CASES: dict[str, Callable[[Path], Path]] = {
    "kitchen (reference)": lambda d: KITCHEN,
    "alias bomb as complex keys": _bomb_keys,
    "YAML 999 deep": _deep,
    "YAML 1.5 GB (sparse)": _huge_yaml,
    "URDF 300-link chain": _chain,
    "OBJ 16.7 M degenerate faces (128 MiB)": _degenerate_mesh,
    "PLY 9 M faces (117 MiB)": _degenerate_ply,
    "symlinks out, loop, FIFO": _symlinks,
}


def run_case(target: Path) -> dict[str, float | int]:
    """Validate ``target`` in a fresh process; wall time [s], peak RSS [MB], exit code."""
    code = (
        "import sys, time; from pathlib import Path;"
        "from kbtool.knowledge.validate import validate;"
        "t = time.perf_counter(); r = validate(Path(sys.argv[1]));"
        "print(len(r.errors), time.perf_counter() - t)"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run(
        ["/usr/bin/time", "-v", sys.executable, "-c", code, str(target)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", proc.stderr)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    assert wall and rss, proc.stderr[-2000:]
    h, m, s = wall.groups()
    process = int(h or 0) * 3600 + int(m) * 60 + float(s)
    errors, seconds = (proc.stdout.split() + ["-1", "nan"])[:2] if proc.returncode == 0 else (-1, 0)
    return {
        "seconds": float(seconds),
        "process_seconds": process,
        "peak_mb": int(rss.group(1)) / 1024,
        "errors": int(errors),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=list(CASES))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.cases:
            d = Path(tmp) / re.sub(r"\W+", "_", name)
            d.mkdir()
            rows[name] = run_case(CASES[name](d))
    ref = rows.get("kitchen (reference)", {}).get("seconds")
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'case':<40} {'validate [s]':>12} {'ratio':>6} {'process [s]':>11} {'peak [MB]':>10}")
    for name, r in rows.items():
        ratio = f"{r['seconds'] / ref:.2f}" if ref else "-"
        print(
            f"{name:<40} {r['seconds']:>12.2f} {ratio:>6} {r['process_seconds']:>11.2f} "
            f"{r['peak_mb']:>10.0f}"
        )
    bad = [n for n, r in rows.items() if r["seconds"] > 5 or r["peak_mb"] > 500 or r["errors"] < 0]
    print("over 5 s / 500 MB or crashed:", ", ".join(bad) or "none")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
