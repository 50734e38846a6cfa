"""Storing learned colour knowledge without rewriting the user's files.

A learned histogram goes to its own sidecar file (kind ``histogram``, with its
provenance); the object file only gains one line naming it, inserted as a
targeted text edit so its comments and layout survive.  Every write is atomic
and the edited object is validated before anything is written.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pydantic import ValidationError

from kbtool.errors import KnowledgeError, UsageError
from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.file_lock import file_lock
from kbtool.io.yaml_source import read_yaml
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.state import HistogramFile, Provenance
from kbtool.knowledge.schema.visual import HistogramLayout

#: A condition name (the knowledge's Name rule): it forms the sidecar's file name.
CONDITION_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]{0,63}$")

SCHEMA_MODELINE = "# yaml-language-server: $schema={}\n"


@dataclass(frozen=True)
class StoredCondition:
    """Where a condition was written.

    Attributes:
        sidecar: the histogram file.
        object_edited: whether the object file was edited (a condition line, or
            the cue switched on).
        cue_enabled: whether the colour cue was off and is now switched on.
    """

    sidecar: Path
    object_edited: bool
    cue_enabled: bool = False


def histogram_text(hist: HistogramFile, schema: str | None = None) -> str:
    """The YAML text of a histogram file (values one bin per entry, 6 decimals)."""
    head = SCHEMA_MODELINE.format(schema) if schema else ""
    head += (
        f"# Colour knowledge of '{hist.object}' under '{hist.condition}' lighting, learned by\n"
        "# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.\n"
    )
    dumped = hist.model_dump(mode="json", exclude={"values"}, exclude_none=True)
    first = ("kind", "object", "condition")
    body = {k: dumped[k] for k in first} | {k: v for k, v in dumped.items() if k not in first}
    text = yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=100)
    values = ", ".join(f"{v:.6f}".rstrip("0").rstrip(".") if v else "0" for v in hist.values)
    return head + text + f"values: [{values}]\n"


def _round_normalised(values: np.ndarray) -> list[float]:
    v = np.round(np.asarray(values, dtype=np.float64), 6)
    v[int(np.argmax(v))] += 1.0 - v.sum()
    return [float(x) for x in v]


def _schema_path(sidecar: Path, root: Path) -> str | None:
    for parent in [root, *root.parents]:
        candidate = parent / "schemas" / "histogram.schema.json"
        if candidate.is_file():
            return os.path.relpath(candidate, sidecar.parent)
    return None


def store_condition(
    object_path: Path,
    condition: str,
    layout: HistogramLayout,
    values: np.ndarray,
    provenance: Provenance,
    separability: float | None,
    root: Path,
    *,
    lock_root: Path | None = None,
) -> StoredCondition:
    """Write a learned histogram and reference it from the object file.

    Args:
        object_path: the object knowledge file.
        condition: the lighting condition's name.
        layout: the bins the histogram was learned with.
        values: (B,) normalised histogram.
        provenance: where it came from.
        separability: object-vs-background Bhattacharyya distance.
        root: the knowledge root (for the schema modeline).
        lock_root: the folder the lock file must stay in (the knowledge root,
            :attr:`~kbtool.knowledge.knowledge_base.KnowledgeBase.write_root`;
            None: the object file's folder).

    Raises:
        PathEscapeError: the object file's folder resolves outside ``lock_root``.
        UsageError: the condition is not a plain name (``bad-name``), is written
            inline, or the object's colour cue
            is in flow style (it cannot be edited without rewriting it).
        KnowledgeError: the object file is invalid, or would be after the edit.
        WriteError: nothing could be written (nothing was).
    """
    if not CONDITION_NAME.match(condition):  # it becomes part of the sidecar's file name
        raise UsageError(
            f"condition '{condition[:40]}' is not a plain name",
            path=object_path,
            key="condition",
            code="bad-name",
            hint="use 1-64 letters, digits, '_' or '-', starting with a letter or '_'",
        )
    with file_lock(object_path, root=lock_root):  # read, edit and write the object file as one step
        return _store_condition(
            object_path, condition, layout, values, provenance, separability, root
        )


def _store_condition(
    object_path: Path,
    condition: str,
    layout: HistogramLayout,
    values: np.ndarray,
    provenance: Provenance,
    separability: float | None,
    root: Path,
) -> StoredCondition:
    doc = read_yaml(object_path)
    try:
        obj = ObjectKnowledge.model_validate(doc.data)
    except ValidationError as e:
        raise KnowledgeError(
            "the object file is invalid",
            path=object_path,
            hint="run kbtool validate and fix it first",
        ) from e
    cue = obj.visual.color
    for f in ("bins", "ranges", "achromatic"):
        if getattr(cue, f) != getattr(layout, f) and cue.conditions:
            raise UsageError(
                f"the object's colour cue uses other {f} than were asked for",
                path=object_path,
                key=f"visual.color.{f}",
                hint="learn with the object's settings (omit --bins), or change them in its file",
            )
    existing = {c.name: c for c in cue.conditions}
    if condition in existing and existing[condition].values is not None:
        raise UsageError(
            f"condition '{condition}' is written inline in the object file",
            path=object_path,
            key="visual.color.conditions",
            hint="remove its values (kbtool then writes a sidecar) or use another name",
        )
    # a histogram learned for a cue that is off switches it on (said in the report):
    # the user learns colour to use it
    text = doc.text if cue.enabled else _enable_cue(doc, object_path)
    if condition in existing:
        sidecar = (object_path.parent / str(existing[condition].file)).resolve()
        rel = str(existing[condition].file)
        new_text = None if cue.enabled else text
    else:
        sidecar = object_path.parent.parent / "histograms" / f"{obj.name}.{condition}.yaml"
        if not sidecar.parent.is_dir():
            sidecar = object_path.parent / f"{obj.name}.{condition}.yaml"
        rel = os.path.relpath(sidecar, object_path.parent)
        new_text = _insert_condition(doc, object_path, condition, rel, text)
    if new_text is not None:
        try:
            ObjectKnowledge.model_validate(yaml.safe_load(new_text))
        except (ValidationError, yaml.YAMLError) as e:
            raise KnowledgeError(
                "the edited object file would be invalid",
                path=object_path,
                hint="add the condition by hand",
            ) from e
    hist = HistogramFile(
        kind="histogram",
        object=obj.name,
        condition=condition,
        bins=layout.bins,
        ranges=layout.ranges,
        achromatic=layout.achromatic,
        values=_round_normalised(values),
        separability=separability,
        provenance=provenance,
    )
    write_text_atomic(sidecar, histogram_text(hist, _schema_path(sidecar, root)))
    if new_text is not None:
        write_text_atomic(object_path, new_text)
    return StoredCondition(sidecar, new_text is not None, not cue.enabled)


def _enable_cue(doc, path: Path) -> str:
    """The object text with ``visual.color.enabled`` set to true (a same-line edit)."""
    key = ("visual", "color", "enabled")
    if key not in doc.values or ("visual", "color") in doc.flow:
        raise UsageError(
            "the object's colour cue is off and cannot be switched on by an edit",
            path=path,
            key="visual.color.enabled",
            hint="write 'enabled: true' under visual.color (as a block mapping) and learn again",
        )
    start, end = doc.values[key], doc.ends[key]
    lines = doc.text.splitlines(keepends=True)
    line = lines[start.line - 1]
    lines[start.line - 1] = line[: start.column - 1] + "true" + line[end.column - 1 :]
    return "".join(lines)


def _insert_condition(doc, path: Path, condition: str, rel: str, text: str) -> str:
    """``text`` (the object's, on the same lines as ``doc``) with the condition added."""
    lines = text.splitlines(keepends=True)
    entry = f"{{name: {condition}, file: {rel}}}"
    conds = ("visual", "color", "conditions")
    color = ("visual", "color")
    if color in doc.flow or ("visual",) in doc.flow or conds in doc.flow:
        raise UsageError(
            "the object's colour cue is written in flow style ({...} or [...])",
            path=path,
            key="visual.color",
            hint="write visual.color as a block mapping with a conditions: list",
        )
    if conds in doc.values and doc.get(conds):
        last = (*conds, len(doc.get(conds)) - 1)
        col = doc.values[last].column - 1  # the item's text starts after "- "
        end_line = doc.ends[last].line - 1 if doc.ends[last].column == 1 else doc.ends[last].line
        new = " " * (col - 2) + f"- {entry}\n"
        lines.insert(end_line, new)
    elif color in doc.values and isinstance(doc.get(color), dict):
        key_col = doc.keys[color].column - 1
        end = doc.ends[color]
        # the block ends where the next key starts: before that line when only
        # indentation precedes the end mark (a sibling such as 'edges:' follows)
        before = lines[end.line - 1][: end.column - 1] if end.line - 1 < len(lines) else ""
        end_line = end.line - 1 if before.strip() == "" else end.line
        if conds in doc.keys:  # "conditions: []" or empty
            raise UsageError(
                "visual.color.conditions is empty",
                path=path,
                hint="write it as a block list, or remove the key",
            )
        new = " " * (key_col + 2) + "conditions:\n" + " " * (key_col + 4) + f"- {entry}\n"
        lines.insert(end_line, new)
    else:
        raise UsageError(
            "the object has no visual.color block to add the condition to",
            path=path,
            key="visual.color",
            hint="add 'color:' with 'enabled: true' under 'visual:'",
        )
    text = "".join(lines)
    if not text.endswith("\n"):
        text += "\n"
    return text
