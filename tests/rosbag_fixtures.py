"""Write small ROS 1 and ROS 2 bags from the bundled sample with rosbags' own writers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from kbtool.geometry.transforms import make_transform, matrix_to_quat, rpy_to_matrix
from kbtool.sensors.image_sets import open_image_set
from kbtool.sensors.ros_images import image_fields

#: A fixed camera mount on the robot base, to make the TF tree a real chain.
T_BASE_CAM = make_transform(rpy_to_matrix([-1.9, 0.1, -1.6]), [0.05, 0.0, 1.4])

T0 = 1_700_000_000  # header stamps start here [s]
PERIOD = 0.1  # frame period [s]


def write_sample_bag(
    path: Path,
    sample: Path,
    *,
    ros1: bool,
    frames: int = 3,
    storage: str = "sqlite3",
    compressed: bool = False,
    depth_encoding: str = "32FC1",
    right_offset: float = 0.002,
    tf: bool = True,
    stereo: bool = True,
    camera_info: bool = True,
    depth_every: int = 1,
    tf_override: dict[int, tuple[list[float], list[float]]] | None = None,
    mutate: Callable[[str, int, bytes], bytes] | None = None,
    left_data: dict[int, bytes] | None = None,
    right_calibration=None,
) -> Path:
    """A bag of the sample's first frames: left, right, depth, camera infos, /tf, /tf_static.

    The right and depth messages are stamped ``right_offset`` later than the left one
    (a real rig's jitter).  Depth is 32FC1 [m] (the folder set's exact values) or 16UC1 [mm].

    Hostile variants: ``stereo=False`` leaves out the right camera, ``camera_info=False``
    every CameraInfo topic; ``depth_every=2`` records depth for every other frame only;
    ``tf_override[k] = (translation, quaternion xyzw)`` replaces frame k's /tf;
    ``mutate(topic, k, raw)`` rewrites the k-th serialised message of a topic;
    ``left_data[k]`` replaces frame k's compressed colour bytes (with ``compressed``);
    ``right_calibration`` replaces the right camera's CameraInfo.
    """
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in ts.types:  # rosbags' Noetic store lacks tf2_msgs
        from rosbags.typesys import get_types_from_msg

        ts.register(
            get_types_from_msg(
                "geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"
            )
        )
    T = ts.types
    s = open_image_set(sample)
    assert s.stereo is not None

    def stamp(t: float):
        sec = int(np.floor(t))
        return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)))

    def header(t: float, frame: str):
        H = T["std_msgs/msg/Header"]
        return (
            H(seq=0, stamp=stamp(t), frame_id=frame) if ros1 else H(stamp=stamp(t), frame_id=frame)
        )

    def info(cal, t: float, frame: str):
        roi = T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        mats = {"d": cal.D, "k": cal.K.ravel(), "r": cal.R.ravel(), "p": cal.P.ravel()}
        mats = {
            (k.upper() if ros1 else k): np.asarray(v, dtype=np.float64) for k, v in mats.items()
        }
        return T["sensor_msgs/msg/CameraInfo"](
            header=header(t, frame),
            height=cal.height,
            width=cal.width,
            distortion_model=cal.distortion_model,
            binning_x=0,
            binning_y=0,
            roi=roi,
            **mats,
        )

    def image(a: np.ndarray, enc: str, t: float, frame: str):
        return T["sensor_msgs/msg/Image"](header=header(t, frame), **image_fields(a, enc))

    def jpeg(p: Path | bytes, t: float, frame: str):
        raw = p if isinstance(p, bytes) else p.read_bytes()
        data = np.frombuffer(raw, dtype=np.uint8)
        return T["sensor_msgs/msg/CompressedImage"](
            header=header(t, frame), format="jpeg", data=data
        )

    def tf_msg(parent: str, child: str, M: np.ndarray, t: float, override=None):
        q, p = matrix_to_quat(M[:3, :3]), M[:3, 3]
        if override is not None:
            p, q = (np.asarray(v, dtype=np.float64) for v in override)
        tr = T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        )
        st = T["geometry_msgs/msg/TransformStamped"](
            header=header(t, parent), child_frame_id=child, transform=tr
        )
        return T["tf2_msgs/msg/TFMessage"](transforms=[st])

    img_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    specs = {
        "/stereo/left/image_raw": img_type,
        "/stereo/right/image_raw": img_type,
        "/stereo/left/camera_info": "sensor_msgs/msg/CameraInfo",
        "/stereo/right/camera_info": "sensor_msgs/msg/CameraInfo",
        "/camera/depth/image_rect": "sensor_msgs/msg/Image",
    }
    if not stereo:
        specs = {k: v for k, v in specs.items() if "right" not in k}
    if not camera_info:
        specs = {k: v for k, v in specs.items() if "camera_info" not in k}
    if tf:
        specs |= {"/tf": "tf2_msgs/msg/TFMessage", "/tf_static": "tf2_msgs/msg/TFMessage"}
    rows: list[tuple[float, str, object]] = []
    if tf:
        rows.append((T0, "/tf_static", tf_msg("base_link", "left_optical", T_BASE_CAM, T0)))
    for k, entry in enumerate(s.entries[:frames]):
        t = T0 + k * PERIOD
        f = s.load(entry)
        rows.append((t, "/stereo/left/camera_info", info(s.stereo.left, t, "left_optical")))
        rows.append(
            (
                t + right_offset,
                "/stereo/right/camera_info",
                info(right_calibration or s.stereo.right, t, "right_optical"),
            )
        )
        if compressed:
            colour = (left_data or {}).get(k, entry.color)
            rows.append((t, "/stereo/left/image_raw", jpeg(colour, t, "left_optical")))
            rows.append(
                (
                    t + right_offset,
                    "/stereo/right/image_raw",
                    jpeg(entry.right, t + right_offset, "right_optical"),
                )
            )
        else:
            rows.append((t, "/stereo/left/image_raw", image(f.bgr, "bgr8", t, "left_optical")))
            rows.append(
                (
                    t + right_offset,
                    "/stereo/right/image_raw",
                    image(f.right_bgr, "bgr8", t + right_offset, "right_optical"),
                )
            )
        assert f.depth is not None
        d = f.depth if depth_encoding == "32FC1" else np.rint(f.depth * 1000).astype(np.uint16)
        rows.append(
            (
                t + right_offset,
                "/camera/depth/image_rect",
                image(
                    d.astype(np.float32) if depth_encoding == "32FC1" else d,
                    depth_encoding,
                    t + right_offset,
                    "left_optical",
                ),
            )
        )
        if tf:
            assert f.T_world_cam is not None
            T_world_base = f.T_world_cam @ np.linalg.inv(T_BASE_CAM)
            over = (tf_override or {}).get(k)
            rows.append((t, "/tf", tf_msg("world", "base_link", T_world_base, t, over)))
    rows = [r for r in rows if r[1] in specs]
    if depth_every > 1:
        depth_rows = [r for r in rows if r[1] == "/camera/depth/image_rect"]
        rows = [r for r in rows if r not in depth_rows[1::depth_every]]
    rows.sort(key=lambda r: r[0])
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w:
            conns = {tp: w.add_connection(tp, ty, typestore=ts) for tp, ty in specs.items()}
            for t, tp, raw in _serialised(
                rows, lambda m, ty: ts.serialize_ros1(m, ty), specs, mutate
            ):
                w.write(conns[tp], int(round(t * 1e9)), raw)
        return path
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer2(path, version=9, storage_plugin=plugin) as w:
        conns = {tp: w.add_connection(tp, ty, typestore=ts) for tp, ty in specs.items()}
        for t, tp, raw in _serialised(rows, lambda m, ty: ts.serialize_cdr(m, ty), specs, mutate):
            w.write(conns[tp], int(round(t * 1e9)), raw)
    return path


def _serialised(rows, serialise, specs, mutate):
    """(time, topic, bytes) of each row, the k-th message of a topic rewritten by ``mutate``."""
    seen: dict[str, int] = {}
    for t, tp, msg in rows:
        raw = bytes(serialise(msg, specs[tp]))
        k = seen[tp] = seen.get(tp, -1) + 1
        yield t, tp, (raw if mutate is None else mutate(tp, k, raw))


def lie_about_data_length(raw: bytes, n: int) -> bytes:
    """An Image message of ``n`` data bytes whose ``data`` length field claims 4 GB.

    ``data`` is the message's last field: its uint32 length sits ``n + 4`` bytes from the end.
    """
    import struct

    at = len(raw) - 4 - n
    assert struct.unpack_from("<I", raw, at)[0] == n
    return raw[:at] + struct.pack("<I", 0xFFFFFFFF) + raw[at + 4 :]


def png_header_claiming(width: int, height: int) -> bytes:
    """A small PNG whose IHDR claims ``width`` x ``height`` pixels (its pixel data is tiny)."""
    import struct
    import zlib

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    idat = zlib.compress(b"\0" * 1024)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


#: Marks a message's last bytes so that its record can be found in the bag file.
MARK = b"\xde\xad\xbe\xef" * 4


def mark_message(raw: bytes) -> bytes:
    """The message with its last 16 bytes replaced by :data:`MARK`."""
    return raw[:-16] + MARK


def lie_about_record_length(path: Path, kind: str, value: int) -> None:
    """Overwrite the record length of the marked message in a ROS 1 ``.bag`` or an ``.mcap``.

    ROS 1: ``header_len, header, data_len, data``; mcap: ``opcode 0x05, u64 length,
    channel u16, sequence u32, log time u64, publish time u64, data``.
    """
    import struct

    b = bytearray(path.read_bytes())
    end = b.index(MARK) + len(MARK)

    def fits(n: int) -> bool:
        if kind == "mcap":
            return b[end - n - 31] == 5 and struct.unpack_from("<Q", b, end - n - 30)[0] == n + 22
        return struct.unpack_from("<I", b, end - n - 4)[0] == n

    first = next(n for n in range(16, end - 31) if fits(n))
    if kind == "ros1":  # that was the Image's data field; the record's length comes next
        first = next(n for n in range(first + 1, first + 256) if fits(n))
    at = end - first - (30 if kind == "mcap" else 4)
    fmt = "<Q" if kind == "mcap" else "<I"
    b[at : at + struct.calcsize(fmt)] = struct.pack(fmt, value)
    path.write_bytes(bytes(b))
