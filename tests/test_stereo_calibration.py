"""kbtool.sensors.stereo_calibration: a set folder's stereo calibration in any known format."""

from __future__ import annotations

import shutil
from dataclasses import replace

import numpy as np
import pytest

from kbtool.errors import KnowledgeError
from kbtool.sensors.calibration import calibration_yaml
from kbtool.sensors.camera_info_msg import msg_yaml
from kbtool.sensors.image_sets import open_image_set
from kbtool.sensors.kalibr import camchain_yaml
from kbtool.sensors.opencv_stereo import write_opencv_stereo
from kbtool.sensors.stereo_calibration import FORMATS, read_stereo_calibration

from .conftest import SAMPLE


@pytest.fixture
def sample_copy(tmp_path):
    dst = tmp_path / "set"
    shutil.copytree(SAMPLE, dst, ignore=shutil.ignore_patterns("mask*"))
    return dst


def _rewrite(root, fmt: str, rig) -> None:
    (root / "left.yaml").unlink()
    (root / "right.yaml").unlink()
    if fmt == "opencv-stereo":
        write_opencv_stereo(rig, root)
    elif fmt == "kalibr":
        (root / "camchain.yaml").write_text(camchain_yaml(rig))
    else:
        (root / "left.yaml").write_text(msg_yaml(rig.left, ros2=True))
        (root / "right.yaml").write_text(msg_yaml(rig.right))


@pytest.mark.parametrize("fmt", ["opencv-stereo", "kalibr", "msg"])
def test_every_format_gives_the_sample_rig(sample_copy, fmt):
    rig = open_image_set(SAMPLE).stereo
    _rewrite(sample_copy, fmt, rig)
    again = open_image_set(sample_copy).stereo
    assert again is not None
    assert again.baseline == pytest.approx(rig.baseline, abs=1e-9)
    for a, b in ((rig.left, again.left), (rig.right, again.right)):
        np.testing.assert_allclose(a.K, b.K, atol=1e-9)
        np.testing.assert_allclose(a.P, b.P, atol=1e-6)
        np.testing.assert_allclose(a.R, b.R, atol=1e-9)


def test_no_calibration_is_refused(sample_copy):
    (sample_copy / "left.yaml").unlink()
    with pytest.raises(KnowledgeError, match="right.yaml|left.yaml"):
        read_stereo_calibration(sample_copy, lambda: (640, 480))


def test_format_table_names_files_once():
    files = [f for fmt in FORMATS for f in fmt.files]
    assert len(files) == len(set(files))


@pytest.mark.parametrize("fmt", ["ros", "msg"])
def test_a_pair_without_baseline_is_refused_at_the_right_camera(sample_copy, fmt):
    rig = open_image_set(SAMPLE).stereo
    P = rig.right.P.copy()
    P[0, 3] = 0.0  # the right camera at the left one
    right = replace(rig.right, P=P)
    if fmt == "msg":
        (sample_copy / "right.yaml").write_text(msg_yaml(right))
    else:
        (sample_copy / "right.yaml").write_text(calibration_yaml(right))
    with pytest.raises(KnowledgeError) as e:
        read_stereo_calibration(sample_copy, lambda: (640, 480))
    assert e.value.path == sample_copy / "right.yaml"
    assert e.value.key and e.value.expected and e.value.hint
