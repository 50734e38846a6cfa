"""kbtool.viewer.listen_address: an empty, foreign or busy address fails fast, naming the option."""

from __future__ import annotations

import socket
import time

import pytest

from kbtool.errors import UsageError
from kbtool.viewer.listen_address import check_listen_address, url_host


def test_viewer_refuses_empty_host():
    """`--host ""` (an empty shell variable) would bind every interface."""
    for host in ("", "  "):
        with pytest.raises(UsageError, match="--host is empty") as e:
            check_listen_address(host, 8080)
        assert e.value.key == "--host"


def test_viewer_fails_fast_on_an_address_it_cannot_bind():
    """A numeric address the machine does not have: an error within a second, not 1,000 ports."""
    t0 = time.monotonic()
    with pytest.raises(UsageError) as e:
        check_listen_address("192.0.2.123", 8080)  # TEST-NET-1: never this machine's
    assert time.monotonic() - t0 < 1.0 and e.value.key == "--host"
    for host in ("not a host", "tcp://x", "a\x00b", "x" * 300):
        t0 = time.monotonic()
        with pytest.raises(UsageError) as e:
            check_listen_address(host, 8080)
        assert time.monotonic() - t0 < 3.0 and e.value.key == "--host"


def test_a_port_in_use_names_the_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(UsageError, match=f"port {port} on 127.0.0.1 is in use") as e:
            check_listen_address("127.0.0.1", port)
    assert e.value.key == "--port" and "--port 0" in e.value.hint


def test_viewer_warns_on_non_loopback_bind():
    local = check_listen_address("127.0.0.1", 0)
    assert local.loopback and local.warning is None
    assert check_listen_address("localhost", 0).loopback
    everywhere = check_listen_address("0.0.0.0", 0)
    assert not everywhere.loopback
    assert everywhere.warning is not None and "every interface" in everywhere.warning
    assert check_listen_address("[::1]", 0).host == "::1" and url_host("::1") == "[::1]"


def test_view_warns_before_serving_on_every_interface():
    import threading

    from kbtool.tasks.view import ViewRequest, run_view

    warned: list[str] = []
    urls: list[str] = []
    stop = threading.Event()

    def ready(url: str) -> None:
        import urllib.request

        urls.append(url)
        with urllib.request.urlopen(url, timeout=10) as resp:  # the printed URL works
            assert resp.status == 200
        stop.set()

    r = run_view(ViewRequest(host="0.0.0.0", port=0), ready=ready, stop=stop, warn=warned.append)
    assert urls and warned and "no password" in warned[0] and r.warnings == warned
    assert urls[0].startswith("http://127.0.0.1:")  # a URL the Host check accepts


def test_cli_view_refuses_empty_host_as_usage_error():
    from typer.testing import CliRunner

    from kbtool.cli.app import app

    r = CliRunner().invoke(app, ["view", "--host", ""])
    assert r.exit_code == 2 and "--host" in r.stderr and "Traceback" not in r.output
    t0 = time.monotonic()
    r = CliRunner().invoke(app, ["view", "--host", "192.0.2.123"])
    assert r.exit_code == 2 and "--host" in r.stderr and time.monotonic() - t0 < 2.0
