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


@pytest.fixture(scope="module")
def local_client():
    """One secured local cluster of one worker for this module's tests."""
    with client_for(1, None) as client:
        yield client


@pytest.mark.slow
def test_local_workers_run_without_malloc_trim_or_profiler(local_client):
    # distributed's MALLOC_TRIM_THRESHOLD_ made every large array a page-faulting mmap
    # (0.48 s system time per sample frame) and its profiler took ~10 % more user time
    got = local_client.run(_worker_settings)
    assert list(got.values()) == [(None, False, "1", 1)]


def _plant(marker: str) -> None:
    with open(marker, "w") as f:
        f.write("ran code in a kbtool worker")


async def _handshake(address: str, security) -> str:
    from distributed.comm import connect

    kwargs = security.get_connection_args("client") if security is not None else {}
    try:
        comm = await connect(address, timeout=3, **kwargs)
    except Exception as e:  # refused: no credentials, or credentials of another CA
        return type(e).__name__
    await comm.close()
    return "connected"


def _within(attempt, seconds: float = 30.0) -> str:
    """``attempt()``'s result, ``"raised"``, or ``"hung"`` after ``seconds`` (a daemon thread)."""
    import threading

    out = ["hung"]

    def run() -> None:
        try:
            out[0] = attempt()
        except Exception:  # whatever the library raises on a refused connection
            out[0] = "raised"

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    return out[0]


@pytest.mark.slow
def test_local_cluster_refuses_unauthenticated_client(local_client, tmp_path):
    """Another local process connecting to kbtool's scheduler or worker cannot run code."""
    import asyncio

    from distributed import Client, Security

    marker = tmp_path / "marker"
    scheduler = local_client.scheduler.address
    (worker,) = local_client.scheduler_info()["workers"]
    assert scheduler.startswith("tls://127.0.0.1:") and worker.startswith("tls://127.0.0.1:")
    intruders = (None, Security.temporary())
    for address in (scheduler, worker):
        plain = "tcp://" + address.split("://", 1)[1]
        for addr, security in ((address, intruders[0]), (plain, None), (address, intruders[1])):
            got = _within(lambda a=addr, s=security: asyncio.run(_handshake(a, s)))
            assert got != "connected", (addr, security)
        # the cluster's own credentials do connect: the refusals are about credentials
        assert asyncio.run(_handshake(address, local_client.security)) == "connected"

    def intrude(security) -> str:
        with Client(scheduler, timeout=3, security=security) as intruder:
            intruder.run(_plant, str(marker))
        return "ran"

    for security in intruders:
        # refused with whatever distributed raises, or (older distributed) left hanging
        # in its connection retries: either way the intruder never gets in
        assert _within(lambda s=security: intrude(s)) != "ran"
    assert not marker.exists()
    local_client.run(_plant, str(marker))  # kbtool's own client still runs code there
    assert marker.exists()
