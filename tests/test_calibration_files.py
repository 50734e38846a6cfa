"""kbtool.sensors.calibration_files: one entry point for every single-camera calibration form."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from kbtool.errors import InputFileError
from kbtool.sensors.calibration import read_calibration
from kbtool.sensors.calibration_files import read_camera_calibration
from kbtool.sensors.camera_info_msg import msg_yaml

from .conftest import SAMPLE


def test_every_form_gives_the_same_calibration(tmp_path):
    ros = read_calibration(SAMPLE / "right.yaml")
    assert read_camera_calibration(SAMPLE / "right.yaml") == ros
    dump = tmp_path / "dump.yaml"
    dump.write_text(msg_yaml(ros, ros2=True))
    assert read_camera_calibration(dump) == ros
    fs = cv2.FileStorage(str(tmp_path / "cv.yml"), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", ros.width)
    fs.write("image_height", ros.height)
    fs.write("camera_matrix", ros.K)
    fs.write("distortion_coefficients", ros.D.reshape(1, -1))
    fs.write("projection_matrix", ros.P)
    fs.release()
    cv = read_camera_calibration(tmp_path / "cv.yml")
    np.testing.assert_array_equal(cv.K, ros.K)
    np.testing.assert_array_equal(cv.P, ros.P)


def test_missing_file():
    with pytest.raises(InputFileError, match="does not exist"):
        read_camera_calibration(SAMPLE / "nope.yaml")
