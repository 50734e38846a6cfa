"""Benchmark: frames/s of recognition on a Dask cluster with 1 and 2 workers (issue 14 target).

On the bundled sample (10 stereo frames, independent mode, the cup and the tea
bottle, the knowledge's particles and iterations), this times:

- the serial run in this process (the reference);
- a local Dask cluster of 1 and of 2 worker processes, made as ``--workers N``
  makes it (:func:`kbtool.tasks.dask_cluster.local_cluster`: one thread each,
  loopback only, no malloc trim threshold, no sampling profiler), each run
  twice with the same job: the first run includes every worker loading the
  knowledge and building its models, the second is the steady state.

The 2-worker speed-up is the ratio of the steady-state frames/s (target >= 1.7x
on 2 cores).  OpenCV, OpenMP and BLAS threads are limited to one per process so
that one worker really is one core.  On a shared machine wall-clock figures
depend on the load, so the load average before and after is printed, and so is
what the load changes less: user and system CPU seconds and minor page faults
per frame (this process for the serial run, the sum over the workers for
Dask), and each worker's busy fraction (its CPU seconds over the wall time).
``cpu_bound_speedup_estimate`` is what 2 workers would give on 2 idle cores if
they stayed CPU-bound: ``2 * cpu_per_frame(1 worker) / cpu_per_frame(2 workers)``.
Results of every run are checked to equal the serial run byte for byte
(timings zeroed).  ``--untuned`` uses distributed's default worker settings, to
show what the tuning saves.

    python benchmarks/dask_scaling.py [--frames 10] [--objects cup,tea_bottle] [--untuned]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

REPO = Path(__file__).resolve().parents[1]


def usage() -> tuple[float, float, int]:
    """This process's user and system CPU seconds and minor page faults."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime, r.ru_stime, r.ru_minflt


def _per_frame(before: tuple, after: tuple, n: int) -> dict[str, float]:
    user, sys_, faults = (a - b for a, b in zip(after, before, strict=True))
    return {
        "cpu_s_per_frame": round((user + sys_) / n, 4),
        "user_s_per_frame": round(user / n, 4),
        "sys_s_per_frame": round(sys_ / n, 4),
        "minor_faults_per_frame": round(faults / n),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--objects", default="cup,tea_bottle")
    parser.add_argument("--untuned", action="store_true")
    args = parser.parse_args(argv)
    import cv2
    import dask

    cv2.setNumThreads(1)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import open_image_set
    from kbtool.tasks import dask_cluster
    from kbtool.tasks.recognize_batch import RecognitionJob, plan_chunks, run_serial
    from kbtool.tasks.recognize_dask import run_dask
    from kbtool.vision.recognition import RecognitionOptions

    if args.untuned:
        dask_cluster.WORKER_CONFIG.clear()
    load_before = os.getloadavg()
    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    s = open_image_set(REPO / "examples" / "kitchen_sample")
    s.entries = s.entries[: args.frames]
    opts = RecognitionOptions(objects=args.objects.split(","), seed=0)
    job = RecognitionJob(kb, opts, None, False, False)
    chunks = plan_chunks([(None, s)], "independent")
    n = sum(len(c.entries) for c in chunks)

    def frames_json(items: list) -> str:
        from kbtool.vision.results import frame_json

        return json.dumps([frame_json(r) for r in items])

    t, u = time.perf_counter(), usage()
    ref = frames_json(run_serial(job, chunks))
    serial = time.perf_counter() - t
    out: dict = {
        "frames": n,
        "tuned_workers": not args.untuned,
        "serial": {"s": round(serial, 3), "fps": round(n / serial, 3)} | _per_frame(u, usage(), n),
    }
    from distributed import Client

    for workers in (1, 2):
        cluster = dask_cluster.local_cluster(workers)
        try:
            with Client(cluster) as c:
                c.run(dask_cluster.one_thread)
                settings = c.run(
                    lambda: (
                        os.environ.get("MALLOC_TRIM_THRESHOLD_"),
                        dask.config.get("distributed.worker.profile.enabled"),
                    )
                )
            wjob = RecognitionJob(kb, opts, None, False, False)
            times = []
            for _ in range(2):
                with Client(cluster) as c:
                    before = c.run(usage)
                t = time.perf_counter()
                with Client(cluster) as c:  # the cluster's own credentials (mutual TLS)
                    got = frames_json(run_dask(wjob, chunks, client=c))
                times.append(time.perf_counter() - t)
                with Client(cluster) as c:
                    after = c.run(usage)
                assert got == ref, "a Dask run differs from the serial run"
        finally:
            cluster.close()
        total_b = tuple(sum(v[i] for v in before.values()) for i in range(3))
        total_a = tuple(sum(v[i] for v in after.values()) for i in range(3))
        busy = [
            round((after[k][0] + after[k][1] - before[k][0] - before[k][1]) / times[1], 3)
            for k in after
        ]
        trim, profile = next(iter(settings.values()))
        out[f"workers_{workers}"] = {
            "first_s": round(times[0], 3),
            "steady_s": round(times[1], 3),
            "steady_fps": round(n / times[1], 3),
            "worker_busy_fraction": busy,
            "worker_malloc_trim_threshold": trim,
            "worker_profiler": profile,
        } | _per_frame(total_b, total_a, n)
    w1, w2 = out["workers_1"], out["workers_2"]
    speedup = w2["steady_fps"] / w1["steady_fps"]
    out["speedup_2_vs_1"] = round(speedup, 3)
    out["speedup_2_vs_serial"] = round(w2["steady_fps"] / out["serial"]["fps"], 3)
    out["cpu_bound_speedup_estimate"] = round(2 * w1["cpu_s_per_frame"] / w2["cpu_s_per_frame"], 3)
    out["worker_cpu_over_serial"] = round(
        w1["cpu_s_per_frame"] / out["serial"]["cpu_s_per_frame"], 3
    )
    out["load_average_before"] = load_before
    out["load_average_after"] = os.getloadavg()
    out["cpus"] = os.cpu_count()
    print(json.dumps(out, indent=1))
    print(
        f"{n} frames: serial {out['serial']['fps']:.2f} frames/s; 1 worker "
        f"{w1['steady_fps']:.2f}; 2 workers {w2['steady_fps']:.2f} frames/s -> wall "
        f"{speedup:.2f}x (target >= 1.7x); CPU per frame: serial "
        f"{out['serial']['cpu_s_per_frame']:.2f} s, workers {w1['cpu_s_per_frame']:.2f} s (1) / "
        f"{w2['cpu_s_per_frame']:.2f} s (2) -> CPU-bound estimate "
        f"{out['cpu_bound_speedup_estimate']:.2f}x; load average {load_before[0]:.1f} -> "
        f"{out['load_average_after'][0]:.1f} on {out['cpus']} cores (shared machine)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
