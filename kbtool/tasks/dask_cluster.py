"""A Dask distributed client: a new local cluster or an existing scheduler.

``workers=N`` starts a ``LocalCluster`` of N worker processes with one thread
each (OpenCV, OpenMP and BLAS pools of one too), listening on loopback only, and
closes it afterwards.  ``scheduler``
connects to a running cluster started with ``dask scheduler`` and
``dask worker tcp://HOST:8786`` (see the README).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from kbtool.errors import MissingExtraError, UsageError

#: Thread-pool sizes set to 1 in local workers: one worker is one core.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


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
        from distributed import Client, LocalCluster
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
    if workers < 1:
        raise UsageError("--workers must be at least 1", key="--workers")
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=40,
        env=dict.fromkeys(THREAD_VARIABLES, "1"),
    )
    try:
        with Client(cluster) as client:
            client.run(one_thread)
            yield client
    finally:
        cluster.close()
