"""kbtool.tasks.dask_options: bad --workers and --scheduler are usage errors naming the option."""

from __future__ import annotations

import importlib.util
import os
import time

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.errors import UsageError
from kbtool.tasks.dask_options import (
    WORKERS_PER_CORE,
    check_scale_out,
    check_scheduler,
    check_workers,
)
from tests.conftest import SAMPLE

BAD = [
    "",
    "   ",
    "foo",  # no scheme
    "127.0.0.1:8786",  # no scheme either
    "/tmp/scheduler.json",  # a file path
    "./scheduler.json",
    "inproc://x",
    "http://127.0.0.1:8786",
    "tcp://[::1",  # malformed IPv6
    "tcp://host",  # no port
    "tcp://host:abc",
    "tcp://host:99999",
    "tcp://:8786",  # no host
    "tls://127.0.0.1:8786",  # no TLS credentials configured
]


@pytest.mark.parametrize("address", BAD)
def test_dask_refuses_bad_scheduler_address(address, monkeypatch):
    for var in [v for v in os.environ if v.startswith("DASK_DISTRIBUTED__COMM__TLS")]:
        monkeypatch.delenv(var)
    t0 = time.monotonic()
    with pytest.raises(UsageError) as e:
        check_scheduler(address)
    assert e.value.key == "--scheduler" and e.value.code == "bad-scheduler"
    assert e.value.hint and time.monotonic() - t0 < 2.0


@pytest.mark.skipif(
    bool(importlib.util.find_spec("distributed_ucxx") or importlib.util.find_spec("ucp")),
    reason="UCX is installed here",
)
def test_dask_refuses_ucx_without_ucx():
    with pytest.raises(UsageError, match="UCX") as e:
        check_scheduler("ucx://10.0.0.5:13337")
    assert e.value.key == "--scheduler"


def test_good_scheduler_addresses_pass_unchanged():
    assert check_scheduler(" tcp://127.0.0.1:8786 ") == "tcp://127.0.0.1:8786"
    assert check_scheduler("tcp://[::1]:8786") == "tcp://[::1]:8786"
    assert check_scheduler("TCP://node7:8786") == "tcp://node7:8786"


def test_dask_refuses_workers_far_above_cores():
    cap = WORKERS_PER_CORE * (os.cpu_count() or 1)
    assert check_workers(cap) == cap and check_workers(1) == 1
    with pytest.raises(UsageError, match=f"at most {WORKERS_PER_CORE} per core") as e:
        check_workers(100_000)
    assert e.value.key == "--workers" and str(cap) in e.value.problem
    with pytest.raises(UsageError):
        check_workers(0)
    with pytest.raises(UsageError, match="not both"):
        check_scale_out(2, "tcp://127.0.0.1:8786")


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--scheduler", ""], "--scheduler"),
        (["--scheduler", "inproc://x"], "--scheduler"),
        (["--scheduler", "tcp://[::1"], "--scheduler"),
        (["--workers", "100000"], "--workers"),
    ],
)
def test_cli_refuses_bad_scale_out_before_reading_anything(args, option, tmp_path):
    t0 = time.monotonic()
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["recognize", str(SAMPLE), "--out", str(out), *args])
    assert r.exit_code == 2, r.output
    assert option in r.stderr and "Traceback" not in r.output and "internal" not in r.stderr
    assert not out.exists() and time.monotonic() - t0 < 5.0


def test_fuzz_any_scheduler_text_is_an_address_or_a_usage_error():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=300, deadline=None)
    @given(st.one_of(st.text(max_size=40), st.text(max_size=30).map(lambda t: "tcp://" + t)))
    def check(text):
        try:
            got = check_scheduler(text)
        except UsageError as e:
            assert e.key == "--scheduler"
            return
        assert got.startswith(("tcp://", "tls://", "ucx://"))

    check()
