"""Refusing cross-site and DNS-rebinding access to the viewer: Origin and Host checks.

Browsers apply no same-origin policy to WebSockets, so without a check any web
page open in the user's browser could connect to the viewer and receive the
whole scene, and a page on a name that resolves to 127.0.0.1 (DNS rebinding)
could read it over plain HTTP too.  As Jupyter does, every HTTP request and
WebSocket handshake is checked before viser sees it (:func:`request_refusal`):

- ``Host`` must name this server with its port: the address the connection
  arrived at (``127.0.0.1:8080``, ``[::1]:8080``), ``localhost`` when that
  address is loopback, the ``--host`` given, or, on a non-loopback bind, this
  machine's host name;
- ``Origin``, when a browser sends one, must be ``http://`` plus one of those
  (the viewer's own page); no ``Origin`` at all is fine (non-browser clients).

Anything else is answered ``403 Forbidden`` and never reaches the scene.
:func:`guard_connections` installs the check on the viser server being
started (viser 1.1 passes a ``process_request`` hook to
``websockets.asyncio.server.serve``; the check wraps it).
"""

from __future__ import annotations

import contextlib
import http
import ipaddress
import logging
import socket
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

log = logging.getLogger(__name__)

_PATCH_LOCK = threading.Lock()


def _ip_literal(ip: str) -> str:
    """An address as it appears in a Host header (IPv6 in brackets, IPv4-mapped as IPv4)."""
    ip = ip.split("%")[0]
    try:
        a = ipaddress.ip_address(ip)
    except ValueError:
        return ip.lower()
    if isinstance(a, ipaddress.IPv6Address) and a.ipv4_mapped is not None:
        return str(a.ipv4_mapped)
    return f"[{a}]" if a.version == 6 else str(a)


def _is_loopback(ip: str) -> bool:
    try:
        a = ipaddress.ip_address(ip.split("%")[0])
    except ValueError:
        return False
    if isinstance(a, ipaddress.IPv6Address) and a.ipv4_mapped is not None:
        return a.ipv4_mapped.is_loopback
    return a.is_loopback


def allowed_authorities(names: frozenset[str], local_ip: str, port: int) -> frozenset[str]:
    """The ``host:port`` values a request arriving at ``local_ip``:``port`` may name.

    Args:
        names: host names the server answers to besides its address (lower case).
        local_ip: the address the connection arrived at.
        port: the port it arrived at.
    """
    hosts = set(names) | {_ip_literal(local_ip)}
    if _is_loopback(local_ip):
        hosts |= {"localhost", "127.0.0.1", "[::1]"}
    out = {f"{h}:{port}" for h in hosts}
    if port == 80:
        out |= hosts
    return frozenset(out)


def request_refusal(
    hosts: list[str], origins: list[str], names: frozenset[str], local_ip: str, port: int
) -> str | None:
    """Why a request must be refused, or None to let it through.

    Args:
        hosts: the request's ``Host`` header values (one expected).
        origins: its ``Origin`` header values (none or one).
        names: host names the server answers to besides its address (lower case).
        local_ip: the address the connection arrived at.
        port: the port it arrived at.
    """
    allowed = allowed_authorities(names, local_ip, port)
    if len(hosts) != 1:
        return "a request needs exactly one Host header"
    host = hosts[0].strip().lower()
    if host not in allowed:
        return f"Host '{host[:80]}' does not name this viewer"
    if not origins:
        return None
    if len(origins) > 1:
        return "more than one Origin header"
    origin = origins[0].strip().lower()
    try:
        parts = urlsplit(origin)
    except ValueError:
        return f"Origin '{origin[:80]}' is not a URL"
    if parts.scheme != "http" or parts.netloc not in allowed or parts.path not in ("", "/"):
        return f"Origin '{origin[:80]}' is not this viewer's page"
    return None


def server_names(host: str, loopback: bool) -> frozenset[str]:
    """The names a viewer bound to ``host`` answers to besides its addresses (lower case).

    Args:
        host: the host given (name or address; ``0.0.0.0`` / ``::`` bind everything).
        loopback: whether the bind is loopback only (then the machine's host
            name is not accepted: a page could not reach it by that name anyway).
    """
    names = {_ip_literal(host)} if host not in ("0.0.0.0", "::") else set()
    if not loopback:
        names.add(socket.gethostname().lower())
    return frozenset(n for n in names if n)


@dataclass
class Guard:
    """The check installed on one server start.

    Attributes:
        names: host names the server answers to besides its addresses.
        serve_calls: how often viser called ``serve`` (binds tried).
        refused: requests refused so far.
    """

    names: frozenset[str]
    serve_calls: int = 0
    refused: list[str] = field(default_factory=list)

    def wrap(self, process_request: Any) -> Any:
        """``process_request`` with the Origin/Host check in front of it."""

        def guarded(connection: Any, request: Any) -> Any:
            local = connection.local_address
            why = request_refusal(
                request.headers.get_all("Host"),
                request.headers.get_all("Origin"),
                self.names,
                str(local[0]),
                int(local[1]),
            )
            if why is not None:
                self.refused.append(why)
                log.warning("kbtool view refused a request: %s", why)
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"Forbidden: {why}\n")
            return None if process_request is None else process_request(connection, request)

        return guarded


@contextlib.contextmanager
def guard_connections(names: frozenset[str]) -> Iterator[Guard]:
    """Install the Origin/Host check on the viser server started inside the block.

    viser's server thread calls ``websockets.asyncio.server.serve`` before the
    server constructor returns; while the block runs, that call gets the check
    in front of viser's own ``process_request``.  A retry (viser walks to the
    next port when a bind fails) binds port 0 instead, so a port lost to a race
    shows as a different port rather than 1,000 attempts.  ``Guard.serve_calls``
    tells the caller whether the check was installed at all.
    """
    import websockets.asyncio.server as ws_server

    guard = Guard(names)
    real = ws_server.serve

    def serve(handler: Any, *args: Any, **kwargs: Any) -> Any:
        if guard.serve_calls and len(args) >= 2:
            args = (args[0], 0, *args[2:])
        guard.serve_calls += 1
        kwargs["process_request"] = guard.wrap(kwargs.get("process_request"))
        return real(handler, *args, **kwargs)

    with _PATCH_LOCK:
        ws_server.serve = serve  # type: ignore[misc,assignment]
        try:
            yield guard
        finally:
            ws_server.serve = real  # type: ignore[misc]


__all__ = [
    "Guard",
    "allowed_authorities",
    "guard_connections",
    "request_refusal",
    "server_names",
]
