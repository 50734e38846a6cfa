"""Starting and stopping a viser server: guarded, quiet, on exactly the port asked for.

:func:`new_server` starts viser's server behind the Origin/Host guard of
:mod:`~kbtool.viewer.origin_guard` (a viser whose start could not be guarded
is stopped and refused), checks that it got the port asked for, and sends
viser's own printed lines to the log.  viser is imported lazily; without it
the error names the ``viewer`` extra.
"""

from __future__ import annotations

import contextlib
import io
import logging
from collections.abc import Iterator
from typing import Any

from kbtool.errors import KbError, MissingExtraError, UsageError
from kbtool.viewer.origin_guard import guard_connections, server_names

log = logging.getLogger(__name__)


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Viser prints its address table and status lines; send them to the log instead."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        yield
    if buf.getvalue().strip():
        log.debug("viser: %s", buf.getvalue().strip())


def viser_module() -> Any:
    """The viser module, or a MissingExtraError naming the ``viewer`` extra."""
    try:
        import viser
        import viser.transforms
    except ImportError as e:
        raise MissingExtraError(
            f"kbtool view needs viser ({e})", hint="pip install 'kbtool[viewer]'"
        ) from e
    return viser


def new_server(host: str, port: int, *, loopback: bool = True) -> Any:
    """A viser server on ``host``:``port`` behind the Origin/Host guard.

    Args:
        host: interface to bind (checked beforehand, see
            :func:`~kbtool.viewer.listen_address.check_listen_address`).
        port: port (0: any free one).
        loopback: whether ``host`` is loopback only (else the machine's host
            name is accepted in ``Host`` too).

    Raises:
        MissingExtraError: viser is not installed.
        UsageError: the port was taken between the check and the bind.
        KbError: this viser could not be guarded (the server is stopped).
    """
    viser = viser_module()
    with guard_connections(server_names(host, loopback)) as guard, quiet():
        server = viser.ViserServer(host=host, port=port, verbose=False)
    if guard.serve_calls == 0:
        stop_server(server)
        raise KbError(
            f"kbtool view cannot check the Origin of connections with viser {viser.__version__}",
            code="viewer-unguarded",
            hint="install the viser version kbtool supports: pip install 'kbtool[viewer]'",
        )
    if port and server.get_port() != port:
        stop_server(server)
        raise UsageError(
            f"port {port} on {host} is in use",
            key="--port",
            code="bad-listen-address",
            hint="pass another --port (--port 0 picks a free one)",
        )
    return server


def stop_server(server: Any) -> None:
    """Stop a server started by :func:`new_server` (quietly)."""
    with quiet():
        server.stop()


__all__ = ["new_server", "quiet", "stop_server", "viser_module"]
