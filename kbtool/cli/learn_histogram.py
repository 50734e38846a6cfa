"""``kbtool learn-histogram``: colour knowledge learned from sample images."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.render import parse_floats
from kbtool.errors import UsageError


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
    condition: Annotated[str, typer.Option(help="Lighting condition name.")] = "normal",
    bins: Annotated[
        str | None, typer.Option(help="H,S,V bin counts (default: the object's).")
    ] = None,
    kb_path: Annotated[Path, typer.Option("--kb", help="Knowledge folder.")] = Path(
        "knowledge/kitchen"
    ),
    plot: Annotated[
        Path | None, typer.Option(help="Save a PNG of the histogram and back-projections.")
    ] = None,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
) -> None:
    """Learn an object's HSV histogram from sample images and store it under a condition.

    The histogram goes to a sidecar file next to the object's knowledge; the
    object file only gains one line, so its comments survive. Writes are atomic.
    """
    from kbtool.io.limits import DEFAULT_LIMITS
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.tasks.learn_histogram import histogram_plot, learn_histogram, resolve_object
    from kbtool.vision.histogram_learning import (
        samples_from_masks,
        samples_from_roi,
        samples_from_set,
    )

    sources = sum(x is not None and x != [] for x in (mask, roi, pose_from))
    if sources != 1:
        raise UsageError(
            "give exactly one of --mask, --roi or --pose-from",
            hint="masks per image, one rectangle, or an image set with poses",
        )
    bin_counts = None
    if bins is not None:
        values = parse_floats(bins, 3, "--bins")
        if any(v < 1 or v != int(v) for v in values):
            raise UsageError(f"--bins takes three positive whole numbers, got '{bins}'")
        bin_counts = tuple(int(v) for v in values)
    kb = load_knowledge(kb_path)
    instance = resolve_object(kb, object_name)
    cap = DEFAULT_LIMITS.max_image_pixels
    if pose_from is not None:
        from kbtool.sensors.image_sets import open_image_set

        samples = samples_from_set(open_image_set(pose_from), kb, instance)
        region = f"pose-from {pose_from}"
    elif not images:
        raise UsageError("no sample images given", hint="list the images after OBJECT")
    elif mask:
        samples = samples_from_masks(list(images), list(mask), cap)
        region = "mask"
    else:
        assert roi is not None
        x, y, w, h = (int(v) for v in parse_floats(roi, 4, "--roi"))
        samples = samples_from_roi(list(images), (x, y, w, h), cap)
        region = f"roi {roi}"
    report = learn_histogram(kb, instance, samples, condition, region, bin_counts)
    if plot is not None:
        cue = kb.instance(instance).knowledge.visual.color
        histogram_plot(plot, report, samples, cue)
    for w in report.warnings:
        typer.echo(f"kbtool: warning: {w}", err=True)
    data = {
        "object": report.object,
        "condition": report.condition,
        "sidecar": str(report.sidecar),
        "object_edited": report.object_edited,
        "samples": len(samples),
        "pixels": report.learned.pixels,
        "separability": report.learned.separability,
        "distances": report.distances,
        "warnings": report.warnings,
    }
    if fmt is Format.json:
        echo_json(data)
        return
    typer.echo(
        f"learned '{report.object}' under '{report.condition}' from {len(samples)} "
        f"image(s), {sum(report.learned.pixels)} pixels -> {shown_path(report.sidecar)}"
    )
    typer.echo(
        f"separability from the background: {report.learned.separability:.3f} "
        "(Bhattacharyya distance; 1 is best)"
    )
    for name, d in report.distances.items():
        typer.echo(f"distance to condition '{name}': {d:.3f}")
    if plot is not None:
        typer.echo(f"wrote {shown_path(plot)}")
