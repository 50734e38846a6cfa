"""Reading image files safely: the size is checked from the header before decoding.

Images are opened through :func:`kbtool.io.bounded_read.open_regular` (a FIFO,
device or folder is refused for what it is), their size is read from the
header and checked against the pixel cap (and, by callers, against the
calibration) before any pixel is decoded, and they are decoded with Pillow
(which refuses truncated files).  They are returned as OpenCV-style arrays:
colour as BGR ``uint8``, 16-bit depth as ``uint16``.  Depth in any other
type (8-bit, float) is refused, never reinterpreted as millimetres.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.bounded_read import open_regular

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


class ImageReadError(InputFileError):
    """An image is missing, truncated, unreadable or over the pixel cap."""


@contextmanager
def _opened(path: Path, max_pixels: int, size: tuple[int, int] | None = None) -> Iterator[PILImage]:
    """The PIL image of ``path``, header read and checked, nothing decoded yet."""
    from PIL import Image

    try:
        fh = open_regular(path, what="image")
    except InputFileError as e:
        raise ImageReadError(e.problem, path=path, code=e.code, hint=e.hint) from e
    with fh:
        Image.MAX_IMAGE_PIXELS = None  # kbtool applies its own cap, below
        try:
            im = Image.open(fh)
        except Exception as e:
            raise ImageReadError(
                f"cannot read image '{path.name}': {e}", path=path, code="bad-image"
            ) from e
        with im:
            w, h = im.size
            if w * h > max_pixels:
                raise FileTooLargeError(
                    f"image '{path.name}' is {w}x{h} = {w * h} pixels, "
                    f"over the {max_pixels}-pixel cap",
                    path=path,
                    code="too-many-pixels",
                    hint="downscale the image, or raise Limits.max_image_pixels",
                )
            if size is not None and (w, h) != tuple(size):
                raise ImageReadError(
                    f"image is {w}x{h}, but {size[0]}x{size[1]} was expected "
                    "(read from its header; nothing decoded)",
                    path=path,
                    code="size-mismatch",
                    hint="the set and its calibration do not match",
                )
            yield im


def image_size(path: Path, max_pixels: int) -> tuple[int, int]:
    """``(width, height)`` of an image, from its header only [px].

    Raises:
        ImageReadError: missing, not a regular file, or not an image.
        FileTooLargeError: over the pixel cap.
    """
    with _opened(path, max_pixels) as im:
        w, h = im.size
        return w, h


def read_color(path: Path, max_pixels: int, size: tuple[int, int] | None = None) -> np.ndarray:
    """A colour image as (H, W, 3) BGR uint8.

    Args:
        path: the image file.
        max_pixels: refuse larger images before decoding.
        size: ``(width, height)`` it must have [px], checked from the header
            before decoding (``size-mismatch``).

    Raises:
        ImageReadError: missing, not a regular file, truncated, not an image or
            of the wrong size.
        FileTooLargeError: over the pixel cap (nothing is decoded).
    """
    with _opened(path, max_pixels, size) as im:
        rgb = _decode(im, path, lambda i: np.asarray(i.convert("RGB")))
    return np.ascontiguousarray(rgb[..., ::-1])


def _decode(im: Any, path: Path, fn: Any) -> np.ndarray:
    try:
        return fn(im)
    except Exception as e:
        raise ImageReadError(
            f"image '{path.name}' is truncated or corrupt: {e}",
            path=path,
            code="bad-image",
            hint="re-export or re-capture the image",
        ) from e


#: Pillow modes of 16-bit single-channel images ("I" is how some versions open 16-bit PNGs).
_DEPTH_MODES = ("I;16", "I;16B", "I;16L", "I")


def read_depth(path: Path, max_pixels: int, size: tuple[int, int] | None = None) -> np.ndarray:
    """A 16-bit depth image as (H, W) uint16 (raw units; scale it yourself).

    8-bit and floating-point images are refused (``depth-units``): their
    values are not millimetres times a depth scale, and reading them as such
    would put every object at the wrong distance.

    Args:
        path: the depth image.
        max_pixels: refuse larger images before decoding.
        size: ``(width, height)`` it must have [px], checked from the header.

    Raises:
        ImageReadError: missing, truncated, of the wrong size, or not
            single-channel 16-bit.
        FileTooLargeError: over the pixel cap.
    """
    with _opened(path, max_pixels, size) as im:
        mode = im.mode
        if mode not in _DEPTH_MODES:
            kind = "floating-point" if mode == "F" else f"{len(im.getbands())}-channel '{mode}'"
            if mode in ("L", "P", "1"):
                kind = "8-bit"
            raise ImageReadError(
                f"depth image '{path.name}' is {kind}, not 16-bit: its values are not millimetres",
                path=path,
                code="depth-units",
                hint="write depth as a single-channel 16-bit PNG in millimetres "
                "(times scene_camera.json's depth_scale)",
            )
        arr = _decode(im, path, np.asarray)
    if arr.dtype != np.uint16 and (arr.min(initial=0) < 0 or arr.max(initial=0) > 65535):
        raise ImageReadError(
            f"depth image '{path.name}' holds values outside 0..65535",
            path=path,
            code="depth-units",
            hint="write depth as a single-channel 16-bit PNG in millimetres",
        )
    return arr.astype(np.uint16, copy=False)


def write_color(path: Path, bgr: np.ndarray, jpeg_quality: int = 92) -> None:
    """Write a BGR image as PNG or JPEG (by the file ending)."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    im = Image.fromarray(np.ascontiguousarray(bgr[..., ::-1]))
    if path.suffix.lower() in (".jpg", ".jpeg"):
        im.save(path, quality=jpeg_quality)
    else:
        im.save(path, compress_level=6)


def write_depth(path: Path, depth: np.ndarray) -> None:
    """Write a (H, W) uint16 depth image as a 16-bit PNG."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(depth, dtype=np.uint16)).save(path)


def write_mask(path: Path, mask: np.ndarray) -> None:
    """Write a boolean mask as an 8-bit PNG (0 or 255)."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.where(mask, 255, 0).astype(np.uint8)).save(path)


def read_mask(path: Path, max_pixels: int) -> np.ndarray:
    """A mask image as (H, W) bool (non-zero is inside).

    Raises:
        ImageReadError: missing, not a regular file, truncated or not an image.
        FileTooLargeError: over the pixel cap.
    """
    with _opened(path, max_pixels) as im:
        arr = _decode(im, path, lambda i: np.asarray(i.convert("L")))
    return arr > 0
