"""kbtool.knowledge.schema_export: committed schemas are fresh, draft-07 valid, match the files."""

from __future__ import annotations

import json
import re

import jsonschema
import pytest
import yaml

from kbtool.knowledge.schema_export import SCHEMA_MODELS, schema_filename, stale_schemas

from .conftest import REPO

SCHEMAS = REPO / "schemas"
MODELINE = re.compile(r"^# yaml-language-server: \$schema=(\S+)$")
BUNDLED = sorted(
    p
    for folder in ("knowledge", "robots", "examples")
    if (REPO / folder).is_dir()
    for p in (REPO / folder).rglob("*.y*ml")
    if "state" not in p.parts
)


@pytest.mark.pinned  # another pydantic writes the same schema with other details
def test_committed_schemas_are_not_stale():
    stale = stale_schemas(SCHEMAS)
    assert not stale, f"stale schemas {stale}; run: kbtool schema --out schemas"


def test_stale_detection(tmp_path):
    assert len(stale_schemas(tmp_path)) == len(SCHEMA_MODELS)


@pytest.mark.parametrize("name", sorted(SCHEMA_MODELS))
def test_schema_is_valid_draft_07(name):
    schema = json.loads((SCHEMAS / schema_filename(name)).read_text())
    assert schema["$schema"] == "http://json-schema.org/draft-07/schema#"
    jsonschema.Draft7Validator.check_schema(schema)
    text = json.dumps(schema)
    assert "prefixItems" not in text and "$defs" not in text


def test_bundled_files_exist():
    assert len(BUNDLED) >= 12


@pytest.mark.parametrize("path", BUNDLED, ids=[str(p.relative_to(REPO)) for p in BUNDLED])
def test_bundled_yaml_has_modeline_and_matches_its_schema(path):
    first = path.read_text().splitlines()[0]
    m = MODELINE.match(first)
    assert m, f"{path} lacks the yaml-language-server modeline"
    schema_path = (path.parent / m.group(1)).resolve()
    assert schema_path.parent == SCHEMAS.resolve() and schema_path.is_file()
    schema = json.loads(schema_path.read_text())
    errors = list(jsonschema.Draft7Validator(schema).iter_errors(yaml.safe_load(path.read_text())))
    assert not errors, [e.message for e in errors]


def test_schema_rejects_unknown_keys_like_the_models():
    schema = json.loads((SCHEMAS / "object.schema.json").read_text())
    bad = {
        "kind": "object",
        "name": "x",
        "mobility": "fixed",
        "shape": {"type": "box", "size": [1, 1, 1], "colour": "red"},
    }
    assert list(jsonschema.Draft7Validator(schema).iter_errors(bad))
    bad["shape"].pop("colour")
    assert not list(jsonschema.Draft7Validator(schema).iter_errors(bad))
    bad["shape"]["size"] = [1, 1]
    assert list(jsonschema.Draft7Validator(schema).iter_errors(bad))


def test_schema_accepts_visual_none_like_the_models():
    from kbtool.knowledge.schema.object import ObjectKnowledge

    schema = json.loads((SCHEMAS / "object.schema.json").read_text())
    doc = {
        "kind": "object",
        "name": "x",
        "mobility": "fixed",
        "shape": {"type": "box", "size": [1, 1, 1]},
        "visual": "none",
    }
    assert not list(jsonschema.Draft7Validator(schema).iter_errors(doc))
    assert ObjectKnowledge.model_validate(doc).visual.occluder_only
    doc["visual"] = "nothing"
    assert list(jsonschema.Draft7Validator(schema).iter_errors(doc))
    doc["visual"] = {"shape": {"enabled": False}}
    assert not list(jsonschema.Draft7Validator(schema).iter_errors(doc))
