"""kbtool.sensors.opencv_storage: FileStorage text read with every OpenCV edge guarded."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import InputFileError, KbError, KnowledgeError
from kbtool.sensors.opencv_storage import read_opencv_calibration


def _mat(name, rows, cols, data):
    return (
        f"{name}: !!opencv-matrix\n  rows: {rows}\n  cols: {cols}\n  dt: d\n"
        f"  data: [{', '.join(map(str, data))}]\n"
    )


GOOD = (
    "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_name: left\n"
    + _mat("camera_matrix", 3, 3, [500, 0, 320, 0, 500, 240, 0, 0, 1])
    + "distortion_model: plumb_bob\n"
    + _mat("distortion_coefficients", 1, 5, [0.1, 0, 0, 0, 0])
)


def test_reads_a_good_file(tmp_path):
    name, w, h, K, D, R, P, model = read_opencv_calibration(GOOD, tmp_path / "c.yaml")
    assert (name, w, h, model) == ("left", 640, 480, "plumb_bob")
    assert K[0, 0] == 500 and D.ravel()[0] == pytest.approx(0.1) and R is None and P is None


@pytest.mark.parametrize(
    "text,code",
    [
        ("%YAML:1.0\n\x01garbage: [[[", "opencv-syntax"),
        ("%YAML:1.0\nfoo: 1\n", "missing-key"),
        ("%YAML:1.0\na: " + "[" * 100_000 + "]" * 100_000 + "\n", "too-deep"),
        ("%YAML:1.0\n" + "".join(" " * i + f"k{i}:\n" for i in range(3000)), "too-deep"),
        ("%YAML:1.0\n" + _mat("camera_matrix", 3, 3, [1, 2]), "opencv-syntax"),
        ("%YAML:1.0\n" + _mat("camera_matrix", 100000, 100000, [1, 2]), "bad-shape"),
        (GOOD.replace("image_width: 640", "image_width: abc"), "not-a-number"),
        (GOOD.replace("plumb_bob", "fisheye9"), "bad-distortion"),
        ("%YAML:1.0\ncamera_matrix: 3\n", "not-a-matrix"),
    ],
)
def test_issue12_item9_garbage_or_deep_filestorage(tmp_path, text, code):
    with pytest.raises(KbError) as e:
        read_opencv_calibration(text, tmp_path / "c.yaml")
    assert isinstance(e.value, (InputFileError, KnowledgeError))
    assert e.value.code == code and e.value.path == tmp_path / "c.yaml"


def test_nan_is_read_and_left_to_the_checks(tmp_path):
    text = GOOD.replace("500, 0, 320", ".nan, 0, 320")
    K = read_opencv_calibration(text, tmp_path / "c.yaml")[3]
    assert np.isnan(K[0, 0])
