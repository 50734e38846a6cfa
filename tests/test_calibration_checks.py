"""kbtool.sensors.calibration_checks: singular, negative and non-finite calibrations refused."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import KnowledgeError
from kbtool.sensors.calibration_checks import check_calibration_arrays, check_intrinsics

K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
P = np.hstack([K, np.zeros((3, 1))])


def test_a_good_calibration_passes():
    out = check_calibration_arrays(640, 480, K, np.zeros(5), np.eye(3), P)
    assert all(a.dtype == np.float64 for a in out)


@pytest.mark.parametrize(
    "change,key,code",
    [
        ({"K": np.zeros((3, 3))}, "camera_matrix", "singular-calibration"),
        ({"K": np.diag([0.0, 500, 1])}, "camera_matrix", "singular-calibration"),
        ({"K": np.diag([-500.0, 500, 1])}, "camera_matrix", "negative-focal-length"),
        (
            {"K": np.array([[500, 0, 320], [0, 500, 240], [0, 0, 0.0]])},
            "camera_matrix",
            "bad-intrinsics",
        ),
        ({"K": np.where(np.eye(3) > 0, np.nan, 0.0)}, "camera_matrix", "not-finite"),
        ({"R": np.zeros((3, 3))}, "rectification_matrix", "singular-calibration"),
        ({"R": np.diag([1.0, 1, -1])}, "rectification_matrix", "not-a-rotation"),
        ({"P": np.zeros((3, 4))}, "projection_matrix", "singular-calibration"),
        (
            {"P": np.hstack([np.diag([0.0, 0, 1]), np.ones((3, 1))])},
            "projection_matrix",
            "singular-calibration",
        ),
        ({"D": np.array([np.inf, 0, 0, 0, 0])}, "distortion_coefficients", "not-finite"),
        ({"D": np.zeros(3)}, "distortion_coefficients", "bad-distortion"),
        ({"width": 0}, "image_width", "bad-image-size"),
        ({"height": 10**9}, "image_height", "bad-image-size"),
    ],
)
def test_issue12_item9_singular_and_item10_negative_calibrations(change, key, code):
    args = {"width": 640, "height": 480, "K": K, "D": np.zeros(5), "R": np.eye(3), "P": P}
    args.update(change)
    with pytest.raises(KnowledgeError) as e:
        check_calibration_arrays(path="c.yaml", **args)
    assert (e.value.key, e.value.code) == (key, code)
    assert e.value.hint and str(e.value).startswith("c.yaml: ")


def test_check_intrinsics_shape():
    with pytest.raises(KnowledgeError) as e:
        check_intrinsics(np.eye(2))
    assert e.value.code == "bad-shape"


def test_where_names_the_part_as_the_format_spells_it(tmp_path):
    from kbtool.sensors.calibration_checks import Where

    other = tmp_path / "extrinsics.yml"
    where = {
        "camera_matrix": Where(tmp_path / "intrinsics.yml", "M1", 4),
        "rectification_matrix": Where(other, "R1"),
    }
    with pytest.raises(KnowledgeError) as e:
        check_calibration_arrays(
            640,
            480,
            np.diag([0.0, 500, 1]),
            np.zeros(5),
            np.eye(3),
            P,
            path=tmp_path / "x.yml",
            where=where,
        )
    assert (e.value.path, e.value.key, e.value.line) == (tmp_path / "intrinsics.yml", "M1", 4)
    assert "M1" in e.value.problem and e.value.expected and e.value.hint
    with pytest.raises(KnowledgeError) as e:
        check_calibration_arrays(640, 480, K, np.zeros(5), np.zeros((3, 3)), P, where=where)
    assert (e.value.path, e.value.key) == (other, "R1")
    with pytest.raises(KnowledgeError) as e:  # parts not in `where` keep their ROS names
        check_calibration_arrays(640, 480, K, np.zeros(3), np.eye(3), P, path=other, where=where)
    assert (e.value.path, e.value.key) == (other, "distortion_coefficients")
