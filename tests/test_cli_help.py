"""`kbtool COMMAND --help` shows every option's help as written, bracketed units included."""

from __future__ import annotations

import re

import pytest
import typer
from typer.testing import CliRunner

from kbtool.cli.app import app

runner = CliRunner()
COMMAND = typer.main.get_command(app)


@pytest.mark.parametrize("name", sorted(COMMAND.commands))  # type: ignore[attr-defined]
def test_bracketed_units_survive_in_help(name):
    cmd = COMMAND.commands[name]  # type: ignore[attr-defined]
    brackets = {
        b for p in cmd.params for b in re.findall(r"\[[^\]]+\]", getattr(p, "help", "") or "")
    }
    shown = " ".join(runner.invoke(app, [name, "--help"], terminal_width=200).output.split())
    assert all(b in shown for b in brackets), sorted(b for b in brackets if b not in shown)


def test_some_command_documents_a_unit():
    helps = [
        p.help or "" for c in COMMAND.commands.values() for p in c.params if hasattr(p, "help")
    ]  # type: ignore[attr-defined]
    assert any("[m]" in h for h in helps)


def test_verbose_turns_on_kbtools_own_logging(tmp_path):
    import logging

    logger = logging.getLogger("kbtool")
    before = (logger.level, list(logger.handlers))
    try:
        r = runner.invoke(app, ["-vv", "schema", "--out", str(tmp_path)])
        assert r.exit_code == 0, r.output
        assert logger.level == logging.DEBUG and len(logger.handlers) == len(before[1]) + 1
    finally:
        logger.setLevel(before[0])
        logger.handlers[:] = before[1]
