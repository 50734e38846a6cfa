"""Where the viewer listens: the host and port checked before any scene is built.

:func:`check_listen_address` refuses an empty host (it would bind every
interface, IPv4 and IPv6), resolves a name in at most
:data:`RESOLVE_TIMEOUT` seconds, and test-binds every address the host
resolves to once.  An address this machine does not have, a port in use or a
privileged port is therefore a :class:`~kbtool.errors.UsageError` naming the
option within a second, rather than a silent walk over the next 1,000 ports.
The result says whether every address is loopback; when one is not, its
:attr:`ListenAddress.warning` tells the user who else can open the viewer.

This module only checks; it starts no server.
"""

from __future__ import annotations

import errno
import ipaddress
import socket
import threading
from dataclasses import dataclass

from kbtool.errors import UsageError

#: Longest a host name may take to resolve [s].
RESOLVE_TIMEOUT = 2.0

#: Host names that bind every interface.
WILDCARDS = frozenset({"0.0.0.0", "::"})


@dataclass(frozen=True)
class ListenAddress:
    """A checked listening address.

    Attributes:
        host: the host as given (a name or a numeric address).
        port: the port (0: any free one).
        addresses: the numeric addresses it resolves to.
        loopback: whether every one of them is a loopback address.
    """

    host: str
    port: int
    addresses: tuple[str, ...]
    loopback: bool

    @property
    def warning(self) -> str | None:
        """What to tell the user about a bind other machines can reach (None: loopback)."""
        if self.loopback:
            return None
        where = (
            "every interface of this machine"
            if self.host in WILDCARDS
            else f"{self.host} ({', '.join(self.addresses)})"
        )
        return (
            f"kbtool view listens on {where}: anyone who can reach it can open the viewer "
            "and see the whole scene (the viewer has no password); use --host 127.0.0.1 "
            "unless that is what you want"
        )


def url_host(host: str) -> str:
    """``host`` as it goes into a URL (an IPv6 address in brackets)."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def _usage(problem: str, key: str, hint: str) -> UsageError:
    return UsageError(problem, key=key, code="bad-listen-address", hint=hint)


def _resolve(host: str, port: int) -> list[tuple[int, tuple]]:
    """``(family, sockaddr)`` of each TCP address ``host`` resolves to (bounded in time)."""
    flags = socket.AI_PASSIVE
    try:  # a numeric address needs no resolver
        infos = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=flags | socket.AI_NUMERICHOST
        )
        return [(i[0], i[4]) for i in infos]
    except (socket.gaierror, UnicodeError, ValueError):
        pass
    out: list = []

    def lookup() -> None:
        try:
            out.append(socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=flags))
        except (OSError, UnicodeError, ValueError) as e:
            out.append(e)

    worker = threading.Thread(target=lookup, daemon=True)
    worker.start()
    worker.join(RESOLVE_TIMEOUT)
    if not out or isinstance(out[0], Exception):
        why = "timed out" if not out else str(out[0])
        raise _usage(
            f"--host '{host}' is not an address of this machine (resolving it: {why})",
            "--host",
            "give 127.0.0.1 (this machine only) or a numeric address of this machine",
        )
    return [(i[0], i[4]) for i in out[0]]


def _probe(family: int, sockaddr: tuple) -> None:
    """Bind (and release) one address the way asyncio's server binds it."""
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6:
            s.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        s.bind(sockaddr)


def _bind_error(e: OSError, host: str, port: int) -> UsageError:
    if e.errno == errno.EADDRINUSE:
        return _usage(
            f"port {port} on {host} is in use",
            "--port",
            "stop what uses it, or pass another --port (--port 0 picks a free one)",
        )
    if e.errno in (errno.EACCES, errno.EPERM):
        return _usage(
            f"port {port} needs privileges kbtool does not have",
            "--port",
            "use a port above 1023 (--port 0 picks a free one)",
        )
    return _usage(
        f"cannot listen on {host}: {e.strerror or e}",
        "--host",
        "give 127.0.0.1 (this machine only) or an address this machine has",
    )


def check_listen_address(host: str, port: int) -> ListenAddress:
    """Check that the viewer can listen on ``host``:``port``, quickly.

    Args:
        host: a host name or numeric address (``0.0.0.0``: every interface).
        port: 0-65535 (0: any free one).

    Returns:
        The checked address (an IPv6 host without its brackets).

    Raises:
        UsageError: an empty host, a host that does not resolve (in
            :data:`RESOLVE_TIMEOUT` s) or is not an address of this machine
            (``--host``); a port out of range, in use or privileged (``--port``).
    """
    if not host.strip():
        raise _usage(
            "--host is empty (an empty host would listen on every interface)",
            "--host",
            "give 127.0.0.1 (this machine only), or 0.0.0.0 if every interface is meant",
        )
    if not 0 <= port <= 65535:
        raise _usage(f"--port {port} is not 0-65535", "--port", "--port 0 picks a free one")
    if "\x00" in host or len(host) > 253 or host != host.strip():
        raise _usage(f"--host '{host[:60]}' is not a host name", "--host", "give 127.0.0.1")
    host = host.removeprefix("[").removesuffix("]")  # [::1] -> ::1
    infos = _resolve(host, port)
    if not infos:
        raise _usage(f"--host '{host}' resolves to no address", "--host", "give 127.0.0.1")
    for family, sockaddr in infos:
        try:
            _probe(family, sockaddr)
        except OSError as e:
            raise _bind_error(e, host, port) from e
    addresses = tuple(dict.fromkeys(str(sa[0]) for _, sa in infos))
    loopback = all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addresses)
    return ListenAddress(host, port, addresses, loopback)


__all__ = ["RESOLVE_TIMEOUT", "WILDCARDS", "ListenAddress", "check_listen_address", "url_host"]
