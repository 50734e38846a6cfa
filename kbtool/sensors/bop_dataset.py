"""BOP datasets: ``camera.json``, ``models/models_info.json`` and split folders of scenes.

Layout (as the BOP toolkit writes and reads it)::

    DATASET/
      camera.json                 {"cx", "cy", "fx", "fy", "width", "height", "depth_scale"}
      models/models_info.json     {"1": {"diameter" [mm], "min_x"..., "symmetries_discrete":
                                  [[16 numbers, t in mm]], "symmetries_continuous":
                                  [{"axis": [3], "offset": [3, mm]}]}}
      models/obj_000001.ply       model in millimetres (optional here)
      test/000048/                one scene: rgb/, depth/, scene_camera.json, scene_gt.json

Each scene is read as an RGB-D set (:mod:`kbtool.sensors.image_sets`), with
``camera.json`` filling the ``cam_K`` and ``depth_scale`` its entries lack.  A
scene without ``cam_R_w2c`` has no camera pose: the camera frame is the world
frame.  This module reads; :mod:`kbtool.sensors.bop` holds the per-scene
JSON files.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KnowledgeError, UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.bop import read_json
from kbtool.sensors.bop_models_info import ModelInfo, read_models_info
from kbtool.sensors.calibration_checks import (
    MAX_SIDE,
    Where,
    check_depth_scale,
    check_intrinsics,
    check_principal_point,
)
from kbtool.sensors.image_sets import LAYOUT_FRAMES, FrameMode, ImageSet, open_image_set

#: Digits of one ``--scenes`` id (BOP writes six).
MAX_SCENE_DIGITS = 12

_HINT = "see the BOP format: https://github.com/thodan/bop_toolkit/blob/master/docs/bop_datasets_format.md"


def read_camera_json(path: Path) -> dict[str, Any]:
    """``camera.json`` as ``scene_camera.json`` defaults (``cam_K``, ``depth_scale``) plus the size.

    Raises:
        InputFileError: not JSON.
        KnowledgeError: a key is missing or not a number.
    """
    data = read_json(path)
    keys = ("fx", "fy", "cx", "cy")
    if not isinstance(data, dict):
        raise KnowledgeError("expected an object", path=path, hint=_HINT)
    for k in (*keys, "width", "height"):
        v = data.get(k)
        if not isinstance(v, int | float) or isinstance(v, bool) or not np.isfinite(v):
            problem = f"missing '{k}'" if v is None else f"'{k}' is not a finite number"
            raise KnowledgeError(problem, path=path, key=k, hint=_HINT)
    fx, fy, cx, cy = (float(data[k]) for k in keys)
    for k in ("width", "height"):
        if data[k] != int(data[k]) or not 1 <= data[k] <= MAX_SIDE:
            raise KnowledgeError(
                f"'{k}' must be a whole number of pixels in 1..{MAX_SIDE}, not {data[k]!r}",
                path=path,
                key=k,
                code="bad-image-size",
                hint=_HINT,
            )
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    check_intrinsics(K, path=path, key="fx, fy, cx, cy")
    width, height = int(data["width"]), int(data["height"])
    check_principal_point(K, width, height, Where(path, "cx, cy"))
    out: dict[str, Any] = {"cam_K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]}
    if "depth_scale" in data:
        v = data["depth_scale"]
        if not isinstance(v, int | float) or isinstance(v, bool) or not np.isfinite(v):
            raise KnowledgeError(
                "'depth_scale' is not a finite number", path=path, key="depth_scale"
            )
        out["depth_scale"] = check_depth_scale(float(v), Where(path, "depth_scale"))
    out["width"], out["height"] = width, height
    return out


@dataclass
class BopDataset:
    """Scenes of one split of a BOP dataset.

    Attributes:
        root: the dataset folder.
        split: the split folder name (``test``, ``val``, ...).
        scene_sets: scene id -> its RGB-D set.
        models_info: object id -> model info (empty without ``models_info.json``).
        camera: ``camera.json`` defaults, if any.
    """

    root: Path
    split: str
    scene_sets: dict[int, ImageSet]
    models_info: dict[int, ModelInfo] = field(default_factory=dict)
    camera: dict[str, Any] | None = None
    layout: str = "bop"

    def __len__(self) -> int:
        return sum(len(s) for s in self.scene_sets.values())

    def scenes(self) -> Iterator[tuple[int, ImageSet]]:
        """(scene id, set) in scene order."""
        yield from sorted(self.scene_sets.items())

    @property
    def default_frames(self) -> FrameMode:
        """BOP images are independent shots."""
        return LAYOUT_FRAMES["bop"]

    @property
    def entries(self) -> list[Any]:
        """Every frame's entry, scene after scene."""
        return [e for _, s in self.scenes() for e in s.entries]

    def model_path(self, obj_id: int) -> Path | None:
        """``models/obj_XXXXXX.ply`` if the dataset has it."""
        p = self.root / "models" / f"obj_{obj_id:06d}.ply"
        return p if p.is_file() else None


def _scene_dirs(split_dir: Path) -> dict[int, Path]:
    """Scene id -> folder, for folders named in ASCII digits holding ``scene_camera.json``.

    Raises:
        InputFileError: two folders name the same scene (``48`` and ``000048``).
    """
    out: dict[int, Path] = {}
    for p in sorted(split_dir.iterdir()):
        if p.name.isascii() and p.name.isdigit() and (p / "scene_camera.json").is_file():
            s = int(p.name)
            if s in out:
                raise InputFileError(
                    f"folders '{out[s].name}' and '{p.name}' are both scene {s}",
                    path=p,
                    code="duplicate-scene",
                    hint="BOP scene folders are six-digit ids (000048); remove or rename one",
                )
            out[s] = p
    return out


def is_bop_dataset(root: Path) -> bool:
    """Whether a folder is a BOP dataset root (split folders of numbered scenes)."""
    root = Path(root)
    if not root.is_dir() or (root / "scene_camera.json").is_file():
        return False
    return any(p.is_dir() and _scene_dirs(p) for p in root.iterdir() if not p.name.startswith("."))


@dataclass(frozen=True)
class SceneSelection:
    """Scene ids chosen with ``--scenes``, kept as inclusive ranges (never expanded).

    Attributes:
        ranges: sorted, merged ``(first, last)`` pairs.
    """

    ranges: tuple[tuple[int, int], ...]

    def __contains__(self, scene: object) -> bool:
        if not isinstance(scene, int):
            return False
        k = bisect_right(self.ranges, (scene, math.inf)) - 1
        return k >= 0 and self.ranges[k][0] <= scene <= self.ranges[k][1]

    def count(self) -> int:
        """How many ids are chosen."""
        return sum(hi - lo + 1 for lo, hi in self.ranges)

    def first_missing(self, found: Iterable[int]) -> int | None:
        """The smallest chosen id not in ``found``, or None (costs O(found), not O(ranges))."""
        have = sorted(s for s in set(found) if s in self)
        k = 0
        for lo, hi in self.ranges:
            expect = lo
            while k < len(have) and have[k] <= hi:
                if have[k] != expect:
                    return expect
                expect += 1
                k += 1
            if expect <= hi:
                return expect
        return None

    @classmethod
    def of(cls, ids: Iterable[int]) -> SceneSelection:
        """A selection of single ids."""
        return cls(_merged([(i, i) for i in ids]))


def _merged(pairs: list[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    out: list[tuple[int, int]] = []
    for lo, hi in sorted(pairs):
        if out and lo <= out[-1][1] + 1:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return tuple(out)


def _scene_id(text: str, whole: str) -> int:
    t = text.strip()
    if not (t.isascii() and t.isdigit()) or len(t) > MAX_SCENE_DIGITS:
        raise UsageError(
            f"--scenes takes ids like 48,49 or 48-50, not '{whole[:80]}'",
            key="--scenes",
            expected=f"non-negative whole numbers of at most {MAX_SCENE_DIGITS} ASCII digits",
        )
    return int(t)


def parse_scenes(text: str | None) -> SceneSelection | None:
    """``"48,49"`` or ``"48-50"`` -> the chosen scenes (None: all), as ranges.

    A range is kept as its two ends, so ``0-100000000000`` costs nothing.

    Raises:
        UsageError: not a list of non-negative integers or ranges, or a range
            whose end is below its start (``50-48``).
    """
    if not text:
        return None
    pairs = []
    for part in text.split(","):
        lo_text, sep, hi_text = part.partition("-")
        lo = _scene_id(lo_text, text)
        hi = _scene_id(hi_text, text) if sep else lo
        if hi < lo:
            raise UsageError(
                f"--scenes range '{part.strip()}' ends before it starts",
                key="--scenes",
                hint=f"write it as {hi}-{lo}",
            )
        pairs.append((lo, hi))
    return SceneSelection(_merged(pairs))


def open_bop_dataset(
    root: Path,
    split: str = "test",
    scenes: SceneSelection | Iterable[int] | None = None,
    limits: Limits = DEFAULT_LIMITS,
) -> BopDataset:
    """Open some scenes of a BOP dataset split without decoding any image.

    Raises:
        UsageError: the split or a scene is missing (the error lists what exists).
        InputFileError: a JSON file is unreadable.
        KnowledgeError: a BOP file is malformed.
    """
    root = Path(root)
    split_dir = root / split
    if not split_dir.is_dir():
        splits = sorted(p.name for p in root.iterdir() if p.is_dir() and _scene_dirs(p))
        raise UsageError(
            f"the dataset has no split '{split}'",
            key="--split",
            hint=f"splits: {', '.join(splits) or 'none'}",
        )
    found = _scene_dirs(split_dir)
    chosen = scenes if isinstance(scenes, SceneSelection | None) else SceneSelection.of(scenes)
    missing = None if chosen is None else chosen.first_missing(found)
    if missing is not None:
        listed = ", ".join(str(s) for s in sorted(found)[:50])
        raise UsageError(
            f"split '{split}' has no scene {missing}",
            key="--scenes",
            hint=f"scenes: {listed}{', ...' if len(found) > 50 else ''}",
        )
    wanted = sorted(s for s in found if chosen is None or s in chosen)
    cam = read_camera_json(root / "camera.json") if (root / "camera.json").is_file() else None
    defaults = {k: v for k, v in (cam or {}).items() if k in ("cam_K", "depth_scale")}
    sets = {}
    for s in wanted:
        image_set = open_image_set(found[s], limits, camera_defaults=defaults or None)
        if image_set.layout != "rgbd":
            raise InputFileError(
                f"scene {s} is not an RGB-D scene (no rgb/)", path=found[s], hint=_HINT
            )
        sets[s] = image_set
    info_path = root / "models" / "models_info.json"
    info = read_models_info(info_path) if info_path.is_file() else {}
    return BopDataset(root, split, sets, info, cam)
