"""kbtool.io.bounded_read: only regular files, the size checked before reading."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.bounded_read import (
    check_regular_file,
    open_regular,
    read_bytes_bounded,
    read_text_bounded,
)


def test_reads_a_small_file(tmp_path):
    p = tmp_path / "a.txt"
    p.write_bytes(b"\xef\xbb\xbfhello")
    assert read_bytes_bounded(p, 100) == b"\xef\xbb\xbfhello"
    assert read_text_bounded(p, 100) == "hello"  # BOM dropped


def test_refuses_over_the_cap_before_reading(tmp_path):
    p = tmp_path / "big.bin"
    with p.open("wb") as fh:  # sparse: 2 GB that would blow the memory if read
        fh.seek(2 * 1024**3)
        fh.write(b"x")
    with pytest.raises(FileTooLargeError) as e:
        read_bytes_bounded(p, 1024)
    assert e.value.code == "too-large" and "2147483649 bytes" in e.value.problem


def test_fifo_is_refused_without_hanging_and_not_called_missing(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(InputFileError) as e:
        read_bytes_bounded(fifo, 100, what="image")
    assert e.value.code == "not-a-regular-file"
    assert "FIFO" in e.value.problem and "does not exist" not in e.value.problem


def test_dev_zero_and_folders_are_named_for_what_they_are(tmp_path):
    with pytest.raises(InputFileError, match="character device") as e:
        read_bytes_bounded(Path("/dev/zero"), 100)
    assert e.value.code == "not-a-regular-file"
    with pytest.raises(InputFileError, match="is a folder") as e:
        check_regular_file(tmp_path, what="scene_camera.json")
    assert e.value.code == "not-a-file"


def test_missing_loop_long_name_and_nul(tmp_path):
    with pytest.raises(InputFileError, match="does not exist") as e:
        read_bytes_bounded(tmp_path / "nope", 10)
    assert e.value.code == "missing-file"
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(InputFileError) as e:
        read_bytes_bounded(tmp_path / "a", 10)
    assert e.value.code == "symlink"
    with pytest.raises(InputFileError) as e:
        read_bytes_bounded(tmp_path / ("x" * 300), 10)
    assert e.value.code == "bad-path"
    with pytest.raises(InputFileError) as e:
        read_bytes_bounded(Path("a\0b"), 10)
    assert e.value.code == "bad-path"


def test_nofollow_refuses_a_final_symlink(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("x")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    assert read_bytes_bounded(link, 10) == b"x"
    with pytest.raises(InputFileError) as e:
        read_bytes_bounded(link, 10, follow_symlinks=False)
    assert e.value.code == "symlink"


def test_non_utf8_is_located(tmp_path):
    p = tmp_path / "t.json"
    p.write_bytes(b'{\n  "a": "\xff"\n}')
    with pytest.raises(InputFileError) as e:
        read_text_bounded(p, 100)
    assert (e.value.line, e.value.column, e.value.code) == (2, 9, "encoding")


def test_open_regular_returns_an_open_file(tmp_path):
    p = tmp_path / "a.bin"
    p.write_bytes(b"abc")
    with open_regular(p, max_bytes=3) as fh:
        assert fh.read() == b"abc"
