"""Benchmark: wall time of a one-frame ``kbtool recognize`` on the sample (issue 14 target).

Runs the CLI in fresh processes on a one-frame copy of the bundled sample (the
knowledge's default objects and settings, no pictures):

- ``kbtool --version`` (interpreter and CLI start-up: the reference);
- one-frame recognize with an empty model cache (distance fields and edge
  tables built and written);
- one-frame recognize with the cache warm (target <= 2 s wall);
- the same with ``--no-cache``.

Each is the median of ``--repeat`` runs; ratios are to the reference run.  The
machine's load average is printed: on a shared machine the figures are higher
than on an idle one.

    python benchmarks/startup.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _one_frame_set(dst: Path) -> Path:
    shutil.copytree(
        REPO / "examples" / "kitchen_sample", dst, ignore=shutil.ignore_patterns("mask*")
    )
    for folder in ("left", "right", "depth"):
        for p in (dst / folder).iterdir():
            if int(p.stem) > 0:
                p.unlink()
    return dst


CPU: list[float] = []


def _time(cmd: list[str], env: dict[str, str]) -> float:
    """Wall seconds of one run; its CPU seconds (user + sys) are appended to CPU."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True, cwd=REPO)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return wall


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        one = _one_frame_set(Path(tmp) / "set")
        cache = Path(tmp) / "cache"
        env = os.environ | {"XDG_CACHE_HOME": str(cache), "PYTHONPATH": str(REPO)}
        cli = [sys.executable, "-c", "from kbtool.cli.app import main; main()"]
        rec = [*cli, "recognize", str(one), "--no-pictures"]
        version = statistics.median(_time([*cli, "--version"], env) for _ in range(args.repeat))
        cold = []
        for _ in range(args.repeat):
            shutil.rmtree(cache, ignore_errors=True)
            cold.append(_time(rec, env))
        CPU.clear()
        warm = statistics.median(_time(rec, env) for _ in range(args.repeat))
        warm_cpu = statistics.median(CPU)
        nocache = statistics.median(_time([*rec, "--no-cache"], env) for _ in range(args.repeat))
    out = {
        "version_s": version,
        "cold_cache_s": statistics.median(cold),
        "warm_cache_s": warm,
        "warm_cache_cpu_s": warm_cpu,
        "no_cache_s": nocache,
        "warm_over_version": warm / version,
        "cold_over_warm": statistics.median(cold) / warm,
        "load_average": os.getloadavg(),
    }
    print(json.dumps(out, indent=1))
    print(
        f"one-frame recognize: {warm:.2f} s wall ({warm_cpu:.2f} s CPU) with a warm cache "
        "(target <= 2 s), "
        f"{out['cold_cache_s']:.2f} s cold, {nocache:.2f} s with --no-cache; "
        f"kbtool --version {version:.2f} s; load average {out['load_average'][0]:.1f} "
        "(shared machine)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
