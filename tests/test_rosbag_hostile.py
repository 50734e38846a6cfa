"""kbtool.sensors.rosbag on hostile and broken bags: each bad message is reported at its frame.

A NaN /tf, a damaged Image message, a CompressedImage whose header claims
30000 x 30000 pixels: each is refused for its frame (a :class:`FrameError`
naming the topic) while the other frames of the bag load, for ROS 1, ROS 2
sqlite3 and ROS 2 mcap bags alike.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError, KnowledgeError, UsageError
from kbtool.sensors.image_sets import FrameError
from kbtool.sensors.rosbag import BagOptions, open_bag

from .conftest import SAMPLE
from .rosbag_fixtures import lie_about_data_length, png_header_claiming, write_sample_bag

LEFT = "/stereo/left/image_raw"
DEPTH = "/camera/depth/image_rect"
KINDS = {
    "ros1": {"ros1": True},
    "sqlite3": {"ros1": False},
    "mcap": {"ros1": False, "storage": "mcap"},
}


def _bag(tmp_path, kind="ros1", **kw):
    name = "rec.bag" if kind == "ros1" else f"rec_{kind}"
    return write_sample_bag(tmp_path / name, SAMPLE, **KINDS[kind], **kw)


def _load_all(s):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow or invalid-value warning
        return list(s)


IDENTITY_Q = [0.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize(
    "translation, quaternion",
    [
        ([0.0, 0.0, 1.0], [np.nan, 0.0, 0.0, 1.0]),  # NaN quaternion
        ([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]),  # all-zero quaternion
        ([0.0, 0.0, 1.0], [1e-310, 0.0, 0.0, 0.0]),  # denormal quaternion
        ([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 2.0]),  # not a unit quaternion
        ([np.nan, 0.0, 1.0], IDENTITY_Q),  # NaN translation
        ([np.inf, 0.0, 1.0], IDENTITY_Q),  # infinite translation
        ([1e300, 0.0, 1.0], IDENTITY_Q),  # absurd but finite translation (item 10)
    ],
)
def test_tf_nan_quaternion_refused_at_topic_other_frames_processed(
    tmp_path, translation, quaternion
):
    p = _bag(tmp_path, tf_override={1: (translation, quaternion)})
    frames = _load_all(open_bag(p))
    assert [f.im_id for f in frames] == [0, 1, 2]
    bad = frames[1]
    assert isinstance(bad, FrameError)
    assert (bad.error.key, bad.error.code) == ("/tf", "bad-transform")
    assert bad.error.path == p and "base_link" in bad.error.problem
    for f in (frames[0], frames[2]):
        assert not isinstance(f, FrameError)
        assert f.T_world_cam is not None and np.all(np.isfinite(f.T_world_cam))


def test_tf_translation_1e300_refused_not_overflowing(tmp_path):
    p = _bag(tmp_path, frames=2, tf_override={0: ([1e300, 1e300, 1e300], IDENTITY_Q)})
    frames = _load_all(open_bag(p))
    assert isinstance(frames[0], FrameError) and "1e+300" in frames[0].error.problem
    assert not isinstance(frames[1], FrameError)


@pytest.mark.parametrize("kind", list(KINDS))
def test_compressed_png_over_pixel_cap_refused_from_header(tmp_path, kind):
    png = png_header_claiming(30000, 30000)
    assert len(png) < 10_000  # 2.7 GB once decoded
    p = _bag(tmp_path, kind, compressed=True, left_data={1: png})
    frames = _load_all(open_bag(p))
    bad = frames[1]
    assert isinstance(bad, FrameError)
    assert (bad.error.key, bad.error.code) == (LEFT, "too-many-pixels")
    assert "30000x30000" in bad.error.problem
    assert not isinstance(frames[0], FrameError) and not isinstance(frames[2], FrameError)


def test_compressed_image_under_the_cap_and_the_cap_from_limits(tmp_path):
    from kbtool.io.limits import Limits

    p = _bag(tmp_path, frames=1, compressed=True)
    (f,) = _load_all(open_bag(p))
    assert not isinstance(f, FrameError)
    (f,) = _load_all(open_bag(p, limits=Limits(max_image_pixels=640 * 480 - 1)))
    assert isinstance(f, FrameError) and f.error.code == "too-many-pixels"


def test_depth_message_shared_by_two_colour_frames(tmp_path):
    # colour at 10 Hz, depth at 5 Hz: frames 0 and 1 share depth 0, frames 2 and 3 depth 2
    p = _bag(tmp_path, frames=4, stereo=False, depth_every=2)
    s = open_bag(p, BagOptions(tolerance=0.15))
    assert s.skipped == 0 and s.im_ids == [0, 1, 2, 3]
    assert s.entries[0].depth == s.entries[1].depth != s.entries[2].depth == s.entries[3].depth
    frames = _load_all(s)
    assert not any(isinstance(f, FrameError) for f in frames)
    np.testing.assert_array_equal(frames[0].depth, frames[1].depth)
    np.testing.assert_array_equal(frames[2].depth, frames[3].depth)
    assert s.load(s.entries[1]).depth is not None
    # a tight tolerance still drops the colour frames without a depth message of their own
    assert open_bag(p, BagOptions(tolerance=0.01)).im_ids == [0, 2]


def test_no_camera_info_topic_is_a_usage_error_naming_the_option(tmp_path):
    p = _bag(tmp_path, frames=1, camera_info=False, stereo=False)
    with pytest.raises(UsageError) as e:
        open_bag(p)
    assert e.value.key == "--camera-info" and "no CameraInfo topic" in e.value.problem
    s = open_bag(p, BagOptions(camera_info_file=SAMPLE / "left.yaml"))
    assert not isinstance(_load_all(s)[0], FrameError)
    (tmp_path / "stereo").mkdir()
    q = _bag(tmp_path / "stereo", frames=1, camera_info=False)
    with pytest.raises(UsageError) as e:
        open_bag(q, BagOptions(camera_info_file=SAMPLE / "left.yaml"))
    assert e.value.key == "--right-camera-info"


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("topic", [LEFT, DEPTH])
def test_damaged_image_message_reported_other_frames_processed(tmp_path, kind, topic):
    n = 640 * 480 * (3 if topic == LEFT else 4)

    def damage(tp, k, raw):
        return lie_about_data_length(raw, n) if (tp, k) == (topic, 1) else raw

    p = _bag(tmp_path, kind, mutate=damage)
    frames = _load_all(open_bag(p))
    assert [f.im_id for f in frames] == [0, 1, 2]
    bad = frames[1]
    assert isinstance(bad, FrameError)
    assert (bad.error.key, bad.error.code, bad.error.path) == (topic, "bad-message", p)
    # the detail (the lying length, 4294967295) is the bag reader's words, which differ
    # between rosbags versions: kbtool's part is the located, per-frame refusal
    assert "cannot be read" in bad.error.problem
    assert not isinstance(frames[0], FrameError) and not isinstance(frames[2], FrameError)


def test_stereo_baseline_of_camera_info_topics_follows_the_shared_policy(tmp_path):
    from dataclasses import replace

    from kbtool.sensors.image_sets import open_image_set

    rig = open_image_set(SAMPLE).stereo
    P = rig.right.P.copy()
    P[0, 3] = -P[0, 0] * 1e-12  # |T| = 1e-12 m
    p = write_sample_bag(
        tmp_path / "b.bag", SAMPLE, ros1=True, frames=1, right_calibration=replace(rig.right, P=P)
    )
    with pytest.raises(KnowledgeError) as e:
        open_bag(p)
    assert (e.value.code, e.value.key, e.value.path) == (
        "bad-baseline",
        "/stereo/right/camera_info",
        p,
    )


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    k=st.integers(0, 2),
    at=st.integers(0, 200),
    value=st.binary(min_size=1, max_size=8),
    topic=st.sampled_from([LEFT, DEPTH, "/tf", "/stereo/left/camera_info"]),
    kind=st.sampled_from(list(KINDS)),
)
def test_fuzzed_messages_give_frames_or_located_errors(tmp_path_factory, k, at, value, topic, kind):
    """Bytes of one message overwritten: every frame is a Frame or a located FrameError."""
    base = tmp_path_factory.mktemp("fuzz")

    def damage(tp, j, raw):
        if (tp, j) != (topic, k):
            return raw
        i = min(at, len(raw) - 1)
        return raw[:i] + value + raw[i + len(value) :]

    p = _bag(base, kind, stereo=False, mutate=damage)
    try:
        frames = _load_all(open_bag(p))
    except KbError:
        return
    assert len(frames) <= 3
    for f in frames:
        if isinstance(f, FrameError):
            assert isinstance(f.error, KbError) and f.error.key
        else:
            assert np.all(np.isfinite(f.bgr.astype(float)))
            if f.T_world_cam is not None:
                assert np.all(np.isfinite(f.T_world_cam))


@pytest.mark.parametrize("kind, value", [("ros1", 0xFFFFFFF0), ("ros1", 16), ("mcap", 2**40)])
def test_record_length_lie_loses_only_that_message(tmp_path, kind, value):
    from .rosbag_fixtures import lie_about_record_length, mark_message

    def mark(tp, k, raw):
        return mark_message(raw) if (tp, k) == (LEFT, 1) else raw

    p = _bag(tmp_path, kind, mutate=mark)
    f = p if kind == "ros1" else next(p.glob("*.mcap"))
    lie_about_record_length(f, kind, value)
    s = open_bag(p)
    frames = _load_all(s)
    good = [f for f in frames if not isinstance(f, FrameError)]
    assert len(good) >= 2  # the colour messages before and after the bad record
    if len(frames) == 2:  # the bad record was lost while indexing: it is recorded
        assert s.unreadable and s.unreadable[0].code == "bad-record"
    else:  # the reader returned the message, and its deserialisation failed
        assert isinstance(frames[1], FrameError)


class _Compressed:
    """A CompressedImage-like message."""

    def __init__(self, data: bytes, fmt: str = "png"):
        self.format = fmt
        self.data = np.frombuffer(data, dtype=np.uint8)


@settings(max_examples=300, deadline=None)
@given(
    w=st.integers(0, 2**32 - 1),
    h=st.integers(0, 2**32 - 1),
    cut=st.integers(0, 200),
    depth=st.booleans(),
)
def test_fuzzed_compressed_headers_give_an_image_within_the_cap_or_a_located_error(
    w, h, cut, depth
):
    from kbtool.sensors.ros_images import decode_color, decode_depth

    data = png_header_claiming(w, h)
    data = data[: len(data) - cut] if cut < len(data) else data
    try:
        img = (decode_depth if depth else decode_color)(_Compressed(data), LEFT, 10_000)
    except KbError as e:
        assert e.key == LEFT and e.code
        return
    assert img.shape[0] * img.shape[1] <= 10_000


@settings(max_examples=500, deadline=None)
@given(
    st.lists(
        st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, 1.0, 1e-310, 1e300]),
        min_size=7,
        max_size=7,
    )
)
def test_fuzzed_transforms_give_a_rigid_transform_or_a_located_refusal(v):
    from types import SimpleNamespace as NS

    from kbtool.sensors.tf_tree import transform_from_msg

    tr = NS(translation=NS(x=v[0], y=v[1], z=v[2]), rotation=NS(x=v[3], y=v[4], z=v[5], w=v[6]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            T = transform_from_msg(tr, "/tf", "cam")
        except KbError as e:
            assert (e.key, e.code) == ("/tf", "bad-transform")
            return
    assert np.all(np.isfinite(T)) and np.abs(T[:3, 3]).max() <= 1e6
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)


@pytest.fixture(scope="module")
def clean_bags(tmp_path_factory):
    d = tmp_path_factory.mktemp("clean")
    return {
        "ros1": write_sample_bag(d / "c.bag", SAMPLE, ros1=True, frames=2, stereo=False),
        "mcap": write_sample_bag(d / "c_mcap", SAMPLE, ros1=False, storage="mcap", frames=2),
    }


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    kind=st.sampled_from(["ros1", "mcap"]),
    edits=st.lists(st.tuples(st.floats(0, 1), st.binary(min_size=1, max_size=8)), max_size=4),
)
def test_fuzzed_bag_files_give_frames_or_located_errors(clean_bags, tmp_path_factory, kind, edits):
    """Bytes anywhere in the bag file overwritten (records, lengths, chunks, indexes)."""
    import shutil

    src = clean_bags[kind]
    dst = tmp_path_factory.mktemp("edit") / src.name
    if src.is_dir():
        shutil.copytree(src, dst)
        f = next(dst.glob("*.mcap"))
    else:
        shutil.copy(src, dst)
        f = dst
    b = bytearray(f.read_bytes())
    for where, value in edits:
        i = int(where * (len(b) - len(value)))
        b[i : i + len(value)] = value
    f.write_bytes(bytes(b))
    try:
        s = open_bag(dst)
        frames = _load_all(s)
    except KbError:
        return
    assert all(isinstance(f.error, KbError) for f in frames if isinstance(f, FrameError))
