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
    p.write_text(json.dumps({"0": [{"obj_id": 1, "cam_R_m2c": [2, 0, 0, 0, 1, 0, 0, 0, 1],
                                    "cam_t_m2c": [0, 0, 0]}]}))
    with pytest.raises(KnowledgeError, match="not a rotation"):
        read_scene_gt(p)
    p.write_text(json.dumps({"x": []}))
    with pytest.raises(KnowledgeError, match="not an integer"):
        read_scene_gt(p)
    p.write_text(json.dumps({"0": [{"obj_id": 1, "cam_R_m2c": [1, 0, 0], "cam_t_m2c": [0, 0, 0]}]}))
    with pytest.raises(KnowledgeError) as e:
        read_scene_gt(p)
    assert "cam_R_m2c" in e.value.key
