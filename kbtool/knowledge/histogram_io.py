"""Reading an object's reference histograms (inline values or learned sidecar files).

Sidecar files are resolved inside the knowledge root (the loader's confinement)
and read through the capped YAML reader; :func:`object_histograms` reads every
condition of an object at load time, so a loaded knowledge base holds its
histograms as values and never reads them later.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import ValidationError

from kbtool.errors import KnowledgeError
from kbtool.io.frozen import FrozenDict, read_only
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.yaml_source import read_yaml
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.state import HistogramFile
from kbtool.knowledge.schema.visual import ColorCondition


def condition_values(
    object_path: Path,
    condition: ColorCondition,
    root: Path | None = None,
    *,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
) -> np.ndarray:
    """The normalised histogram of one lighting condition.

    Args:
        object_path: the object file (sidecar paths are relative to it).
        condition: the condition.
        root: the knowledge root the sidecar must stay in (None: not checked, as
            for a file the caller has already confined).
        allow_outside: lift that rule.
        limits: size caps of the sidecar read.

    Returns:
        (B,) float64 values, summing to 1.

    Raises:
        PathEscapeError: the sidecar leaves the knowledge root.
        KnowledgeError: the sidecar file is not a valid histogram file.
    """
    if condition.values is not None:
        values = np.asarray(condition.values, dtype=np.float64)
    else:
        assert condition.file is not None
        if root is None:
            path = (object_path.parent / condition.file).resolve()
        else:
            path = resolve_reference(condition.file, object_path, root, allow_outside=allow_outside)
        doc = read_yaml(path, limits)
        try:
            values = np.asarray(HistogramFile.model_validate(doc.data).values, dtype=np.float64)
        except ValidationError as e:
            raise KnowledgeError(
                "invalid histogram file", path=path, hint="run kbtool validate on the knowledge"
            ) from e
    total = values.sum()
    return values / total if total > 0 else values


def object_histograms(
    obj: ObjectKnowledge,
    object_path: Path,
    root: Path,
    *,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
) -> FrozenDict:
    """Every colour condition's normalised histogram: name -> (B,) read-only float64."""
    return FrozenDict(
        {
            c.name: read_only(
                condition_values(object_path, c, root, allow_outside=allow_outside, limits=limits)
            )
            for c in obj.visual.color.conditions
        }
    )
