"""kbtool.cli.numbers: command-line numbers are finite, bounded and located; names are plain."""

from __future__ import annotations

import subprocess
import sys

import pytest
import typer

from kbtool.cli.numbers import (
    check_name,
    finite_option,
    parse_bins,
    parse_floats,
    parse_pose,
    parse_roi,
    parse_sigmas,
    parse_vec3,
)
from kbtool.errors import UsageError


def test_good_values():
    assert parse_floats(" 1, 2.5 ,-3", 3, "--light-dir") == (1.0, 2.5, -3.0)
    assert parse_vec3("1,0.8,0.55", "--light-color") == (1.0, 0.8, 0.55)
    assert parse_roi("10,20,30,40") == (10, 20, 30, 40)
    assert parse_bins("16,4,1") == (16, 4, 1)
    assert parse_pose("cup=1,2,3") == ("cup", [1.0, 2.0, 3.0, 0.0])
    assert parse_sigmas(["shape=0.005", "color=0.2"]) == {"shape": 0.005, "color": 0.2}
    assert check_name("dim_warm-2", "--condition") == "dim_warm-2"
    assert finite_option(1.5) == 1.5 and finite_option(None) is None


@pytest.mark.parametrize(
    "call,key,code",
    [
        (lambda: parse_roi("1,2,nan,inf"), "--roi", "not-finite"),
        (lambda: parse_roi("1,2,3"), "--roi", "bad-option"),
        (lambda: parse_roi("-1,2,3,4"), "--roi", "bad-option"),
        (lambda: parse_bins("16,4,1.5"), "--bins", "bad-option"),
        (lambda: parse_bins("16,4,1000"), "--bins", "bad-option"),
        (lambda: parse_floats("1,x,3", 3, "--light-dir"), "--light-dir", "not-a-number"),
        (lambda: parse_floats("1,1e999,3", 3, "--light-dir"), "--light-dir", "not-finite"),
        (
            lambda: parse_floats("1," + "9" * 5000 + ",3", 3, "--light-dir"),
            "--light-dir",
            "too-long",
        ),
        (lambda: parse_pose("cup"), "--pose", "bad-option"),
        (lambda: parse_pose("cup=1,2,nan"), "--pose", "not-finite"),
        (lambda: parse_sigmas(["shape=nan"]), "--sigma", "not-finite"),
        (lambda: parse_sigmas(["shape=0"]), "--sigma", "bad-option"),
        (lambda: parse_sigmas(["colour=1"]), "--sigma", "bad-option"),
        (lambda: check_name("../x", "--condition"), "--condition", "bad-name"),
        (lambda: check_name("", "--condition"), "--condition", "bad-name"),
    ],
)
def test_bad_values_are_usage_errors_naming_the_option(call, key, code):
    with pytest.raises(UsageError) as e:
        call()
    assert (e.value.key, e.value.code, e.value.exit_code) == (key, code, 2)


def test_finite_option_refuses_nan():
    with pytest.raises(typer.BadParameter):
        finite_option(float("nan"))


def test_the_cli_parsers_import_no_numpy():
    code = "import sys, kbtool.cli.numbers; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "False", out.stderr
