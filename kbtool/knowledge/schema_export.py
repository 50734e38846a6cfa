"""JSON Schemas of the knowledge file kinds, generated from the pydantic models.

The schemas are committed under ``schemas/`` and used by editors through the
``# yaml-language-server: $schema=...`` modeline, so they are kept draft-07
compatible: definitions live under ``definitions`` and vectors are arrays with
length bounds.  A test fails when a committed schema is stale.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from kbtool.io.atomic_write import write_text_atomic
from kbtool.knowledge.schema import KINDS
from kbtool.sensors.calibration import CameraInfoFile

DRAFT_07 = "http://json-schema.org/draft-07/schema#"

#: Schema name -> model: every knowledge kind, plus ROS camera_info calibrations.
SCHEMA_MODELS: dict[str, type[BaseModel]] = {**KINDS, "camera_info": CameraInfoFile}


def schema_filename(name: str) -> str:
    """``object`` -> ``object.schema.json``."""
    return f"{name}.schema.json"


def json_schema(name: str) -> dict[str, Any]:
    """The draft-07 JSON Schema of one file kind."""
    model = SCHEMA_MODELS[name]
    schema = model.model_json_schema(ref_template="#/definitions/{model}")
    defs = schema.pop("$defs", None)
    out: dict[str, Any] = {"$schema": DRAFT_07, "$id": schema_filename(name)}
    out.update(schema)
    if defs:
        out["definitions"] = defs
    return out


def schema_text(name: str) -> str:
    """The schema as committed: indented JSON with a final newline."""
    return json.dumps(json_schema(name), indent=2, sort_keys=True) + "\n"


def write_schemas(folder: Path) -> list[Path]:
    """Write every schema into ``folder``; returns the files written."""
    written = []
    for name in SCHEMA_MODELS:
        path = folder / schema_filename(name)
        write_text_atomic(path, schema_text(name))
        written.append(path)
    return written


def stale_schemas(folder: Path) -> list[Path]:
    """The schema files in ``folder`` that are missing or differ from the models."""
    stale = []
    for name in SCHEMA_MODELS:
        path = folder / schema_filename(name)
        if not path.is_file() or path.read_text(encoding="utf-8") != schema_text(name):
            stale.append(path)
    return stale
