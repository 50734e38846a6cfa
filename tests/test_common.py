"""kbtool.knowledge.checks.common: name hints and name lookups."""

from __future__ import annotations

from pathlib import Path

import pytest

from kbtool.errors import LookupKbError
from kbtool.knowledge.names import lookup_named, unknown_name_hint


def test_hint_suggests_the_closest_name():
    assert unknown_name_hint("tea_botle", ["cup", "tea_bottle"]) == "did you mean 'tea_bottle'?"
    assert unknown_name_hint("zzz", ["a", "b"]) == "known: a, b"
    assert unknown_name_hint("zzz", []) == "known: (none)"


def test_lookup_returns_the_item():
    assert lookup_named({"a": 1, "b": 2}, "b", "no b", path=None) == 2


def test_lookup_error_names_file_key_and_closest_name():
    with pytest.raises(LookupKbError) as e:
        lookup_named({"pour": 1}, "pur", "'x' has no motion 'pur'", path=Path("x.yaml"), key="m")
    assert e.value.problem == "'x' has no motion 'pur'"
    assert e.value.path == Path("x.yaml") and e.value.key == "m"
    assert e.value.hint == "did you mean 'pour'?"


def test_lookup_suggests_from_the_given_names():
    with pytest.raises(LookupKbError) as e:
        lookup_named({}, "bar/frnt", "no spot", path=None, known=["bar/front"])
    assert e.value.hint == "did you mean 'bar/front'?"
