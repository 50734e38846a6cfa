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

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KnowledgeError, UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.sensors.bop import MM, read_json
from kbtool.sensors.image_sets import LAYOUT_FRAMES, FrameMode, ImageSet, open_image_set

_HINT = "see the BOP format: https://github.com/thodan/bop_toolkit/blob/master/docs/bop_datasets_format.md"


@dataclass(frozen=True)
class ModelInfo:
    """One object of ``models_info.json``.

    Attributes:
        obj_id: BOP object id.
        diameter: largest distance between two model points [m].
        symmetries_discrete: (N, 4, 4) model-frame symmetries [m] (identity not included).
        symmetries_continuous: (axis (3,), offset (3,) [m]) pairs.
    """

    obj_id: int
    diameter: float
    symmetries_discrete: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4)))
    symmetries_continuous: tuple[tuple[np.ndarray, np.ndarray], ...] = ()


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
    out: dict[str, Any] = {"cam_K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]}
    if "depth_scale" in data:
        out["depth_scale"] = float(data["depth_scale"])
    out["width"], out["height"] = int(data["width"]), int(data["height"])
    return out


def read_models_info(path: Path) -> dict[int, ModelInfo]:
    """``models_info.json``: object id -> diameter and symmetries (converted to metres).

    Raises:
        InputFileError: not JSON.
        KnowledgeError: an entry of the wrong form; the key names it (``5.symmetries_discrete``).
    """
    data = read_json(path)
    if not isinstance(data, dict):
        raise KnowledgeError("expected an object keyed by obj_id", path=path, hint=_HINT)
    out = {}
    for key, e in data.items():
        where = "obj_id"
        try:
            obj_id = int(key)
            if not isinstance(e, dict):
                raise TypeError("not an object")
            where = "diameter"
            diameter = float(e["diameter"]) / MM
            where = "symmetries_discrete"
            disc = np.asarray(e.get("symmetries_discrete", []), dtype=np.float64).reshape(-1, 4, 4)
            disc[:, :3, 3] /= MM
            where = "symmetries_continuous"
            cont = tuple(
                (
                    np.asarray(s["axis"], dtype=np.float64).reshape(3),
                    np.asarray(s["offset"], dtype=np.float64).reshape(3) / MM,
                )
                for s in e.get("symmetries_continuous", [])
            )
        except (KeyError, TypeError, ValueError) as err:
            raise KnowledgeError(
                f"bad entry: {err}",
                path=path,
                key=f"{key}.{where}",
                hint=_HINT,
            ) from err
        if not (np.isfinite(diameter) and diameter > 0) or not np.all(np.isfinite(disc)):
            raise KnowledgeError("non-finite or non-positive value", path=path, key=key)
        out[obj_id] = ModelInfo(obj_id, diameter, disc, cont)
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
    out = {}
    for p in sorted(split_dir.iterdir()):
        if p.is_dir() and p.name.isdigit() and (p / "scene_camera.json").is_file():
            out[int(p.name)] = p
    return out


def is_bop_dataset(root: Path) -> bool:
    """Whether a folder is a BOP dataset root (split folders of numbered scenes)."""
    root = Path(root)
    if not root.is_dir() or (root / "scene_camera.json").is_file():
        return False
    return any(p.is_dir() and _scene_dirs(p) for p in root.iterdir() if not p.name.startswith("."))


def parse_scenes(text: str | None) -> list[int] | None:
    """``"48,49"`` or ``"48-50"`` -> scene ids (None: all).

    Raises:
        UsageError: not a list of non-negative integers or ranges.
    """
    if not text:
        return None
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            ids = range(int(lo), int(hi) + 1) if sep else [int(lo)]
            if len(ids) > 100_000 or len(out) > 100_000:  # never expand a huge range
                raise UsageError(
                    "--scenes names more than 100,000 scenes", hint="give the scenes you have"
                )
            out.extend(ids)
    except ValueError:
        raise UsageError(f"--scenes takes ids like 48,49 or 48-50, not '{text}'") from None
    if any(i < 0 for i in out):
        raise UsageError("scene ids are non-negative", key="--scenes")
    return sorted(set(out))


def open_bop_dataset(
    root: Path,
    split: str = "test",
    scenes: list[int] | None = None,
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
    wanted = scenes if scenes is not None else sorted(found)
    missing = [s for s in wanted if s not in found]
    if missing:
        raise UsageError(
            f"split '{split}' has no scene {missing[0]}",
            key="--scenes",
            hint=f"scenes: {', '.join(str(s) for s in sorted(found))}",
        )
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
