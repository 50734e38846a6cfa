"""Options several commands share: the knowledge folder, the robot profile, scale-out, frames.

The defaults name the repository's bundled kitchen and humanoid, relative to
the current folder: they work when kbtool runs from a checkout of its
repository (as the README's commands do).  Anywhere else give ``--kb`` and
``--robot``; a missing default is a usage error that says so.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from kbtool.cli.ranges import bounds
from kbtool.errors import UsageError

if TYPE_CHECKING:
    from kbtool.sensors.frame_selection import FrameSelection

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


# Frame selection: the same three options on every command that reads an image
# set, a ROS bag or a BOP dataset, parsed by frame_selection() below.
FramesSelectOption = Annotated[
    str | None,
    typer.Option(
        "--frames-select",
        help="Frames to use: image ids and ranges, e.g. 0,3-5 (any input).",
    ),
]
EveryOption = Annotated[
    int,
    typer.Option(
        "--every", **bounds("--every"), help="Use every N-th of the selected frames (any input)."
    ),
]
FirstOption = Annotated[
    int | None,
    typer.Option(
        "--first", **bounds("--first"), help="Use only the first N selected frames (any input)."
    ),
]


def frame_selection(
    frames_select: str | None, every: int = 1, first: int | None = None
) -> FrameSelection:
    """The frames ``--frames-select``, ``--every`` and ``--first`` keep.

    Raises:
        UsageError: a selection that is not image ids and ranges.
    """
    from kbtool.sensors.frame_selection import parse_selection

    return parse_selection(frames_select, first, every)


def selection_needs(selection: FrameSelection, given: object, option: str) -> None:
    """A usage error when frames are selected but ``option`` (the input) is not given.

    Raises:
        UsageError: ``selection`` is not everything and ``given`` is None.
    """
    if given is None and not selection.everything:
        raise UsageError(
            f"--frames-select, --every and --first choose frames of {option}, which is not given",
            key="--frames-select",
            hint=f"add {option} SET, or leave the frame options out",
        )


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
