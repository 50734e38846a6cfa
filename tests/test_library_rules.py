"""The library's own rules: it never prints, and only kbtool.cli imports typer."""

from __future__ import annotations

import ast

from .conftest import REPO

LIB = REPO / "kbtool"


def _modules():
    return sorted(LIB.rglob("*.py"))


def test_library_never_prints_and_only_cli_imports_typer():
    for path in _modules():
        in_cli = "cli" in path.relative_to(LIB).parts
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                assert in_cli, f"{path}:{node.lineno} prints"
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = (
                    [a.name for a in node.names]
                    if isinstance(node, ast.Import)
                    else [node.module or ""]
                )
                if any(n.split(".")[0] in ("typer", "rich") for n in names):
                    assert in_cli, f"{path}:{node.lineno} imports typer/rich outside kbtool.cli"


def test_modules_stay_small():
    for path in _modules():
        n = len(path.read_text().splitlines())
        assert n <= 450, f"{path} has {n} lines; split it"


def test_no_catch_all_utils():
    assert not [p for p in _modules() if p.stem in ("utils", "util", "helpers", "misc")]
