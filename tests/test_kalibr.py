"""kbtool.sensors.kalibr: Kalibr camchain.yaml to a rectified stereo rig."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError, KnowledgeError
from kbtool.sensors.kalibr import camchain_yaml, read_camchain
from kbtool.sensors.opencv_stereo import rig_extrinsics

# The layout of Kalibr's own example output (camchain-<bag>.yaml), values of a VI-sensor.
CAMCHAIN = """cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.9999972564779, 0.0023150343, 0.0003131930, -0.1100738081]
  - [-0.0023171710, 0.9998980486, 0.0140898358, 0.0003991822]
  - [-0.0002805483, -0.0140905163, 0.9999006821, -0.0008539383]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  distortion_model: radtan
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
"""


def _write(tmp_path, text=CAMCHAIN):
    p = tmp_path / "camchain.yaml"
    p.write_text(text)
    return p


def test_reads_a_camchain(tmp_path):
    rig = read_camchain(_write(tmp_path))
    assert (rig.left.width, rig.left.height) == (752, 480)
    assert rig.left.K[0, 0] == 458.654 and rig.right.K[1, 2] == 255.238
    assert rig.baseline == pytest.approx(0.1100780, abs=1e-6)
    # the rectified frames differ by the baseline along x only
    R, t = rig_extrinsics(rig)
    T = np.array(yaml.safe_load(CAMCHAIN)["cam1"]["T_cn_cnm1"])
    np.testing.assert_allclose(R, T[:3, :3], atol=1e-5)
    np.testing.assert_allclose(t, T[:3, 3], atol=1e-7)


def test_round_trip(tmp_path):
    rig = read_camchain(_write(tmp_path))
    (tmp_path / "b").mkdir()
    again = read_camchain(_write(tmp_path / "b", camchain_yaml(rig)))
    for a, b in ((rig.left, again.left), (rig.right, again.right)):
        np.testing.assert_allclose(a.K, b.K)
        np.testing.assert_allclose(a.D, b.D)
        np.testing.assert_allclose(a.P, b.P, atol=1e-6)
        np.testing.assert_allclose(a.R, b.R, atol=1e-9)


def test_equidistant(tmp_path):
    text = CAMCHAIN.replace("radtan", "equidistant")
    rig = read_camchain(_write(tmp_path, text))
    assert rig.left.distortion_model == "equidistant"
    assert rig.baseline == pytest.approx(0.11, abs=2e-3)


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("  intrinsics: [457.587, 456.134, 379.999, 255.238]\n", "", "cam1.intrinsics"),
        ("  T_cn_cnm1:\n", "  T_old:\n", "cam1.T_cn_cnm1"),
        ("cam1:", "cam2:", "cam1"),
        (
            "camera_model: pinhole\n  distortion_coeffs: [-0.28340811",
            "camera_model: omni\n  distortion_coeffs: [-0.28340811",
            "cam0.camera_model",
        ),
        (
            "resolution: [752, 480]\n  rostopic: /cam0",
            "resolution: [752]\n  rostopic: /cam0",
            "cam0.resolution",
        ),
    ],
)
def test_refusals_name_the_key(tmp_path, old, new, key):
    assert old in CAMCHAIN
    with pytest.raises(KnowledgeError) as e:
        read_camchain(_write(tmp_path, CAMCHAIN.replace(old, new, 1)))
    assert e.value.key == key and e.value.hint is not None


T_ROWS = """  - [0.9999972564779, 0.0023150343, 0.0003131930, -0.1100738081]
  - [-0.0023171710, 0.9998980486, 0.0140898358, 0.0003991822]
  - [-0.0002805483, -0.0140905163, 0.9999006821, -0.0008539383]
"""


@pytest.mark.parametrize(
    ("old", "new", "key", "code"),
    [
        ("intrinsics: [458.654,", "intrinsics: [0.0,", "cam0.intrinsics", "singular-calibration"),
        (
            "intrinsics: [458.654,",
            "intrinsics: [-458.654,",
            "cam0.intrinsics",
            "negative-focal-length",
        ),
        (
            "resolution: [752, 480]\n  rostopic: /cam0",
            "resolution: [752.5, 480]\n  rostopic: /cam0",
            "cam0.resolution",
            "knowledge",
        ),
        (
            "resolution: [752, 480]\n  rostopic: /cam0",
            "resolution: [0, 480]\n  rostopic: /cam0",
            "cam0.resolution",
            "bad-image-size",
        ),
        (
            T_ROWS,
            "  - [0, 0, 0, -0.11]\n  - [0, 0, 0, 0]\n  - [0, 0, 0, 0]\n",
            "cam1.T_cn_cnm1",
            "knowledge",
        ),  # singular rotation
        (
            T_ROWS,
            "  - [1, 0, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n",
            "cam1.T_cn_cnm1",
            "bad-baseline",
        ),  # zero baseline
        (
            T_ROWS,
            "  - [1, 0, 0, 0.11]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n",
            "cam1.T_cn_cnm1",
            "bad-baseline",
        ),  # cam1 on the left
    ],
)
def test_bad_calibrations_are_refused_with_file_line_key_expected_and_hint(
    tmp_path, old, new, key, code
):
    assert old in CAMCHAIN
    p = _write(tmp_path, CAMCHAIN.replace(old, new, 1))
    with pytest.raises(KnowledgeError) as e:
        read_camchain(p)
    err = e.value
    assert (err.key, err.code) == (key, code), str(err)
    assert err.path == p and err.line is not None and err.expected and err.hint


@pytest.mark.parametrize(
    ("old", "new", "line"),
    [
        ("intrinsics: [457.587,", "intrinsics: [.nan,", 19),
        ("distortion_coeffs: [-0.28340811,", "distortion_coeffs: [.inf,", 4),
    ],
)
def test_non_finite_numbers_are_refused_where_they_are_written(tmp_path, old, new, line):
    p = _write(tmp_path, CAMCHAIN.replace(old, new, 1))
    with pytest.raises(KbError, match="not a finite number") as e:
        read_camchain(p)
    assert e.value.path == p and e.value.line == line and e.value.hint


_NUMBERS = st.lists(
    st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -1.0])),
    min_size=0,
    max_size=5,
)


@settings(max_examples=60, deadline=None)
@given(
    cam=st.sampled_from(["cam0", "cam1"]),
    key=st.sampled_from(["intrinsics", "distortion_coeffs", "resolution", "T_cn_cnm1"]),
    values=_NUMBERS,
)
def test_fuzzed_camchains_give_a_usable_rig_or_a_located_refusal(
    tmp_path_factory, cam, key, values
):
    doc = yaml.safe_load(CAMCHAIN)
    if key == "T_cn_cnm1":
        T = np.array(doc["cam1"][key], dtype=float)
        T[: len(values[:3]), 3] = values[:3]
        doc["cam1"][key] = T.tolist()
    else:
        doc[cam][key] = values
    p = tmp_path_factory.mktemp("fuzz") / "camchain.yaml"
    p.write_text(yaml.safe_dump(doc))
    try:
        rig = read_camchain(p)
    except KbError as e:
        assert e.path == p and (e.key or e.line is not None) and e.hint
        return
    for c in (rig.left, rig.right):
        assert c.K[0, 0] > 0 and c.K[1, 1] > 0 and c.P[0, 0] > 0
        assert all(np.isfinite(a).all() for a in (c.K, c.D, c.R, c.P))
    assert rig.baseline > 0
