"""kbtool.io.finite: NaN, infinity and endless numbers are refused with a location."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kbtool.errors import InputFileError, UsageError
from kbtool.io.finite import finite_array, finite_float, parse_int, parse_number


def test_finite_array_accepts_numbers_and_checks_shape():
    a = finite_array([[1, 2, 3]], shape=(1, 3))
    assert a.dtype == np.float64 and a.tolist() == [[1.0, 2.0, 3.0]]
    with pytest.raises(InputFileError) as e:
        finite_array([1, 2], shape=(3,), path="x.json", key="t")
    assert e.value.code == "bad-shape" and e.value.key == "t"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_finite_array_refuses_non_finite(bad):
    with pytest.raises(UsageError) as e:
        finite_array([0.0, bad], what="pose", error=UsageError, line=3)
    assert e.value.code == "not-finite" and "index 1" in e.value.problem and e.value.line == 3


def test_finite_array_checks_size_and_carries_hint_and_expected():
    assert finite_array([[1, 2], [3, 4]], size=4).shape == (2, 2)
    with pytest.raises(InputFileError) as e:
        finite_array([1, 2, 3], size=4, hint="calibrate again", path="c.yaml", line=7)
    err = e.value
    assert (err.code, err.expected, err.line) == ("bad-shape", "4 numbers", 7)
    assert err.hint.endswith("calibrate again")
    with pytest.raises(InputFileError) as e:
        finite_array([math.nan], expected="a focal length [px]")
    assert e.value.expected == "a focal length [px]" and "nan at index 0" in e.value.problem


def test_finite_array_refuses_text():
    with pytest.raises(InputFileError) as e:
        finite_array(["a", 1])
    assert e.value.code == "not-a-number"


def test_finite_float():
    assert finite_float(3) == 3.0
    for bad, code in [
        (True, "not-a-number"),
        ("1", "not-a-number"),
        (math.nan, "not-finite"),
        (10**400, "not-finite"),
    ]:
        with pytest.raises(InputFileError) as e:
            finite_float(bad)
        assert e.value.code == code


def test_parse_number_and_int():
    assert parse_number(" 1.5e3 ") == 1500.0
    assert parse_int(" -7 ") == -7
    for text, code in [
        ("nan", "not-finite"),
        ("inf", "not-finite"),
        ("1e999", "not-finite"),
        ("x", "not-a-number"),
        ("9" * 5001, "too-long"),
        ("", "not-a-number"),
    ]:
        with pytest.raises(InputFileError) as e:
            parse_number(text)
        assert e.value.code == code
    with pytest.raises(InputFileError) as e:
        parse_int("1.5")
    assert e.value.code == "not-a-number"
    with pytest.raises(InputFileError) as e:
        parse_int("1" * 5001)
    assert e.value.code == "too-long"
