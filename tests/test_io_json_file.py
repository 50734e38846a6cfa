"""kbtool.io.json_file: JSON read within caps, written without NaN."""

from __future__ import annotations

import json
import math

import pytest

from kbtool.errors import FileTooLargeError, InputFileError, WriteError
from kbtool.io.json_file import dumps_json, loads_json, read_json
from kbtool.io.limits import Limits


def test_round_trip(tmp_path):
    p = tmp_path / "a.json"
    p.write_text(dumps_json({"a": [1, 2.5, None, "x"]}))
    assert read_json(p) == {"a": [1, 2.5, None, "x"]}


@pytest.mark.parametrize(
    "text,code",
    [
        ('{"a": NaN}', "not-finite"),
        ('{"a": -Infinity}', "not-finite"),
        ('{"a": 1e999}', "not-finite"),
        ('{"a": ' + "1" * 5001 + "}", "too-long"),
        ("[" * 100_000 + "]" * 100_000, "too-deep"),
        ("[" * 40 + "]" * 40, "too-deep"),
        ('{"a": 1', "json-syntax"),
    ],
)
def test_refusals(text, code):
    with pytest.raises(InputFileError) as e:
        loads_json(text)
    assert e.value.code == code


def test_syntax_error_is_located(tmp_path):
    p = tmp_path / "a.json"
    p.write_text('{\n "a": [1,\n}')
    with pytest.raises(InputFileError) as e:
        read_json(p)
    assert e.value.path == p and e.value.line == 3


def test_size_cap(tmp_path):
    p = tmp_path / "a.json"
    p.write_text("[" + "1," * 100 + "1]")
    with pytest.raises(FileTooLargeError):
        read_json(p, Limits(max_json_bytes=50))


def test_depth_within_the_cap_is_fine():
    assert loads_json("[" * 32 + "]" * 32) is not None


def test_dumps_refuses_nan():
    with pytest.raises(WriteError) as e:
        dumps_json({"x": [1.0, math.nan]})
    assert e.value.code == "not-finite"
    assert json.loads(dumps_json({"x": 1.0})) == {"x": 1.0}
