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
    with pytest.raises(InputFileError, match="does not exist"):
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


# -- issue 12: hostile YAML (each test named after its item) ---------------------------


def _bomb(levels: int, leaf: str = "x") -> str:
    text = f"a: &a [{', '.join([leaf] * 10)}]\n"
    prev = "a"
    for i in range(levels):
        name = f"n{i}"
        text += f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 10) + "]\n"
        prev = name
    return text + f"? *{prev}\n: 1\n"


def test_yaml_alias_complex_keys_bounded(tmp_path):
    """Item 1: aliases used as complex mapping keys bypassed the node budget (>60 s, >2.7 GB)."""
    text = _bomb(9)
    assert len(text) < 600
    with pytest.raises(InputFileError, match="too many YAML nodes") as e:
        read_yaml(write(tmp_path, text))
    assert e.value.line is not None
    # a complex key that is small is refused too: keys are plain names
    with pytest.raises(YamlSyntaxError, match="mapping key must be a plain name") as e:
        read_yaml(write(tmp_path, "? [a, b]\n: 1\n"))
    assert (e.value.line, e.value.column) == (1, 3)


def test_yaml_merge_key_bomb_bounded(tmp_path):
    text = "m0: &m0 {x: 1, y: 2}\n"
    for i in range(1, 40):
        text += f"m{i}: &m{i}\n  <<: [*m{i - 1}, *m{i - 1}]\n  k{i}: 1\n"
    with pytest.raises(InputFileError, match="too many YAML nodes"):
        read_yaml(write(tmp_path, text))


@pytest.mark.parametrize("depth", [65, 500, 999, 5000])
def test_yaml_nesting_depth_is_a_located_diagnostic(tmp_path, depth):
    """Deep nesting is a located InputFileError and one JSON diagnostic, never exit 70.

    kbtool stops YAML nested over 64 levels; newer PyYAML stops a very deep flow collection
    itself while scanning ahead, before kbtool sees its events. Either layer may stop the input:
    what is asserted is kbtool's answer, a located error on the nested line.
    """
    import json

    from typer.testing import CliRunner

    from kbtool.cli.app import app

    p = write(tmp_path, "kind: object\nv: " + "[" * depth + "]" * depth + "\n")
    with pytest.raises(InputFileError, match="nest") as e:
        read_yaml(p)
    assert e.value.path == p and e.value.line == 2
    assert 4 + 63 <= e.value.column <= 4 + depth  # on a bracket past the cap (the top is level 1)
    if depth <= 999:  # well below any parser's own limit, kbtool's cap is what stops it
        assert "nested more than 64 levels" in str(e.value) and e.value.column == 4 + 63
    block = tmp_path / "block.yaml"
    levels = min(depth, 999)
    block.write_text("".join(" " * i + f"k{i}:\n" for i in range(levels)) + " " * levels + "v\n")
    with pytest.raises(InputFileError, match="nested") as e:
        read_yaml(block)
    assert e.value.line == 65
    result = CliRunner().invoke(app, ["validate", "--format", "json", str(p)])
    assert result.exit_code == 1, result.output
    report = json.loads(result.stdout)
    (d,) = report["diagnostics"]
    assert d["line"] == 2 and d["path"].endswith("f.yaml")
    assert d["code"] in ("too-large", "yaml-syntax")


def test_yaml_size_cap_checked_before_reading(tmp_path):
    """Item 3: the cap was checked after reading the whole file (1.6 GB resident for 1.5 GB)."""
    p = tmp_path / "huge.yaml"
    with p.open("wb") as fh:  # a sparse 3 GB file: reading it would take seconds and gigabytes
        fh.truncate(3 * 1024**3)
    with pytest.raises(FileTooLargeError, match="over the 4194304-byte cap"):
        read_yaml(p)


def test_yaml_5001_digit_integer_is_a_diagnostic(tmp_path):
    """Item 9: a 5001-digit integer exited 70 (Python refuses to parse it)."""
    with pytest.raises(InputFileError, match="5001 characters") as e:
        read_yaml(write(tmp_path, "kind: object\nn: " + "9" * 5001 + "\n"))
    assert (e.value.line, e.value.column) == (2, 4)
    assert read_yaml(write(tmp_path, "n: 12345678901234567890\n")).data == {
        "n": 12345678901234567890
    }


@pytest.mark.parametrize("text", ["x: .nan\n", "x: -.inf\n", "x: 1.0e+999\n", "x: [1, .NaN]\n"])
def test_yaml_non_finite_numbers_refused(tmp_path, text):
    """Items 9/10: NaN and infinity never enter the knowledge silently."""
    with pytest.raises(InputFileError, match="not a finite number") as e:
        read_yaml(write(tmp_path, text))
    assert e.value.line == 1


def test_yaml_merge_key_override_is_applied(tmp_path):
    """Item 11: '<<: *base' then a key was reported as a duplicate and the override dropped."""
    doc = read_yaml(write(tmp_path, "base: &b {a: 1, b: 2}\nd:\n  <<: *b\n  b: 3\n  c: 4\n"))
    assert doc.data["d"] == {"a": 1, "b": 3, "c": 4}
    assert not doc.duplicates
    assert doc.keys[("d", "b")] == Mark(4, 3)
    # a list of merged mappings: earlier ones win, own keys win over all
    doc = read_yaml(write(tmp_path, "x: &x {a: 1}\ny: &y {a: 2, b: 2}\nz:\n  <<: [*x, *y]\n"))
    assert doc.data["z"] == {"a": 1, "b": 2}
    # a real duplicate is still one
    doc = read_yaml(write(tmp_path, "base: &b {a: 1}\nd:\n  <<: *b\n  a: 2\n  a: 3\n"))
    assert doc.data["d"] == {"a": 2} and len(doc.duplicates) == 1
    with pytest.raises(YamlSyntaxError, match="merge key"):
        read_yaml(write(tmp_path, "d:\n  <<: 5\n"))


def test_yaml_encoding_error_has_line_and_column(tmp_path):
    """Item 16: encoding errors were located at :0:0."""
    p = tmp_path / "bad.yaml"
    p.write_bytes(b"kind: object\nname: caf\xe9\n")
    with pytest.raises(InputFileError, match="UTF-8") as e:
        read_yaml(p)
    assert (e.value.line, e.value.column) == (2, 10)


def test_yaml_python_tuple_key_is_an_unsupported_tag(tmp_path):
    """Item 16: a '!!python/tuple' key was coded as a syntax error."""
    with pytest.raises(UnsafeInputError, match="python/tuple") as e:
        read_yaml(write(tmp_path, "a: 1\n? !!python/tuple [1, 2]\n: x\n"))
    assert (e.value.line, e.value.column) == (2, 3)
    with pytest.raises(UnsafeInputError, match="not allowed"):
        read_yaml(write(tmp_path, "!!python/str k: 1\n"))


def test_yaml_fifo_is_named_not_missing(tmp_path):
    """Item 16: a FIFO was reported as 'does not exist' (and could hang the reader)."""
    import os

    p = tmp_path / "pipe.yaml"
    os.mkfifo(p)
    with pytest.raises(InputFileError, match="FIFO"):
        read_yaml(p)
    with pytest.raises(InputFileError, match="folder"):
        read_yaml(tmp_path)


@pytest.mark.parametrize("text", ["kind: object\nshape: &a [*a]\n", "a: &a {b: {c: *a}}\n"])
def test_yaml_self_referencing_alias_is_a_located_diagnostic(tmp_path, text):
    """An alias inside its own anchor's collection built a tree that contains itself.

    Every walk over it then recursed without end (RecursionError, exit 70); found by
    the knowledge fuzz test.
    """
    with pytest.raises(InputFileError, match="contains itself") as e:
        read_yaml(write(tmp_path, text))
    assert e.value.line is not None and e.value.line >= 1


def test_yaml_alias_after_its_anchor_closes_is_fine(tmp_path):
    data = read_yaml(write(tmp_path, "base: &b {x: 1}\nuse: [*b, *b]\n")).data
    assert data == {"base": {"x": 1}, "use": [{"x": 1}, {"x": 1}]}
