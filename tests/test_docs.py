"""The documentation: README short and linked to docs/, every page in mkdocs' nav present,
the generated reference complete, and user pages free of development-journal material."""

from __future__ import annotations

import importlib.util
import re

import pytest
import yaml

from .conftest import REPO

DOCS = REPO / "docs"
README = (REPO / "README.md").read_text()


def _nav_pages() -> list[str]:
    config = yaml.safe_load((REPO / "mkdocs.yml").read_text())

    def walk(node):
        if isinstance(node, str):
            yield node
        elif isinstance(node, list):
            for item in node:
                yield from walk(item)
        elif isinstance(node, dict):
            for value in node.values():
                yield from walk(value)

    return list(walk(config["nav"]))


def _hook():
    spec = importlib.util.spec_from_file_location("docs_reference", DOCS / "hooks" / "reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _user_pages() -> list:
    return [REPO / "README.md", *sorted(DOCS.rglob("*.md"))]


def test_readme_is_at_most_250_lines():
    assert len(README.splitlines()) <= 250


def test_every_page_in_the_nav_exists_and_every_page_is_in_the_nav():
    nav = _nav_pages()
    assert len(nav) == len(set(nav)), "a page is listed twice"
    missing = [p for p in nav if not (DOCS / p).is_file()]
    assert not missing, f"in mkdocs.yml's nav but not in docs/: {missing}"
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert pages == set(nav), f"not in the nav: {sorted(pages - set(nav))}"


def test_the_nav_has_the_four_kinds_of_page():
    nav = yaml.safe_load((REPO / "mkdocs.yml").read_text())["nav"]
    sections = [next(iter(item)) for item in nav]
    for kind in ("Tutorials", "How-to guides", "Reference", "Explanation", "Benchmarks"):
        assert kind in sections


def test_readme_links_resolve():
    for target in re.findall(r"\]\(((?:docs/)?[^)#:]+\.md)(?:#[^)]*)?\)", README):
        assert (REPO / target).is_file(), target


def test_readme_test_command_is_the_one_ci_runs():
    ci = (REPO / ".ci" / "run").read_text()
    (command,) = re.findall(r"^test_command='(.*)'$", ci, flags=re.M)
    assert f"```bash\n{command}\n```" in README


@pytest.mark.parametrize(
    "pattern",
    [
        r"\bissues? \d+",  # issue numbers
        r"\bcommit [0-9a-f]{7,40}\b",  # commit hashes
        r"load average",
        r"\bthis session\b",
        r"\bmain's\b",  # the branch, as in "main's faster shape cue"
    ],
)
def test_user_docs_hold_no_development_journal(pattern):
    found = [
        f"{p.relative_to(REPO)}: {m.group(0)}"
        for p in _user_pages()
        for m in re.finditer(pattern, p.read_text(), flags=re.I)
    ]
    assert not found, found


def test_the_cli_reference_has_every_command():
    from typer.main import get_command

    from kbtool.cli.app import app

    text = _hook().cli_markdown()
    for name in get_command(app).commands:  # type: ignore[attr-defined]
        assert f"## kbtool {name}\n" in text
        assert f"Usage: kbtool {name} [OPTIONS]" in text
    assert "--format" in text and "[m]" in text  # option help and units come through


SCHEMAS = sorted((REPO / "schemas").glob("*.schema.json"))


@pytest.mark.parametrize("path", SCHEMAS, ids=lambda p: p.name)
def test_the_file_formats_page_shows_every_schema_and_field(path):
    import json

    name = path.name.removesuffix(".schema.json")
    assert f"<!-- generated: schema {name} -->" in (DOCS / "reference" / "formats.md").read_text()
    schema = json.loads(path.read_text())
    text = _hook().schema_markdown(name)
    for field in schema.get("properties", {}):
        assert f"| `{field}` |" in text
    for model in schema.get("definitions", {}):
        assert f"### {model} {{#{name}-{model.lower()}}}" in text


def test_the_hook_fills_markers_and_leaves_other_text():
    hook = _hook()
    page = "# T\n\nintro\n\n<!-- generated: schema histogram -->\n\nend\n"
    out = hook.on_page_markdown(page, None, None, None)
    assert out.startswith("# T\n\nintro\n\n") and out.endswith("\n\nend\n")
    assert "<!-- generated" not in out and "| `values` |" in out
