"""An exclusive lock around a read–merge–write of one file (``fcntl.flock`` on a lock file).

Two kbtool processes that update the same world state or knowledge file take
:func:`file_lock` on it first, so the second reads what the first wrote
instead of overwriting it.  The lock file ``.<name>.lock`` sits next to the
target and is left in place (removing it would race with a waiting process);
the kernel releases the lock when the holder exits, even on SIGKILL.

The lock is re-entrant within one process (``flock`` locks held through two
descriptors of one process would otherwise deadlock each other).
"""

from __future__ import annotations

import fcntl
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from kbtool.errors import WriteError

#: Seconds :func:`file_lock` waits for another process by default.
DEFAULT_TIMEOUT = 60.0

_held: dict[Path, tuple[int, int]] = {}  # lock file -> (descriptor, depth)
_guard = threading.Lock()


def lock_path(target: Path) -> Path:
    """The lock file of ``target``: ``.<name>.lock`` in the same folder."""
    return target.parent / f".{target.name}.lock"


@contextmanager
def file_lock(target: Path, *, timeout: float = DEFAULT_TIMEOUT) -> Iterator[Path]:
    """Hold an exclusive lock on ``target`` for the duration of the block.

    Args:
        target: the file to be read, merged and written (it need not exist;
            its folder is created).
        timeout: seconds to wait for another holder before giving up.

    Yields:
        The lock file's path.

    Raises:
        WriteError: the lock file cannot be created (``lock-failed``) or
            another process held the lock for ``timeout`` seconds (``locked``).
    """
    lock = lock_path(Path(target)).absolute()
    with _guard:
        held = _held.get(lock)
        if held is not None:
            _held[lock] = (held[0], held[1] + 1)
    if held is not None:
        try:
            yield lock
        finally:
            _release(lock)
        return
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
    except OSError as e:
        raise WriteError(
            f"cannot create the lock file '{lock.name}': {e.strerror}",
            path=lock,
            code="lock-failed",
            hint="check that the folder is writable",
        ) from e
    deadline = time.monotonic() + timeout
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:
            if time.monotonic() >= deadline:
                os.close(fd)
                raise WriteError(
                    f"'{Path(target).name}' is locked by another kbtool process",
                    path=target,
                    code="locked",
                    hint=f"wait for it to finish (waited {timeout:g} s)",
                ) from None
            time.sleep(0.02)
    with _guard:
        _held[lock] = (fd, 1)
    try:
        yield lock
    finally:
        _release(lock)


def _release(lock: Path) -> None:
    with _guard:
        fd, depth = _held[lock]
        if depth > 1:
            _held[lock] = (fd, depth - 1)
            return
        del _held[lock]
    fcntl.flock(fd, fcntl.LOCK_UN)
    os.close(fd)


__all__ = ["DEFAULT_TIMEOUT", "file_lock", "lock_path"]
