"""Decoding ``sensor_msgs/Image`` and ``sensor_msgs/CompressedImage`` into arrays.

Colour encodings: ``bgr8``, ``rgb8``, ``bgra8``, ``rgba8``, ``mono8`` (to BGR);
depth encodings (REP 118): ``16UC1``/``mono16`` in millimetres and ``32FC1`` in
metres (to float32 metres, 0 where unknown: NaN, inf and non-positive values).
Compressed images are decoded with ``cv2.imdecode`` (``jpeg``/``png``), and
``compressedDepth`` (image_transport's 16-bit PNG behind a 12-byte header),
after their size is read from the header (Pillow) and checked against the
pixel cap folder images have; raw images are checked the same way from
their ``width`` and ``height`` fields.
Encoding of these messages (for tests and tools) is here too.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.limits import DEFAULT_LIMITS

#: The pixel cap of folder images (:attr:`~kbtool.io.limits.Limits.max_image_pixels`).
MAX_PIXELS = DEFAULT_LIMITS.max_image_pixels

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


def _check_pixels(w: int, h: int, max_pixels: int, topic: str, what: str) -> None:
    """Refuse an image over the pixel cap folder images have (before decoding it)."""
    if w * h > max_pixels:
        raise FileTooLargeError(
            f"{what} is {w}x{h} = {w * h} pixels, over the {max_pixels}-pixel cap "
            "(read from its header; nothing decoded)",
            key=topic,
            code="too-many-pixels",
            hint="record smaller images, or raise Limits.max_image_pixels",
        )


def compressed_size(data: np.ndarray, topic: str) -> tuple[int, int]:
    """``(width, height)`` [px] of a PNG or JPEG from its header only (Pillow, nothing decoded).

    Raises:
        InputFileError: not an image Pillow recognises.
    """
    from PIL import Image

    Image.MAX_IMAGE_PIXELS = None  # kbtool applies its own cap (as for folder images)
    try:
        with Image.open(io.BytesIO(data.tobytes())) as im:
            w, h = im.size
    except Exception as e:  # Pillow raises several classes for unknown or cut headers
        raise _bad(f"cannot read the compressed image's header: {e}", topic) from e
    return int(w), int(h)


def _decode_compressed(data: np.ndarray, topic: str, max_pixels: int, flags: int) -> Any:
    import cv2

    w, h = compressed_size(data, topic)
    _check_pixels(w, h, max_pixels, topic, "the compressed image")
    img = cv2.imdecode(data, flags)
    if img is not None and img.shape[:2] != (h, w):
        raise _bad(f"the compressed image decodes to a size other than its header's {w}x{h}", topic)
    return img


def _raw_array(msg: Any, topic: str, dtype: np.dtype, channels: int, max_pixels: int) -> np.ndarray:
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    _check_pixels(w, h, max_pixels, topic, "the image")
    data = np.asarray(msg.data, dtype=np.uint8)
    row = w * channels * dtype.itemsize
    if h <= 0 or w <= 0 or step < row or data.size < step * h:
        raise _bad(f"image of {w}x{h}, step {step} holds only {data.size} bytes", topic)
    rows = data[: step * h].reshape(h, step)[:, :row]
    dt = dtype.newbyteorder(">") if msg.is_bigendian else dtype
    return (
        np.ascontiguousarray(rows).view(dt).reshape(h, w, channels).astype(dtype.newbyteorder("="))
    )


def decode_color(msg: Any, topic: str, max_pixels: int = MAX_PIXELS) -> np.ndarray:
    """(H, W, 3) uint8 BGR from an Image or CompressedImage message.

    Args:
        msg: the message.
        topic: its topic, for errors.
        max_pixels: refuse larger images, from the header, before decoding.

    Raises:
        InputFileError: unknown encoding or a truncated or undecodable image.
        FileTooLargeError: over the pixel cap (``too-many-pixels``).
    """
    import cv2

    if hasattr(msg, "format"):
        data = np.asarray(msg.data, dtype=np.uint8)
        img = _decode_compressed(data, topic, max_pixels, cv2.IMREAD_COLOR)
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
    a = _raw_array(msg, topic, np.dtype(np.uint8), _COLOR[enc], max_pixels)
    conv = {
        "rgb8": cv2.COLOR_RGB2BGR,
        "bgra8": cv2.COLOR_BGRA2BGR,
        "rgba8": cv2.COLOR_RGBA2BGR,
        "mono8": cv2.COLOR_GRAY2BGR,
    }.get(enc)
    return np.ascontiguousarray(a if conv is None else cv2.cvtColor(a, conv))


def decode_depth(msg: Any, topic: str, max_pixels: int = MAX_PIXELS) -> np.ndarray:
    """(H, W) float32 depth [m], 0 where unknown, from an Image or CompressedImage message.

    Args:
        msg: the message.
        topic: its topic, for errors.
        max_pixels: refuse larger images, from the header, before decoding.

    Raises:
        InputFileError: unknown encoding or a truncated or undecodable image.
        FileTooLargeError: over the pixel cap (``too-many-pixels``).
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
        img = _decode_compressed(data, topic, max_pixels, cv2.IMREAD_UNCHANGED)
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
        raw = _raw_array(msg, topic, _DEPTH[enc], 1, max_pixels)[..., 0]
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
