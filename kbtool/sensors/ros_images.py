"""Decoding ``sensor_msgs/Image`` and ``sensor_msgs/CompressedImage`` into arrays.

Colour encodings: ``bgr8``, ``rgb8``, ``bgra8``, ``rgba8``, ``mono8`` (to BGR);
depth encodings (REP 118): ``16UC1``/``mono16`` in millimetres and ``32FC1`` in
metres (to float32 metres, 0 where unknown: NaN, inf and non-positive values).
Compressed images are decoded with ``cv2.imdecode`` (``jpeg``/``png``), and
``compressedDepth`` (image_transport's 16-bit PNG behind a 12-byte header).
Encoding of these messages (for tests and tools) is here too.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.errors import InputFileError

_COLOR = {"bgr8": 3, "rgb8": 3, "bgra8": 4, "rgba8": 4, "mono8": 1}
_DEPTH: dict[str, np.dtype] = {
    "16uc1": np.dtype("<u2"),
    "mono16": np.dtype("<u2"),
    "32fc1": np.dtype("<f4"),
}

#: compressed_depth_image_transport's header before the PNG: format int32 + 2 floats.
COMPRESSED_DEPTH_HEADER = 12


def _bad(problem: str, topic: str, hint: str = "") -> InputFileError:
    return InputFileError(problem, key=topic, hint=hint)


def _raw_array(msg: Any, topic: str, dtype: np.dtype, channels: int) -> np.ndarray:
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    row = w * channels * dtype.itemsize
    if h <= 0 or w <= 0 or step < row or data.size < step * h:
        raise _bad(f"image of {w}x{h}, step {step} holds only {data.size} bytes", topic)
    rows = data[: step * h].reshape(h, step)[:, :row]
    dt = dtype.newbyteorder(">") if msg.is_bigendian else dtype
    return (
        np.ascontiguousarray(rows).view(dt).reshape(h, w, channels).astype(dtype.newbyteorder("="))
    )


def decode_color(msg: Any, topic: str) -> np.ndarray:
    """(H, W, 3) uint8 BGR from an Image or CompressedImage message.

    Raises:
        InputFileError: unknown encoding or a truncated or undecodable image.
    """
    import cv2

    if hasattr(msg, "format"):
        img = cv2.imdecode(np.asarray(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            raise _bad(f"cannot decode the compressed image ({msg.format})", topic)
        return img
    enc = msg.encoding.lower()
    if enc not in _COLOR:
        raise _bad(
            f"colour encoding '{msg.encoding}' is not supported",
            topic,
            "use bgr8, rgb8, bgra8, rgba8 or mono8 images",
        )
    a = _raw_array(msg, topic, np.dtype(np.uint8), _COLOR[enc])
    conv = {
        "rgb8": cv2.COLOR_RGB2BGR,
        "bgra8": cv2.COLOR_BGRA2BGR,
        "rgba8": cv2.COLOR_RGBA2BGR,
        "mono8": cv2.COLOR_GRAY2BGR,
    }.get(enc)
    return np.ascontiguousarray(a if conv is None else cv2.cvtColor(a, conv))


def decode_depth(msg: Any, topic: str) -> np.ndarray:
    """(H, W) float32 depth [m], 0 where unknown, from an Image or CompressedImage message.

    Raises:
        InputFileError: unknown encoding or a truncated or undecodable image.
    """
    import cv2

    if hasattr(msg, "format"):
        data = np.asarray(msg.data, dtype=np.uint8)
        fmt = msg.format.lower()
        if "compresseddepth" in fmt:
            if "32fc1" in fmt:
                raise _bad(
                    "32FC1 compressedDepth (quantised inverse depth) is not supported",
                    topic,
                    "record 16UC1 depth or raw images",
                )
            data = data[COMPRESSED_DEPTH_HEADER:]
        img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
        if img is None or img.ndim != 2:
            raise _bad(f"cannot decode the compressed depth image ({msg.format})", topic)
        raw = img
    else:
        enc = msg.encoding.lower()
        if enc not in _DEPTH:
            raise _bad(
                f"depth encoding '{msg.encoding}' is not supported",
                topic,
                "depth images are 16UC1 [mm] or 32FC1 [m] (REP 118)",
            )
        raw = _raw_array(msg, topic, _DEPTH[enc], 1)[..., 0]
    if raw.dtype == np.uint16:
        return raw.astype(np.float32) * np.float32(0.001)
    depth = raw.astype(np.float32)
    depth[~np.isfinite(depth) | (depth <= 0)] = 0.0
    return depth


def image_fields(array: np.ndarray, encoding: str) -> dict[str, Any]:
    """The ``height, width, encoding, is_bigendian, step, data`` of an Image message."""
    a = np.ascontiguousarray(array)
    h, w = a.shape[:2]
    return {
        "height": h,
        "width": w,
        "encoding": encoding,
        "is_bigendian": 0,
        "step": a.strides[0],
        "data": a.view(np.uint8).reshape(-1),
    }
