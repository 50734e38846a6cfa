"""Which topics of a bag are the colour, right, depth and camera-info streams.

Given topics are checked against the bag; missing ones are detected by message
type and name: image topics (``sensor_msgs/Image`` or ``CompressedImage``) whose
name says ``depth`` are depth; of the others a name with ``right`` is the right
camera and one with ``left``, ``rgb``, ``color`` or ``image`` the colour camera.
The camera info of an image topic is the ``camera_info`` topic in its namespace
(``/cam/left/image_raw`` -> ``/cam/left/camera_info``).  When that leaves more
than one candidate the caller is asked to choose, with the candidates listed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from kbtool.errors import UsageError

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
INFO_TYPE = "sensor_msgs/msg/CameraInfo"


@dataclass(frozen=True)
class BagTopics:
    """Topic names; None means detect (or, for right and depth, none when absent).

    Attributes:
        left: the colour (left) image topic.
        right: the right image topic of a stereo pair.
        depth: a depth image registered to the colour image.
        camera_info: the colour camera's CameraInfo topic.
        right_camera_info: the right camera's CameraInfo topic.
    """

    left: str | None = None
    right: str | None = None
    depth: str | None = None
    camera_info: str | None = None
    right_camera_info: str | None = None


def _namespace(topic: str) -> str:
    parts = topic.rstrip("/").split("/")
    # /cam/left/image_raw/compressed -> /cam/left
    while parts and parts[-1] in (
        "compressed",
        "compressedDepth",
        "image_raw",
        "image_rect",
        "image_rect_raw",
        "image",
        "image_color",
        "image_rect_color",
    ):
        parts.pop()
    return "/".join(parts)


def _pick(candidates: list[str], option: str, role: str, required: bool) -> str | None:
    if len(candidates) == 1:
        return candidates[0]
    if not candidates and not required:
        return None
    if not candidates:
        raise UsageError(f"the bag has no {role} topic", key=option, hint=f"name it with {option}")
    raise UsageError(
        f"the bag has several {role} topics: {', '.join(sorted(candidates))}",
        key=option,
        hint=f"choose one with {option}",
    )


def _info_for(image: str | None, infos: list[str], option: str) -> str | None:
    if image is None:
        return None
    if not infos:
        return None
    ns = _namespace(image)
    near = [t for t in infos if t.rsplit("/", 1)[0] == ns]
    if len(near) == 1:
        return near[0]
    return _pick(infos if not near else near, option, f"camera info for {image}", True)


def choose_topics(types: dict[str, str], given: BagTopics) -> BagTopics:
    """Check the given topics and fill in the others.

    Args:
        types: topic -> ROS 2 style message type (``sensor_msgs/msg/Image``).
        given: the user's choices.

    Raises:
        UsageError: a given topic is absent or of the wrong type, or a choice is ambiguous.
    """
    for name, option, want in (
        ("left", "--left", IMAGE_TYPES),
        ("right", "--right", IMAGE_TYPES),
        ("depth", "--depth", IMAGE_TYPES),
        ("camera_info", "--camera-info", (INFO_TYPE,)),
        ("right_camera_info", "--right-camera-info", (INFO_TYPE,)),
    ):
        topic = getattr(given, name)
        if topic is not None and types.get(topic) not in want:
            found = f"is {types[topic]}" if topic in types else "is not in the bag"
            raise UsageError(
                f"topic {topic} {found}",
                key=option,
                hint=f"expected {' or '.join(want)}; topics: {', '.join(sorted(types))}",
            )
    images = [t for t, ty in types.items() if ty in IMAGE_TYPES]
    infos = [t for t, ty in types.items() if ty == INFO_TYPE]
    depth_c = [t for t in images if "depth" in t.lower()]
    rest = [t for t in images if t not in depth_c]
    out = given
    if out.depth is None:
        used = {given.left, given.right}
        out = replace(
            out, depth=_pick([t for t in depth_c if t not in used], "--depth", "depth", False)
        )
    if out.left is None:
        left = [t for t in rest if t != out.right and "right" not in t.lower()]
        named = [t for t in left if any(w in t.lower() for w in ("left", "rgb", "color", "colour"))]
        out = replace(out, left=_pick(named or left, "--left", "colour image", True))
    if out.right is None:
        out = replace(
            out,
            right=_pick([t for t in rest if "right" in t.lower()], "--right", "right image", False),
        )
    if out.camera_info is None:
        out = replace(out, camera_info=_info_for(out.left, infos, "--camera-info"))
    if out.right_camera_info is None and out.right is not None:
        out = replace(out, right_camera_info=_info_for(out.right, infos, "--right-camera-info"))
    return out
