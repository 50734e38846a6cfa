"""The ``kbtool`` command: one sub-command per job."""

from __future__ import annotations

import logging

import typer

from kbtool._version import __version__
from kbtool.cli.evaluate import evaluate_command
from kbtool.cli.learn_histogram import learn_histogram_command
from kbtool.cli.plan import plan_command
from kbtool.cli.recognize import recognize_command
from kbtool.cli.recognize_scan import recognize_scan_command
from kbtool.cli.render import render_command
from kbtool.cli.schema import schema_command
from kbtool.cli.simulate import simulate_command
from kbtool.cli.validate import validate_command
from kbtool.cli.view import view_command

app = typer.Typer(
    name="kbtool",
    help="Robot world knowledge written once, used everywhere: validate it, recognise objects "
    "with it, plan whole-body motions with it.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help texts are plain: units such as [m] and [Hz] stay visible
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"kbtool {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
    verbose: int = typer.Option(
        0, "--verbose", "-v", count=True, help="Log progress to stderr (-vv: per frame)."
    ),
) -> None:
    """Robot world knowledge written once, used everywhere."""
    logger = logging.getLogger("kbtool")
    # one invocation's handler only: a second run in the same process (tests,
    # scripts calling the app) must not log to the first one's closed stderr
    for old in [h for h in logger.handlers if getattr(h, "kbtool_cli", False)]:
        logger.removeHandler(old)
    logger.setLevel(logging.NOTSET)
    if verbose:
        level = logging.INFO if verbose == 1 else logging.DEBUG
        handler = logging.StreamHandler()  # stderr
        handler.setFormatter(logging.Formatter("kbtool: %(name)s: %(message)s"))
        handler.kbtool_cli = True  # type: ignore[attr-defined]
        logger.addHandler(handler)
        logger.setLevel(level)


app.command("validate")(validate_command)
app.command("recognize")(recognize_command)
app.command("recognize-scan")(recognize_scan_command)
app.command("schema")(schema_command)
app.command("render")(render_command)
app.command("evaluate")(evaluate_command)
app.command("learn-histogram")(learn_histogram_command)
app.command("plan")(plan_command)
app.command("view")(view_command)
app.command("simulate")(simulate_command)


def main() -> None:
    """Console-script entry point."""
    app()
