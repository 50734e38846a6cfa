"""kbtool.tasks.recognize_dask: absolute paths, lost workers and aborted runs on a real cluster.

Each test starts a small secured local cluster (seconds), so they are marked slow.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kbtool.sensors.image_sets import open_image_set
from kbtool.tasks import dask_cluster
from kbtool.tasks.recognize_set import recognize_set
from kbtool.vision.recognition import RecognitionOptions
from tests.conftest import KITCHEN, REPO, SAMPLE

OPTS = RecognitionOptions(objects=["cup"], particles=60, iterations=2, seed=3)


def _small_set(folder: Path, frames: int) -> Path:
    shutil.copytree(SAMPLE, folder, ignore=shutil.ignore_patterns("mask*"))
    keep = {p.name for p in sorted((folder / "left").iterdir())[:frames]}
    for sub in ("left", "right", "depth"):
        for p in (folder / sub).iterdir() if (folder / sub).is_dir() else []:
            if p.name not in keep:
                p.unlink()
    return folder


@pytest.mark.slow
def test_dask_relative_paths_equal_serial(kitchen_kb, tmp_path, monkeypatch):
    """A worker in another folder: relative set and --out still read and written right."""
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    elsewhere.mkdir()
    _small_set(work / "set", 2)
    monkeypatch.chdir(work)

    def one_thread_elsewhere() -> int:  # sent by value: the worker runs from another folder
        import os

        os.chdir(str(elsewhere))
        return os.getpid()

    monkeypatch.setattr(dask_cluster, "one_thread", one_thread_elsewhere)
    reports = {}
    for name, kw in (("serial", {}), ("dask", {"workers": 1})):
        s = open_image_set(Path("set"))
        reports[name] = recognize_set(
            kitchen_kb, s, OPTS, out=Path(f"out_{name}"), timings=False, **kw
        )
    for r in reports.values():
        assert not r.errors and len(r.frames) == 2
    for f in ("results.json", "results_bop.csv"):
        assert (work / "out_dask" / f).read_bytes() == (work / "out_serial" / f).read_bytes()
    pngs = sorted(p.name for p in (work / "out_dask" / "overlays").iterdir())
    assert pngs == sorted(p.name for p in (work / "out_serial" / "overlays").iterdir())
    assert len(pngs) == 2 and list(elsewhere.iterdir()) == []


@pytest.mark.slow
def test_dask_all_workers_killed_is_workers_lost(kitchen_kb, tmp_path, monkeypatch):
    """kill -9 of every worker mid-run: a clean workers-lost error, --out untouched."""
    from kbtool.tasks.recognize_dask import WorkersLostError

    pids = tmp_path / "pids"
    pids.write_text("")

    def one_thread_noting_pid() -> int:
        import os

        with open(str(pids), "a") as f:
            f.write(f"{os.getpid()}\n")
        return os.getpid()

    monkeypatch.setattr(dask_cluster, "one_thread", one_thread_noting_pid)
    killed: list[int] = []

    def progress(done: int, total: int) -> None:
        if not killed:
            killed.extend(int(p) for p in pids.read_text().split())
            for p in killed:
                os.kill(p, signal.SIGKILL)  # the worker processes this test started

    s = open_image_set(_small_set(tmp_path / "set", 5))
    out = tmp_path / "out"
    with pytest.raises(WorkersLostError) as e:
        recognize_set(kitchen_kb, s, OPTS, out=out, overlays=False, workers=2, progress=progress)
    assert len(killed) == 2 and e.value.code == "workers-lost" and e.value.exit_code == 1
    assert e.value.key == "--workers" and "nothing was written" in e.value.hint
    assert not out.exists() and [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.slow
def test_dask_abort_waits_until_no_task_runs(kitchen_kb, tmp_path):
    """An aborted run on a cluster kbtool did not start returns only once its tasks stopped."""
    from kbtool.io.absolute_paths import absolute_paths
    from kbtool.tasks.recognize_batch import RecognitionJob, plan_chunks
    from kbtool.tasks.recognize_dask import _running, run_dask

    s = open_image_set(_small_set(tmp_path / "set", 3))
    (tmp_path / "stage").mkdir()
    dest, chunks = absolute_paths((tmp_path / "stage", plan_chunks([(None, s)], "sequence")))
    job = RecognitionJob(kitchen_kb, OPTS, dest, True, False)  # the knowledge as a value

    def progress(done: int, total: int) -> None:
        raise KeyboardInterrupt

    with dask_cluster.client_for(1, None) as client:
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            # one sequence chunk: it ends early, at the stop asked for (not after every frame)
            run_dask(job, [*chunks, *chunks], client=client, progress=progress)
        assert sum(client.run(_running, job.token).values()) == 0
        assert time.monotonic() - t0 < 60
        written = sorted((tmp_path / "stage" / "overlays").iterdir())
        time.sleep(1.0)
        assert sorted((tmp_path / "stage" / "overlays").iterdir()) == written


@pytest.mark.slow
def test_dask_sigterm_leaves_no_output_and_nothing_written_after_exit(tmp_path):
    """SIGTERM mid-run: workers stopped before the hidden folder goes; nothing appears later."""
    s = _small_set(tmp_path / "set", 6)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "kbtool", "recognize", str(s), "--kb", str(KITCHEN)]
    cmd += ["--objects", "cup", "--particles", "150", "--iterations", "4", "--workers", "1"]
    cmd += ["--out", str(out)]
    env = os.environ | {"PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and not list(tmp_path.glob(".out.*/overlays/*.png")):
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err.decode()
    assert b"Traceback" not in err
    for _ in range(3):  # a worker still running would write into it again
        assert not out.exists() and not list(tmp_path.glob(".out.*")), list(tmp_path.iterdir())
        time.sleep(1.0)
