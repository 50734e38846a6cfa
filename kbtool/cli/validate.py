"""``kbtool validate``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.output import Format, echo_json, handle_errors


@handle_errors
def validate_command(
    path: Annotated[
        Path,
        typer.Argument(
            help="Knowledge folder, environment, object or histogram file, or robot profile.",
        ),
    ] = Path("knowledge"),
    fmt: Annotated[
        Format, typer.Option("--format", "-f", help="text for people, json for scripts.")
    ] = Format.text,
    allow_outside: Annotated[
        bool,
        typer.Option(
            "--allow-outside",
            help="Accept absolute paths and files outside the knowledge root.",
        ),
    ] = False,
    root: Annotated[
        Path | None,
        typer.Option(
            help="Knowledge root that references must stay inside (default: PATH if a folder, "
            "else the nearest folder above it holding an environment.yaml).",
        ),
    ] = None,
    strict: Annotated[bool, typer.Option("--strict", help="Treat warnings as errors.")] = False,
) -> None:
    """Check knowledge files and report every problem, each as file:line:column.

    Exit codes: 0 clean (warnings allowed), 1 errors found, 2 usage error.
    """
    from kbtool.knowledge.validate import validate

    report = validate(path, root=root, allow_outside=allow_outside)
    if fmt is Format.json:
        echo_json(report.to_dict() | {"exit_code": report.exit_code(strict)})
    else:
        cwd = Path.cwd()
        for d in report.sorted():
            typer.echo(d.format(relative_to=cwd))
        n_err, n_warn = len(report.errors), len(report.warnings)
        summary = (
            f"{n_err} error{'s' * (n_err != 1)}, {n_warn} warning{'s' * (n_warn != 1)} "
            f"in {len(report.files)} file{'s' * (len(report.files) != 1)}"
        )
        typer.echo(("ok: " if report.ok else "failed: ") + summary, err=not report.ok)
    raise typer.Exit(report.exit_code(strict))
