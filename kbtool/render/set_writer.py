"""Writing a rendered image set in one of the layouts kbtool reads, atomically as a whole.

The set is written into a temporary folder next to the destination and renamed
into place at the end (:class:`kbtool.io.staged_output.StagedOutput`), so an
interrupted render (an error, a full disk, SIGTERM, Ctrl-C) leaves no
half-written set, and the folder of one killed with SIGKILL is removed by the
next render beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import UsageError
from kbtool.io.json_file import dumps_json
from kbtool.io.staged_output import StagedOutput
from kbtool.sensors.bop import CameraInfo, GtPose, write_scene_camera, write_scene_gt
from kbtool.sensors.calibration import CameraCalibration, write_calibration
from kbtool.sensors.images import write_color, write_depth, write_mask

#: Depth images store millimetres divided by this (BOP's depth_scale): 0.1 mm steps.
DEPTH_SCALE = 0.1


@dataclass
class SetWriter:
    """Accumulates frames of one set in a temporary folder.

    Attributes:
        out: the destination folder.
        layout: stereo, rgbd or mono.
        image_format: png or jpg for colour images.
        overwrite: replace an existing destination.
    """

    out: Path
    layout: str
    image_format: str = "png"
    overwrite: bool = False
    cameras: dict[int, CameraInfo] = field(default_factory=dict)
    gt: dict[int, list[GtPose]] = field(default_factory=dict)
    gt_info: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    tmp: Path = field(init=False)
    _stage: StagedOutput = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Create the temporary folder.

        Raises:
            UsageError: ``out`` exists and ``overwrite`` is off.
            WriteError: the folder cannot be created.
        """
        if self.out.exists() and not self.overwrite:
            raise UsageError(
                f"'{self.out}' already exists",
                path=self.out,
                hint="choose another --out, or pass --overwrite",
            )
        self._stage = StagedOutput(self.out, replace=True)
        self.tmp = self._stage.open()

    @property
    def color_dir(self) -> str:
        """Folder of the (left) colour images."""
        return {"stereo": "left", "rgbd": "rgb", "mono": "images"}[self.layout]

    def calibrations(self, left: CameraCalibration, right: CameraCalibration | None) -> None:
        """Write the set's calibration files."""
        if self.layout == "stereo":
            assert right is not None
            write_calibration(left, self.tmp / "left.yaml")
            write_calibration(right, self.tmp / "right.yaml")
        else:
            write_calibration(left, self.tmp / "camera.yaml")

    def frame(
        self,
        im_id: int,
        bgr: np.ndarray,
        right: np.ndarray | None,
        depth: np.ndarray | None,
        info: CameraInfo,
        gt: list[GtPose],
        masks: list[tuple[np.ndarray, np.ndarray]],
    ) -> None:
        """Write one frame: images, depth, masks and its BOP entries.

        Args:
            im_id: image id.
            bgr: (H, W, 3) colour image (left for stereo).
            right: the right image, for stereo.
            depth: (H, W) float32 depth [m] registered to ``bgr`` (0 = none).
            info: the camera entry.
            gt: ground-truth poses.
            masks: per ground-truth pose, its (full, visible) masks.
        """
        name = f"{im_id:06d}"
        write_color(self.tmp / self.color_dir / f"{name}.{self.image_format}", bgr)
        if right is not None:
            write_color(self.tmp / "right" / f"{name}.{self.image_format}", right)
        if depth is not None:
            raw = np.clip(np.rint(depth * 1000.0 / DEPTH_SCALE), 0, 65535).astype(np.uint16)
            write_depth(self.tmp / "depth" / f"{name}.png", raw)
        self.cameras[im_id] = info
        self.gt[im_id] = gt
        rows = []
        for k, (full, visib) in enumerate(masks):
            write_mask(self.tmp / "mask" / f"{name}_{k:06d}.png", full)
            write_mask(self.tmp / "mask_visib" / f"{name}_{k:06d}.png", visib)
            rows.append(_gt_info(full, visib))
        self.gt_info[str(im_id)] = rows

    def finish(self, info: dict[str, Any]) -> Path:
        """Write the BOP files and move the set into place.

        Raises:
            WriteError: a file or the move failed (nothing is left behind).
        """
        try:
            write_scene_camera(self.tmp / "scene_camera.json", self.cameras)
            write_scene_gt(self.tmp / "scene_gt.json", self.gt)
            (self.tmp / "scene_gt_info.json").write_text(dumps_json(self.gt_info, indent=1))
            (self.tmp / "render_info.json").write_text(dumps_json(info, indent=2))
            return self._stage.commit()
        finally:
            self._stage.close()

    def abort(self) -> None:
        """Remove the temporary folder."""
        self._stage.close()


def _bbox(mask: np.ndarray) -> list[int]:
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return [-1, -1, 0, 0]
    return [
        int(xs.min()),
        int(ys.min()),
        int(xs.max() - xs.min() + 1),
        int(ys.max() - ys.min() + 1),
    ]


def _gt_info(full: np.ndarray, visib: np.ndarray) -> dict[str, Any]:
    n_all, n_vis = int(full.sum()), int(visib.sum())
    return {
        "bbox_obj": _bbox(full),
        "bbox_visib": _bbox(visib),
        "px_count_all": n_all,
        "px_count_visib": n_vis,
        "visib_fract": n_vis / n_all if n_all else 0.0,
    }
