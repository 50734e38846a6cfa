"""kbtool.io.yaml_source: YAML with locations, duplicate keys, tags and caps."""

from __future__ import annotations

from pathlib import Path

import pytest

from kbtool.errors import FileTooLargeError, InputFileError, UnsafeInputError
from kbtool.io.limits import Limits
from kbtool.io.yaml_source import Mark, YamlSyntaxError, format_path, read_yaml


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "f.yaml"
    p.write_text(text)
    return p


def test_values_and_keys_are_located(tmp_path):
    doc = read_yaml(write(tmp_path, "a: 1\nb:\n  c: [1, 2.5]\n  d: {e: x}\n"))
    assert doc.data == {"a": 1, "b": {"c": [1, 2.5], "d": {"e": "x"}}}
    assert doc.values[("b", "c", 1)] == Mark(3, 10)
    assert doc.keys[("b", "d")] == Mark(4, 3)
    assert doc.mark(("b", "d", "e"), key=True) == Mark(4, 7)


def test_resolve_skips_components_not_in_the_data(tmp_path):
    doc = read_yaml(write(tmp_path, "shape:\n  type: box\n  size: [1, 0, 1]\n"))
    assert doc.resolve(("shape", "box", "size", 1)) == ("shape", "size", 1)
    assert doc.mark(("shape", "box", "size", 1)) == Mark(3, 13)


def test_duplicate_keys_are_recorded_not_lost(tmp_path):
    doc = read_yaml(write(tmp_path, "a: 1\nb: 2\na: 3\n"))
    assert doc.data == {"a": 1, "b": 2}
    (dup,) = doc.duplicates
    assert dup.path == ("a",) and dup.mark == Mark(3, 1) and dup.first == Mark(1, 1)


def test_yaml11_boolean_keys_stay_strings(tmp_path):
    doc = read_yaml(write(tmp_path, "on: table/top\nno: 1\n"))
    assert doc.data == {"on": "table/top", "no": 1}


def test_python_tags_are_refused(tmp_path):
    with pytest.raises(UnsafeInputError) as e:
        read_yaml(write(tmp_path, "x: !!python/object/apply:os.system ['true']\n"))
    assert e.value.line == 1 and e.value.column == 4


def test_custom_tags_are_refused(tmp_path):
    with pytest.raises(UnsafeInputError, match="not allowed"):
        read_yaml(write(tmp_path, "x: !secret abc\n"))


def test_syntax_error_has_location(tmp_path):
    with pytest.raises(YamlSyntaxError) as e:
        read_yaml(write(tmp_path, "a: [1, 2\nb: 3\n"))
    assert e.value.line == 2 and e.value.hint


def test_size_cap(tmp_path):
    with pytest.raises(FileTooLargeError, match="cap"):
        read_yaml(write(tmp_path, "a: 1\n" * 100), Limits(max_yaml_bytes=50))


def test_alias_bomb_is_bounded(tmp_path):
    text = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
    prev = "a"
    for i in range(8):
        text += f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{prev}"] * 10) + "]\n"
        prev = chr(98 + i)
    with pytest.raises(InputFileError, match="too many YAML nodes"):
        read_yaml(write(tmp_path, text), Limits(max_yaml_nodes=10_000))


def test_missing_and_non_utf8(tmp_path):
    with pytest.raises(InputFileError, match="cannot read"):
        read_yaml(tmp_path / "nope.yaml")
    p = tmp_path / "bin.yaml"
    p.write_bytes(b"a: \xff\xfe\n")
    with pytest.raises(InputFileError, match="UTF-8"):
        read_yaml(p)


def test_empty_file_gives_none(tmp_path):
    assert read_yaml(write(tmp_path, "")).data is None


def test_format_path():
    assert format_path(("handles", 0, "link")) == "handles[0].link"
    assert format_path(()) == ""
