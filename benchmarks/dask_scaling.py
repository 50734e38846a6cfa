"""Benchmark: frames/s of recognition on a Dask cluster with 1 and 2 workers (issue 14 target).

On the bundled sample (10 stereo frames, independent mode, the cup and the tea
bottle, the knowledge's particles and iterations), this times:

- the serial run in this process (the reference);
- a local Dask cluster of 1 and of 2 worker processes (one thread each, loopback
  only), each run twice with the same job: the first run includes every worker
  loading the knowledge and building its models, the second is the steady state.

The 2-worker speed-up is the ratio of the steady-state frames/s (target >= 1.7x
on 2 cores).  OpenCV, OpenMP and BLAS threads are limited to one per process so
that one worker really is one core.  The machine's load average is printed: on
a shared machine the figures are lower than on an idle one.  CPU seconds per
frame (this process for the serial run, the sum over workers for Dask) show
the overhead independently of the load.  Results of every
run are checked to equal the serial run byte for byte (timings zeroed).

    python benchmarks/dask_scaling.py [--frames 10] [--objects cup,tea_bottle]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--objects", default="cup,tea_bottle")
    args = parser.parse_args(argv)
    import cv2
    from distributed import LocalCluster

    cv2.setNumThreads(1)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import open_image_set
    from kbtool.tasks.dask_cluster import THREAD_VARIABLES, one_thread
    from kbtool.tasks.recognize_batch import RecognitionJob, plan_chunks, run_dask, run_serial
    from kbtool.vision.recognition import RecognitionOptions

    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    s = open_image_set(REPO / "examples" / "kitchen_sample")
    s.entries = s.entries[: args.frames]
    opts = RecognitionOptions(objects=args.objects.split(","), seed=0)
    job = RecognitionJob(kb.root, opts, None, False, False)
    chunks = plan_chunks([(None, s)], "independent")
    n = sum(len(c.entries) for c in chunks)

    def frames_json(items: list) -> str:
        from kbtool.vision.results import frame_json

        return json.dumps([frame_json(r) for r in items])

    t, c = time.perf_counter(), time.process_time()
    ref = frames_json(run_serial(job, chunks, kb))
    serial, serial_cpu = time.perf_counter() - t, time.process_time() - c
    out = {
        "frames": n,
        "serial_s": serial,
        "serial_fps": n / serial,
        "serial_cpu_s_per_frame": serial_cpu / n,
    }
    for workers in (1, 2):
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
            env=dict.fromkeys(THREAD_VARIABLES, "1"),
        )
        try:
            from distributed import Client

            with Client(cluster) as c:
                c.run(one_thread)
            wjob = RecognitionJob(kb.root, opts, None, False, False)
            times, cpu = [], 0.0
            for _ in range(2):
                with Client(cluster) as c:
                    before = sum(c.run(time.process_time).values())
                t = time.perf_counter()
                got = frames_json(run_dask(wjob, chunks, scheduler=cluster.scheduler_address))
                times.append(time.perf_counter() - t)
                with Client(cluster) as c:
                    cpu = sum(c.run(time.process_time).values()) - before
                assert got == ref, "a Dask run differs from the serial run"
        finally:
            cluster.close()
        out[f"workers_{workers}"] = {
            "first_s": times[0],
            "steady_s": times[1],
            "steady_fps": n / times[1],
            "steady_worker_cpu_s_per_frame": cpu / n,
        }
    speedup = out["workers_2"]["steady_fps"] / out["workers_1"]["steady_fps"]
    out["speedup_2_vs_1"] = speedup
    out["speedup_2_vs_serial"] = out["workers_2"]["steady_fps"] / out["serial_fps"]
    out["load_average"] = os.getloadavg()
    out["cpus"] = os.cpu_count()
    print(json.dumps(out, indent=1))
    print(
        f"{n} frames: serial {out['serial_fps']:.2f} frames/s; 1 worker "
        f"{out['workers_1']['steady_fps']:.2f}; 2 workers {out['workers_2']['steady_fps']:.2f} "
        f"frames/s -> {speedup:.2f}x (target >= 1.7x); load average "
        f"{out['load_average'][0]:.1f} on {out['cpus']} cores (shared machine); CPU per frame: "
        f"serial {out['serial_cpu_s_per_frame']:.2f} s, workers "
        f"{out['workers_1']['steady_worker_cpu_s_per_frame']:.2f} s (1) / "
        f"{out['workers_2']['steady_worker_cpu_s_per_frame']:.2f} s (2)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
