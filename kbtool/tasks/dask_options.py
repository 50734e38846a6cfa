"""Checking ``--workers`` and ``--scheduler`` before anything is started or read.

:func:`check_workers` refuses a worker count far above the machine's cores
(more than :data:`WORKERS_PER_CORE` per core reported by ``os.cpu_count()``:
``--workers 100000`` is a typo, not a plan).  :func:`check_scheduler` accepts
``tcp://HOST:PORT`` and ``tls://HOST:PORT`` (with TLS credentials configured),
``ucx://`` only when UCX support is installed, and refuses everything else as a
usage error naming the option: an empty address, no scheme, a file path,
``inproc://`` (one process only), a malformed host or port.  Both run in
microseconds (distributed's own address parser, no connection).
"""

from __future__ import annotations

import importlib.util
import os

from kbtool.errors import MissingExtraError, UsageError

#: Local workers allowed per core (os.cpu_count()).
WORKERS_PER_CORE = 4

#: Address schemes kbtool connects to (ucx only with UCX installed).
SCHEMES = ("tcp", "tls", "ucx")

_HINT = "give the address `dask scheduler` prints, e.g. tcp://10.0.0.5:8786"


def max_workers() -> int:
    """The most ``--workers`` accepted here: :data:`WORKERS_PER_CORE` per core."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_workers(workers: int) -> int:
    """``workers``, checked against the machine.

    Raises:
        UsageError: below 1, or above :func:`max_workers`.
    """
    if workers < 1:
        raise UsageError("--workers must be at least 1", key="--workers", code="bad-workers")
    cap = max_workers()
    if workers > cap:
        raise UsageError(
            f"--workers {workers} is far more than this machine's {os.cpu_count() or 1} "
            f"cores (at most {WORKERS_PER_CORE} per core: {cap})",
            key="--workers",
            code="bad-workers",
            hint="one worker per core is the fastest; use --scheduler for a larger cluster",
        )
    return workers


def _bad(problem: str, hint: str = _HINT) -> UsageError:
    return UsageError(problem, key="--scheduler", code="bad-scheduler", hint=hint)


def _tls_configured() -> bool:
    import dask
    import distributed  # noqa: F401  (registers distributed's configuration)

    cfg = dask.config.get("distributed.comm.tls", default={}) or {}
    client = cfg.get("client", {}) or {}
    return bool(cfg.get("ca-file") and client.get("cert"))


def check_scheduler(address: str) -> str:
    """``address`` (stripped), checked to be a scheduler address kbtool can use.

    Raises:
        UsageError: empty, no ``scheme://``, a file path, an unsupported scheme
            (``inproc://``; ``ucx://`` without UCX), ``tls://`` without TLS
            credentials, or a malformed host or port.
        MissingExtraError: dask[distributed] is not installed.
    """
    text = address.strip()
    if not text:
        raise _bad("--scheduler is empty")
    if "://" not in text:
        what = "a file path" if "/" in text or os.sep in text else "no scheme"
        raise _bad(f"--scheduler '{text[:80]}' is {what}, not an address like tcp://HOST:PORT")
    scheme, _, location = text.partition("://")
    scheme = scheme.lower()
    if scheme not in SCHEMES:
        hint = "inproc:// reaches only a scheduler inside this very process; " + _HINT
        raise _bad(f"--scheduler scheme '{scheme[:20]}://' is not supported", hint)
    if scheme == "ucx" and not (
        importlib.util.find_spec("distributed_ucxx") or importlib.util.find_spec("ucp")
    ):
        raise _bad("ucx:// needs UCX support, which is not installed", "install distributed-ucxx")
    try:
        from distributed.comm.addressing import parse_host_port
    except ImportError as e:
        raise MissingExtraError(
            "scale-out needs dask[distributed]", hint="pip install 'kbtool[dask]'"
        ) from e
    try:
        host, port = parse_host_port(location)
    except (ValueError, TypeError) as e:
        raise _bad(f"--scheduler '{text[:80]}' is not HOST:PORT ({e})") from e
    if not host or not 1 <= int(port) <= 65535:
        raise _bad(f"--scheduler '{text[:80]}' needs a host and a port of 1-65535")
    if scheme == "tls" and not _tls_configured():
        raise _bad(
            "tls:// needs TLS credentials, and none are configured",
            "set distributed.comm.tls.ca-file, .client.cert and .client.key (e.g. "
            "DASK_DISTRIBUTED__COMM__TLS__CA_FILE=...), or use tcp://",
        )
    return f"{scheme}://{location}"


def check_scale_out(workers: int | None, scheduler: str | None) -> None:
    """Check the two options together: at most one of them, each valid.

    Raises:
        UsageError: both given, or either invalid (see :func:`check_workers`,
            :func:`check_scheduler`).
    """
    if workers is not None and scheduler is not None:
        raise UsageError("give either --workers or --scheduler, not both", key="--workers")
    if workers is not None:
        check_workers(workers)
    if scheduler is not None:
        check_scheduler(scheduler)


__all__ = [
    "SCHEMES",
    "WORKERS_PER_CORE",
    "check_scale_out",
    "check_scheduler",
    "check_workers",
    "max_workers",
]
