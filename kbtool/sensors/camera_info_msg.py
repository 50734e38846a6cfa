"""ROS ``sensor_msgs/CameraInfo`` messages, as dumped by ``rostopic echo`` or ``ros2 topic echo``.

ROS 1 spells the matrices ``K`` (3x3), ``D``, ``R`` (3x3) and ``P`` (3x4), flat and
row-major; ROS 2 spells them ``k``, ``d``, ``r`` and ``p``.  Both carry ``height``,
``width`` and ``distortion_model``, and a ``header`` kbtool ignores.  This module
reads such a dump into a :class:`~kbtool.sensors.calibration.CameraCalibration`,
converts a message read from a bag, and writes dumps back (for tests and tools).
It does not read the ``camera_calibration`` YAML (``camera_matrix`` etc.): that is
:mod:`kbtool.sensors.calibration`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.io.finite import finite_array
from kbtool.sensors.calibration import CameraCalibration
from kbtool.sensors.calibration_checks import Where, check_calibration_arrays

#: message field -> (ROS 1 key, ROS 2 key, number of values or None for any).
_FIELDS = {
    "K": ("K", "k", 9),
    "D": ("D", "d", None),
    "R": ("R", "r", 9),
    "P": ("P", "p", 12),
}

#: distortion models kbtool projects with (``sensor_msgs/distortion_models.h``).
MODELS = ("plumb_bob", "rational_polynomial", "equidistant")


def is_camera_info_msg(data: Any) -> bool:
    """Whether parsed YAML is a CameraInfo message (``K``/``k``, no ``camera_matrix``)."""
    return (
        isinstance(data, dict)
        and "camera_matrix" not in data
        and any(k in data for k in ("K", "k", "P", "p"))
    )


def _fail(
    path: Path | None,
    key: str,
    problem: str,
    hint: str,
    line: int | None = None,
    expected: str | None = None,
) -> None:
    raise KnowledgeError(problem, path=path, key=key, line=line, hint=hint, expected=expected)


def calibration_from_msg(
    data: dict[str, Any], path: Path | None = None, marks: Any = None
) -> CameraCalibration:
    """A calibration from a CameraInfo message given as a mapping (ROS 1 or ROS 2 keys).

    Args:
        data: the message's fields.
        path: the file it came from, for errors.
        marks: a :class:`~kbtool.io.yaml_source.SourceDoc` for line numbers, if any.

    Raises:
        KnowledgeError: a field is missing, of the wrong length or not finite, or
            the camera is singular (zero or negative focal length, ``R`` not a
            rotation; :func:`~kbtool.sensors.calibration_checks.check_calibration_arrays`);
            the error's key names the field as the file spells it (``K`` or ``k``).
    """
    ros2 = "k" in data or "p" in data
    hint = (
        "a ROS 2 CameraInfo has height, width, distortion_model, d, k, r and p"
        if ros2
        else "a ROS 1 CameraInfo has height, width, distortion_model, D, K, R and P"
    )

    def line_of(key: str) -> int | None:
        return marks.mark((key,), key=True).line if marks is not None else None

    arrays: dict[str, np.ndarray] = {}
    for name, (k1, k2, n) in _FIELDS.items():
        key = k2 if ros2 else k1
        if key not in data:
            _fail(path, key, f"missing '{key}'", hint, expected=f"{n or 'N'} numbers")
        a = finite_array(
            data[key],
            what=f"'{key}'",
            size=n,
            hint=hint,
            error=KnowledgeError,
            path=path,
            line=line_of(key),
            key=key,
        ).ravel()
        arrays[name] = a
    for key in ("width", "height"):
        v = data.get(key)
        if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= 100_000:
            problem = f"missing '{key}'" if v is None else f"'{key}' must be a positive integer"
            line = None if v is None else line_of(key)
            _fail(path, key, problem, hint, line, "an integer in 1..100000 [px]")
    model = data.get("distortion_model") or "plumb_bob"
    if model not in MODELS:
        _fail(
            path,
            "distortion_model",
            f"distortion model '{model}' is not supported",
            f"use one of {', '.join(MODELS)}",
            line_of("distortion_model"),
        )
    where = {
        "image_width": Where(path, "width", line_of("width")),
        "image_height": Where(path, "height", line_of("height")),
    }
    for part, name in (
        ("camera_matrix", "K"),
        ("distortion_coefficients", "D"),
        ("rectification_matrix", "R"),
        ("projection_matrix", "P"),
    ):
        key = name.lower() if ros2 else name
        where[part] = Where(path, key, line_of(key))
    K, D, R, P = check_calibration_arrays(
        data["width"],
        data["height"],
        arrays["K"].reshape(3, 3),
        arrays["D"],
        arrays["R"].reshape(3, 3),
        arrays["P"].reshape(3, 4),
        path=path,
        where=where,
    )
    name = ""
    header = data.get("header")
    if isinstance(header, dict) and isinstance(header.get("frame_id"), str):
        name = header["frame_id"]
    return CameraCalibration(
        name,
        int(data["width"]),
        int(data["height"]),
        K,
        D,
        R,
        P,
        str(model),
    )


def msg_yaml(cal: CameraCalibration, ros2: bool = False, frame_id: str | None = None) -> str:
    """The ``rostopic echo`` (or ``ros2 topic echo``) text of a calibration, ending with ``---``."""

    def flat(a: np.ndarray) -> str:
        return "[" + ", ".join(repr(float(v)) for v in np.asarray(a).ravel()) + "]"

    fid = cal.name if frame_id is None else frame_id
    if ros2:
        header = f"header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: {fid}\n"
        keys = ("d", "k", "r", "p")
    else:
        header = f'header:\n  seq: 0\n  stamp:\n    secs: 0\n    nsecs: 0\n  frame_id: "{fid}"\n'
        keys = ("D", "K", "R", "P")
    d, k, r, p = keys
    return (
        header
        + f"height: {cal.height}\nwidth: {cal.width}\n"
        + f'distortion_model: "{cal.distortion_model}"\n'
        + f"{d}: {flat(cal.D)}\n{k}: {flat(cal.K)}\n{r}: {flat(cal.R)}\n{p}: {flat(cal.P)}\n"
        + "binning_x: 0\nbinning_y: 0\n"
        + "roi:\n  x_offset: 0\n  y_offset: 0\n  height: 0\n  width: 0\n  do_rectify: false\n"
        + "---\n"
    )


def calibration_from_rosbags(msg: Any) -> CameraCalibration:
    """A calibration from a ``sensor_msgs/msg/CameraInfo`` deserialised by ``rosbags``.

    ROS 2 messages spell the matrices ``k d r p``, ROS 1 ones ``K D R P``.

    Raises:
        KnowledgeError: the message is not a usable calibration.
    """

    def field(name: str) -> list[float]:
        return [float(v) for v in getattr(msg, name, getattr(msg, name.upper(), []))]

    return calibration_from_msg(
        {
            "header": {"frame_id": msg.header.frame_id},
            "width": int(msg.width),
            "height": int(msg.height),
            "distortion_model": msg.distortion_model or "plumb_bob",
        }
        | {k: field(k) for k in "kdrp"}
    )
