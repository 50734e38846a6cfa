"""Hostile bags, BOP datasets and calibrations for :mod:`benchmarks.hostile_inputs`.

:func:`write_cases` writes each case into a folder; :func:`read_case` is what
the measured child process runs: it opens the input as ``kbtool recognize``
would (every frame of a bag decoded, every scene of a dataset opened) and
returns an outcome such as ``frames=2,errors=1`` or the refusal's code.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "examples" / "kitchen_sample"
LEFT = "/stereo/left/image_raw"


def _bag_cases(folder: Path) -> dict[str, tuple[str, Path]]:
    from tests.rosbag_fixtures import (
        lie_about_data_length,
        lie_about_record_length,
        mark_message,
        png_header_claiming,
        write_sample_bag,
    )

    kinds = {
        "ros1": {"ros1": True},
        "sqlite3": {"ros1": False},
        "mcap": {"ros1": False, "storage": "mcap"},
    }

    def bag(name: str, kind: str = "ros1", **kw) -> Path:
        p = folder / (f"{name}.bag" if kind == "ros1" else name)
        return write_sample_bag(p, SAMPLE, **kinds[kind], **kw)

    out: dict[str, tuple[str, Path]] = {}
    nan_q = {1: ([0.0, 0.0, 1.0], [float("nan"), 0.0, 0.0, 1.0])}
    out["bag_tf_nan_quaternion"] = ("bag", bag("tfnan", tf_override=nan_q))
    out["bag_tf_zero_quaternion"] = (
        "bag",
        bag("tfzero", tf_override={1: ([0, 0, 1], [0, 0, 0, 0])}),
    )
    out["bag_tf_translation_1e300"] = (
        "bag",
        bag("tfhuge", tf_override={1: ([1e300, 0, 0], [0, 0, 0, 1])}),
    )
    png = png_header_claiming(30000, 30000)
    out["bag_png_30000x30000_mcap"] = (
        "bag",
        bag("png", "mcap", compressed=True, left_data={1: png}),
    )
    out["bag_sync_depth_5hz_colour_10hz"] = (
        "bag_tol_0.15",
        bag("sync", frames=4, stereo=False, depth_every=2),
    )
    out["bag_no_camera_info"] = ("bag", bag("noinfo", frames=1, camera_info=False, stereo=False))
    n = 640 * 480 * 3

    def damage(tp: str, k: int, raw: bytes) -> bytes:
        return lie_about_data_length(raw, n) if (tp, k) == (LEFT, 1) else raw

    for kind in kinds:
        out[f"bag_data_length_4GB_{kind}"] = ("bag", bag(f"dmg_{kind}", kind, mutate=damage))

    def mark(tp: str, k: int, raw: bytes) -> bytes:
        return mark_message(raw) if (tp, k) == (LEFT, 1) else raw

    for kind, value in (("ros1", 0xFFFFFFF0), ("mcap", 2**40)):
        p = bag(f"rec_{kind}", kind, mutate=mark)
        lie_about_record_length(p if kind == "ros1" else next(p.glob("*.mcap")), kind, value)
        out[f"bag_record_length_lie_{kind}"] = ("bag", p)
    return out


def _bop_cases(folder: Path) -> dict[str, tuple[str, Path]]:
    from tests.bop_fixtures import make_bop_dataset

    ds = make_bop_dataset(folder / "ds", SAMPLE)
    out: dict[str, tuple[str, Path]] = {
        "bop_scenes_0-100000000": ("bop_scenes_0-100000000", ds),
        "bop_scenes_0-100000000000": ("bop_scenes_0-100000000000", ds),
        "bop_scenes_reversed_50-48": ("bop_scenes_50-48", ds),
    }
    uni = make_bop_dataset(folder / "uni", SAMPLE)
    for name in ("²", "٤٨"):
        shutil.copytree(uni / "test" / "000049", uni / "test" / name)
    out["bop_scene_folders_not_ascii"] = ("bop_scenes_", uni)
    info = folder / "models_info_300x3.json"
    rot = [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]
    cont = [{"axis": [0, 0, 1], "offset": [0, 0, 0]}] * 3
    info.write_text(
        json.dumps(
            {
                "1": {
                    "diameter": 100,
                    "symmetries_discrete": [rot] * 300,
                    "symmetries_continuous": cont,
                }
            }
        )
    )
    out["models_info_300x3_symmetries"] = ("models_info", info)
    zero = folder / "models_info_zero_axis.json"
    zero.write_text(
        json.dumps(
            {
                "1": {
                    "diameter": 100,
                    "symmetries_continuous": [{"axis": [0, 0, 0], "offset": [0, 0, 0]}],
                }
            }
        )
    )
    out["models_info_zero_axis"] = ("models_info", zero)
    cam = {"fx": 1e308, "fy": 1e308, "cx": 320, "cy": 240, "width": 640, "height": 480}
    p = folder / "camera_fx_1e308.json"
    p.write_text(json.dumps(cam))
    out["camera_json_fx_1e308"] = ("camera_json", p)
    p = folder / "camera_depth_scale_1e300.json"
    p.write_text(json.dumps(cam | {"fx": 500, "fy": 500, "depth_scale": 1e300}))
    out["camera_json_depth_scale_1e300"] = ("camera_json", p)
    return out


def _stereo_cases(folder: Path) -> dict[str, tuple[str, Path]]:
    from dataclasses import replace

    import numpy as np

    from kbtool.sensors.calibration import read_calibration, write_calibration
    from tests.test_opencv_stereo import _stereo_calib_files

    out: dict[str, tuple[str, Path]] = {}
    cv = folder / "opencv_T_1e-12"
    cv.mkdir()
    _stereo_calib_files(cv, change={"T": lambda T: T / np.linalg.norm(T) * 1e-12})
    out["stereo_opencv_baseline_1e-12"] = ("stereo", cv)
    right = read_calibration(SAMPLE / "right.yaml")
    for name, change in (
        ("stereo_ros_baseline_1e-12", {"P": right.P * [1, 1, 1, 1e-12 / right.baseline]}),
        ("stereo_ros_principal_point_1e6", {"P": right.P + [[0, 0, 1e6, 0], [0] * 4, [0] * 4]}),
        ("stereo_ros_fx_1e308", {"K": right.K * [[1e308 / right.K[0, 0]], [1], [1]]}),
    ):
        d = folder / name
        d.mkdir()
        shutil.copy(SAMPLE / "left.yaml", d / "left.yaml")
        write_calibration(replace(right, **change), d / "right.yaml")
        out[name] = ("stereo", d)
    return out


def write_cases(folder: Path) -> dict[str, tuple[str, Path]]:
    """Case name -> (reader kind, path) of every bag, BOP and stereo case."""
    return _bag_cases(folder) | _bop_cases(folder) | _stereo_cases(folder)


def read_case(kind: str, path: Path) -> str:
    """Open the input as recognition would; the outcome (frames and errors), or raise KbError."""
    if kind.startswith("bag"):
        from kbtool.sensors.image_sets import FrameError
        from kbtool.sensors.rosbag import BagOptions, open_bag

        tol = float(kind.split("_")[-1]) if kind.startswith("bag_tol") else 0.01
        frames = list(open_bag(path, BagOptions(tolerance=tol)))
        errors = [f for f in frames if isinstance(f, FrameError)]
        codes = sorted({f.error.code for f in errors})
        return f"frames={len(frames) - len(errors)},errors={len(errors)}" + (
            f"({'+'.join(codes)})" if codes else ""
        )
    if kind.startswith("bop_scenes"):
        from kbtool.sensors.bop_dataset import open_bop_dataset, parse_scenes

        ds = open_bop_dataset(path, "test", parse_scenes(kind.removeprefix("bop_scenes_") or None))
        return f"scenes={len(ds.scene_sets)}"
    if kind == "models_info":
        from kbtool.sensors.bop_models_info import read_models_info

        return f"objects={len(read_models_info(path))}"
    if kind == "camera_json":
        from kbtool.sensors.bop_dataset import read_camera_json

        read_camera_json(path)
        return "ok"
    from kbtool.sensors.stereo_calibration import read_stereo_calibration

    read_stereo_calibration(path, lambda: (640, 480))
    return "ok"
