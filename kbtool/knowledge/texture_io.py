"""Reading an object's texture image at load time: inside the knowledge root, under the cap."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kbtool.io.frozen import read_only
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.sensors.images import read_color


def object_texture(
    obj: ObjectKnowledge,
    object_path: Path,
    root: Path,
    *,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
) -> np.ndarray | None:
    """The object's ``appearance.texture`` as a (H, W, 3) read-only BGR uint8 image (None: none).

    Raises:
        PathEscapeError: the image leaves the knowledge root.
        ImageReadError: missing, truncated or not an image.
        FileTooLargeError: over ``limits.max_image_pixels`` (nothing decoded).
    """
    if obj.appearance.texture is None:
        return None
    path = resolve_reference(obj.appearance.texture, object_path, root, allow_outside=allow_outside)
    return read_only(read_color(path, limits.max_image_pixels))
