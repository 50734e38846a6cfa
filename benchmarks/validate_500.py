"""Benchmark: validating a knowledge folder of 500 object files (target: under 2 s).

Mesh loading is excluded: the objects have primitive shapes, so what is timed
is YAML reading with locations, schema validation and the semantic checks.
The reference is plain ``yaml.safe_load`` of the same files in the same
process, so the ratio is comparable across noisy machines.

    python benchmarks/validate_500.py [--objects 500] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

OBJECT = """# yaml-language-server: $schema=../../schemas/object.schema.json
# Generated object {i} for the validation benchmark.
kind: object
name: item_{i}
description: Benchmark item {i}.
bop_id: {bop}
mobility: movable
shape:
  type: cylinder
  radius: {r:.3f}
  length: 0.12
  origin: {{xyz: [0.0, 0.0, 0.06]}}
appearance: {{color: [0.2, 0.4, 0.6]}}
handles:
  - name: body
    pose: {{xyz: [0.0, 0.0, 0.06]}}
    constraint: {{type: free_axis, axis: [0.0, 0.0, 1.0]}}
    approach: {{direction: [1.0, 0.0, 0.0], pregrasp: 0.1, retreat: 0.08}}
spots:
  - {{name: front, xy: [-0.4, 0.0], yaw: 0.0}}
manipulate:
  pose: {{xyz: [0.0, 0.0, 0.12]}}
  motions:
    - name: tilt
      keyframes:
        - {{t: 0.0, pose: {{xyz: [0.0, 0.0, 0.0]}}}}
        - {{t: 1.0, pose: {{xyz: [0.0, 0.0, 0.02], rpy: [0.5, 0.0, 0.0]}}}}
        - {{t: 2.0, pose: {{xyz: [0.0, 0.0, 0.0]}}}}
visual:
  shape: {{enabled: true, sigma: 0.01}}
  color:
    enabled: true
    bins: {{h: 8, s: 2, v: 2}}
    conditions:
      - name: normal
        values: [{values}]
  edges: {{enabled: false}}
recognition:
  state: xy
  symmetry: {{type: continuous}}
"""


def make_knowledge(folder: Path, n: int) -> Path:
    """Write an environment placing ``n`` generated objects; returns its folder."""
    kb = folder / "bench_kb"
    (kb / "objects").mkdir(parents=True, exist_ok=True)
    values = ", ".join(["0.03125"] * 32 + ["0.0", "0.0"])
    lines = ["kind: environment", "name: bench", "instances:"]
    for i in range(n):
        (kb / "objects" / f"item_{i}.yaml").write_text(
            OBJECT.format(i=i, bop=i + 1, r=0.03 + 0.00001 * i, values=values)
        )
        x, y = 10.0 * (i % 25), 10.0 * (i // 25)
        lines += [f"  - name: item_{i}", f"    object: objects/item_{i}.yaml",
                  f"    pose: {{xyz: [{x:.1f}, {y:.1f}, 0.0]}}"]
    (kb / "environment.yaml").write_text("\n".join(lines) + "\n")
    return kb


def _reference(files: list[Path]) -> None:
    import yaml

    for f in files:
        yaml.safe_load(f.read_text())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=500)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--target", type=float, default=2.0, help="seconds")
    args = parser.parse_args(argv)
    from kbtool.knowledge.validate import validate

    with tempfile.TemporaryDirectory() as tmp:
        kb = make_knowledge(Path(tmp), args.objects)
        files = sorted(kb.rglob("*.yaml"))
        validate(kb)  # warm-up: imports, caches
        runs, refs = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            _reference(files)
            refs.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            report = validate(kb)
            runs.append(time.perf_counter() - t0)
        assert report.ok, report.errors[:3]
    best, ref = min(runs), min(refs)
    result = {
        "benchmark": "validate_500",
        "files": len(files),
        "validate_s": round(best, 4),
        "reference_yaml_safe_load_s": round(ref, 4),
        "ratio_vs_reference": round(best / ref, 2),
        "target_s": args.target,
        "pass": best < args.target,
    }
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
