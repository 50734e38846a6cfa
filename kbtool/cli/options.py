"""Options several commands share: the knowledge folder, the robot profile, scale-out.

The defaults name the repository's bundled kitchen and humanoid, relative to
the current folder: they work when kbtool runs from a checkout of its
repository (as the README's commands do).  Anywhere else give ``--kb`` and
``--robot``; a missing default is a usage error that says so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.ranges import bounds
from kbtool.errors import UsageError

DEFAULT_KB = Path("knowledge/kitchen")
DEFAULT_ROBOT = Path("robots/kbhumanoid.yaml")

KbOption = Annotated[
    Path,
    typer.Option("--kb", help="Knowledge folder (the default is relative to the current folder)."),
]
RobotOption = Annotated[
    Path,
    typer.Option("--robot", help="Robot profile (the default is relative to the current folder)."),
]

WorkersOption = Annotated[
    int | None,
    typer.Option(
        **bounds("--workers"),
        help="Run on a secured local Dask cluster of N processes "
        "(at most 4 per core of this machine).",
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        help="Run on the Dask cluster at tcp://HOST:PORT (or tls://HOST:PORT with "
        "distributed's TLS settings)."
    ),
]


def given_or_default(path: Path, default: Path, option: str) -> Path:
    """``path``, or a usage error when it is the default and the default is not here.

    Raises:
        UsageError: ``path`` is the repository default and does not exist.
    """
    if path == default and not path.exists():
        raise UsageError(
            f"no {option} given and no '{default}' under the current folder",
            key=option,
            hint=f"run from the kbtool repository, or pass {option} PATH",
        )
    return path
