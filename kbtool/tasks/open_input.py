"""Open whatever ``kbtool recognize`` is given: a ROS bag, a BOP dataset or an image-set folder.

=====================================  ==========================================
input                                  read by
=====================================  ==========================================
``.bag`` file, ROS 2 bag folder or     :func:`kbtool.sensors.rosbag.open_bag`
its ``.db3`` / ``.mcap`` file
folder of split folders of scenes      :func:`kbtool.sensors.bop_dataset.open_bop_dataset`
folder with ``rgb/``, ``left/`` or     :func:`kbtool.sensors.image_sets.open_image_set`
images
=====================================  ==========================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from kbtool.errors import UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.bop_dataset import SceneSelection, is_bop_dataset, open_bop_dataset
from kbtool.sensors.frame_selection import FrameSelection
from kbtool.sensors.image_sets import open_image_set
from kbtool.sensors.rosbag import BagOptions, is_bag, open_bag


@dataclass(frozen=True)
class InputOptions:
    """Options that only some inputs take.

    Attributes:
        bag: bag reading options (topics, tolerance, every, start, end, world frame).
        split: BOP dataset split.
        scenes: BOP scene ids (None: all).
        bag_only: names of bag options the user set (refused for other inputs).
        bop_only: names of BOP options the user set (refused for other inputs).
        selection: which frames to keep (every input kind; None: all).
    """

    bag: Any = None
    split: str = "test"
    scenes: SceneSelection | None = None
    bag_only: tuple[str, ...] = field(default_factory=tuple)
    bop_only: tuple[str, ...] = field(default_factory=tuple)
    selection: FrameSelection | None = None


def open_input(path: Path, options: InputOptions, limits: Limits = DEFAULT_LIMITS) -> Any:
    """The frames of a bag, a BOP dataset or an image set (same iteration interface).

    Raises:
        UsageError: an option that this kind of input does not take.
        InputFileError, KnowledgeError: as the reader raises them.
    """
    selection = options.selection or FrameSelection()
    if is_bag(path):
        _refuse(options.bop_only, "a ROS bag")
        return selection.apply(open_bag(path, options.bag or BagOptions(), limits))
    _refuse(options.bag_only, "a folder")
    if is_bop_dataset(path):
        return selection.apply(open_bop_dataset(path, options.split, options.scenes, limits))
    _refuse(options.bop_only, "an image set (not a BOP dataset root)")
    return selection.apply(open_image_set(path, limits))


def _refuse(names: tuple[str, ...], what: str) -> None:
    if names:
        raise UsageError(
            f"{names[0]} does not apply to {what}",
            key=names[0],
            hint="pick frames of any input with --frames-select 0,3-5, --every N or --first N",
        )
