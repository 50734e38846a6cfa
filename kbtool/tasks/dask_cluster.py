"""A Dask distributed client: a new local cluster or an existing scheduler.

``workers=N`` starts a ``LocalCluster`` of N worker processes with one thread
each (OpenCV, OpenMP and BLAS pools of one too), listening on loopback only, and
closes it afterwards.  ``scheduler``
connects to a running cluster started with ``dask scheduler`` and
``dask worker tcp://HOST:8786`` (see the README).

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

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from kbtool.errors import MissingExtraError, UsageError

#: Thread-pool sizes set to 1 in local workers: one worker is one core.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


#: dask config for local clusters: no malloc trim threshold, no sampling profiler.
WORKER_CONFIG: dict[str, Any] = {
    "distributed.nanny.pre-spawn-environ": dict.fromkeys(THREAD_VARIABLES, 1),
    "distributed.worker.profile.enabled": False,
}


def local_cluster(workers: int) -> Any:
    """A ``LocalCluster`` of ``workers`` one-thread processes on loopback (see the module doc).

    Raises:
        MissingExtraError: dask[distributed] is not installed.
        UsageError: ``workers < 1``.
    """
    if workers < 1:
        raise UsageError("--workers must be at least 1", key="--workers")
    try:
        import dask
        from distributed import LocalCluster
    except ImportError as e:
        raise MissingExtraError(
            "scale-out needs dask[distributed]", hint="pip install 'kbtool[dask]'"
        ) from e
    with dask.config.set(WORKER_CONFIG):  # read by the nannies as they spawn workers
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
            env=dict.fromkeys(THREAD_VARIABLES, "1"),
        )


def one_thread() -> None:
    """Make OpenCV use one thread in this (worker) process."""
    import cv2

    cv2.setNumThreads(1)


@contextmanager
def client_for(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    """Yield a connected ``distributed.Client``.

    Raises:
        MissingExtraError: dask[distributed] is not installed.
        UsageError: both or neither of ``workers`` and ``scheduler``, or the scheduler
            cannot be reached.
    """
    if (workers is None) == (scheduler is None):
        raise UsageError("give either --workers or --scheduler")
    try:
        from distributed import Client
    except ImportError as e:
        raise MissingExtraError(
            "scale-out needs dask[distributed]", hint="pip install 'kbtool[dask]'"
        ) from e
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as e:
            raise UsageError(
                f"cannot reach the Dask scheduler at {scheduler}",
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
            client.run(one_thread)
            yield client
    finally:
        cluster.close()
