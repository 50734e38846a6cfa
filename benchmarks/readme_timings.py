"""Benchmark: the README's commands as a user runs them, wall and CPU time.

The quick-start command is read from README.md (the bash block holding
``kbtool validate``), its ``pip install`` step left out (the environment is
installed already), and each ``&&`` step run in a fresh scratch copy of the
repository's data (knowledge, robots, examples, schemas) with an empty model
cache, as a newcomer's first run. ``--with-tests`` also times the README's test
command (``python -m pytest``, long: minutes) in the repository itself.

CPU is the children's user + system time (``resource.RUSAGE_CHILDREN``). The
load average before and after is printed: on a shared machine wall times are
higher than on an idle one.

    python benchmarks/readme_timings.py [--with-tests]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def quick_start_steps(readme: str) -> list[str]:
    """The quick-start command's ``&&`` steps after its ``pip install``."""
    blocks = re.findall(r"```bash\n(.*?)```", readme, flags=re.S)
    (command,) = [b for b in blocks if "kbtool validate" in b]
    steps = [s.strip() for s in command.strip().split(" && ")]
    return [s for s in steps if not s.startswith("pip install")]


def test_command(readme: str) -> str:
    """The README's test command after its ``pip install`` (``python -m pytest``)."""
    blocks = re.findall(r"```bash\n(.*?)```", readme, flags=re.S)
    (command,) = [b for b in blocks if "python -m pytest" in b]
    return command.strip().split(" && ")[-1]


def timed(command: str, cwd: Path, env: dict[str, str], log: Path | None = None) -> dict[str, Any]:
    """Run one shell command; its wall time and its processes' CPU time [s].

    Its output goes to ``log`` when given; its last line is kept (pytest's summary), and
    its exit code, so that a failing run is still reported with its timings.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(command, shell=True, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if log is not None:
        log.write_text(r.stdout + r.stderr)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    tail = r.stdout.strip().splitlines()[-1:]  # pytest's summary line, for the test command
    out: dict[str, Any] = {"command": command, "returncode": r.returncode}
    out |= {"wall_s": round(wall, 1), "cpu_s": round(cpu, 1), "last": tail}
    if r.returncode != 0 and log is None:
        out["output_tail"] = (r.stdout[-2000:] + r.stderr[-2000:]).strip()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--with-tests", action="store_true", help="also time the test command")
    args = parser.parse_args()
    readme = (REPO / "README.md").read_text()
    out: dict[str, object] = {"cores": os.cpu_count(), "load_before": os.getloadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / "repo"
        for name in ("knowledge", "robots", "examples", "schemas"):
            shutil.copytree(REPO / name, work / name, ignore=shutil.ignore_patterns("state"))
        env = {**os.environ, "XDG_CACHE_HOME": str(Path(tmp) / "cache")}
        steps = [timed(step, work, env) for step in quick_start_steps(readme)]
    out["quick_start"] = {
        "steps": steps,
        "wall_s": round(sum(float(s["wall_s"]) for s in steps), 1),
        "cpu_s": round(sum(float(s["cpu_s"]) for s in steps), 1),
    }
    if args.with_tests:
        log = Path(tempfile.gettempdir()) / "readme_timings_pytest.txt"
        tests = timed(test_command(readme), REPO, dict(os.environ), log)
        out["test_command"] = tests
        out["test_output"] = str(log)
    out["load_after"] = os.getloadavg()
    print(json.dumps(out, indent=2))
    runs = [*steps, *([tests] if args.with_tests else [])]
    failed = [str(r["command"]) for r in runs if r["returncode"] != 0]
    if failed:
        sys.exit(f"{len(failed)} command(s) failed: " + "; ".join(failed))


if __name__ == "__main__":
    main()
