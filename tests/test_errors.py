"""kbtool.errors: the single hierarchy and its structured fields."""

from __future__ import annotations

import kbtool.errors as errors
from kbtool.errors import KbError, KnowledgeError, UsageError


def test_every_error_derives_from_kberror():
    for name in errors.__all__:
        assert issubclass(getattr(errors, name), KbError)


def test_format_and_fields():
    e = KnowledgeError(
        "unknown link 'rim'",
        path="objects/cup.yaml",
        line=14,
        column=7,
        key="handles[0].link",
        expected=["base"],
        hint="use one of the links",
    )
    assert str(e) == (
        "objects/cup.yaml:14:7: handles[0].link: unknown link 'rim'; hint: use one of the links"
    )
    d = e.to_dict()
    assert d["line"] == 14 and d["expected"] == ["base"] and d["error"] == "KnowledgeError"
    assert e.exit_code == 1 and UsageError("x").exit_code == 2


def test_location_parts_are_optional():
    assert KbError("x").format() == "x"
    assert KbError("x", path="a.yaml").format() == "a.yaml: x"
    assert KbError("x", path="a.yaml", line=3).format() == "a.yaml:3: x"
