"""A Dask distributed client: a new local cluster or an existing scheduler.

``workers=N`` starts a ``LocalCluster`` of N worker processes with one thread
each (OpenCV, OpenMP and BLAS pools of one too), listening on loopback only, and
closes it afterwards.  The local cluster is secured with distributed's
temporary credentials (``Security.temporary()``: a self-signed key and
certificate made for this run, held in memory and handed only to its own
workers): every connection is mutual TLS, so no other process, of this user or
another, can connect to the scheduler or a worker and run code in them.
``scheduler`` connects to a running cluster started with ``dask scheduler`` and
``dask worker tcp://HOST:8786`` (its security is that cluster's own); the
address is checked first (:mod:`kbtool.tasks.dask_options`).

Two of distributed's defaults cost a recognition worker CPU the serial loop
does not spend, so local workers turn them off (:data:`WORKER_CONFIG`):

- the nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``.  Setting it
  switches off glibc's dynamic mmap threshold, so every array over 128 KiB is
  a fresh ``mmap`` whose pages fault in zeroed: measured on the sample, 173 000
  minor page faults and 0.48 s system time per frame against 8 000 and 0.06 s
  without it;
- the statistical profiler samples every thread's stack every 10 ms, holding
  the GIL while it does (about 10 % more user time per frame here).
"""

from __future__ import annotations

import importlib.util
import logging
import os
import signal
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from typing import Any

from kbtool.errors import MissingExtraError, UsageError
from kbtool.tasks.dask_options import check_scheduler, check_workers

#: Thread-pool sizes set to 1 in local workers: one worker is one core.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


#: dask config for local clusters: no malloc trim threshold, no sampling profiler.
WORKER_CONFIG: dict[str, Any] = {
    "distributed.nanny.pre-spawn-environ": dict.fromkeys(THREAD_VARIABLES, 1),
    "distributed.worker.profile.enabled": False,
}


def local_cluster(workers: int) -> Any:
    """A secured ``LocalCluster`` of ``workers`` one-thread processes on loopback.

    See the module doc: mutual TLS with credentials made for this cluster.

    Raises:
        MissingExtraError: dask[distributed] or cryptography is not installed.
        UsageError: ``workers`` below 1 or far above the machine's cores.
    """
    check_workers(workers)
    try:
        import dask
        from distributed import LocalCluster, Security
    except ImportError as e:
        raise MissingExtraError(
            f"scale-out needs dask[distributed] ({e})", hint="pip install 'kbtool[dask]'"
        ) from e
    if importlib.util.find_spec("cryptography") is None:  # Security.temporary() needs it
        raise MissingExtraError(
            "a secured local cluster needs cryptography", hint="pip install 'kbtool[dask]'"
        )
    with dask.config.set(WORKER_CONFIG):  # read by the nannies as they spawn workers
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.CRITICAL,  # lost workers are reported as a KbError
            env=dict.fromkeys(THREAD_VARIABLES, "1"),
            security=Security.temporary(),
        )


def one_thread() -> int:
    """Make OpenCV use one thread in this (worker) process; returns its process id."""
    import cv2

    cv2.setNumThreads(1)
    return os.getpid()


def _kill(pids: Iterable[int]) -> None:
    """SIGKILL the worker processes this run started (already gone ones are skipped)."""
    for pid in pids:
        if pid == os.getpid():
            continue
        with suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)


@contextmanager
def client_for(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    """Yield a connected ``distributed.Client``.

    Raises:
        MissingExtraError: dask[distributed] is not installed.
        UsageError: both or neither of ``workers`` and ``scheduler``, a bad
            worker count or scheduler address, or the scheduler cannot be reached.
    """
    if (workers is None) == (scheduler is None):
        raise UsageError("give either --workers or --scheduler")
    if scheduler is not None:
        scheduler = check_scheduler(scheduler)
    try:
        from distributed import Client
    except ImportError as e:
        raise MissingExtraError(
            "scale-out needs dask[distributed]", hint="pip install 'kbtool[dask]'"
        ) from e
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError, TypeError) as e:
            raise UsageError(
                f"cannot reach the Dask scheduler at {scheduler} ({type(e).__name__}: {e})",
                key="--scheduler",
                hint="start it with `dask scheduler` and workers with `dask worker ADDRESS`",
            ) from e
        try:
            yield client
        finally:
            client.close()
        return
    assert workers is not None
    cluster = local_cluster(workers)
    try:
        with Client(cluster) as client:
            pids = client.run(one_thread)
            try:
                yield client
            except BaseException:
                # an aborted run (SIGTERM, Ctrl-C, an error): its workers die now, before
                # the caller removes its output folder, so none of them writes into it again
                _kill(pids.values())
                raise
    finally:
        cluster.close()
