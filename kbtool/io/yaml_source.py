"""Reading YAML with source locations, duplicate-key detection and size caps.

PyYAML's safe loader composes the node tree (it never builds arbitrary Python
objects); this module walks that tree itself to build plain data and a map
from each data path, such as ``("handles", 0, "link")``, to the line and column
of its key and value.  Duplicate keys, which PyYAML would silently keep, are
recorded instead of lost.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import yaml
from pydantic import ValidationError

from kbtool.errors import InputFileError, KnowledgeError, UnsafeInputError
from kbtool.io.bounded_read import read_text_bounded
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.yaml_budget import check_events

_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_BaseLoader):  # type: ignore[misc, valid-type]
    """The safe loader with its implicit-tag resolution memoised.

    Knowledge files repeat the same scalars ("0.0", "base", "true") many times;
    resolving each once makes reading hundreds of files several times faster.
    Path-dependent resolvers, which would make the cache wrong, are not used.
    """

    _resolved: dict[tuple[Any, str, Any], str] = {}

    def resolve(self, kind: Any, value: Any, implicit: Any) -> str:
        if kind is not yaml.ScalarNode:
            return super().resolve(kind, value, implicit)
        key = (kind, value, implicit)
        tag = self._resolved.get(key)
        if tag is None:
            tag = super().resolve(kind, value, implicit)
            if len(self._resolved) < 100_000:
                self._resolved[key] = tag
        return tag


DataPath = tuple[str | int, ...]


class Mark(NamedTuple):
    """A 1-based line and column in a file (a named tuple: cheap, as every node has two)."""

    line: int
    column: int


@dataclass(frozen=True)
class DuplicateKey:
    """A mapping key given twice: where it is repeated and where it first stood."""

    path: DataPath
    mark: Mark
    first: Mark


@dataclass
class SourceDoc:
    """A YAML document as data, with the location of every key and value.

    Attributes:
        path: the file.
        data: the document as plain Python data (dict, list, str, int, float, bool, None).
        values: data path -> mark of the value.
        keys: data path -> mark of the mapping key (absent for list items).
        duplicates: repeated keys, in file order.
        text: the file's text.
        ends: data path -> mark just after the value.
        flow: paths of mappings and sequences written in flow style (``{...}``, ``[...]``).
    """

    path: Path
    data: Any
    values: dict[DataPath, Mark] = field(default_factory=dict)
    keys: dict[DataPath, Mark] = field(default_factory=dict)
    duplicates: list[DuplicateKey] = field(default_factory=list)
    text: str = ""
    ends: dict[DataPath, Mark] = field(default_factory=dict)
    flow: set[DataPath] = field(default_factory=set)

    def resolve(self, loc: tuple[Any, ...]) -> DataPath:
        """The longest prefix of a (pydantic) location that exists in the data.

        Components that are not in the data, such as a discriminated union's tag
        name, are skipped.
        """
        cur: DataPath = ()
        for part in loc:
            nxt = cur + (part,)
            if nxt in self.values:
                cur = nxt
        return cur

    def mark(self, loc: tuple[Any, ...], key: bool = False) -> Mark:
        """Where ``loc`` is written: its key's mark if ``key`` and one exists, else its value's."""
        path = self.resolve(loc)
        if key and path in self.keys:
            return self.keys[path]
        return self.values.get(path, Mark(1, 1))

    def get(self, path: DataPath, default: Any = None) -> Any:
        """The data at ``path``, or ``default``."""
        cur = self.data
        for part in path:
            try:
                cur = cur[part]
            except (KeyError, IndexError, TypeError):
                return default
        return cur


def format_path(path: tuple[Any, ...]) -> str:
    """``("handles", 0, "link")`` -> ``handles[0].link``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


class YamlSyntaxError(InputFileError):
    """The file is not valid YAML (truncated, bad indentation, tabs, ...)."""


_PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{t}"
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "timestamp", "merge")
)


_STR, _INT, _FLOAT = (f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float"))


def _mark(node: yaml.Node) -> Mark:
    return Mark(node.start_mark.line + 1, node.start_mark.column + 1)


_MERGE = "tag:yaml.org,2002:merge"

#: Longest integer or float literal accepted (Python refuses ints over 4300 digits).
MAX_NUMBER_CHARS = 100


def _located(cls: type[InputFileError], problem: str, path: Path, node: Any, hint: str) -> Any:
    m = _mark(node)
    return cls(problem, path=path, line=m.line, column=m.column, hint=hint)


class _Builder:
    """Builds plain data from the node tree, spending one unit of budget per node visited.

    Aliases are expanded, so a node reached through ``n`` aliases costs ``n``
    units: alias bombs (also in keys and merge keys) run out of budget early.
    """

    def __init__(self, loader: Any, doc: SourceDoc, max_nodes: int) -> None:
        self.loader = loader
        self.doc = doc
        self.max_nodes = max_nodes
        self.budget = max_nodes
        self.seen: dict[int, tuple[Mark, Mark, bool]] = {}  # the tree is alive meanwhile

    def spend(self, node: yaml.Node) -> None:
        if node.tag not in _PLAIN_TAGS:
            raise _located(
                UnsafeInputError,
                f"YAML tag '{node.tag}' is not allowed",
                self.doc.path,
                node,
                "knowledge files are plain YAML: remove the '!!' or '!' tag",
            )
        self.budget -= 1
        if self.budget < 0:
            raise _located(
                InputFileError,
                f"too many YAML nodes (alias expansion?): over {self.max_nodes}",
                self.doc.path,
                node,
                "split the file or remove recursive anchors",
            )

    def marks(self, node: yaml.Node) -> tuple[Mark, Mark, bool]:
        """A node's start and end marks and flow style, made once per node (aliases repeat it)."""
        got = self.seen.get(id(node))
        if got is None:
            end = Mark(node.end_mark.line + 1, node.end_mark.column + 1)
            got = self.seen[id(node)] = (_mark(node), end, bool(getattr(node, "flow_style", 0)))
        return got

    def build(self, node: yaml.Node, path: DataPath, record: bool = True) -> Any:
        self.spend(node)
        if record:
            start, end, flow = self.marks(node)
            self.doc.values[path] = start
            self.doc.ends[path] = end
            if flow:
                self.doc.flow.add(path)
        if isinstance(node, yaml.MappingNode):
            return self._mapping(node, path)
        if isinstance(node, yaml.SequenceNode):
            return [self.build(child, path + (i,)) for i, child in enumerate(node.value)]
        return self._scalar(node)

    def _key(self, knode: yaml.Node) -> str:
        self.spend(knode)
        if not isinstance(knode, yaml.ScalarNode):
            raise _located(
                YamlSyntaxError,
                "a mapping key must be a plain name, not a list or mapping",
                self.doc.path,
                knode,
                "write the key as a plain word (remove the '?' complex key)",
            )
        # Keys are taken as written: YAML 1.1 would turn `on:` or `no:` into booleans.
        return str(knode.value)

    def _mapping(self, node: yaml.MappingNode, path: DataPath) -> dict[str, Any]:
        merged: dict[str, Any] = {}
        own: dict[str, Any] = {}
        for knode, vnode in node.value:
            if knode.tag == _MERGE:
                self.spend(knode)
                self._merge(vnode, path, merged)
                continue
            key = self._key(knode)
            kpath = path + (key,)
            if key in own:
                self.doc.duplicates.append(
                    DuplicateKey(kpath, _mark(knode), self.doc.keys.get(kpath, Mark(1, 1)))
                )
                continue
            self.doc.keys[kpath] = _mark(knode)
            own[key] = self.build(vnode, kpath)
        # YAML merge keys: the mapping's own keys override merged ones.
        merged.update(own)
        return merged

    def _merge(self, vnode: yaml.Node, path: DataPath, into: dict[str, Any]) -> None:
        """Merge ``<<: *base`` (or a list of them) into ``into``; earlier mappings win."""
        subs = vnode.value if isinstance(vnode, yaml.SequenceNode) else [vnode]
        if isinstance(vnode, yaml.SequenceNode):
            self.spend(vnode)
        for sub in subs:
            if not isinstance(sub, yaml.MappingNode):
                raise _located(
                    YamlSyntaxError,
                    "a merge key '<<' needs a mapping or a list of mappings",
                    self.doc.path,
                    sub,
                    "write '<<: *anchor' where the anchor names a mapping",
                )
            # the merged values keep the marks of where the anchor wrote them
            for key, value in self.build(sub, path, record=False).items():
                into.setdefault(key, value)

    def _scalar(self, node: yaml.Node) -> Any:
        tag = node.tag
        if tag == _STR:
            return node.value
        if tag in (_INT, _FLOAT) and len(node.value) > MAX_NUMBER_CHARS:
            raise _located(
                InputFileError,
                f"number with {len(node.value)} characters, over {MAX_NUMBER_CHARS}",
                self.doc.path,
                node,
                "write a plain number of reasonable size in SI units",
            )
        if tag == _FLOAT:
            value = self.loader.construct_yaml_float(node)
            if not math.isfinite(value):
                raise _located(
                    InputFileError,
                    f"'{node.value}' is not a finite number",
                    self.doc.path,
                    node,
                    "knowledge values are finite numbers; remove .nan or .inf",
                )
            return value
        if tag == _INT:
            return self.loader.construct_yaml_int(node)
        return self.loader.construct_object(node, deep=True)


def read_yaml(path: Path, limits: Limits = DEFAULT_LIMITS) -> SourceDoc:
    """Read one YAML document with the safe loader, keeping every location.

    The size is checked on the open file before reading (a FIFO or device is
    refused), then at most the cap is read; events (keys and aliases included)
    and nesting depth are counted before the node tree is built, and alias
    expansion is budgeted while it is.

    Args:
        path: the file.
        limits: size caps.

    Returns:
        The document; an empty file gives ``data=None``.

    Raises:
        InputFileError: the file is missing, not a regular file, unreadable, not
            UTF-8 (at the bad byte), too deep or too big once expanded.
        FileTooLargeError: the file is over ``limits.max_yaml_bytes``.
        YamlSyntaxError: the text is not YAML; line and column point at the fault.
        UnsafeInputError: the text uses a tag such as ``!!python/object``.
    """
    text = read_text_bounded(path, limits.max_yaml_bytes, what="YAML file")
    # ``rostopic echo`` / ``ros2 topic echo`` end a message with a bare ``---``
    text = re.sub(r"\n---[ \t]*\n?\Z", "\n", text)
    doc = SourceDoc(path=path, data=None, text=text)
    try:
        scan = _Loader(text)
        try:
            check_events(scan, path, limits.max_yaml_nodes, limits.max_yaml_depth)
        finally:
            scan.dispose()
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            if node is not None:
                doc.data = _Builder(loader, doc, limits.max_yaml_nodes).build(node, ())
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = mark.line + 1 if mark else None
        col = mark.column + 1 if mark else None
        problem = f"invalid YAML: {e.problem or e.context}"
        if e.context and e.problem:
            problem = f"invalid YAML: {e.problem} ({e.context})"
        raise YamlSyntaxError(
            problem,
            path=path,
            line=line,
            column=col,
            hint="check indentation, quotes and brackets here; the file may be truncated",
        ) from e
    except yaml.YAMLError as e:
        raise YamlSyntaxError(f"invalid YAML: {e}", path=path) from e
    return doc


def located_error(doc: SourceDoc, err: ValidationError, hint: str) -> KnowledgeError:
    """A :class:`~kbtool.errors.KnowledgeError` for a pydantic ``ValidationError`` of ``doc``.

    It points at the first error's file, line, column and key, and keeps every
    error in ``diagnostics``.
    """
    first = err.errors()[0]
    loc = doc.resolve(tuple(first["loc"]))
    mark = doc.mark(loc)
    shown = loc + ((first["loc"][-1],) if first["type"] == "missing" else ())
    return KnowledgeError(
        str(first["msg"]).removeprefix("Value error, "),
        path=doc.path,
        line=mark.line,
        column=mark.column,
        key=format_path(shown),
        diagnostics=err.errors(),
        hint=hint,
    )
