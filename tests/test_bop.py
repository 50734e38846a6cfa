"""kbtool.sensors.bop: scene_camera.json and scene_gt.json in metres, BOP in millimetres."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.errors import InputFileError, KnowledgeError
from kbtool.geometry.transforms import make_transform, rpy_to_matrix
from kbtool.sensors.bop import (
    CameraInfo,
    GtPose,
    read_scene_camera,
    read_scene_gt,
    write_scene_camera,
    write_scene_gt,
)


def test_round_trip(tmp_path):
    R = rpy_to_matrix([0.1, -0.2, 0.3])
    gt = {0: [GtPose(1, R, np.array([0.1, -0.05, 0.7]), "cup")], 5: []}
    write_scene_gt(tmp_path / "scene_gt.json", gt)
    raw = json.loads((tmp_path / "scene_gt.json").read_text())
    assert raw["0"][0]["cam_t_m2c"] == pytest.approx([100.0, -50.0, 700.0])
    back = read_scene_gt(tmp_path / "scene_gt.json")
    np.testing.assert_allclose(back[0][0].R_m2c, R)
    np.testing.assert_allclose(back[0][0].t_m2c, [0.1, -0.05, 0.7])
    assert back[0][0].instance == "cup" and back[5] == []
    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    T = make_transform(R, [0.5, 0.2, 1.1])
    write_scene_camera(tmp_path / "scene_camera.json", {3: CameraInfo(K, 0.1, T)})
    cam = read_scene_camera(tmp_path / "scene_camera.json")[3]
    np.testing.assert_allclose(cam.K, K)
    np.testing.assert_allclose(cam.T_cam_world, T)
    assert cam.depth_scale == 0.1


def test_errors(tmp_path):
    p = tmp_path / "scene_gt.json"
    p.write_text('{"0": [\n  {"obj_id": 1,\n')
    with pytest.raises(InputFileError) as e:
        read_scene_gt(p)
    assert e.value.line == 3
    p.write_text(
        json.dumps(
            {"0": [{"obj_id": 1, "cam_R_m2c": [2, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 0]}]}
        )
    )
    with pytest.raises(KnowledgeError, match="not a rotation"):
        read_scene_gt(p)
    p.write_text(json.dumps({"x": []}))
    with pytest.raises(KnowledgeError, match="not an integer"):
        read_scene_gt(p)
    p.write_text(json.dumps({"0": [{"obj_id": 1, "cam_R_m2c": [1, 0, 0], "cam_t_m2c": [0, 0, 0]}]}))
    with pytest.raises(KnowledgeError) as e:
        read_scene_gt(p)
    assert "cam_R_m2c" in e.value.key


def _cam(**kw):
    e = {"cam_K": [500, 0, 320, 0, 500, 240, 0, 0, 1], "depth_scale": 1.0}
    e.update(kw)
    return e


def test_issue12_item8_nan_camera_pose_is_refused(tmp_path):
    import pytest

    from kbtool.errors import InputFileError
    from kbtool.sensors.bop import read_scene_camera

    p = tmp_path / "scene_camera.json"
    p.write_text(
        '{"0": {"cam_K": [500, 0, 320, 0, 500, 240, 0, 0, 1], '
        '"cam_R_w2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_w2c": [NaN, 0, 0]}}'
    )
    with pytest.raises(InputFileError) as e:
        read_scene_camera(p)
    assert e.value.code == "not-finite" and e.value.path == p


def test_issue12_item9_scene_camera_bad_bytes_depth_and_numbers(tmp_path):
    import json

    import pytest

    from kbtool.errors import InputFileError, KnowledgeError
    from kbtool.sensors.bop import read_scene_camera, read_scene_gt

    p = tmp_path / "scene_camera.json"
    p.write_bytes(b'{"0": {"cam_K": [1, 0, 0, 0, 1, 0, 0, 0, 1], "x": "\xff"}}')
    with pytest.raises(InputFileError) as e:
        read_scene_camera(p)
    assert (e.value.code, e.value.line) == ("encoding", 1)
    p.write_text('{"0": ' + "[" * 5000 + "]" * 5000 + "}")
    with pytest.raises(InputFileError) as e:
        read_scene_camera(p)
    assert e.value.code == "too-deep"
    p.write_text('{"0": {"cam_K": [' + "1" * 5001 + ", 0, 0, 0, 1, 0, 0, 0, 1]}}")
    with pytest.raises(InputFileError) as e:
        read_scene_camera(p)
    assert e.value.code == "too-long"
    p.write_text('{"' + "1" * 5001 + '": {}}')
    with pytest.raises(KnowledgeError) as e:
        read_scene_camera(p)
    assert e.value.code == "too-long"
    for bad, code, key in [
        (_cam(cam_K=[0] * 9), "singular-calibration", "0.cam_K"),
        (_cam(cam_K=[-5, 0, 3, 0, -5, 2, 0, 0, 1]), "negative-focal-length", "0.cam_K"),
        (_cam(depth_scale="x"), "bad-entry", "0.depth_scale"),
        (_cam(cam_R_w2c=[1, 0, 0, 0, 1, 0, 0, 0, 1]), "missing-key", "0.cam_t_w2c"),
        ([1, 2], "bad-entry", "0"),
    ]:
        p.write_text(json.dumps({"0": bad}))
        with pytest.raises(KnowledgeError) as e:
            read_scene_camera(p)
        assert (e.value.code, e.value.key, e.value.path) == (code, key, p)
    g = tmp_path / "scene_gt.json"
    g.write_text(
        json.dumps(
            {"0": [{"obj_id": 1, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0]}]}
        )
    )
    with pytest.raises(KnowledgeError) as e:
        read_scene_gt(g)
    assert (e.value.code, e.value.key) == ("bad-entry", "0[0].cam_t_m2c")


@pytest.mark.parametrize(
    "entry, key, code",
    [
        ({"depth_scale": 1e300}, "0.depth_scale", "bad-depth-scale"),
        ({"cam_K": [1e308, 0, 320, 0, 500, 240, 0, 0, 1]}, "0.cam_K", "focal-out-of-range"),
        ({"cam_K": [500, 0, 1e300, 0, 500, 240, 0, 0, 1]}, "0.cam_K", None),
        (
            {"cam_R_w2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_w2c": [1e300, 0, 0]},
            "0.cam_t_w2c",
            "translation-out-of-range",
        ),
    ],
)
def test_scene_camera_absurd_finite_numbers_refused(tmp_path, entry, key, code):
    import json
    import warnings

    p = tmp_path / "scene_camera.json"
    p.write_text(json.dumps({"0": {"cam_K": [500, 0, 320, 0, 500, 240, 0, 0, 1]} | entry}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(KnowledgeError) as e:
            read_scene_camera(p)
    assert e.value.key == key and e.value.path == p
    assert code is None or e.value.code == code


def test_scene_gt_translation_1e300_refused(tmp_path):
    import json

    p = tmp_path / "scene_gt.json"
    row = {"obj_id": 1, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 1e300]}
    p.write_text(json.dumps({"3": [row]}))
    with pytest.raises(KnowledgeError) as e:
        read_scene_gt(p)
    assert (e.value.key, e.value.code) == ("3[0].cam_t_m2c", "translation-out-of-range")
