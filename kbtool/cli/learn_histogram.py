"""``kbtool learn-histogram``: colour knowledge learned from sample images."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.numbers import check_name, parse_bins, parse_roi
from kbtool.cli.options import (
    DEFAULT_KB,
    EveryOption,
    FirstOption,
    FramesSelectOption,
    KbOption,
    frame_selection,
    given_or_default,
    selection_needs,
)
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import loading_knowledge, progress_bar

# kbtool.tasks.learn_histogram.DEFAULT_CONDITION, repeated so that `kbtool --help` stays light.
DEFAULT_CONDITION = "normal"


@handle_errors
def learn_histogram_command(
    object_name: Annotated[str, typer.Argument(metavar="OBJECT", help="Instance or object name.")],
    images: Annotated[list[Path] | None, typer.Argument(help="Sample images.")] = None,
    mask: Annotated[
        list[Path] | None, typer.Option(help="Mask image per sample (non-zero = object).")
    ] = None,
    roi: Annotated[
        str | None, typer.Option(help="x,y,w,h rectangle of the object in every image.")
    ] = None,
    pose_from: Annotated[
        Path | None,
        typer.Option(
            help="Image set: project the model at its ground truth (or world-state) pose."
        ),
    ] = None,
    condition: Annotated[str, typer.Option(help="Lighting condition name.")] = DEFAULT_CONDITION,
    bins: Annotated[
        str | None, typer.Option(help="H,S,V bin counts (default: the object's).")
    ] = None,
    kb_path: KbOption = DEFAULT_KB,
    plot: Annotated[
        Path | None, typer.Option(help="Save a PNG of the histogram and back-projections.")
    ] = None,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
    frames_select: FramesSelectOption = None,
    every: EveryOption = 1,
    first: FirstOption = None,
) -> None:
    """Learn an object's HSV histogram from sample images and store it under a condition.

    The histogram goes to a sidecar file next to the object's knowledge; the
    object file only gains one line, so its comments survive. Writes are atomic.
    """
    check_name(condition, "--condition")
    bin_counts = parse_bins(bins) if bins is not None else None
    roi_box = parse_roi(roi) if roi is not None else None
    selection = frame_selection(frames_select, every, first)
    selection_needs(selection, pose_from, "--pose-from")
    kb = loading_knowledge(given_or_default(kb_path, DEFAULT_KB, "--kb"))  # shows a spinner
    from kbtool.tasks.learn_histogram import SampleSource, learn_from  # light once kb is loaded

    source = SampleSource(tuple(images or ()), tuple(mask or ()), roi_box, pose_from, selection)
    with progress_bar("learning the histogram", 1) as bar:
        report = learn_from(kb, object_name, source, condition, bin_counts, plot, progress=bar)
    for w in report.warnings:
        typer.echo(f"kbtool: warning: {w}", err=True)
    data = {
        "object": report.object,
        "condition": report.condition,
        "sidecar": str(report.sidecar),
        "object_edited": report.object_edited,
        "cue_enabled": report.cue_enabled,
        "samples": report.samples,
        "pixels": report.learned.pixels,
        "separability": report.learned.separability,
        "distances": report.distances,
        "warnings": report.warnings,
    }
    if fmt is Format.json:
        echo_json(data)
        return
    typer.echo(
        f"learned '{report.object}' under '{report.condition}' from {report.samples} "
        f"image(s), {sum(report.learned.pixels)} pixels -> {shown_path(report.sidecar)}"
    )
    typer.echo(
        f"separability from the background: {report.learned.separability:.3f} "
        "(Bhattacharyya distance; 1 is best)"
    )
    for name, d in report.distances.items():
        typer.echo(f"distance to condition '{name}': {d:.3f}")
    if report.cue_enabled:
        typer.echo(
            f"switched on the colour cue of '{report.object}' (visual.color.enabled: true); "
            "recognition uses it from now on"
        )
    if plot is not None:
        typer.echo(f"wrote {shown_path(plot)}")
