"""kbtool.sensors.bop_dataset: dataset roots with camera.json, models_info.json and scenes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import InputFileError, KbError, KnowledgeError, UsageError
from kbtool.sensors.bop_dataset import (
    SceneSelection,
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
    assert parse_scenes("48,49") == SceneSelection(((48, 49),))
    assert parse_scenes("47-49,51") == SceneSelection(((47, 49), (51, 51)))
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


def test_scenes_huge_range_bounded_without_expanding(dataset):
    import tracemalloc

    tracemalloc.start()
    sel = parse_scenes("0-100000000000,5")
    assert sel is not None and sel.count() == 100000000001
    assert 99_999_999_999 in sel and 100_000_000_001 not in sel
    with pytest.raises(UsageError) as e:
        open_bop_dataset(dataset, scenes=parse_scenes("0-100000000"))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 20_000_000  # a list of 1e8 ids would be gigabytes
    assert e.value.key == "--scenes" and "no scene 0" in e.value.problem
    with pytest.raises(UsageError, match="no scene 50"):
        open_bop_dataset(dataset, scenes=parse_scenes("48-100000000000"))
    assert list(open_bop_dataset(dataset, scenes=parse_scenes("48-49")).scene_sets) == [48, 49]


@pytest.mark.parametrize("text", ["50-48", "1,3-2"])
def test_scenes_reversed_range_is_a_usage_error(text):
    with pytest.raises(UsageError) as e:
        parse_scenes(text)
    assert e.value.key == "--scenes" and "ends before it starts" in e.value.problem


@pytest.mark.parametrize("text", ["²", "٤٨", "4 8", "-1", "1e3", "0x10", "9" * 13, "1--2"])
def test_scenes_option_takes_ascii_digits_only(text):
    with pytest.raises(UsageError) as e:
        parse_scenes(text)
    assert e.value.key == "--scenes"


def test_scene_folder_names_ascii_digits_only(dataset):
    import shutil

    split = dataset / "test"
    for name in ("²", "٤٨", "４８"):  # str.isdigit() accepts these; int() of "²" fails
        shutil.copytree(split / "000049", split / name)
    ds = open_bop_dataset(dataset, "test")
    assert sorted(ds.scene_sets) == [48, 49]  # "٤٨" does not shadow scene 48
    assert ds.scene_sets[48].root == split / "000048"
    shutil.copytree(split / "000049", split / "48")
    with pytest.raises(InputFileError) as e:
        open_bop_dataset(dataset, "test")
    assert e.value.code == "duplicate-scene" and "000048" in e.value.problem


def test_models_info_symmetry_product_capped_with_located_error(tmp_path):
    import tracemalloc

    p = tmp_path / "models_info.json"
    rot = [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]
    cont = [{"axis": [0, 0, 1], "offset": [0, 0, 0]}] * 3
    p.write_text(
        json.dumps(
            {
                "1": {
                    "diameter": 100,
                    "symmetries_discrete": [rot] * 300,
                    "symmetries_continuous": cont,
                }
            }
        )
    )
    tracemalloc.start()
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 20_000_000
    assert (e.value.code, e.value.key, e.value.path) == (
        "too-many-symmetries",
        "1.symmetries_continuous",
        p,
    )
    assert "284445" in e.value.problem
    p.write_text(json.dumps({"1": {"diameter": 100, "symmetries_discrete": [rot] * 5000}}))
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    assert (e.value.code, e.value.key) == ("too-many-symmetries", "1.symmetries_discrete")
    # a real object's set (T-LESS: a few discrete, one continuous) is well under the cap
    p.write_text(
        json.dumps(
            {
                "1": {
                    "diameter": 100,
                    "symmetries_discrete": [rot] * 3,
                    "symmetries_continuous": cont[:1],
                }
            }
        )
    )
    assert len(read_models_info(p)[1].symmetries_discrete) == 3


@pytest.mark.parametrize("axis", [[0, 0, 0], [1e-320, 0, 0]])
def test_models_info_zero_axis_refused_with_file_and_key(tmp_path, axis):
    p = tmp_path / "models_info.json"
    cont = [{"axis": [0, 0, 1], "offset": [0, 0, 0]}, {"axis": axis, "offset": [0, 0, 0]}]
    p.write_text(json.dumps({"7": {"diameter": 100, "symmetries_continuous": cont}}))
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    assert (e.value.code, e.value.key, e.value.path) == (
        "zero-axis",
        "7.symmetries_continuous[1].axis",
        p,
    )


def test_models_info_discrete_symmetry_must_be_rigid(tmp_path):
    p = tmp_path / "models_info.json"
    p.write_text(json.dumps({"2": {"diameter": 100, "symmetries_discrete": [[2] * 16]}}))
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    assert (e.value.code, e.value.key) == ("not-a-rigid-transform", "2.symmetries_discrete[0]")
    p.write_text(json.dumps({"٣": {"diameter": 100}}))
    with pytest.raises(KnowledgeError) as e:
        read_models_info(p)
    assert e.value.key == "٣.obj_id"


@pytest.mark.parametrize(
    "key, value, code",
    [
        ("fx", 1e308, "focal-out-of-range"),
        ("cx", 1e300, "principal-point-out-of-range"),
        ("depth_scale", 1e300, "bad-depth-scale"),
        ("depth_scale", 0.0, "bad-depth-scale"),
        ("width", 1e300, "bad-image-size"),
    ],
)
def test_camera_json_absurd_numbers_refused(tmp_path, key, value, code):
    p = tmp_path / "camera.json"
    cam = {"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480}
    p.write_text(json.dumps(cam | {key: value}))
    with pytest.raises(KnowledgeError) as e:
        read_camera_json(p)
    assert e.value.code == code and e.value.path == p and key in str(e.value.key)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 60), st.integers(0, 60)).map(sorted),
        min_size=1,
        max_size=6,
    ),
    st.integers(0, 70),
)
def test_fuzzed_scene_ranges_match_their_expansion(pairs, probe):
    text = ",".join(f"{lo}-{hi}" if lo != hi else f"{lo}" for lo, hi in pairs)
    sel = parse_scenes(text)
    ids = {i for lo, hi in pairs for i in range(lo, hi + 1)}
    assert sel is not None and sel.count() == len(ids)
    assert (probe in sel) == (probe in ids)
    found = set(range(0, 70, 3))
    missing = sorted(ids - found)
    assert sel.first_missing(found) == (missing[0] if missing else None)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=30))
def test_fuzzed_scenes_text_is_a_selection_or_a_usage_error(text):
    try:
        sel = parse_scenes(text)
    except UsageError as e:
        assert e.key == "--scenes"
        return
    assert sel is None or all(0 <= lo <= hi for lo, hi in sel.ranges)


_number = st.floats(allow_nan=False, allow_infinity=False) | st.sampled_from([0, 1, -1, 1e-320])


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    n_disc=st.integers(0, 400),
    n_cont=st.integers(0, 20),
    axis=st.lists(_number, min_size=3, max_size=3),
    offset=st.lists(_number, min_size=3, max_size=3),
)
def test_fuzzed_symmetries_give_a_bounded_set_or_a_located_refusal(
    tmp_path, n_disc, n_cont, axis, offset
):
    from kbtool.evaluation.bop_recall import symmetry_transforms
    from kbtool.sensors.bop_models_info import MAX_SYMMETRY_TRANSFORMS

    p = tmp_path / "models_info.json"
    rot = [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]
    cont = [{"axis": axis, "offset": offset}] * n_cont
    p.write_text(
        json.dumps(
            {
                "4": {
                    "diameter": 50,
                    "symmetries_discrete": [rot] * n_disc,
                    "symmetries_continuous": cont,
                }
            }
        )
    )
    try:
        info = read_models_info(p)[4]
    except KnowledgeError as e:
        assert e.path == p and e.key.startswith("4.") and e.code
        return
    syms = symmetry_transforms(info.symmetries_discrete, info.symmetries_continuous)
    assert len(syms) <= MAX_SYMMETRY_TRANSFORMS and np.all(np.isfinite(syms))


def test_scene_principal_point_far_outside_the_image_is_reported_for_its_frame(dataset):
    from kbtool.sensors.image_sets import FrameError

    p = dataset / "test" / "000049" / "scene_camera.json"
    cams = json.loads(p.read_text())
    cams["1"]["cam_K"] = [500, 0, 1e6, 0, 500, 240, 0, 0, 1]
    p.write_text(json.dumps(cams))
    s49 = open_bop_dataset(dataset, scenes=[49]).scene_sets[49]
    frames = list(s49)
    assert not isinstance(frames[0], FrameError)
    bad = frames[1]
    assert isinstance(bad, FrameError)
    assert (bad.error.code, bad.error.key, bad.error.path) == (
        "principal-point-out-of-range",
        "1.cam_K",
        p,
    )


@pytest.mark.parametrize("scale", [0, -1, "0.1", None, True])
def test_bad_depth_scale_in_camera_json_names_camera_json_and_the_key(dataset, scale):
    cam = json.loads((dataset / "camera.json").read_text())
    cam["depth_scale"] = scale
    (dataset / "camera.json").write_text(json.dumps(cam))
    with pytest.raises(KnowledgeError) as e:
        open_bop_dataset(dataset, "test")
    assert e.value.path == dataset / "camera.json" and e.value.key == "depth_scale"
    assert "scene_camera" not in e.value.format()
