"""``kbtool schema``: write or check the JSON Schemas of the knowledge files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kbtool.cli.output import handle_errors, shown_path


@handle_errors
def schema_command(
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder of the schema files.")] = Path(
        "schemas"
    ),
    check: Annotated[
        bool,
        typer.Option(
            "--check",
            help="Write nothing; exit 1 if a schema is missing or stale.",
        ),
    ] = False,
) -> None:
    """Generate the JSON Schemas (draft-07) that editors use to complete knowledge files."""
    from kbtool.knowledge.schema_export import stale_schemas, write_schemas

    if check:
        stale = stale_schemas(out)
        for p in stale:
            typer.echo(f"stale: {shown_path(p)}", err=True)
        if stale:
            typer.echo("run: kbtool schema --out " + shown_path(out), err=True)
            raise typer.Exit(1)
        typer.echo("schemas are up to date")
        return
    for p in write_schemas(out):
        typer.echo(f"wrote {shown_path(p)}")
