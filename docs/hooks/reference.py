"""A mkdocs hook: the reference pages are filled from the code at build time, never stale.

A page holds a marker where generated text goes:

- ``<!-- generated: cli -->``: ``kbtool --help`` and every sub-command's ``--help``, from the
  typer app itself (the same text the terminal shows);
- ``<!-- generated: schema NAME -->``: the fields of ``schemas/NAME.schema.json`` (generated
  from the pydantic models by ``kbtool schema``), one table per model.

``tests/test_docs.py`` calls :func:`cli_markdown` and :func:`schema_markdown` directly.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
MARKER = re.compile(r"<!-- generated: (cli|schema ([a-z_]+)) -->")
WIDTH = 100  # help text is wrapped as in a 100-column terminal


def _help(command: Any, info_name: str, parent: Any = None) -> tuple[str, Any]:
    ctx = command.context_class(
        command, info_name=info_name, parent=parent, terminal_width=WIDTH, max_content_width=WIDTH
    )
    return command.get_help(ctx), ctx


def cli_markdown() -> str:
    """Markdown with ``kbtool --help`` and a section per sub-command with its ``--help``."""
    import typer

    from kbtool.cli.app import app

    group = typer.main.get_command(app)
    text, ctx = _help(group, "kbtool")
    out = ["```text", text.rstrip(), "```", ""]
    for name in group.list_commands(ctx):  # type: ignore[attr-defined]
        sub = group.get_command(ctx, name)  # type: ignore[attr-defined]
        sub_text, _ = _help(sub, name, ctx)
        out += [f"## kbtool {name}", "", "```text", sub_text.rstrip(), "```", ""]
    return "\n".join(out)


def _anchor(name: str, title: str) -> str:
    return f"{name}-{title.lower()}"


def _type(spec: dict[str, Any], name: str) -> str:
    """A short, readable type for one JSON Schema node, with links to the models it names."""
    if "$ref" in spec:
        model = spec["$ref"].rsplit("/", 1)[-1]
        return f"[{model}](#{_anchor(name, model)})"
    for key in ("anyOf", "oneOf"):
        if key in spec:
            parts = [_type(s, name) for s in spec[key] if s.get("type") != "null"]
            optional = any(s.get("type") == "null" for s in spec[key])
            return " or ".join(parts) + (" or null" if optional else "")
    if "const" in spec:
        return f"`{json.dumps(spec['const'])}`"
    if "enum" in spec:
        return " \\| ".join(f"`{v}`" for v in spec["enum"])
    kind = spec.get("type", "any")
    if kind == "array":
        items = spec.get("items", {})
        if isinstance(items, list):  # a fixed-length tuple
            return "[" + ", ".join(_type(s, name) for s in items) + "]"
        n = spec.get("minItems")
        size = f"{n} " if n is not None and n == spec.get("maxItems") else ""
        return f"list of {size}{_type(items, name)}"
    if kind == "object" and isinstance(spec.get("additionalProperties"), dict):
        return f"map of name to {_type(spec['additionalProperties'], name)}"
    return str(kind)


def _limits(spec: dict[str, Any]) -> str:
    words = {
        "minimum": ">=",
        "exclusiveMinimum": ">",
        "maximum": "<=",
        "exclusiveMaximum": "<",
        "minLength": "length >=",
        "maxLength": "length <=",
    }
    return ", ".join(f"{w} {spec[k]}" for k, w in words.items() if k in spec)


def _cell(text: str) -> str:
    """One table cell: on one line, ``|`` escaped, and ``_``/``*`` literal outside code spans."""
    parts = re.split(r"(`+[^`]*`+)", " ".join(text.split()))
    for i in range(0, len(parts), 2):  # the even parts are outside code spans
        parts[i] = re.sub(r"([_*<])", r"\\\1", parts[i])
    return "".join(parts).replace("|", "\\|")


def _table(model: dict[str, Any], name: str) -> list[str]:
    rows = ["| field | type | default | description |", "| --- | --- | --- | --- |"]
    required = set(model.get("required", []))
    for field, spec in model.get("properties", {}).items():
        default = "required" if field in required else f"`{json.dumps(spec.get('default'))}`"
        if field not in required and "default" not in spec:
            default = ""
        about = _cell(spec.get("description", ""))
        limits = _limits(spec)
        if limits:
            about = f"{about} ({limits})" if about else limits
        rows.append(f"| `{field}` | {_type(spec, name)} | {default} | {about} |")
    return rows


def schema_markdown(name: str) -> str:
    """Markdown tables for ``schemas/<name>.schema.json``: the file, then each model it uses."""
    schema = json.loads((REPO / "schemas" / f"{name}.schema.json").read_text())
    out = [_cell(schema.get("description", "")), "", *_table(schema, name), ""]
    for title, model in sorted(schema.get("definitions", {}).items()):
        out += [f"### {title} {{#{_anchor(name, title)}}}", ""]
        if model.get("description"):
            out += [_cell(model["description"]), ""]
        if "properties" in model:
            out += _table(model, name)
        else:
            out.append(f"One of: {_type(model, name)}")
        out.append("")
    return "\n".join(out)


def _fill(match: re.Match[str]) -> str:
    return cli_markdown() if match.group(1) == "cli" else schema_markdown(match.group(2))


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace each marker with its generated text (mkdocs' page_markdown event)."""
    return MARKER.sub(_fill, markdown)
