"""kbtool.sensors.bop_dataset: dataset roots with camera.json, models_info.json and scenes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError, KnowledgeError, UsageError
from kbtool.sensors.bop_dataset import (
    is_bop_dataset,
    open_bop_dataset,
    parse_scenes,
    read_camera_json,
    read_models_info,
)
from kbtool.sensors.image_sets import open_image_set

from .bop_fixtures import make_bop_dataset
from .conftest import SAMPLE


@pytest.fixture
def dataset(tmp_path):
    return make_bop_dataset(tmp_path / "ds", SAMPLE)


def test_opens_scenes_with_camera_json_defaults(dataset):
    assert is_bop_dataset(dataset) and not is_bop_dataset(SAMPLE)
    ds = open_bop_dataset(dataset, "test")
    assert [s for s, _ in ds.scenes()] == [48, 49] and len(ds) == 5
    assert ds.default_frames == "independent"
    ref = open_image_set(SAMPLE)
    s48 = ds.scene_sets[48]
    f = s48.load(s48.entries[2])
    g = ref.load(ref.entries[2])
    np.testing.assert_array_equal(f.bgr, g.bgr)
    np.testing.assert_array_equal(f.depth, g.depth)  # depth_scale from camera.json
    np.testing.assert_array_equal(f.camera.K, g.camera.K)  # cam_K from camera.json
    np.testing.assert_allclose(f.T_world_cam, g.T_world_cam)
    s49 = ds.scene_sets[49]
    assert s49.load(s49.entries[0]).T_world_cam is None
    assert ds.models_info[1].diameter == pytest.approx(0.11)
    assert len(ds.models_info[2].symmetries_continuous) == 1


def test_scene_choice(dataset):
    assert list(open_bop_dataset(dataset, scenes=[49]).scene_sets) == [49]
    assert parse_scenes("48,49") == [48, 49] and parse_scenes("47-49") == [47, 48, 49]
    with pytest.raises(UsageError) as e:
        open_bop_dataset(dataset, scenes=[50])
    assert "48, 49" in e.value.hint
    with pytest.raises(UsageError, match="no split 'val'"):
        open_bop_dataset(dataset, "val")
    with pytest.raises(UsageError):
        parse_scenes("a,b")


def test_camera_json_refusals_name_the_key(tmp_path):
    p = tmp_path / "camera.json"
    p.write_text(json.dumps({"fx": 1, "fy": 1, "cx": 1, "width": 4, "height": 4}))
    with pytest.raises(KnowledgeError) as e:
        read_camera_json(p)
    assert e.value.key == "cy"
    p.write_text(json.dumps({"fx": 1, "fy": 1, "cx": 1, "cy": 1, "width": 4, "height": 4}))
    assert read_camera_json(p)["cam_K"] == [1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]


def test_models_info_units_and_refusals(tmp_path):
    p = tmp_path / "models_info.json"
    sym = [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 50, 0, 0, 0, 1]
    p.write_text(json.dumps({"3": {"diameter": 200, "symmetries_discrete": [sym]}}))
    info = read_models_info(p)[3]
    assert info.diameter == pytest.approx(0.2)
    assert info.symmetries_discrete[0, 2, 3] == pytest.approx(0.05)
    p.write_text(json.dumps({"3": {"diameter": 200, "symmetries_discrete": [[1, 2, 3]]}}))
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    assert e.value.key == "3.symmetries_discrete"
    p.write_text(json.dumps({"3": {"symmetries_discrete": []}}))
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    assert e.value.key == "3.diameter"


_json = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers(-5, 500) | st.text(max_size=4),
    lambda c: st.lists(c, max_size=5) | st.dictionaries(st.text(max_size=3), c, max_size=4),
    max_leaves=20,
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.dictionaries(st.sampled_from(["1", "x", "2"]), _json, max_size=3), _json)
def test_arbitrary_json_is_refused_cleanly(tmp_path, info, cam):
    p = tmp_path / "models_info.json"
    p.write_text(json.dumps(info))
    q = tmp_path / "camera.json"
    q.write_text(json.dumps(cam))
    for fn, path in ((read_models_info, p), (read_camera_json, q)):
        try:
            fn(path)
        except KbError:
            pass


@pytest.mark.parametrize("scale", [0, -1, "0.1", None, True])
def test_bad_depth_scale_in_camera_json_names_camera_json_and_the_key(dataset, scale):
    cam = json.loads((dataset / "camera.json").read_text())
    cam["depth_scale"] = scale
    (dataset / "camera.json").write_text(json.dumps(cam))
    with pytest.raises(KnowledgeError) as e:
        open_bop_dataset(dataset, "test")
    assert e.value.path == dataset / "camera.json" and e.value.key == "depth_scale"
    assert "scene_camera" not in e.value.format()
