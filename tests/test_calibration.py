"""kbtool.sensors.calibration: ROS camera_info and OpenCV FileStorage calibrations."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import InputFileError, KnowledgeError
from kbtool.sensors.calibration import (
    CameraCalibration,
    calibration_yaml,
    read_calibration,
    write_calibration,
)

from .conftest import ROBOTS

CAMS = ROBOTS / "kbhumanoid" / "cameras"


def test_read_bundled_stereo_pair():
    left = read_calibration(CAMS / "left.yaml")
    right = read_calibration(CAMS / "right.yaml")
    assert (left.width, left.height) == (640, 480)
    assert left.K[0, 0] == 450.0 and left.baseline == 0.0
    assert right.baseline == pytest.approx(0.07)


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    K = np.array([[612.123456789, 0, 321.987654321], [0, 611.5, 240.25], [0, 0, 1]])
    cal = CameraCalibration(
        "cam/x",
        1280,
        720,
        K,
        rng.normal(size=5) * 1e-3,
        np.eye(3),
        np.hstack([K, [[-45.678901234], [0], [0]]]),
        "plumb_bob",
    )
    p = tmp_path / "c.yaml"
    write_calibration(cal, p)
    back = read_calibration(p)
    assert back == cal
    write_calibration(back, tmp_path / "d.yaml")
    assert (tmp_path / "d.yaml").read_text() == p.read_text() == calibration_yaml(cal)


def test_opencv_filestorage_loads(tmp_path):
    import cv2

    p = tmp_path / "ocv.yaml"
    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    D = np.array([[0.1, -0.05, 0.001, 0.002, 0.0]])
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", D)
    fs.release()
    assert "!!opencv-matrix" in p.read_text()
    cal = read_calibration(p)
    np.testing.assert_array_equal(cal.K, K)
    np.testing.assert_array_equal(cal.D, D.ravel())
    np.testing.assert_array_equal(cal.P[:, :3], K)
    assert (cal.width, cal.height) == (640, 480)


def test_bad_calibrations_name_line_and_key(tmp_path):
    text = (CAMS / "left.yaml").read_text().replace("  rows: 3\n  cols: 4", "  rows: 3\n  cols: 3")
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    assert e.value.key.startswith("projection_matrix") and e.value.line > 1
    p.write_text("image_width: 640\n")
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    assert "missing" in str(e.value).lower() or "required" in str(e.value).lower()
    with pytest.raises(InputFileError, match="does not exist"):
        read_calibration(tmp_path / "none.yaml")


OPENCV_3_TEXT = """%YAML:1.0
---
image_width: 640
image_height: 480
camera_name: old_cam
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 520.5, 0., 3.195e+02, 0., 521.25, 2.395e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 1.e-02, 0., 0., 0., 0. ]
"""


def test_classic_yaml_1_0_filestorage(tmp_path):
    p = tmp_path / "old.yaml"
    p.write_text(OPENCV_3_TEXT)
    cal = read_calibration(p)
    assert cal.name == "old_cam" and cal.K[0, 0] == 520.5 and cal.D[0] == 0.01


def _camera_info(fx=450.0, fy=450.0, R="[1, 0, 0, 0, 1, 0, 0, 0, 1]"):
    return (
        "image_width: 640\nimage_height: 480\ncamera_name: c\n"
        f"camera_matrix: {{rows: 3, cols: 3, data: [{fx}, 0, 320, 0, {fy}, 240, 0, 0, 1]}}\n"
        "distortion_model: plumb_bob\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
        f"rectification_matrix: {{rows: 3, cols: 3, data: {R}}}\n"
        f"projection_matrix: {{rows: 3, cols: 4, "
        f"data: [{fx}, 0, 320, 0, 0, {fy}, 240, 0, 0, 0, 1, 0]}}\n"
    )


@pytest.mark.parametrize(
    "text,key,code",
    [
        (_camera_info(fx=0.0), "camera_matrix", "singular-calibration"),
        (_camera_info(fx=-450.0, fy=-450.0), "camera_matrix", "negative-focal-length"),
        (
            _camera_info(R="[0, 0, 0, 0, 0, 0, 0, 0, 0]"),
            "rectification_matrix",
            "singular-calibration",
        ),
    ],
)
def test_issue12_item9_singular_calibration_yaml(tmp_path, text, key, code):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    assert (e.value.key, e.value.code, e.value.path) == (key, code, p)


def test_issue12_item9_singular_opencv_storage(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(
        "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
        "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
        "  data: [0, 0, 0, 0, 0, 0, 0, 0, 0]\n"
    )
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    assert e.value.code == "singular-calibration" and e.value.path == p


def test_issue12_item16_fifo_folder_and_huge_calibration(tmp_path):
    import os

    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    with pytest.raises(InputFileError, match="FIFO") as e:
        read_calibration(fifo)
    assert e.value.code == "not-a-regular-file"
    (tmp_path / "dir.yaml").mkdir()
    with pytest.raises(InputFileError, match="is a folder") as e:
        read_calibration(tmp_path / "dir.yaml")
    big = tmp_path / "big.yaml"
    with big.open("wb") as fh:
        fh.seek(3 * 1024**3)
        fh.write(b"\n")
    with pytest.raises(InputFileError) as e:
        read_calibration(big)
    assert e.value.code == "too-large"
