"""``kbtool recognize-scan``: a model's 6-DoF pose in a range scan (PLY point cloud)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.numbers import parse_floats
from kbtool.cli.output import Format, echo_json, handle_errors
from kbtool.cli.progress import progress_bar
from kbtool.cli.ranges import bounds


@handle_errors
def recognize_scan_command(
    scan: Annotated[Path, typer.Argument(help="Range scan: a PLY point cloud (faces ignored).")],
    model: Annotated[Path, typer.Option(help="Model mesh (.ply, .stl, .obj, .glb, .dae).")],
    scale: Annotated[
        float,
        typer.Option(**bounds("--scale"), help="Scan units to metres (0.001 for millimetres)."),
    ] = 1.0,
    model_scale: Annotated[
        float | None,
        typer.Option(**bounds("--model-scale"), help="Model units to metres (default: --scale)."),
    ] = None,
    near: Annotated[
        str | None,
        typer.Option(help="x,y,z [m]: roughly where the model is, scan frame (default: anywhere)."),
    ] = None,
    spread: Annotated[
        float, typer.Option(**bounds("--spread"), help="How far --near may be off [m].")
    ] = 0.05,
    seed: Annotated[int, typer.Option(**bounds("--seed"), help="Seed of the search.")] = 0,
    fmt: Annotated[
        Format, typer.Option("--format", "-f", help="text for people, json for scripts.")
    ] = Format.text,
) -> None:
    """Find a model in a range scan: Open3D FPFH + RANSAC hypotheses, then the particle filter.

    Needs the 'global' extra (pip install 'kbtool[global]').  The pose is the model
    file's frame in the scan's frame [m].  Exit codes: 0 recognised, 1 not confident
    or an unreadable scan or model, 2 usage error, 3 missing extra.
    """
    from kbtool.tasks.recognize_scan import ScanRequest, recognize_scan

    xyz = None if near is None else parse_floats(near, 3, "--near")
    request = ScanRequest(scan, model, scale, model_scale, xyz, spread, seed)
    with progress_bar("recognising the scan", 3) as bar:
        report = recognize_scan(request, progress=bar)
    if fmt is Format.json:
        echo_json(report.to_dict())
    else:
        T = report.T_scan_model
        verdict = "recognised" if report.recognized else f"not confident: {report.reason}"
        typer.echo(f"position [m]: {' '.join(f'{v:.4f}' for v in T[:3, 3])}")
        typer.echo("rotation:\n" + "\n".join(" ".join(f"{v:8.5f}" for v in r) for r in T[:3, :3]))
        typer.echo(f"{verdict} (fitness {report.fitness:.2f}, {report.seconds:.1f} s)")
    raise typer.Exit(0 if report.recognized else 1)
