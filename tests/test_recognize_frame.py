"""kbtool.tasks.recognize_frame: one in-memory frame recognised as a set recognises it."""

from __future__ import annotations

import re
import textwrap

import numpy as np
import pytest

import kbtool
from kbtool.errors import UsageError
from kbtool.sensors.image_sets import open_image_set
from kbtool.tasks.recognize_frame import depth_frame, recognize, rgbd_frame, stereo_frame
from kbtool.tasks.recognize_set import recognize_set
from kbtool.vision.recognition import RecognitionOptions

from .conftest import REPO, SAMPLE

OPTS = RecognitionOptions(objects=["cup"], particles=120, iterations=4, seed=7)


def _first(path):
    s = open_image_set(path)
    s.entries = s.entries[:1]
    return s, next(iter(s))


def _same(a, b):
    assert [o.instance for o in a.objects] == [o.instance for o in b.objects]
    for x, y in zip(a.objects, b.objects, strict=True):
        np.testing.assert_array_equal(x.T_world_object, y.T_world_object)
        assert x.recognized == y.recognized


def test_the_facade_docstring_example_runs(monkeypatch, capsys):
    block = re.search(r"::\n\n(.*?)\n\n(?=\S)", kbtool.__doc__ or "", flags=re.S)
    assert block is not None
    monkeypatch.chdir(REPO)  # the example's paths are relative to a checkout
    exec(textwrap.dedent(block.group(1)), {"kbtool": kbtool})
    assert capsys.readouterr().out.startswith("cup ")


def test_a_numpy_stereo_pair_gives_the_sets_result(kitchen_kb):
    s, f = _first(SAMPLE)
    frame = stereo_frame(
        np.array(f.bgr), np.array(f.right_bgr), f.stereo, T_world_cam=f.T_world_cam, im_id=f.im_id
    )
    _same(recognize(kitchen_kb, frame, OPTS), recognize_set(kitchen_kb, s, OPTS).frames[0])


def test_an_rgbd_frame_gives_the_sets_result(kitchen_kb, rendered_sets):
    s, f = _first(rendered_sets["rgbd"])
    frame = rgbd_frame(f.bgr, f.depth, f.camera, T_world_cam=f.T_world_cam, im_id=f.im_id)
    _same(recognize(kitchen_kb, frame, OPTS), recognize_set(kitchen_kb, s, OPTS).frames[0])


def test_a_depth_only_frame_is_scored_by_shape_alone(kitchen_kb, rendered_sets):
    _, f = _first(rendered_sets["rgbd"])
    frame = depth_frame(f.depth, f.camera, T_world_cam=f.T_world_cam, im_id=f.im_id)
    result = kbtool.recognize(kitchen_kb, frame, OPTS)
    cup = result.objects[0]
    assert cup.instance == "cup" and np.all(np.isfinite(cup.T_world_object))
    assert "color" not in cup.likelihoods and "shape" in cup.likelihoods


def test_bad_arrays_are_usage_errors(kitchen_kb):
    _, f = _first(SAMPLE)
    cam = f.camera
    with pytest.raises(UsageError, match="uint8"):
        rgbd_frame(f.bgr.astype(np.float32), np.zeros((cam.height, cam.width)), cam)
    with pytest.raises(UsageError, match="NaN"):
        depth_frame(np.full((cam.height, cam.width), np.nan), cam)
    with pytest.raises(UsageError, match="float"):
        depth_frame(np.zeros((cam.height, cam.width), np.uint16), cam)
    with pytest.raises(UsageError, match="4, 4"):
        depth_frame(np.zeros((cam.height, cam.width)), cam, T_world_cam=np.eye(3))
    frame = depth_frame(np.zeros((cam.height, cam.width)), cam)
    with pytest.raises(UsageError, match="sequence"):
        recognize(kitchen_kb, frame, RecognitionOptions(objects=["cup"], frames="sequence"))


def test_paths_may_be_str_everywhere():
    kitchen = str(REPO / "knowledge" / "kitchen")
    assert kbtool.validate(kitchen).exit_code() == 0
    assert kbtool.load_knowledge(kitchen).environment.name == "kitchen"
    assert len(kbtool.open_image_set(str(SAMPLE))) > 0
    assert kbtool.read_scenario(kitchen + "/scenarios/paper_demo.yaml").steps
    assert kbtool.load_robot(str(REPO / "robots" / "kbhumanoid.yaml")).profile.name
    assert kbtool.PlanRequest(instance="cup", motion="wash", images=str(SAMPLE)).images == SAMPLE


def test_the_frames_howto_runs_as_written(monkeypatch, capsys):
    page = (REPO / "docs" / "howto" / "frames.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```$", page, flags=re.M | re.S)
    assert len(blocks) == 2
    monkeypatch.chdir(REPO)
    scope: dict = {}
    for block in blocks:
        exec(block, scope)
    assert capsys.readouterr().out.startswith("True ")
    assert scope["kb2"].environment.name == "my_kitchen"
    assert scope["opened"].instance("water_outlet").instance.configuration["lever_joint"] == 0.5
