"""kbtool.sensors.ros_images: Image / CompressedImage messages to arrays."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError
from kbtool.sensors.ros_images import (
    COMPRESSED_DEPTH_HEADER,
    decode_color,
    decode_depth,
    image_fields,
)


def _img(a: np.ndarray, enc: str) -> SimpleNamespace:
    return SimpleNamespace(**image_fields(a, enc))


def test_colour_encodings():
    rng = np.random.default_rng(0)
    bgr = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)
    np.testing.assert_array_equal(decode_color(_img(bgr, "bgr8"), "/c"), bgr)
    np.testing.assert_array_equal(decode_color(_img(bgr[..., ::-1], "rgb8"), "/c"), bgr)
    rgba = np.dstack([bgr[..., ::-1], np.full((5, 7), 9, np.uint8)])
    np.testing.assert_array_equal(decode_color(_img(rgba, "rgba8"), "/c"), bgr)
    mono = decode_color(_img(bgr[..., 0].copy(), "mono8"), "/c")
    np.testing.assert_array_equal(mono[..., 2], bgr[..., 0])


def test_depth_encodings_and_padding():
    mm = np.array([[0, 1000, 2500], [65535, 10, 0]], dtype=np.uint16)
    d = decode_depth(_img(mm, "16UC1"), "/d")
    np.testing.assert_allclose(d, mm.astype(np.float32) * np.float32(0.001))
    m = np.array([[np.nan, 1.5, -1.0], [np.inf, 0.25, 0.0]], dtype=np.float32)
    np.testing.assert_array_equal(decode_depth(_img(m, "32FC1"), "/d"), [[0, 1.5, 0], [0, 0.25, 0]])
    # a row step wider than the pixels (padding), big-endian data
    padded = np.zeros((2, 8), dtype=np.uint8)
    padded[:, :6] = mm.astype(">u2").view(np.uint8).reshape(2, 6)
    msg = SimpleNamespace(
        height=2, width=3, encoding="16UC1", is_bigendian=1, step=8, data=padded.ravel()
    )
    np.testing.assert_allclose(decode_depth(msg, "/d"), d)


def test_compressed_depth():
    mm = np.arange(12, dtype=np.uint16).reshape(3, 4) * 100
    ok, png = cv2.imencode(".png", mm)
    assert ok
    data = np.concatenate([np.zeros(COMPRESSED_DEPTH_HEADER, np.uint8), png.ravel()])
    msg = SimpleNamespace(format="16UC1; compressedDepth png", data=data)
    np.testing.assert_allclose(decode_depth(msg, "/d"), mm * np.float32(0.001))
    with pytest.raises(KbError, match="32FC1"):
        decode_depth(SimpleNamespace(format="32FC1; compressedDepth", data=data), "/d")


def test_unknown_encoding_names_the_topic():
    with pytest.raises(KbError) as e:
        decode_color(_img(np.zeros((2, 2), np.uint16), "bayer_rggb16"), "/cam/image")
    assert e.value.key == "/cam/image"


@settings(max_examples=80, deadline=None)
@given(
    st.integers(-2, 6),
    st.integers(-2, 6),
    st.integers(-4, 30),
    st.sampled_from(["bgr8", "rgb8", "mono8", "16UC1", "32FC1", "mono16", "xyz"]),
    st.binary(max_size=200),
    st.booleans(),
)
def test_arbitrary_messages_fail_cleanly(h, w, step, enc, data, big):
    msg = SimpleNamespace(
        height=h,
        width=w,
        encoding=enc,
        is_bigendian=int(big),
        step=step,
        data=np.frombuffer(data, dtype=np.uint8),
    )
    for fn in (decode_color, decode_depth):
        try:
            out = fn(msg, "/t")
        except KbError:
            continue
        assert out.shape[:2] == (h, w)
