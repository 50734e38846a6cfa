"""kbtool.sensors.images: header-first pixel cap and strict decoding."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import FileTooLargeError
from kbtool.sensors.images import ImageReadError, read_color, read_depth, write_color, write_depth


def test_color_round_trip(tmp_path):
    img = (np.random.default_rng(0).random((20, 30, 3)) * 255).astype(np.uint8)
    write_color(tmp_path / "a.png", img)
    np.testing.assert_array_equal(read_color(tmp_path / "a.png", 10**6), img)


def test_depth_round_trip(tmp_path):
    d = (np.random.default_rng(0).random((20, 30)) * 60000).astype(np.uint16)
    write_depth(tmp_path / "d.png", d)
    np.testing.assert_array_equal(read_depth(tmp_path / "d.png", 10**6), d)
    write_color(tmp_path / "c.png", np.zeros((20, 30, 3), np.uint8))
    with pytest.raises(ImageReadError, match="3-channel"):
        read_depth(tmp_path / "c.png", 10**6)


@pytest.mark.parametrize("suffix", [".png", ".jpg"])
def test_truncated_images_are_refused(tmp_path, suffix):
    img = (np.random.default_rng(1).random((64, 64, 3)) * 255).astype(np.uint8)
    p = tmp_path / f"a{suffix}"
    write_color(p, img)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(ImageReadError, match="truncated or corrupt"):
        read_color(p, 10**6)


def test_pixel_cap_is_checked_before_decoding(tmp_path):
    p = tmp_path / "big.png"
    write_color(p, np.zeros((100, 100, 3), np.uint8))
    with pytest.raises(FileTooLargeError, match="10000 pixels"):
        read_color(p, 9999)


def test_missing_and_garbage(tmp_path):
    with pytest.raises(ImageReadError, match="does not exist"):
        read_color(tmp_path / "none.png", 10)
    (tmp_path / "g.png").write_bytes(b"not an image")
    with pytest.raises(ImageReadError, match="cannot read"):
        read_color(tmp_path / "g.png", 10)


def test_issue12_item16_fifo_dev_zero_and_folder_as_image(tmp_path):
    import os
    from pathlib import Path

    os.mkfifo(tmp_path / "f.png")
    (tmp_path / "d.png").mkdir()
    for path, code, words in [
        (tmp_path / "f.png", "not-a-regular-file", "FIFO"),
        (Path("/dev/zero"), "not-a-regular-file", "character device"),
        (tmp_path / "d.png", "not-a-file", "folder"),
        (tmp_path / "none.png", "missing-file", "does not exist"),
    ]:
        with pytest.raises(ImageReadError) as e:
            read_color(path, 10**6)
        assert e.value.code == code and words in e.value.problem
