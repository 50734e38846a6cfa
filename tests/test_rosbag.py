"""kbtool.sensors.rosbag: ROS 1 and ROS 2 bags (written by rosbags' writers) as image sets."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import InputFileError, KbError, UsageError
from kbtool.sensors.image_sets import FrameError, open_image_set
from kbtool.sensors.rosbag import BagOptions, bag_paths, open_bag
from kbtool.sensors.rosbag_topics import BagTopics

from .conftest import SAMPLE
from .rosbag_fixtures import PERIOD, T0, write_sample_bag


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("bags")
    return {
        "ros1": write_sample_bag(d / "rec.bag", SAMPLE, ros1=True),
        "ros2": write_sample_bag(d / "rec2", SAMPLE, ros1=False),
        "mcap": write_sample_bag(d / "rec_mcap", SAMPLE, ros1=False, storage="mcap"),
    }


@pytest.mark.parametrize("kind", ["ros1", "ros2", "mcap"])
def test_frames_equal_the_folder_set(bags, kind):
    ref = open_image_set(SAMPLE)
    s = open_bag(bags[kind])
    assert s.topics.right == "/stereo/right/image_raw"
    assert s.topics.depth == "/camera/depth/image_rect"
    assert s.topics.camera_info == "/stereo/left/camera_info"
    assert s.layout == "bag" and s.default_frames == "sequence"
    assert s.stereo is not None and s.stereo.baseline == pytest.approx(ref.stereo.baseline)
    frames = list(s)
    assert [f.im_id for f in frames] == [0, 1, 2]
    for f in frames:
        assert not isinstance(f, FrameError)
        g = ref.load(ref.entries[f.im_id])
        np.testing.assert_array_equal(f.bgr, g.bgr)
        np.testing.assert_array_equal(f.right_bgr, g.right_bgr)
        np.testing.assert_array_equal(f.depth, g.depth)
        # the pose went through /tf (world -> base_link) and /tf_static (base_link -> camera)
        np.testing.assert_allclose(f.T_world_cam, g.T_world_cam, atol=1e-12)
        assert f.stamp == pytest.approx(T0 + f.im_id * PERIOD, abs=1e-6)
    assert s.load(s.entries[1]).im_id == 1


def test_ros2_storage_file_means_its_folder(bags):
    db = next(bags["ros2"].glob("*.db3"))
    assert bag_paths(db) == [bags["ros2"]]
    with pytest.raises(InputFileError, match="not a ROS bag"):
        bag_paths(SAMPLE)


def test_every_start_end(bags):
    s = open_bag(bags["ros1"], BagOptions(every=2))
    assert s.im_ids == [0, 2]
    s = open_bag(bags["ros1"], BagOptions(start=0.05, end=0.15))
    assert s.im_ids == [1]


def test_sync_tolerance_drops_unpartnered_frames(tmp_path):
    p = write_sample_bag(tmp_path / "late.bag", SAMPLE, ros1=True, frames=2, right_offset=0.03)
    assert len(open_bag(p, BagOptions(tolerance=0.05))) == 2
    s = open_bag(p, BagOptions(tolerance=0.01))
    assert len(s) == 0 and s.skipped == 2


def test_compressed_images_and_16uc1_depth(tmp_path):
    p = write_sample_bag(
        tmp_path / "c.bag", SAMPLE, ros1=True, frames=1, compressed=True, depth_encoding="16UC1"
    )
    ref = open_image_set(SAMPLE)
    (f,) = list(open_bag(p))
    g = ref.load(ref.entries[0])
    # JPEG decoders may differ by a grey level; depth is rounded to whole millimetres
    assert np.abs(f.bgr.astype(int) - g.bgr).max() <= 2
    assert np.abs(f.depth - g.depth).max() <= 0.0005 + 1e-6


def test_without_tf_the_pose_is_unknown(tmp_path):
    p = write_sample_bag(tmp_path / "notf.bag", SAMPLE, ros1=True, frames=1, tf=False)
    s = open_bag(p)
    assert s.tf is None
    (f,) = list(s)
    assert f.T_world_cam is None
    s = open_bag(p, BagOptions(world_frame="map"))
    assert s.tf is None


def test_topic_errors_name_the_option(bags):
    with pytest.raises(UsageError) as e:
        open_bag(bags["ros1"], BagOptions(topics=BagTopics(left="/nope")))
    assert e.value.key == "--left" and "/stereo/left/image_raw" in e.value.hint
    with pytest.raises(UsageError) as e:
        open_bag(bags["ros1"], BagOptions(topics=BagTopics(depth="/stereo/left/camera_info")))
    assert e.value.key == "--depth"


def test_camera_info_file_instead_of_topic(bags):
    s = open_bag(bags["ros2"], BagOptions(camera_info_file=SAMPLE / "left.yaml"))
    assert s.camera.K[0, 0] == 450.0


def test_recognition_equals_the_folder_set(bags, kitchen_kb):
    from kbtool.tasks.recognize_set import recognize_set
    from kbtool.vision.recognition import RecognitionOptions

    opts = RecognitionOptions(objects=["cup"], particles=120, iterations=4, seed=3)
    ref = open_image_set(SAMPLE)
    ref.entries = ref.entries[:2]
    want = recognize_set(kitchen_kb, ref, opts, frames="sequence", timings=False)
    for kind in ("ros1", "mcap"):
        s = open_bag(bags[kind], BagOptions(end=0.15))
        got = recognize_set(kitchen_kb, s, opts, timings=False)
        assert [r.im_id for r in got.frames] == [0, 1]
        for a, b in zip(got.frames, want.frames, strict=True):
            assert a.stamp is not None and b.stamp is None
            np.testing.assert_allclose(
                a.objects[0].T_world_object, b.objects[0].T_world_object, atol=1e-9
            )
        frames = got.to_dict(kitchen_kb, s)["frames"]
        assert json.loads(json.dumps(frames))[1]["stamp"] == pytest.approx(T0 + PERIOD)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.binary(max_size=300))
def test_arbitrary_bytes_are_refused_cleanly(tmp_path, data):
    p = tmp_path / "junk.bag"
    p.write_bytes(b"#ROSBAG V2.0\n" + data if data[:1] == b"\0" else data)
    with pytest.raises(KbError):
        open_bag(p)


def test_truncated_bag_is_refused(bags, tmp_path):
    data = bags["ros1"].read_bytes()
    p = tmp_path / "cut.bag"
    p.write_bytes(data[: len(data) // 3])
    with pytest.raises(KbError):
        s = open_bag(p)
        for f in s:
            if isinstance(f, FrameError):
                raise f.error
