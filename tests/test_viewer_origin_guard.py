"""kbtool.viewer.origin_guard: foreign Origin and Host get 403 before viser sees them."""

from __future__ import annotations

import base64
import os
import socket
import time

import pytest

from kbtool.viewer.origin_guard import request_refusal, server_names
from kbtool.viewer.primitives import Label, ViewerScene

LOOP = frozenset({"127.0.0.1"})
LOCAL_NAMES = {"localhost", "127.0.0.1", "[::1]"}


@pytest.mark.parametrize(
    ("host", "origin"),
    [
        ("127.0.0.1:8080", None),
        ("localhost:8080", "http://localhost:8080"),
        ("[::1]:8080", "http://[::1]:8080"),
        ("127.0.0.1:8080", "http://127.0.0.1:8080"),
        ("LOCALHOST:8080", "http://LocalHost:8080"),
    ],
)
def test_the_viewers_own_page_and_plain_clients_pass(host, origin):
    assert request_refusal([host], [origin] if origin else [], LOOP, "127.0.0.1", 8080) is None


@pytest.mark.parametrize(
    ("hosts", "origins"),
    [
        (["evil.example"], []),  # DNS rebinding: a foreign name resolving to loopback
        (["evil.example:8080"], ["http://evil.example:8080"]),
        (["127.0.0.1:8080"], ["http://evil.example"]),  # cross-site WebSocket
        (["127.0.0.1:8080"], ["null"]),  # a file:// page or sandboxed frame
        (["127.0.0.1:8080"], ["https://127.0.0.1:8080"]),
        (["127.0.0.1:8080"], ["http://127.0.0.1:9999"]),  # another local server's page
        (["127.0.0.1"], []),  # no port
        ([], []),
        (["127.0.0.1:8080", "evil.example"], []),
        (["127.0.0.1:8080"], ["http://127.0.0.1:8080", "http://evil.example"]),
    ],
)
def test_foreign_origin_or_host_is_refused(hosts, origins):
    assert request_refusal(hosts, origins, LOOP, "127.0.0.1", 8080) is not None


def test_names_of_a_wildcard_bind_are_the_machines():
    names = server_names("0.0.0.0", loopback=False)
    assert socket.gethostname().lower() in names and "0.0.0.0" not in names
    assert request_refusal(["192.0.2.7:80"], [], names, "192.0.2.7", 80) is None  # its address
    assert request_refusal(["localhost:80"], [], names, "192.0.2.7", 80) is not None
    assert server_names("::1", loopback=True) == {"[::1]"}


def _handshake(port: int, host: str, origin: str | None, websocket: bool = True) -> bytes:
    lines = ["GET / HTTP/1.1", f"Host: {host}"]
    if websocket:
        key = base64.b64encode(os.urandom(16)).decode()
        lines += [
            "Upgrade: websocket",
            "Connection: Upgrade",
            f"Sec-WebSocket-Key: {key}",
            "Sec-WebSocket-Version: 13",
            "Sec-WebSocket-Protocol: viser-v1.1.1",
        ]
    if origin is not None:
        lines.append(f"Origin: {origin}")
    data = b""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        s.settimeout(1.5)
        deadline = time.monotonic() + 3
        try:
            while time.monotonic() < deadline and len(data) < 1_000_000:
                chunk = s.recv(65536)
                if not chunk:
                    break
                data += chunk
        except TimeoutError:
            pass
    return data


@pytest.fixture(scope="module")
def live_port():
    from kbtool.viewer.server import start_server
    from kbtool.viewer.viser_server import stop_server

    scene = ViewerScene()
    scene.add(Label("/secret_instance/label", "secret_instance", (0.0, 0.0, 0.0)))
    server, _ = start_server(scene, "127.0.0.1", 0)
    yield server.get_port()
    stop_server(server)


def test_viewer_refuses_foreign_origin_websocket(live_port):
    """A page on evil.example opening ws://127.0.0.1:PORT gets 403 and no scene."""
    port = live_port
    refused = _handshake(port, "evil.example", "http://evil.example")
    assert refused.startswith(b"HTTP/1.1 403") and b"secret_instance" not in refused
    refused = _handshake(port, f"127.0.0.1:{port}", "http://evil.example")
    assert refused.startswith(b"HTTP/1.1 403") and len(refused) < 1000
    # the viewer's own page and a plain client (no Origin) still get the scene
    own = _handshake(port, f"localhost:{port}", f"http://localhost:{port}")
    assert own.startswith(b"HTTP/1.1 101") and len(own) > len(refused)
    assert _handshake(port, f"127.0.0.1:{port}", None).startswith(b"HTTP/1.1 101")


def test_viewer_refuses_foreign_host_http(live_port):
    """DNS rebinding: plain HTTP with a foreign Host gets 403, the local name gets the page."""
    port = live_port
    assert _handshake(port, "evil.example", None, websocket=False).startswith(b"HTTP/1.1 403")
    page = _handshake(port, f"127.0.0.1:{port}", None, websocket=False)
    assert page.startswith(b"HTTP/1.1 200")


def test_fuzz_any_headers_are_accepted_or_refused_never_an_error():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    header = st.text(max_size=60)

    @settings(max_examples=500, deadline=None)
    @given(st.lists(header, max_size=3), st.lists(header, max_size=3), st.integers(1, 65535))
    def check(hosts, origins, port):
        why = request_refusal(hosts, origins, LOOP, "127.0.0.1", port)
        if why is None:  # what passes names this viewer exactly
            host = hosts[0].strip().lower() if len(hosts) == 1 else ""
            assert host.endswith(f":{port}") or (port == 80 and host in LOCAL_NAMES)

    check()
