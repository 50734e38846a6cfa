"""kbtool.tasks.dask_cluster: a local cluster or an existing scheduler, never both."""

from __future__ import annotations

import pytest

from kbtool.errors import UsageError
from kbtool.tasks.dask_cluster import client_for


@pytest.mark.parametrize(
    ("workers", "scheduler"), [(None, None), (2, "tcp://127.0.0.1:1"), (0, None)]
)
def test_refusals(workers, scheduler):
    with pytest.raises(UsageError), client_for(workers, scheduler):
        pass


@pytest.mark.slow
def test_unreachable_scheduler_is_a_usage_error():
    with (
        pytest.raises(UsageError, match="cannot reach") as e,
        client_for(None, "tcp://127.0.0.1:9"),
    ):
        pass
    assert "dask scheduler" in e.value.hint


def _worker_settings() -> tuple:
    import os

    import cv2
    import dask

    return (
        os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        dask.config.get("distributed.worker.profile.enabled"),
        os.environ.get("OMP_NUM_THREADS"),
        cv2.getNumThreads(),
    )


@pytest.mark.slow
def test_local_workers_run_without_malloc_trim_or_profiler():
    # distributed's MALLOC_TRIM_THRESHOLD_ made every large array a page-faulting mmap
    # (0.48 s system time per sample frame) and its profiler took ~10 % more user time
    with client_for(1, None) as client:
        got = client.run(_worker_settings)
    assert list(got.values()) == [(None, False, "1", 1)]
