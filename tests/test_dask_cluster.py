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
