"""Opening ROS bags with ``rosbags``: which paths are bags, and a reader whose errors are located.

A ROS 1 bag is a ``.bag`` file; a ROS 2 bag is a folder with ``metadata.yaml``
(its ``.db3`` or ``.mcap`` file means that folder).  :func:`bag_reader` opens
any of them with rosbags' ``AnyReader`` and turns its errors into
:class:`~kbtool.errors.InputFileError`.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from kbtool.errors import InputFileError, KbError, MissingExtraError

ROS2_SUFFIXES = (".db3", ".mcap")


def bag_paths(path: Path) -> list[Path]:
    """What ``AnyReader`` opens for a bag path (a ROS 2 file means its folder).

    Raises:
        InputFileError: not a bag.
    """
    p = Path(path)
    if p.is_file() and p.suffix == ".bag":
        return [p]
    if p.is_file() and p.suffix in ROS2_SUFFIXES:
        if (p.parent / "metadata.yaml").is_file():
            return [p.parent]
        raise InputFileError(
            "a ROS 2 storage file without its metadata.yaml",
            path=p,
            hint="give the bag folder that ros2 bag record wrote (with metadata.yaml)",
        )
    if p.is_dir() and (p / "metadata.yaml").is_file():
        return [p]
    raise InputFileError(
        f"'{p}' is not a ROS bag", path=p, hint="give a .bag file or a ROS 2 bag folder"
    )


def is_bag(path: Path) -> bool:
    """Whether a path is a ROS 1 or ROS 2 bag."""
    try:
        bag_paths(path)
    except InputFileError:
        return False
    return True


@contextmanager
def bag_reader(path: Path) -> Iterator[Any]:
    """An open ``rosbags`` AnyReader; its errors (damaged, truncated bags) become InputFileError.

    Raises:
        MissingExtraError: rosbags is not installed.
        InputFileError: the bag cannot be opened or read.
    """
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as e:
        raise MissingExtraError(
            "reading ROS bags needs the rosbags package", hint="pip install 'kbtool[ros]'"
        ) from e

    paths = bag_paths(path)
    try:
        reader = AnyReader(paths, default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as e:  # rosbags raises its own error classes per format
        raise InputFileError(
            f"cannot open the bag: {e}", path=path, hint="the bag may be damaged or truncated"
        ) from e
    try:
        yield reader
    except KbError:
        raise
    except Exception as e:  # a damaged chunk or message met while reading
        raise InputFileError(
            f"cannot read the bag: {e}", path=path, hint="the bag may be damaged or truncated"
        ) from e
    finally:
        reader.close()


__all__ = ["ROS2_SUFFIXES", "bag_paths", "bag_reader", "is_bag"]
