"""Recognition chunks as Dask tasks: results in chunk order, lost workers and signals handled.

:func:`run_dask` sends the job and each image set to every worker once
(scatter, broadcast), submits one task per chunk and puts the results back in
chunk order, so the numbers equal a serial run's
(:func:`kbtool.tasks.recognize_batch.run_serial`).

Two failures end a run cleanly instead of with an internal error:

- **workers lost**: when the workers die (``kill -9``, the OOM killer, a
  machine gone) the data scattered to them goes with them and their tasks are
  cancelled or fail with ``KilledWorker``; that is a
  :class:`WorkersLostError` (exit 1), and the caller's staged output leaves
  ``--out`` as it was.  (One worker of two lost: the other holds the
  broadcast data and finishes the run, with the same results.)
- **aborted** (SIGTERM, Ctrl-C, any error here): a distributed ``Event`` asks
  every task of the job to stop before its next frame, the futures are
  cancelled, and, on a cluster kbtool did not start, :func:`run_dask` waits (at
  most :data:`STOP_TIMEOUT` s) until no worker still runs a task of this job;
  workers kbtool started are killed right away
  (:func:`kbtool.tasks.dask_cluster.client_for`).  Only then does the caller
  remove its hidden output folder, so nothing is written into it after
  kbtool has exited.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import threading
import time
from collections.abc import Callable
from typing import Any

from kbtool.errors import KbError
from kbtool.tasks.dask_cluster import client_for
from kbtool.tasks.recognize_batch import Chunk, RecognitionJob, _recognizer, run_chunk

#: Longest wait for the tasks of an aborted run to stop on a cluster kbtool did not start [s].
STOP_TIMEOUT = 30.0

#: Tasks of each job (by token) running in this (worker) process.
_RUNNING: dict[str, int] = {}
_RUNNING_LOCK = threading.Lock()


class WorkersLostError(KbError):
    """The Dask workers died (or the scheduler went away) before the run finished."""

    default_code = "workers-lost"


def _stop_event(token: str, client: Any = None) -> Any:
    from distributed import Event

    return Event(f"kbtool-stop-{token}", client=client)


def _prepare(job: RecognitionJob) -> None:
    """Import kbtool and build the job's recogniser in this worker (before any task)."""
    _recognizer(job)


def _run_remote(
    job: RecognitionJob, image_set: Any, entries: tuple, mode: str, scene_id: int | None
) -> list[Any]:
    """A worker's task: one chunk of a set the worker already holds; stops when asked to."""
    with _RUNNING_LOCK:
        _RUNNING[job.token] = _RUNNING.get(job.token, 0) + 1
    try:
        stop = _stop_event(job.token)
        return run_chunk(job, Chunk(image_set, entries, mode, scene_id), stop=stop.is_set)
    finally:
        with _RUNNING_LOCK:
            _RUNNING[job.token] -= 1
            if not _RUNNING[job.token]:
                del _RUNNING[job.token]


def _running(token: str) -> int:
    """How many tasks of job ``token`` this worker process is running."""
    with _RUNNING_LOCK:
        return _RUNNING.get(token, 0)


def _lost_errors() -> tuple[type[BaseException], ...]:
    import distributed.client
    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker

    # distributed >= 2024.8 raises FutureCancelledError; before, CancelledError (listed below)
    cancelled: type[BaseException] = getattr(
        distributed.client, "FutureCancelledError", concurrent.futures.CancelledError
    )
    return (
        cancelled,
        KilledWorker,
        CommClosedError,
        asyncio.CancelledError,
        concurrent.futures.CancelledError,
    )


def _lost(key: str, done: int, total: int, e: BaseException) -> WorkersLostError:
    return WorkersLostError(
        f"the Dask workers were lost before the run finished ({done} of {total} chunks "
        f"done; {type(e).__name__})",
        key=key,
        hint="a worker was killed or ran out of memory; nothing was written to --out; "
        "run again (with fewer workers, or more memory per worker)",
    )


def _stop_tasks(client: Any, job: RecognitionJob, futures: list[Any], wait: bool) -> None:
    """Ask the job's tasks to stop, cancel them and (``wait``) see that none still runs."""
    try:
        _stop_event(job.token, client).set()
        client.cancel(futures, force=True)
        deadline = time.monotonic() + STOP_TIMEOUT
        while wait and time.monotonic() < deadline:
            if not sum(client.run(_running, job.token).values()):
                return
            time.sleep(0.2)
    except Exception:  # the cluster is gone already: nothing of it can still write
        return


def _collect(
    futures: list[Any],
    chunks: list[Chunk],
    key: str,
    progress: Callable[[int, int], None] | None,
) -> list[list[Any] | None]:
    from distributed import as_completed

    total = sum(len(c.entries) for c in chunks)
    index = {f.key: k for k, f in enumerate(futures)}
    results: list[list[Any] | None] = [None] * len(chunks)
    done = 0
    for fut in as_completed(futures):
        k = index[fut.key]
        try:
            results[k] = fut.result()
        except _lost_errors() as e:
            raise _lost(key, sum(r is not None for r in results), len(chunks), e) from e
        done += len(chunks[k].entries)
        if progress is not None:
            progress(done, total)
    return results


def run_dask(
    job: RecognitionJob,
    chunks: list[Chunk],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """Run the chunks as Dask tasks, results in chunk order.

    The cluster is a new secured local one of ``workers`` processes (one
    thread each, loopback only), the one at ``scheduler``, or the one
    ``client`` is connected to.  Every path in ``job`` and ``chunks`` must be
    absolute (workers run in other folders; see
    :func:`kbtool.io.absolute_paths.absolute_paths`).

    Raises:
        MissingExtraError: dask[distributed] is not installed.
        UsageError: a bad worker count or scheduler address, or the scheduler
            cannot be reached.
        WorkersLostError: the workers died before the run finished.
    """
    if client is not None:
        return _run(client, job, chunks, "--scheduler", progress, wait=True)
    with client_for(workers, scheduler) as c:
        key = "--workers" if workers is not None else "--scheduler"
        return _run(c, job, chunks, key, progress, wait=workers is None)


def _run(
    client: Any,
    job: RecognitionJob,
    chunks: list[Chunk],
    key: str,
    progress: Callable[[int, int], None] | None,
    *,
    wait: bool,
) -> list[Any]:
    futures: list[Any] = []
    try:
        # every worker loads the knowledge and builds its models once, all at the same
        # time, rather than inside its first task (a worker that got no task in one run
        # would otherwise pay for it in the next)
        client.run(_prepare, job)
        # the job and each set go to every worker once, not with every task
        job_f = client.scatter(job, broadcast=True, hash=False)
        sets = {id(c.image_set): c.image_set for c in chunks}
        set_f = {k: client.scatter(s, broadcast=True, hash=False) for k, s in sets.items()}
        futures = [
            client.submit(
                _run_remote,
                job_f,
                set_f[id(c.image_set)],
                c.entries,
                c.mode,
                c.scene_id,
                pure=False,
            )
            for c in chunks
        ]
        results = _collect(futures, chunks, key, progress)
    except WorkersLostError:
        _stop_tasks(client, job, futures, wait)
        raise
    except _lost_errors() as e:  # lost while preparing or sending the data
        _stop_tasks(client, job, futures, wait)
        raise _lost(key, 0, len(chunks), e) from e
    except BaseException:
        _stop_tasks(client, job, futures, wait)
        raise
    return [r for chunk in results for r in (chunk or [])]


__all__ = ["STOP_TIMEOUT", "WorkersLostError", "run_dask"]
