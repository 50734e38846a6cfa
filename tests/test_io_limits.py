"""kbtool.io.limits: the caps, and the "Safety of inputs" page that states them."""

from __future__ import annotations

import dataclasses

import pytest

from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.opencv_storage import MAX_DEPTH, MAX_MATRIX_SIDE

from .conftest import REPO


def _section() -> str:
    return (REPO / "docs" / "reference" / "input-safety.md").read_text()


def _mib(n: int) -> str:
    assert n % (1024 * 1024) == 0
    return f"{n // (1024 * 1024)} MiB"


def test_limits_are_frozen_and_overridable():
    custom = Limits(max_json_bytes=10)
    assert custom.max_json_bytes == 10 and DEFAULT_LIMITS.max_json_bytes != 10
    with pytest.raises(dataclasses.FrozenInstanceError):
        DEFAULT_LIMITS.max_json_bytes = 1  # type: ignore[misc]


def test_readme_states_the_sensor_and_result_caps():
    s = _section()
    L = DEFAULT_LIMITS
    for stated in (
        _mib(L.max_calibration_bytes),
        _mib(L.max_json_bytes),
        _mib(L.max_csv_bytes),
        f"nested at most {L.max_json_depth} levels",
        f"numbers at most {L.max_number_chars} characters",
        f"{L.max_csv_field:,} characters per field",
        f"{L.max_image_pixels // 1_000_000} megapixels",
        f"nested at most {MAX_DEPTH} levels",
        f"at most {MAX_MATRIX_SIDE} x {MAX_MATRIX_SIDE}",
    ):
        assert stated in s, stated
