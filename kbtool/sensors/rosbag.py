"""ROS bags as image sets: ROS 1 ``.bag`` and ROS 2 (folder, ``.db3``, ``.mcap``) via ``rosbags``.

Topics (``sensor_msgs/Image`` or ``CompressedImage``, ``sensor_msgs/CameraInfo``)
are given or detected.  The colour (left) topic drives the frames: each of its
messages is a frame, joined to the right and depth messages whose header stamps
are nearest to it, within ``tolerance`` [s]; a frame without a partner is
skipped and counted.  Frame ids are the index of the colour message in the bag,
so ``--every``/``--start``/``--end`` keep the ids of the full bag.  The camera
pose comes from ``/tf`` and ``/tf_static`` at the frame's stamp when the world
frame is an ancestor of the camera's frame; otherwise it is left unknown.
Nothing is decoded before a frame is loaded; :meth:`BagSet.load` opens the bag
itself, so a frame can be loaded in another process.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from kbtool.errors import InputFileError, KbError, UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.calibration import CameraCalibration
from kbtool.sensors.calibration_files import read_camera_calibration as read_calibration
from kbtool.sensors.camera import PinholeCamera
from kbtool.sensors.camera_info_msg import calibration_from_rosbags
from kbtool.sensors.image_sets import LAYOUT_FRAMES, Frame, FrameError
from kbtool.sensors.ros_images import decode_color, decode_depth
from kbtool.sensors.rosbag_index import BagEntry, deserialize, index_bag, join_frames, messages
from kbtool.sensors.rosbag_reader import ROS2_SUFFIXES, bag_paths, bag_reader, is_bag
from kbtool.sensors.rosbag_topics import BagTopics, choose_topics
from kbtool.sensors.stereo_rig import StereoRig
from kbtool.sensors.tf_tree import TfTree

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BagOptions:
    """How to read a bag.

    Attributes:
        topics: the topics to use (None entries are detected).
        tolerance: largest stamp difference of joined messages and of the TF used [s].
        every: keep every N-th colour frame.
        start: skip frames stamped earlier than this, from the bag's first message [s].
        end: skip frames stamped later than this, from the bag's first message [s].
        world_frame: the TF frame the knowledge's world is.
        camera_info_file: a calibration file used instead of a CameraInfo topic.
    """

    topics: BagTopics = field(default_factory=BagTopics)
    tolerance: float = 0.01
    every: int = 1
    start: float | None = None
    end: float | None = None
    world_frame: str = "world"
    camera_info_file: Path | None = None


@dataclass
class BagSet:
    """A bag read as an image set (same interface as :class:`~kbtool.sensors.image_sets.ImageSet`).

    Attributes:
        root: the bag path.
        layout: ``bag``.
        entries: the frames.
        topics: the topics used.
        camera: the colour camera.
        stereo: the stereo rig, when a right topic is used.
        options: the reading options.
        skipped: colour frames dropped for want of a partner within the tolerance.
        tf: the transform tree, or None when the world frame is not in it.
        camera_frame: the TF frame of the colour camera.
        limits: caps applied when decoding.
        unreadable: records of the bag the reader could not read while indexing.
    """

    root: Path
    entries: list[BagEntry]
    topics: BagTopics
    camera: PinholeCamera
    stereo: StereoRig | None
    options: BagOptions
    skipped: int = 0
    tf: TfTree | None = None
    camera_frame: str = ""
    limits: Limits = DEFAULT_LIMITS
    layout: str = "bag"
    gt: dict | None = None
    unreadable: list[KbError] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def im_ids(self) -> list[int]:
        """Frame ids in order."""
        return [e.im_id for e in self.entries]

    @property
    def default_frames(self) -> str:
        """A bag is a recording: particles carry over from frame to frame."""
        return LAYOUT_FRAMES["bag"]

    def _keys(self, entry: BagEntry) -> list[tuple[str, int]]:
        """(topic, bag time) of the entry's messages (none for a frame already in error)."""
        if entry.error is not None:
            return []
        t = self.topics
        return [
            (topic, time)
            for topic, time in (
                (t.left, entry.color),
                (t.right, entry.right),
                (t.depth, entry.depth),
            )
            if topic is not None and time is not None
        ]

    def _frame(self, entry: BagEntry, msgs: dict[tuple[str, int], Any]) -> Frame:

        left, right, depth = self.topics.left, self.topics.right, self.topics.depth
        cap = self.limits.max_image_pixels
        bgr = decode_color(msgs[(str(left), entry.color)], left or "", cap)
        if bgr.shape[:2] != (self.camera.height, self.camera.width):
            raise InputFileError(
                f"image is {bgr.shape[1]}x{bgr.shape[0]}, but the camera info says "
                f"{self.camera.width}x{self.camera.height}",
                path=self.root,
                key=self.topics.left,
            )
        frame = Frame(entry.im_id, bgr, self.camera, stereo=self.stereo, path=self.root)
        frame.stamp = entry.stamp
        if entry.right is not None:
            frame.right_bgr = decode_color(msgs[(str(right), entry.right)], right or "", cap)
            if frame.right_bgr.shape != bgr.shape:
                raise InputFileError(
                    "right image differs in size from the left one",
                    path=self.root,
                    key=self.topics.right,
                )
        if entry.depth is not None:
            frame.depth = decode_depth(msgs[(str(depth), entry.depth)], depth or "", cap)
            if frame.depth.shape != bgr.shape[:2]:
                raise InputFileError(
                    "depth image differs in size from the colour image (not registered?)",
                    path=self.root,
                    key=self.topics.depth,
                    hint="record the depth registered to the colour camera",
                )
        if self.tf is not None:
            refused = self.tf.refusal_at(self.camera_frame, entry.stamp)
            if refused is not None:
                raise refused
            frame.T_world_cam = self.tf.lookup(
                self.options.world_frame, self.camera_frame, entry.stamp
            )
        return frame

    def _messages(self, entries: list[BagEntry]) -> Iterator[tuple[BagEntry, dict]]:
        """Each entry with its deserialised messages, reading the bag once in order.

        A message is kept until the last entry that uses it is yielded (a depth
        message may serve several colour frames); a message that cannot be
        deserialised is kept as its error, for its frames to report.
        """
        users: dict[tuple[str, int], int] = {}
        for e in entries:
            for k in self._keys(e):
                users[k] = users.get(k, 0) + 1
        topics = {topic for topic, _ in users}
        pending = deque(entries)
        got: dict[tuple[str, int], Any] = {}
        lost: list[KbError] = []  # records the reader could not read

        def ready(e: BagEntry, now: int) -> bool:  # complete, or its messages' time is past
            keys = self._keys(e)
            return all(k in got for k in keys) or max((t for _, t in keys), default=-1) < now

        def with_lost(e: BagEntry) -> dict:
            return got | {k: lost[-1] for k in self._keys(e) if lost and k not in got}

        with bag_reader(self.root) as reader:
            conns = [c for c in reader.connections if c.topic in topics]
            lo, hi = min((t for _, t in users), default=0), max((t for _, t in users), default=0)
            for conn, t, raw in messages(reader, conns, lo, hi + 1, lost, self.root):
                if (conn.topic, t) in users:
                    got[(conn.topic, t)] = deserialize(reader, conn, t, raw, self.root)
                while pending and ready(pending[0], t):
                    e = pending.popleft()
                    yield e, with_lost(e)
                    for k in self._keys(e):
                        users[k] -= 1
                        if not users[k]:
                            got.pop(k, None)
        for e in pending:
            yield e, with_lost(e)

    def load(self, entry: BagEntry) -> Frame:
        """Decode one frame (opens the bag).

        Raises:
            InputFileError: a message is missing, truncated or of an unknown encoding.
        """
        for e, msgs in self._messages([entry]):
            return self._checked(e, msgs)
        raise InputFileError(f"frame {entry.im_id} is not in the bag", path=self.root)

    def _checked(self, entry: BagEntry, msgs: dict) -> Frame:
        if entry.error is not None:
            raise entry.error
        if any(k not in msgs for k in self._keys(entry)):
            raise InputFileError(
                f"a message of frame {entry.im_id} is missing from the bag", path=self.root
            )
        for k in self._keys(entry):
            if isinstance(msgs[k], KbError):
                raise msgs[k]
        return self._frame(entry, msgs)

    def __iter__(self) -> Iterator[Frame | FrameError]:
        """Every frame in order; a frame that cannot be loaded is its :class:`FrameError`.

        Should the bag itself fail part-way (a damaged chunk), the frames not
        yet read each report that error.
        """
        done = 0
        try:
            for entry, msgs in self._messages(self.entries):
                done += 1
                try:
                    yield self._checked(entry, msgs)
                except KbError as e:
                    yield FrameError(entry.im_id, self.root, e)
        except KbError as e:
            for entry in self.entries[done:]:
                yield FrameError(entry.im_id, self.root, e)


def _calibration(
    reader: Any, topic: str | None, path: Path, option: str, image: str
) -> tuple[CameraCalibration, str]:
    """The first usable CameraInfo message of ``topic`` (its damaged messages reported).

    Raises:
        UsageError: no CameraInfo topic, or it has no message.
        KnowledgeError, InputFileError: its messages are not a usable calibration.
    """
    if topic is None:
        raise UsageError(
            f"the bag has no CameraInfo topic for {image}",
            key=option,
            hint="record the camera_info topic, or give a calibration file with "
            "--camera-info FILE (ROS camera_info YAML)",
        )
    conns = [c for c in reader.connections if c.topic == topic]
    first: KbError | None = None
    lost: list[KbError] = []
    for conn, t, raw in messages(reader, conns, errors=lost, path=path):
        msg = deserialize(reader, conn, t, raw, path)
        try:
            if isinstance(msg, KbError):
                raise msg
            return calibration_from_rosbags(msg), msg.header.frame_id
        except KbError as e:
            first = first or type(e)(
                e.problem, path=path, key=topic, code=e.code, expected=e.expected, hint=e.hint
            )
    if first is not None or lost:
        raise first or lost[0]
    raise UsageError(
        f"no camera info for the images in the bag (topic {topic} has no message)",
        key=option,
        hint="name the CameraInfo topic with --camera-info, or give a calibration file",
    )


def open_bag(
    path: Path, options: BagOptions = BagOptions(), limits: Limits = DEFAULT_LIMITS
) -> BagSet:
    """Index a bag: choose topics, join the frames by stamp, read camera info and TF.

    A damaged image message or an untrustworthy transform does not stop the
    bag: the frames it belongs to report it (:class:`FrameError`), the others load.

    Raises:
        InputFileError: not a bag, or unreadable.
        UsageError: topics missing or ambiguous (the error lists the candidates),
            or no camera info for the images.
        KnowledgeError: a CameraInfo message or file is not a usable calibration.
    """
    root = Path(path)
    with bag_reader(root) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        topics = choose_topics(types, options.topics)
        image_topics = [t for t in (topics.left, topics.right, topics.depth) if t]
        index = index_bag(reader, image_topics, max(options.tolerance, 0.05), root)
        if options.camera_info_file is not None:
            left = read_calibration(options.camera_info_file, limits)
            cam_frame = index.frame_ids.get(topics.left or "", "")
        else:
            left, cam_frame = _calibration(
                reader, topics.camera_info, root, "--camera-info", str(topics.left)
            )
        rig = None
        if topics.right:
            right, _ = _calibration(
                reader, topics.right_camera_info, root, "--right-camera-info", topics.right
            )
            try:
                rig = StereoRig(left, right)
            except KbError as e:
                raise type(e)(
                    e.problem,
                    path=root,
                    key=topics.right_camera_info,
                    code=e.code,
                    expected=e.expected,
                    hint=e.hint,
                ) from e
        t0 = reader.start_time * 1e-9
    cam_frame = cam_frame or index.frame_ids.get(topics.left or "", "")
    span = (options.every, options.start, options.end)
    entries, skipped = join_frames(index, topics, options.tolerance, span, t0)
    if skipped:
        log.warning("%d colour frames had no partner within %.3f s", skipped, options.tolerance)
    tf = index.tf
    world = options.world_frame.lstrip("/")
    use_tf = tf if (world in tf.frames() and cam_frame.lstrip("/") in tf.frames()) else None
    camera = PinholeCamera.from_calibration(left)
    if index.unreadable:
        log.warning("%d record(s) of the bag could not be read", len(index.unreadable))
    refused = sum(len(r.rows) + (r.static is not None) for r in index.tf.refused.values())
    if refused:
        log.warning("%d transform(s) of /tf or /tf_static refused", refused)
    return BagSet(
        root,
        entries,
        topics,
        camera,
        rig,
        options,
        skipped,
        use_tf,
        cam_frame,
        limits,
        unreadable=index.unreadable,
    )


__all__ = ["ROS2_SUFFIXES", "BagEntry", "BagOptions", "BagSet", "bag_paths", "is_bag", "open_bag"]
