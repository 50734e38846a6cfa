"""A first pass over a YAML text's events: bounded count and nesting depth, no self-reference.

The safe loader composes a node tree recursively, and kbtool's builder walks
it recursively; a text nested hundreds of levels deep would exhaust the stack,
and one with millions of events would take long.  Counting events (scalars,
aliases, mapping and sequence starts, keys included) and tracking depth on
the event stream first, which libyaml produces without recursion, bounds
both before any tree is built.  Alias *expansion* is budgeted separately, by
the builder, as it visits nodes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from kbtool.errors import InputFileError

_OPEN = (yaml.MappingStartEvent, yaml.SequenceStartEvent)
_CLOSE = (yaml.MappingEndEvent, yaml.SequenceEndEvent)
_NODE = (yaml.ScalarEvent, yaml.AliasEvent, yaml.MappingStartEvent, yaml.SequenceStartEvent)


class YamlBudgetError(InputFileError):
    """A YAML text is nested too deeply or holds too many nodes."""


def check_events(loader: Any, path: Path, max_nodes: int, max_depth: int) -> None:
    """Walk ``loader``'s events, refusing too many nodes or too deep nesting.

    Args:
        loader: a fresh PyYAML loader over the text (consumed by this call).
        path: the file, for the error.
        max_nodes: cap on node events (scalars, aliases, collections; keys included).
        max_depth: cap on nested mappings and sequences.

    Raises:
        YamlBudgetError: a cap is exceeded; line and column point at the event.
        yaml.YAMLError: the text is not YAML (the caller locates it).
    """
    depth = 0
    nodes = 0
    # the anchors of the collections open around the current event: an alias to
    # one of them would make the tree contain itself (``a: &x [*x]``)
    open_anchors: list[str | None] = []
    while True:
        event = loader.get_event()
        if event is None or isinstance(event, yaml.StreamEndEvent):
            return
        if isinstance(event, _NODE):
            nodes += 1
            if nodes > max_nodes:
                raise _error(path, event, f"more than {max_nodes} YAML nodes", "split the file")
        if isinstance(event, yaml.AliasEvent) and event.anchor in open_anchors:
            raise _error(
                path,
                event,
                f"alias *{event.anchor} refers to the collection it stands in "
                "(a structure that contains itself)",
                f"refer to &{event.anchor} only after its collection has ended",
            )
        if isinstance(event, _OPEN):
            open_anchors.append(event.anchor)
            depth += 1
            if depth > max_depth:
                raise _error(
                    path,
                    event,
                    f"YAML nested more than {max_depth} levels deep",
                    "knowledge files are shallow; flatten this structure",
                )
        elif isinstance(event, _CLOSE):
            open_anchors.pop()
            depth -= 1


def _error(path: Path, event: Any, problem: str, hint: str) -> YamlBudgetError:
    mark = event.start_mark
    return YamlBudgetError(
        problem, path=path, line=mark.line + 1, column=mark.column + 1, hint=hint
    )
