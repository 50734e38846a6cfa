"""kbtool.sensors.image_sets: the layouts, lazy reading and per-frame errors."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from kbtool.errors import FileTooLargeError, InputFileError, KnowledgeError
from kbtool.io.limits import Limits
from kbtool.sensors.bop import read_scene_gt
from kbtool.sensors.calibration import read_calibration
from kbtool.sensors.image_sets import Frame, FrameError, open_image_set
from kbtool.sensors.images import write_color

from .conftest import ROBOTS, SAMPLE


def test_sample_set():
    s = open_image_set(SAMPLE)
    assert s.layout == "stereo" and len(s) == 10 and s.gt is not None
    frames = list(s)
    assert all(isinstance(f, Frame) for f in frames)
    f = frames[0]
    assert f.bgr.shape == (480, 640, 3) and f.right_bgr.shape == (480, 640, 3)
    assert f.depth.dtype == np.float32 and 0.2 < np.median(f.depth[f.depth > 0]) < 3.0
    assert f.T_world_cam is not None and {g.instance for g in f.gt} >= {"cup", "tea_bottle"}


@pytest.mark.parametrize("layout", ["stereo", "rgbd"])
def test_rendered_sets_round_trip(rendered_sets, humanoid, layout):
    root = rendered_sets[layout]
    s = open_image_set(root)
    assert s.layout == layout and len(s) == 2
    left = read_calibration(humanoid.calibration_path("left"))
    for f in s:
        assert isinstance(f, Frame)
        np.testing.assert_array_equal(f.camera.K, left.K)
        assert f.depth is not None
    gt = read_scene_gt(root / "scene_gt.json")
    for im_id, poses in gt.items():
        assert [g.instance for g in s.gt[im_id]] == [g.instance for g in poses]
        for a, b in zip(s.gt[im_id], poses, strict=True):
            np.testing.assert_allclose(a.T_m2c, b.T_m2c)
    if layout == "stereo":
        assert s.stereo.baseline == pytest.approx(0.07)


def test_bad_frames_are_reported_and_the_rest_kept(tmp_path):
    root = tmp_path / "set"
    shutil.copytree(SAMPLE, root)
    (root / "left" / "000002.jpg").write_bytes((root / "left" / "000002.jpg").read_bytes()[:3000])
    (root / "right" / "000005.jpg").unlink()
    big = np.zeros((2000, 2000, 3), np.uint8)
    write_color(root / "left" / "000007.jpg", big)
    s = open_image_set(root, Limits(max_image_pixels=1_000_000))
    items = list(s)
    errors = {e.im_id: e for e in items if isinstance(e, FrameError)}
    assert set(errors) == {2, 5, 7}
    assert errors[2].path.name == "000002.jpg" and "truncated" in errors[2].error.problem
    assert errors[5].path.name == "000005.jpg" and "does not exist" in errors[5].error.problem
    assert isinstance(errors[7].error, FileTooLargeError)
    assert len([f for f in items if isinstance(f, Frame)]) == 7


def test_missing_calibration_names_the_file(tmp_path):
    root = tmp_path / "set"
    shutil.copytree(SAMPLE, root)
    (root / "right.yaml").unlink()
    with pytest.raises(KnowledgeError) as e:
        open_image_set(root)
    assert "right.yaml" in e.value.problem and e.value.hint


def test_size_mismatch_with_calibration(tmp_path):
    root = tmp_path / "mono"
    (root / "images").mkdir(parents=True)
    shutil.copy(ROBOTS / "kbhumanoid" / "cameras" / "left.yaml", root / "camera.yaml")
    write_color(root / "images" / "a.png", np.zeros((100, 100, 3), np.uint8))
    write_color(root / "images" / "b.png", np.zeros((480, 640, 3), np.uint8))
    s = open_image_set(root)
    assert s.layout == "mono" and s.im_ids == [0, 1]
    items = list(s)
    assert isinstance(items[0], FrameError) and "640x480 was expected" in items[0].error.problem
    assert items[0].error.code == "size-mismatch"
    assert isinstance(items[1], Frame)


def test_issue12_item15_header_mismatch_is_refused_before_decoding(tmp_path):
    """A 4000x3000 PNG whose pixel data is cut off: refused from its header, not decoded."""
    root = tmp_path / "mono"
    (root / "images").mkdir(parents=True)
    shutil.copy(ROBOTS / "kbhumanoid" / "cameras" / "left.yaml", root / "camera.yaml")
    write_color(
        root / "images" / "0.png",
        np.random.default_rng(0).integers(0, 255, (3000, 4000, 3), dtype=np.uint8),
    )
    data = (root / "images" / "0.png").read_bytes()
    (root / "images" / "0.png").write_bytes(data[:4096])  # header intact, pixels gone
    (item,) = list(open_image_set(root))
    assert isinstance(item, FrameError)
    assert item.error.code == "size-mismatch" and "4000x3000" in item.error.problem


def test_issue12_item16_folder_as_scene_camera_and_image(tmp_path):
    root = tmp_path / "rgbd"
    (root / "rgb").mkdir(parents=True)
    (root / "scene_camera.json").mkdir()
    with pytest.raises(InputFileError) as e:
        open_image_set(root)
    assert e.value.code == "not-a-file" and "is a folder" in e.value.problem
    (root / "scene_camera.json").rmdir()
    os.mkfifo(root / "scene_camera.json")
    with pytest.raises(InputFileError) as e:
        open_image_set(root)
    assert e.value.code == "not-a-regular-file" and "FIFO" in e.value.problem


def test_issue12_item10_8bit_and_float_depth_are_refused(tmp_path):
    from PIL import Image

    from kbtool.sensors.images import read_depth

    Image.fromarray(np.full((4, 5), 200, np.uint8)).save(tmp_path / "d8.png")
    Image.fromarray(np.full((4, 5), 0.8, np.float32)).save(tmp_path / "df.tiff")
    for name, kind in (("d8.png", "8-bit"), ("df.tiff", "floating-point")):
        with pytest.raises(InputFileError) as e:
            read_depth(tmp_path / name, 10**6)
        assert e.value.code == "depth-units" and kind in e.value.problem
    Image.fromarray(np.full((4, 5), 70000, np.int32)).save(tmp_path / "d32.tiff")
    with pytest.raises(InputFileError, match="outside 0..65535"):
        read_depth(tmp_path / "d32.tiff", 10**6)


def test_not_a_set(tmp_path):
    with pytest.raises(InputFileError, match="not an image set"):
        open_image_set(tmp_path)
    (tmp_path / "rgb").mkdir()
    with pytest.raises(KnowledgeError, match="scene_camera.json"):
        open_image_set(tmp_path)


def test_issue12_item16_folder_or_fifo_named_like_a_frame_or_calibration(tmp_path):
    root = tmp_path / "mono"
    (root / "images").mkdir(parents=True)
    shutil.copy(ROBOTS / "kbhumanoid" / "cameras" / "left.yaml", root / "camera.yaml")
    write_color(root / "images" / "000000.png", np.zeros((480, 640, 3), np.uint8))
    (root / "images" / "000001.png").mkdir()
    os.mkfifo(root / "images" / "000002.png")
    items = list(open_image_set(root))
    assert isinstance(items[0], Frame)
    assert [(i.im_id, i.error.code) for i in items[1:]] == [
        (1, "not-a-file"),
        (2, "not-a-regular-file"),
    ]
    (root / "camera.yaml").unlink()
    (root / "camera.yaml").mkdir()
    with pytest.raises(InputFileError) as e:
        open_image_set(root)
    assert e.value.code == "not-a-file" and "calibration file" in e.value.problem
