"""Progress of long jobs on stderr: a live rich bar on a terminal, one line per step otherwise.

Tasks report progress through a callback ``(done, total[, phase])`` and never
print; :func:`progress_bar` turns those calls into output.  On a terminal the
bar redraws itself ten times a second (a spinner and the elapsed time), so no
phase looks stalled however long one step takes; the ``phase`` replaces the
bar's description (``planning key postures``, ``snapshots``).  When stderr is
not a terminal (a pipe, a log file, CI) every call that moves the count or
changes the phase prints one plain line, e.g.
``kbtool: recognising: 3/10 (12.4 s)``: one line per frame.  With ``-v``
every new phase is also logged (``kbtool: kbtool.cli.progress: phase: ...``).
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import IO, Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
)

#: What a task calls: ``(steps done, steps total[, the phase now])``.
ProgressCallback = Callable[..., None]

log = logging.getLogger(__name__)


@contextmanager
def progress_bar(
    description: str, total: int, stream: IO[str] | None = None, terminal: bool | None = None
) -> Iterator[ProgressCallback]:
    """Yield a progress callback drawing on ``stream`` (default stderr).

    Args:
        description: what the job does (shown until a phase replaces it).
        total: its steps.
        stream: where to draw (tests pass their own).
        terminal: force the terminal (bar) or plain (line) form (default: ``stream.isatty()``).
    """
    out = stream if stream is not None else sys.stderr
    tty = out.isatty() if terminal is None else terminal
    log.info("phase: %s", description)
    if not tty:
        yield _logged(description, _lines(description, out))
        return
    console = Console(file=out, force_terminal=True)
    with Progress(
        SpinnerColumn(),
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        refresh_per_second=10,
    ) as bar:
        task = bar.add_task(description, total=total)

        def update(done: int, total_: int, phase: str | None = None) -> None:
            # total 0: not known yet (the bar pulses)
            bar.update(task, completed=done, total=total_ or None, description=phase or description)

        yield _logged(description, update)


def _logged(description: str, update: ProgressCallback) -> ProgressCallback:
    """``update``, also logging each new phase (seen with ``-v``)."""
    last = [description]

    def logged(done: int, total: int, phase: str | None = None) -> None:
        if phase is not None and phase != last[0]:
            last[0] = phase
            log.info("phase: %s", phase)
        update(done, total, phase)

    return logged


@contextmanager
def working(description: str) -> Iterator[None]:
    """A spinner (a line when piped) around one step of unknown length."""
    with progress_bar(description, 1) as bar:
        bar(0, 1)
        yield
        bar(1, 1)


@contextmanager
def progress_until(
    description: str, last: str, stream: IO[str] | None = None, terminal: bool | None = None
) -> Iterator[ProgressCallback]:
    """Like :func:`progress_bar`, but the bar goes away when a call names the phase ``last``.

    For jobs that go on without steps once ready (a server): the bar shows the
    building, not the serving.
    """
    with ExitStack() as stack:
        bar = stack.enter_context(progress_bar(description, 1, stream, terminal))

        closed = [False]

        def update(done: int, total: int, phase: str | None = None) -> None:
            if phase == last:
                closed[0] = True
                stack.close()
            elif not closed[0]:
                bar(done, total, phase)

        yield update


def _lines(description: str, out: IO[str]) -> ProgressCallback:
    t0 = time.perf_counter()
    last: list[tuple[int, int, str] | None] = [None]

    def update(done: int, total: int, phase: str | None = None) -> None:
        key = (done, total, phase or description)
        if key == last[0]:
            return
        last[0] = key
        of = total if total > 0 else "?"  # 0: the total is not known yet
        out.write(
            f"kbtool: {phase or description}: {done}/{of} ({time.perf_counter() - t0:.1f} s)\n"
        )
        out.flush()

    return update


def loading_knowledge(path: Path) -> Any:
    """Load the knowledge at ``path`` with a spinner (a line when piped): it takes seconds."""
    with working("loading the knowledge"):  # its imports (trimesh, scipy) take seconds too
        from kbtool.knowledge.knowledge_base import load_knowledge

        return load_knowledge(path)
