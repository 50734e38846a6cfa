"""kbtool.sensors.camera_info_msg: CameraInfo message dumps (ROS 1 K/D/R/P, ROS 2 k/d/r/p)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError, KnowledgeError
from kbtool.sensors.calibration_files import read_camera_calibration as read_calibration
from kbtool.sensors.camera_info_msg import calibration_from_msg, msg_yaml

from .conftest import SAMPLE

# What `rostopic echo -n 1 /camera/camera_info` prints (ROS 1 Noetic), verbatim in form.
ROS1_ECHO = """header:
  seq: 1520
  stamp:
    secs: 1700000000
    nsecs: 120000000
  frame_id: "camera_color_optical_frame"
height: 480
width: 640
distortion_model: "plumb_bob"
D: [0.1, -0.25, 0.001, 0.0, 0.0]
K: [615.3, 0.0, 320.1, 0.0, 615.9, 241.7, 0.0, 0.0, 1.0]
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [615.3, 0.0, 320.1, 0.0, 0.0, 615.9, 241.7, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
binning_y: 0
roi:
  x_offset: 0
  y_offset: 0
  height: 0
  width: 0
  do_rectify: False
---
"""

# What `ros2 topic echo --once /camera/camera_info` prints (block lists).
ROS2_ECHO = """header:
  stamp:
    sec: 1700000000
    nanosec: 120000000
  frame_id: camera_color_optical_frame
height: 480
width: 640
distortion_model: plumb_bob
d:
- 0.1
- -0.25
- 0.001
- 0.0
- 0.0
k:
- 615.3
- 0.0
- 320.1
- 0.0
- 615.9
- 241.7
- 0.0
- 0.0
- 1.0
r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
p: [615.3, 0.0, 320.1, 0.0, 0.0, 615.9, 241.7, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
binning_y: 0
roi:
  x_offset: 0
  y_offset: 0
  height: 0
  width: 0
  do_rectify: false
---
"""


@pytest.mark.parametrize("text", [ROS1_ECHO, ROS2_ECHO])
def test_reads_echo_dumps(tmp_path, text):
    p = tmp_path / "camera_info.yaml"
    p.write_text(text)
    cal = read_calibration(p)
    assert (cal.width, cal.height) == (640, 480)
    assert cal.K[0, 0] == 615.3 and cal.K[1, 2] == 241.7
    np.testing.assert_array_equal(cal.D, [0.1, -0.25, 0.001, 0.0, 0.0])
    assert cal.name == "camera_color_optical_frame"


@pytest.mark.parametrize("ros2", [False, True])
def test_round_trip_of_the_sample_cameras(tmp_path, ros2):
    for side in ("left", "right"):
        cal = read_calibration(SAMPLE / f"{side}.yaml")
        p = tmp_path / f"{side}_{ros2}.yaml"
        p.write_text(msg_yaml(cal, ros2=ros2))
        assert read_calibration(p) == cal


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (ROS1_ECHO.replace("K: [", "X: ["), "K"),
        (ROS2_ECHO.replace("\nwidth: 640", ""), "width"),
        (ROS1_ECHO.replace("P: [615.3, 0.0,", "P: ["), "P"),
        (
            ROS2_ECHO.replace("distortion_model: plumb_bob", "distortion_model: fov"),
            "distortion_model",
        ),
    ],
)
def test_refusals_name_the_key(tmp_path, text, key):
    p = tmp_path / "camera_info.yaml"
    p.write_text(text)
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    assert e.value.key == key and e.value.path == p and e.value.hint


def test_nan_is_refused():
    with pytest.raises(KnowledgeError, match="not finite"):
        calibration_from_msg(
            {
                "width": 4,
                "height": 4,
                "K": [float("nan")] * 9,
                "D": [],
                "R": [0.0] * 9,
                "P": [0.0] * 12,
            }
        )


@settings(max_examples=60, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(["K", "k", "D", "width", "height", "P", "r"]),
        st.one_of(
            st.integers(-3, 700), st.lists(st.floats(), max_size=13), st.text(max_size=5), st.none()
        ),
    )
)
def test_arbitrary_messages_fail_cleanly(data):
    try:
        calibration_from_msg(data)
    except KbError:
        pass


@pytest.mark.parametrize(
    ("old", "new", "ros2", "key", "code"),
    [
        ("K: [615.3,", "K: [0.0,", False, "K", "singular-calibration"),  # zero focal length
        ("- 615.9\n", "- -615.9\n", True, "k", "negative-focal-length"),
        (
            "R: [1.0, 0.0, 0.0, 0.0, 1.0,",
            "R: [0.0, 0.0, 0.0, 0.0, 0.0,",
            False,
            "R",
            "not-a-rotation",
        ),
        ("r: [1.0,", "r: [-1.0,", True, "r", "not-a-rotation"),  # a reflection
        ("P: [615.3,", "P: [0.0,", False, "P", "singular-calibration"),
        (
            "D: [0.1, -0.25, 0.001, 0.0, 0.0]",
            "D: [0.1, -0.25, 0.001]",
            False,
            "D",
            "bad-distortion",
        ),
        ("height: 480", "height: 0", False, "height", "knowledge"),
    ],
)
def test_bad_calibrations_are_refused_with_file_line_key_expected_and_hint(
    tmp_path, old, new, ros2, key, code
):
    text = ROS2_ECHO if ros2 else ROS1_ECHO
    assert old in text
    p = tmp_path / "camera_info.yaml"
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(KnowledgeError) as e:
        read_calibration(p)
    err = e.value
    assert (err.key, err.code) == (key, code), str(err)
    assert err.path == p and err.line is not None and err.expected and err.hint


def test_non_finite_distortion_is_refused():
    msg = {"width": 640, "height": 480, "K": [500.0, 0, 320, 0, 500, 240, 0, 0, 1]}
    msg |= {"D": [0.0, float("inf"), 0, 0, 0], "R": np.eye(3).ravel().tolist()}
    msg |= {"P": [500.0, 0, 320, 0, 0, 500, 240, 0, 0, 0, 1, 0]}
    with pytest.raises(KnowledgeError) as e:
        calibration_from_msg(msg)
    assert e.value.key == "D" and e.value.expected and e.value.hint


_NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -1.0, 1e300])
)


@settings(max_examples=60, deadline=None)
@given(key=st.sampled_from(["K", "D", "R", "P"]), index=st.integers(0, 11), value=_NUMBER)
def test_fuzzed_numbers_give_a_usable_camera_or_a_located_refusal(key, index, value):
    import yaml

    msg = yaml.safe_load(ROS1_ECHO.replace("---\n", ""))
    msg[key][index % len(msg[key])] = value
    try:
        cal = calibration_from_msg(msg)
    except KbError as e:
        assert e.key == key and e.hint
        return
    assert cal.K[0, 0] > 0 and cal.K[1, 1] > 0 and cal.P[0, 0] > 0
    assert all(np.isfinite(a).all() for a in (cal.K, cal.D, cal.R, cal.P))
