"""kbtool.io.npz_file: caps from the .npy headers before anything is decompressed."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.npz_file import npz_headers, read_npz_bounded

P = Path("d.npz")


def _npz(**arrays: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


def test_headers_give_shapes_and_dtypes_without_the_data():
    data = _npz(a=np.zeros((5, 3)), b=np.arange(4, dtype=np.int16))
    assert npz_headers(data, P) == {"a": ((5, 3), np.dtype("<f8")), "b": ((4,), np.dtype("<i2"))}


def test_arrays_within_the_cap_are_read_exactly():
    a = np.random.default_rng(0).normal(size=(50, 3))
    got = read_npz_bounded(_npz(a=a, w=np.ones(50)), P, 50 * 4 * 8)
    np.testing.assert_array_equal(got["a"], a)
    with pytest.raises(FileTooLargeError, match="at most 1,599 bytes") as e:
        read_npz_bounded(_npz(a=a, w=np.ones(50)), P, 50 * 4 * 8 - 1)
    assert e.value.key == "a"


def test_other_compressions_and_pickles_are_refused_unread():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_BZIP2) as z:
        w = io.BytesIO()
        np.lib.format.write_array(w, np.ones(3))
        z.writestr("a.npy", w.getvalue())
    with pytest.raises(InputFileError, match="compressed or encrypted otherwise"):
        npz_headers(buf.getvalue(), P)
    with pytest.raises(InputFileError, match="Python objects"):
        npz_headers(_npz(a=np.array([None], dtype=object)), P)
    with pytest.raises(InputFileError, match="not a .npz archive"):
        npz_headers(b"PK\x03\x04 truncated", P)
