"""``kbtool view``: the knowledge, a plan and recognition results in a 3D web viewer."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.options import EveryOption, FirstOption, FramesSelectOption, frame_selection
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import progress_until
from kbtool.cli.ranges import bounds


@handle_errors
def view_command(
    kb_path: Annotated[
        Path, typer.Argument(metavar="KB", help="Knowledge folder or environment file.")
    ] = Path("knowledge/kitchen"),
    plan: Annotated[
        Path | None, typer.Option(help="A `kbtool plan --out` folder: animate its robot.")
    ] = None,
    results: Annotated[
        Path | None,
        typer.Option(help="A `kbtool recognize --out` folder: cameras, estimates, particles."),
    ] = None,
    images: Annotated[
        Path | None, typer.Option(help="The image set of --results (images in the frustums).")
    ] = None,
    robot_path: Annotated[
        Path | None,
        typer.Option("--robot", help="The plan's robot profile (default robots/<robot>.yaml)."),
    ] = None,
    host: Annotated[str, typer.Option(help="Interface to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(**bounds("--port"), help="Port (0: any free one).")] = 8080,
    export: Annotated[
        Path | None,
        typer.Option(help="Write one self-contained HTML page (no server, no network) instead."),
    ] = None,
    fmt: Annotated[Format, typer.Option("--format", "-f")] = Format.text,
    frames_select: FramesSelectOption = None,
    every: EveryOption = 1,
    first: FirstOption = None,
) -> None:
    """Show the knowledge, a plan and recognition results in a 3D web viewer.

    The environment (meshes, handles, spots, supports, edges), a plan's robot
    along its trajectory, and recognition results per frame; or a static page.

    Exit codes: 0 done (Ctrl-C stops the server), 1 bad input, 2 usage.
    """
    selection = frame_selection(frames_select, every, first)
    with progress_until("building the scene", "ready") as bar:  # the bar ends before serving
        bar(0, 1)  # the viewer's imports take seconds
        from kbtool.tasks.view import ViewRequest, run_view

        request = ViewRequest(
            kb=kb_path,
            plan=plan,
            results=results,
            images=images,
            robot=robot_path,
            host=host,
            port=port,
            export=export,
        )

        def ready(url: str) -> None:
            typer.echo(f"kbtool view: open {url} (Ctrl-C to stop)")

        def warn(text: str) -> None:
            typer.echo(f"kbtool: warning: {text}", err=True)

        result = run_view(
            request,
            ready=ready if fmt is Format.text else None,
            warn=warn,
            frames=selection,
            progress=bar,
        )
    if fmt is Format.json:
        echo_json(result.model_dump(mode="json"))
    elif result.exported is not None:
        typer.echo(
            f"wrote {shown_path(result.exported)}: {result.primitives} primitives, "
            f"{result.samples} trajectory samples, {result.frames} frames"
        )
