"""kbtool.sensors.opencv_stereo: stereo_calib's intrinsics.yml and extrinsics.yml."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.errors import InputFileError, KbError, KnowledgeError
from kbtool.sensors.opencv_stereo import read_opencv_stereo, rig_extrinsics, write_opencv_stereo
from kbtool.sensors.stereo_calibration import read_stereo_calibration

SIZE = (640, 480)


def _stereo_calib_files(folder, drop: str | None = None, change: dict | None = None):
    """Write the two files exactly as samples/cpp/stereo_calib.cpp does (cv::FileStorage).

    ``change`` maps a key to ``f(matrix) -> matrix`` applied before writing.
    """
    M1 = np.array([[452.0, 0, 320.5], [0, 451.0, 238.0], [0, 0, 1]])
    M2 = np.array([[449.0, 0, 318.0], [0, 450.5, 241.0], [0, 0, 1]])
    D1 = np.array([[-0.21, 0.05, 0.001, -0.0005, 0.0]])
    D2 = np.array([[-0.19, 0.04, -0.001, 0.0002, 0.0]])
    R, _ = cv2.Rodrigues(np.array([0.01, -0.02, 0.005]))
    T = np.array([[-0.07], [0.001], [0.0005]])
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(
        M1, D1, M2, D2, SIZE, R, T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=-1
    )
    mats = {"M1": M1, "D1": D1, "M2": M2, "D2": D2, "R": R, "T": T, "R1": R1, "R2": R2}
    mats |= {"P1": P1, "P2": P2}
    for k, f in (change or {}).items():
        mats[k] = f(mats[k].copy())
    M1, D1, M2, D2, R, T, R1, R2, P1, P2 = mats.values()
    fs = cv2.FileStorage(str(folder / "intrinsics.yml"), cv2.FILE_STORAGE_WRITE)
    for k, v in (("M1", M1), ("D1", D1), ("M2", M2), ("D2", D2)):
        if k != drop:
            fs.write(k, v)
    fs.release()
    fs = cv2.FileStorage(str(folder / "extrinsics.yml"), cv2.FILE_STORAGE_WRITE)
    for k, v in (("R", R), ("T", T), ("R1", R1), ("R2", R2), ("P1", P1), ("P2", P2), ("Q", Q)):
        if k != drop:
            fs.write(k, v)
    fs.release()
    return M1, D1, R, T, P2


def test_reads_stereo_calib_output(tmp_path):
    M1, D1, R, T, P2 = _stereo_calib_files(tmp_path)
    rig = read_opencv_stereo(tmp_path / "intrinsics.yml", tmp_path / "extrinsics.yml", SIZE)
    np.testing.assert_array_equal(rig.left.K, M1)
    np.testing.assert_array_equal(rig.left.D, D1.ravel())
    np.testing.assert_array_equal(rig.right.P, P2)
    assert (rig.left.width, rig.left.height) == SIZE
    assert rig.baseline == pytest.approx(np.linalg.norm(T), rel=1e-9)
    R_back, T_back = rig_extrinsics(rig)
    np.testing.assert_allclose(R_back, R, atol=1e-9)
    np.testing.assert_allclose(T_back, T.ravel(), atol=1e-9)


def test_round_trip(tmp_path):
    _stereo_calib_files(tmp_path)
    rig = read_opencv_stereo(tmp_path / "intrinsics.yml", tmp_path / "extrinsics.yml", SIZE)
    out = tmp_path / "again"
    out.mkdir()
    again = read_opencv_stereo(*write_opencv_stereo(rig, out), SIZE)
    assert again.left == rig.left and again.right == rig.right


@pytest.mark.parametrize("key", ["M1", "D2", "T", "P2"])
def test_missing_key_is_named(tmp_path, key):
    _stereo_calib_files(tmp_path, drop=key)
    with pytest.raises(KnowledgeError) as e:
        read_opencv_stereo(tmp_path / "intrinsics.yml", tmp_path / "extrinsics.yml", SIZE)
    assert e.value.key == key and e.value.path is not None and e.value.hint
    assert e.value.path.name == ("intrinsics.yml" if key in ("M1", "D2") else "extrinsics.yml")


def test_wrong_shape_and_missing_file(tmp_path):
    _stereo_calib_files(tmp_path)
    fs = cv2.FileStorage(str(tmp_path / "extrinsics.yml"), cv2.FILE_STORAGE_APPEND)
    fs.release()
    with pytest.raises(InputFileError):
        read_opencv_stereo(tmp_path / "nope.yml", tmp_path / "extrinsics.yml", SIZE)
    fs = cv2.FileStorage(str(tmp_path / "intrinsics.yml"), cv2.FILE_STORAGE_WRITE)
    for k in ("M1", "D1", "D2"):
        fs.write(k, np.eye(3) if k == "M1" else np.zeros((1, 5)))
    fs.write("M2", np.eye(2))
    fs.release()
    with pytest.raises(KnowledgeError, match="expected 3x3") as e:
        read_opencv_stereo(tmp_path / "intrinsics.yml", tmp_path / "extrinsics.yml", SIZE)
    assert e.value.key == "M2"


def test_set_folder_finds_the_pair(tmp_path):
    _stereo_calib_files(tmp_path)
    rig = read_stereo_calibration(tmp_path, lambda: SIZE)
    assert rig.left.K[0, 0] == 452.0


def test_set_folder_names_the_missing_partner(tmp_path):
    _stereo_calib_files(tmp_path)
    (tmp_path / "extrinsics.yml").unlink()
    with pytest.raises(KnowledgeError, match="extrinsics.yml"):
        read_stereo_calibration(tmp_path, lambda: SIZE)


def _set(r, c, v):
    def f(m):
        m[r, c] = v
        return m

    return f


@pytest.mark.parametrize(
    ("key", "change", "code"),
    [
        ("M1", _set(0, 0, 0.0), "singular-calibration"),  # zero focal length
        ("M2", _set(1, 1, -450.5), "negative-focal-length"),
        ("M1", _set(0, 0, np.nan), "not-finite"),
        ("D1", _set(0, 1, np.inf), "not-finite"),
        ("R1", lambda m: m * 0, "singular-calibration"),
        ("R2", lambda m: np.diag([1.0, 1.0, -1.0]), "not-a-rotation"),
        ("R", lambda m: m * 0, "singular-calibration"),
        ("T", lambda m: m * 0, "bad-baseline"),  # zero baseline
        ("P2", _set(0, 3, 0.0), "bad-baseline"),  # zero baseline in the projection
        ("P1", lambda m: m * 0, "singular-calibration"),
    ],
)
def test_bad_calibrations_are_refused_with_file_key_expected_and_hint(tmp_path, key, change, code):
    _stereo_calib_files(tmp_path, change={key: change})
    with pytest.raises(KnowledgeError) as e:
        read_opencv_stereo(tmp_path / "intrinsics.yml", tmp_path / "extrinsics.yml", SIZE)
    err = e.value
    assert (err.key, err.code) == (key, code), str(err)
    assert err.path is not None and err.path.name == (
        "intrinsics.yml" if key[0] in "MD" else "extrinsics.yml"
    )
    assert err.expected and err.hint


_NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -1.0, 1e300, -0.0]),
)


@settings(max_examples=40, deadline=None)
@given(
    key=st.sampled_from(["M1", "M2", "D1", "R", "T", "R1", "R2", "P1", "P2"]),
    row=st.integers(0, 2),
    col=st.integers(0, 3),
    value=_NUMBER,
)
def test_fuzzed_matrices_give_a_usable_rig_or_a_located_refusal(
    tmp_path_factory, key, row, col, value
):
    folder = tmp_path_factory.mktemp("fuzz")

    def f(m):
        m[min(row, m.shape[0] - 1), min(col, m.shape[1] - 1)] = value
        return m

    _stereo_calib_files(folder, change={key: f})
    try:
        rig = read_opencv_stereo(folder / "intrinsics.yml", folder / "extrinsics.yml", SIZE)
    except KbError as e:
        assert e.path is not None and e.key and e.hint
        return
    for c in (rig.left, rig.right):
        assert c.K[0, 0] > 0 and c.K[1, 1] > 0 and c.P[0, 0] > 0
        assert all(np.isfinite(a).all() for a in (c.K, c.D, c.R, c.P))
    assert rig.baseline > 0
