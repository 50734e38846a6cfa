"""Outputs written out of sight and moved into place at the end: all of them, or none.

:class:`StagedOutput` gives a hidden temporary folder next to the destination
(``.<name>.<pid>.<random>.tmp``).  On success :meth:`StagedOutput.commit`
moves its content into place: the whole folder (``replace=True``, e.g. a
rendered image set) or file by file into an existing folder (``replace=False``,
e.g. recognition results next to other files).  On any failure — an
exception, a full or read-only disk, SIGTERM, SIGHUP or Ctrl-C — the
temporary folder is removed and the destination is as it was.  After a
SIGKILL the folder is left behind, and the next run writing beside it
removes it (:func:`kbtool.io.atomic_write.clean_orphans`).

SIGTERM and SIGHUP are turned into ``SystemExit(128 + signal)`` while the
block runs (main thread only; the previous handlers are restored after).
"""

from __future__ import annotations

import os
import shutil
import signal
import threading
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

from kbtool.errors import WriteError
from kbtool.io.atomic_write import make_temp_dir, temp_prefix

#: Signals that abort a staged output cleanly (SIGINT already raises KeyboardInterrupt).
SIGNALS = (signal.SIGTERM, signal.SIGHUP)


def _exit_on_signal(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)


def write_error(e: OSError, out: Path) -> WriteError:
    """The :class:`WriteError` for an OS error met while writing into ``out``."""
    return WriteError(
        f"cannot write '{out}': {e.strerror or e}",
        path=out,
        code="write-failed",
        hint="check that the folder is writable and the disk is not full; nothing was written",
    )


def _os_error(exc: BaseException | None) -> OSError | None:
    """The OS error behind ``exc``: itself, or the cause of a WriteError met inside the stage."""
    if isinstance(exc, OSError):
        return exc
    if isinstance(exc, WriteError) and isinstance(exc.__cause__, OSError):
        return exc.__cause__  # it names a file in the hidden folder: name ``out`` instead
    return None


class StagedOutput:
    """A destination written through a temporary folder (use as a context manager).

    Attributes:
        out: the destination folder.
        tmp: the temporary folder to write into (exists inside the block).
        replace: whether :meth:`commit` replaces ``out`` as a whole.
    """

    def __init__(self, out: Path, *, replace: bool = False) -> None:
        self.out = Path(out)
        self.replace = replace
        self.tmp = Path()
        self._committed = False
        self._old_handlers: dict[int, Any] = {}

    def open(self) -> Path:
        """Create the temporary folder and catch SIGTERM/SIGHUP; returns the folder.

        Raises:
            WriteError: the folder cannot be created (read-only or full disk).
        """
        try:
            self.tmp = make_temp_dir(self.out)
        except OSError as e:
            raise write_error(e, self.out) from e
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._old_handlers[s] = signal.signal(s, _exit_on_signal)
        return self.tmp

    def close(self) -> None:
        """Restore the signal handlers; remove the temporary folder unless committed."""
        for s, h in self._old_handlers.items():
            signal.signal(s, h)
        self._old_handlers.clear()
        if not self._committed:
            self.abort()

    def __enter__(self) -> StagedOutput:
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            if exc is None:
                self.commit()
        finally:
            self.close()
        os_error = _os_error(exc)
        if os_error is not None:
            raise write_error(os_error, self.out) from exc

    def path(self, relative: str | Path) -> Path:
        """Where to write ``relative`` (a path inside the destination) for now."""
        return self.tmp / relative

    def commit(self) -> Path:
        """Move everything into place.

        Returns:
            The destination folder.

        Raises:
            WriteError: it cannot be moved (the destination is unchanged for
                ``replace=True``; files already moved stay for ``replace=False``).
        """
        try:
            if self.replace:
                self._replace_folder()
            else:
                self._merge_files()
        except OSError as e:
            raise write_error(e, self.out) from e
        self._committed = True
        return self.out

    def _replace_folder(self) -> None:
        if self.out.exists():
            old = self.out.with_name(temp_prefix(self.out) + "old.tmp")
            os.replace(self.out, old)
            os.replace(self.tmp, self.out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(self.tmp, self.out)

    def _merge_files(self) -> None:
        for folder, _, files in os.walk(self.tmp):
            rel = Path(folder).relative_to(self.tmp)
            (self.out / rel).mkdir(parents=True, exist_ok=True)
            for name in files:
                os.replace(Path(folder) / name, self.out / rel / name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def abort(self) -> None:
        """Remove the temporary folder (the destination is left as it was)."""
        if self.tmp != Path():
            shutil.rmtree(self.tmp, ignore_errors=True)


__all__ = ["SIGNALS", "StagedOutput", "write_error"]
