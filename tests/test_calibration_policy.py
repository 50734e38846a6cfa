"""One calibration sanity policy for every format: ROS camera_info, CameraInfo dumps,
OpenCV ``stereo_calib``, Kalibr and BOP cameras refuse the same absurd numbers.

Each refusal is a located :class:`KnowledgeError` (file, key, code), never a
numpy overflow warning or a rig whose stereo depth is meaningless.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError, KnowledgeError
from kbtool.sensors.calibration import read_calibration, write_calibration
from kbtool.sensors.calibration_checks import MIN_RECTIFIED_COVERAGE
from kbtool.sensors.calibration_files import read_camera_calibration
from kbtool.sensors.camera_info_msg import msg_yaml
from kbtool.sensors.stereo_calibration import read_stereo_calibration
from kbtool.sensors.stereo_rig import rectified_coverage

from .conftest import SAMPLE
from .test_kalibr import CAMCHAIN
from .test_opencv_stereo import _stereo_calib_files

SIZE = (640, 480)


def _ros_pair(folder, left=None, right=None):
    folder.mkdir(exist_ok=True)
    for name, cal in (("left", left), ("right", right)):
        write_calibration(cal or read_calibration(SAMPLE / f"{name}.yaml"), folder / f"{name}.yaml")
    return folder


def _read(folder):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return read_stereo_calibration(folder, lambda: SIZE)


def _right_with_baseline(b: float):
    right = read_calibration(SAMPLE / "right.yaml")
    P = right.P.copy()
    P[0, 3] = -P[0, 0] * b
    return replace(right, P=P)


@pytest.mark.parametrize("baseline", [1e-12, 1e7])
def test_baseline_policy_shared_by_every_format(tmp_path, baseline):
    # ROS camera_info pair: the right camera's P carries the baseline
    ros = _ros_pair(tmp_path / "ros", right=_right_with_baseline(baseline))
    with pytest.raises(KnowledgeError) as e:
        _read(ros)
    assert (e.value.code, e.value.path) == ("bad-baseline", ros / "right.yaml")
    # OpenCV stereo_calib: |T| = baseline (P2 made consistent by stereoRectify)
    cv = tmp_path / "cv"
    cv.mkdir()
    _stereo_calib_files(cv, change={"T": lambda T: T / np.linalg.norm(T) * baseline})
    with pytest.raises(KnowledgeError) as e:
        _read(cv)
    assert e.value.code == "bad-baseline" and e.value.path == cv / "extrinsics.yml"
    assert e.value.key in ("T", "P2")
    # Kalibr: the translation of T_cn_cnm1
    kb = tmp_path / "kalibr"
    kb.mkdir()
    text = CAMCHAIN.replace("-0.1100738081]", f"{-baseline!r}]")
    text = text.replace("0.0003991822]", "0.0]").replace("-0.0008539383]", "0.0]")
    (kb / "camchain.yaml").write_text(text)
    with pytest.raises(KnowledgeError) as e:
        _read(kb)
    assert (e.value.code, e.value.key) == ("bad-baseline", "cam1.T_cn_cnm1")
    assert e.value.path == kb / "camchain.yaml" and e.value.line is not None


def test_sane_baselines_still_read_in_every_format(tmp_path):
    assert _read(_ros_pair(tmp_path / "ros")).baseline > 0
    cv = tmp_path / "cv"
    cv.mkdir()
    _stereo_calib_files(cv)
    assert _read(cv).baseline == pytest.approx(0.07, rel=0.01)
    kb = tmp_path / "kalibr"
    kb.mkdir()
    (kb / "camchain.yaml").write_text(CAMCHAIN)
    assert _read(kb).baseline == pytest.approx(0.11, rel=0.01)


@pytest.mark.parametrize("fx", [1e308, 1e7, 0.5])
def test_absurd_focal_length_refused_in_every_format(tmp_path, fx):
    left = read_calibration(SAMPLE / "left.yaml")
    K = left.K.copy()
    K[0, 0] = fx
    ros = tmp_path / "left.yaml"
    write_calibration(replace(left, K=K), ros)
    with pytest.raises(KnowledgeError) as e:
        read_calibration(ros)
    assert (e.value.code, e.value.key, e.value.path) == ("focal-out-of-range", "camera_matrix", ros)
    dump = tmp_path / "dump.yaml"
    dump.write_text(msg_yaml(replace(left, K=K)))
    with pytest.raises(KnowledgeError) as e:
        read_camera_calibration(dump)
    assert (e.value.code, e.value.key) == ("focal-out-of-range", "K")
    kb = tmp_path / "kalibr"
    kb.mkdir()
    (kb / "camchain.yaml").write_text(CAMCHAIN.replace("[458.654,", f"[{fx!r},"))
    with pytest.raises(KnowledgeError) as e:
        _read(kb)
    assert (e.value.code, e.value.key) == ("focal-out-of-range", "cam0.intrinsics")
    cv = tmp_path / "cv"
    cv.mkdir()
    _stereo_calib_files(cv, change={"M1": lambda m: m * [[fx / m[0, 0]], [1], [1]]})
    with pytest.raises(KnowledgeError) as e:
        _read(cv)
    assert (e.value.code, e.value.key) == ("focal-out-of-range", "M1")
    bop = tmp_path / "scene_camera.json"
    bop.write_text(json.dumps({"0": {"cam_K": [fx, 0, 320, 0, 500, 240, 0, 0, 1]}}))
    from kbtool.sensors.bop import read_scene_camera

    with pytest.raises(KnowledgeError) as e:
        read_scene_camera(bop)
    assert (e.value.code, e.value.key) == ("focal-out-of-range", "0.cam_K")


def test_rectification_that_loses_the_image_refused(tmp_path):
    # principal point of the rectified camera at 1e6 px: every rectified pixel is outside
    right = read_calibration(SAMPLE / "right.yaml")
    P = right.P.copy()
    P[0, 2] = 1e6
    p = tmp_path / "right.yaml"
    write_calibration(replace(right, P=P), p)
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    assert (e.value.code, e.value.key) == ("principal-point-out-of-range", "projection_matrix")
    # a rectification rotated 80 degrees away: its principal point is sane, its rays miss
    from kbtool.geometry.transforms import axis_rotation

    R = axis_rotation([0.0, 1.0, 0.0], np.radians(80))
    bad = _ros_pair(tmp_path / "rot", right=replace(right, R=R))
    with pytest.raises(KnowledgeError) as e:
        _read(bad)
    assert (e.value.code, e.value.path) == ("bad-rectification", bad / "right.yaml")
    assert rectified_coverage(replace(right, R=R)) < MIN_RECTIFIED_COVERAGE
    assert rectified_coverage(right) > 0.9


def test_rectified_coverage_equals_the_full_remap_table():
    """The 32 x 32 lattice agrees with the share computed from the full-size maps."""
    import cv2

    from kbtool.geometry.transforms import axis_rotation

    right = read_calibration(SAMPLE / "right.yaml")
    for angle in (0.0, 20.0, 35.0):
        cal = replace(right, R=axis_rotation([0.0, 1.0, 0.0], np.radians(angle)))
        mx, my = cv2.initUndistortRectifyMap(
            cal.K, cal.D, cal.R, cal.P[:, :3], (cal.width, cal.height), cv2.CV_32FC1
        )
        full = np.mean((mx >= 0) & (mx <= cal.width - 1) & (my >= 0) & (my <= cal.height - 1))
        assert rectified_coverage(cal) == pytest.approx(full, abs=0.06)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    fx=st.floats(-1e308, 1e308) | st.sampled_from([1e-300, 5e-324, 1e308, 450.0]),
    cx=st.floats(-1e308, 1e308) | st.sampled_from([320.0, 1e6, -1e6]),
    b=st.floats(0, 1e308) | st.sampled_from([1e-12, 0.1, 1e7]),
    angle=st.floats(-180, 180),
)
def test_fuzzed_ros_pairs_give_a_usable_rig_or_a_located_refusal(tmp_path, fx, cx, b, angle):
    from kbtool.geometry.transforms import axis_rotation

    right = _right_with_baseline(0.1)
    K, P = right.K.copy(), right.P.copy()
    K[0, 0], P[0, 2] = fx, cx
    with np.errstate(over="ignore"):
        P[0, 3] = -P[0, 0] * b
    R = axis_rotation([0.0, 1.0, 0.0], np.radians(angle))
    folder = tmp_path / "pair"
    _ros_pair(folder, right=replace(right, K=K, P=P, R=R))
    try:
        rig = _read(folder)
    except KbError as e:
        assert e.path is not None and e.key and e.code
        return
    assert 1e-6 <= rig.baseline <= 1e6
    assert rectified_coverage(rig.right) >= MIN_RECTIFIED_COVERAGE
