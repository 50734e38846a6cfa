"""An exclusive lock around a read–merge–write of one file (``fcntl.flock`` on a lock file).

Two kbtool processes that update the same world state or knowledge file take
:func:`file_lock` on it first, so the second reads what the first wrote
instead of overwriting it.  The lock file ``.<name>.lock`` sits next to the
target and is left in place (removing it would race with a waiting process);
the kernel releases the lock when the holder exits, even on SIGKILL.

The lock file is opened inside a root folder (the knowledge root, or the
target's own folder): every folder from the root down is opened with
``O_NOFOLLOW`` relative to the one above (``openat``), and the lock file itself
with ``O_NOFOLLOW``, so a symbolic link planted as the lock file (or swapped in
for a folder) is refused and no file is ever created outside the root.

The lock is re-entrant within one process (``flock`` locks held through two
descriptors of one process would otherwise deadlock each other).
"""

from __future__ import annotations

import errno
import fcntl
import os
import stat
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from kbtool.errors import WriteError
from kbtool.io.confine import confine

#: Seconds :func:`file_lock` waits for another process by default.
DEFAULT_TIMEOUT = 60.0

_held: dict[Path, tuple[int, int]] = {}  # lock file -> (descriptor, depth)
_guard = threading.Lock()


def lock_path(target: Path) -> Path:
    """The lock file of ``target``: ``.<name>.lock`` in the same folder."""
    return target.parent / f".{target.name}.lock"


_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC
_LOCK_FLAGS = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC


def _lock_error(lock: Path, e: OSError, name: str = "") -> WriteError:
    if e.errno == errno.ELOOP:
        what = f"the lock file '{lock.name}'" if name in ("", lock.name) else f"folder '{name}'"
        return WriteError(
            f"{what} is a symbolic link; kbtool does not follow it for its lock file",
            path=lock,
            code="lock-symlink",
            hint="remove the link: kbtool creates its lock files itself",
        )
    return WriteError(
        f"cannot create the lock file '{lock.name}': {e.strerror}",
        path=lock,
        code="lock-failed",
        hint="check that the folder is writable",
    )


def open_lock_file(lock: Path, root: Path) -> int:
    """Open (create) the lock file ``lock`` inside ``root`` without following any link.

    The folders from ``root`` down to the lock's are opened one by one with
    ``O_NOFOLLOW`` (created when missing), then the lock file itself, so
    nothing is created or opened outside ``root``.

    Args:
        lock: the lock file's path.
        root: the folder it must stay in (it must exist).

    Returns:
        A read-write descriptor of the lock file (close-on-exec).

    Raises:
        PathEscapeError: the lock's folder resolves outside ``root``.
        WriteError: the lock file is a symbolic link (``lock-symlink``), not a
            regular file, or cannot be created (``lock-failed``).
    """
    real_root = Path(os.path.realpath(root))
    parts = confine(lock.parent, root, what="lock folder").relative_to(real_root).parts
    try:
        fd = os.open(real_root, _DIR_FLAGS)
    except OSError as e:
        raise _lock_error(lock, e) from e
    name = ""
    try:
        for name in parts:
            try:
                os.mkdir(name, 0o777, dir_fd=fd)
            except FileExistsError:
                pass
            sub = os.open(name, _DIR_FLAGS | os.O_NOFOLLOW, dir_fd=fd)
            os.close(fd)
            fd = sub
        name = lock.name
        lock_fd = os.open(name, _LOCK_FLAGS, 0o666, dir_fd=fd)
    except OSError as e:
        raise _lock_error(lock, e, name) from e
    finally:
        os.close(fd)
    if not stat.S_ISREG(os.fstat(lock_fd).st_mode):
        os.close(lock_fd)
        raise WriteError(
            f"the lock file '{lock.name}' is not a regular file",
            path=lock,
            code="lock-failed",
            hint="remove it: kbtool creates its lock files itself",
        )
    return lock_fd


@contextmanager
def file_lock(
    target: Path, *, root: Path | None = None, timeout: float = DEFAULT_TIMEOUT
) -> Iterator[Path]:
    """Hold an exclusive lock on ``target`` for the duration of the block.

    Args:
        target: the file to be read, merged and written (it need not exist;
            its folder is created).
        root: the folder the lock file must stay in, e.g. the knowledge root
            (None: the target's own folder, created if missing).
        timeout: seconds to wait for another holder before giving up.

    Yields:
        The lock file's path.

    Raises:
        PathEscapeError: the target's folder resolves outside ``root``.
        WriteError: the lock file is a symbolic link (``lock-symlink``), cannot
            be created (``lock-failed``), or another process held the lock for
            ``timeout`` seconds (``locked``).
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
    if root is None:
        try:
            lock.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise _lock_error(lock, e) from e
    fd = open_lock_file(lock, lock.parent if root is None else Path(root))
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


__all__ = ["DEFAULT_TIMEOUT", "file_lock", "lock_path", "open_lock_file"]
