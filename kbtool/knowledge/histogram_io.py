"""Reading an object's reference histograms (inline values or learned sidecar files)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import ValidationError

from kbtool.errors import KnowledgeError
from kbtool.io.yaml_source import read_yaml
from kbtool.knowledge.schema.state import HistogramFile
from kbtool.knowledge.schema.visual import ColorCondition


def condition_values(object_path: Path, condition: ColorCondition) -> np.ndarray:
    """The normalised histogram of one lighting condition.

    Args:
        object_path: the object file (sidecar paths are relative to it).
        condition: the condition.

    Returns:
        (B,) float64 values, summing to 1.

    Raises:
        KnowledgeError: the sidecar file is not a valid histogram file.
    """
    if condition.values is not None:
        values = np.asarray(condition.values, dtype=np.float64)
    else:
        assert condition.file is not None
        path = (object_path.parent / condition.file).resolve()
        doc = read_yaml(path)
        try:
            values = np.asarray(HistogramFile.model_validate(doc.data).values, dtype=np.float64)
        except ValidationError as e:
            raise KnowledgeError(
                "invalid histogram file", path=path, hint="run kbtool validate on the knowledge"
            ) from e
    total = values.sum()
    return values / total if total > 0 else values
