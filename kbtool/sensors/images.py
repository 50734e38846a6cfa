"""Reading image files safely: the size is checked from the header before decoding.

Images are decoded with Pillow (which refuses truncated files) and returned as
OpenCV-style arrays: colour as BGR ``uint8``, 16-bit depth as ``uint16``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kbtool.errors import FileTooLargeError, InputFileError

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


class ImageReadError(InputFileError):
    """An image is missing, truncated, unreadable or over the pixel cap."""


def _open(path: Path, max_pixels: int) -> PILImage:
    from PIL import Image

    if not path.is_file():
        raise ImageReadError(f"image '{path.name}' does not exist", path=path)
    Image.MAX_IMAGE_PIXELS = None  # kbtool applies its own cap, below
    try:
        im = Image.open(path)
    except Exception as e:
        raise ImageReadError(f"cannot read image '{path.name}': {e}", path=path) from e
    w, h = im.size
    if w * h > max_pixels:
        im.close()
        raise FileTooLargeError(
            f"image '{path.name}' is {w}x{h} = {w * h} pixels, over the {max_pixels}-pixel cap",
            path=path,
            hint="downscale the image, or raise Limits.max_image_pixels",
        )
    return im


def read_color(path: Path, max_pixels: int) -> np.ndarray:
    """A colour image as (H, W, 3) BGR uint8.

    Raises:
        ImageReadError: missing, truncated or not an image.
        FileTooLargeError: over the pixel cap (nothing is decoded).
    """
    im = _open(path, max_pixels)
    try:
        with im:
            rgb = np.asarray(im.convert("RGB"))
    except Exception as e:
        raise ImageReadError(
            f"image '{path.name}' is truncated or corrupt: {e}",
            path=path,
            hint="re-export or re-capture the image",
        ) from e
    return np.ascontiguousarray(rgb[..., ::-1])


def read_depth(path: Path, max_pixels: int) -> np.ndarray:
    """A 16-bit depth image as (H, W) uint16 (raw units; scale it yourself).

    Raises:
        ImageReadError: missing, truncated, or not single-channel 16-bit.
        FileTooLargeError: over the pixel cap.
    """
    im = _open(path, max_pixels)
    try:
        with im:
            arr = np.asarray(im)
    except Exception as e:
        raise ImageReadError(
            f"depth image '{path.name}' is truncated or corrupt: {e}", path=path
        ) from e
    if arr.ndim != 2:
        raise ImageReadError(
            f"depth image '{path.name}' has {arr.shape[2]} channels, not 1",
            path=path,
            hint="depth is a single-channel 16-bit PNG",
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
    """A mask image as (H, W) bool (non-zero is inside)."""
    im = _open(path, max_pixels)
    try:
        with im:
            arr = np.asarray(im.convert("L"))
    except Exception as e:
        raise ImageReadError(f"mask '{path.name}' is truncated or corrupt: {e}", path=path) from e
    return arr > 0
