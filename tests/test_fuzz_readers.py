"""Property-based fuzzing of every sensor/result reader and the CLI number parsers.

Each reader gets inputs built by mutating a valid file (keys dropped, values
swapped for other types, NaN, huge numbers, deep nesting, raw bytes).  The only
acceptable outcomes are a result that passes the reader's own invariants, or a
:class:`~kbtool.errors.KbError` diagnostic; any other exception fails.  The
default run takes 1,000 examples per reader; the ``slow`` variants 10,000.
Hypothesis's deadline bounds the time of each case (5 s, also on a loaded machine).
The slow variants run only when selected: ``pytest -m slow tests/test_fuzz_readers.py``.
"""

from __future__ import annotations

import json
import math
import random
import struct
import tempfile
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.cli.numbers import (
    check_name,
    parse_bins,
    parse_floats,
    parse_pose,
    parse_roi,
    parse_sigmas,
)
from kbtool.errors import KbError, UsageError
from kbtool.sensors.bop import read_results, read_scene_camera, read_scene_gt
from kbtool.sensors.calibration import read_calibration

FAST = settings(
    max_examples=1000,
    deadline=timedelta(seconds=5),
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
SLOW = settings(
    FAST,
    max_examples=10_000,
    derandomize=False,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)


_TMP = Path(tempfile.mkdtemp(prefix="kbtool-fuzz-"))

# --- random building blocks (driven by a hypothesis-chosen seed: cheap to generate) -----

SPECIAL = [
    0,
    0.0,
    -0.0,
    1e308,
    -1e308,
    5e-324,
    450.0,
    1.0,
    -1,
    10**80,
    float("nan"),
    float("inf"),
    float("-inf"),
    True,
    None,
    "",
    "x",
    "1.5",
    "nan",
    "9" * 5000,
]
ALPHABET = "abc01 ._-/\\:,[]{}#&*!|>'\"\x00\x7f\u00e9\u4e2d\U0001f600"


def _number(r: random.Random) -> object:
    k = r.randrange(6)
    if k == 0:
        return r.randint(-(10**6), 10**6)
    if k == 1:
        return r.uniform(-1e4, 1e4)
    if k == 2:
        return r.choice(SPECIAL[:13])
    if k == 3:
        return r.randint(-(10**80), 10**80)
    if k == 4:
        return r.choice([0.0, 1.0, -1.0, 0.5])
    return struct.unpack("<d", r.randbytes(8))[0]


def _text(r: random.Random, n: int = 12) -> str:
    return "".join(r.choice(ALPHABET) for _ in range(r.randrange(n)))


def _value(r: random.Random, depth: int = 0) -> object:
    k = r.randrange(9 if depth < 3 else 5)
    if k == 0:
        return _number(r)
    if k == 1:
        return r.choice(SPECIAL)
    if k == 2:
        return _text(r)
    if k == 3:
        return None if r.random() < 0.5 else r.random() < 0.5
    if k == 4:
        return [_number(r) for _ in range(r.randrange(12))]
    if k in (5, 6):
        return [_value(r, depth + 1) for _ in range(r.randrange(5))]
    if k == 7:
        return {_text(r, 6): _value(r, depth + 1) for _ in range(r.randrange(4))}
    return _deep(r.choice([2, 40, 999, 3000]))


def _deep(depth: int, leaf: object = 1) -> object:
    out: object = leaf
    for _ in range(depth):
        out = [out]
    return out


def _mutate(template: dict, r: random.Random) -> dict:
    """Each key of a valid document: kept, dropped, replaced, or its value perturbed."""
    out = {}
    for k, v in template.items():
        action = "keep" if r.random() < 0.8 else r.choice(["drop", "replace", "perturb"])
        if action == "keep":
            out[k] = v
        elif action == "replace":
            out[k] = _value(r)
        elif action == "perturb" and isinstance(v, list):
            vv = list(v)
            if vv and r.random() < 0.5:
                vv[r.randrange(len(vv))] = _number(r)
            else:
                vv = vv[: r.randrange(len(vv) + 1)] + [_number(r) for _ in range(r.randrange(3))]
            out[k] = vv
        elif action == "perturb" and isinstance(v, dict):
            out[k] = _mutate(v, r)
        elif action != "drop":
            out[k] = v
    for _ in range(r.randrange(3) if r.random() < 0.3 else 0):
        out[_text(r, 8)] = _value(r)
    return out


def _raw_mutation(text: str, r: random.Random) -> bytes:
    data = bytearray(text.encode())
    for _ in range(1 + r.randrange(6)):
        pos = r.randrange(len(data) + 1)
        kind = r.randrange(3)
        if kind == 0:
            n = 1 + r.randrange(12)
            data[pos:pos] = r.randbytes(n) if r.random() < 0.3 else _text(r, n).encode()
        elif kind == 1:
            del data[pos : pos + 1 + r.randrange(40)]
        elif data:
            data[min(pos, len(data) - 1)] = r.randrange(256)
    return bytes(data)


def _write(name: str, data: bytes) -> Path:
    p = _TMP / name
    p.write_bytes(data)
    return p


def _dump_json(data: object) -> bytes:
    try:
        return json.dumps(data).encode()
    except (ValueError, RecursionError):
        return b"[" * 5000


seeds = st.integers(0, 2**63).map(random.Random)


# --- camera_info YAML and OpenCV FileStorage ---------------------------------------------

K = [450.0, 0, 320, 0, 450, 240, 0, 0, 1]
CAMERA_INFO = {
    "image_width": 640,
    "image_height": 480,
    "camera_name": "left",
    "camera_matrix": {"rows": 3, "cols": 3, "data": K},
    "distortion_model": "plumb_bob",
    "distortion_coefficients": {"rows": 1, "cols": 5, "data": [0.1, -0.2, 0, 0, 0]},
    "rectification_matrix": {"rows": 3, "cols": 3, "data": [1, 0, 0, 0, 1, 0, 0, 0, 1]},
    "projection_matrix": {
        "rows": 3,
        "cols": 4,
        "data": [450, 0, 320, -31.5, 0, 450, 240, 0, 0, 0, 1, 0],
    },
}


def _yaml_text(data: dict) -> str:
    try:
        return yaml.safe_dump(data, default_flow_style=None)
    except (yaml.YAMLError, RecursionError, ValueError):
        return "a: " + "[" * 3000 + "\n"


def _filestorage(r: random.Random) -> str:
    keys = [
        "camera_matrix",
        "K",
        "distortion_coefficients",
        "D",
        "rectification_matrix",
        "projection_matrix",
        "image_width",
        "image_height",
        "camera_name",
        "distortion_model",
        "junk",
    ]
    lines = ["%YAML:1.0", "---"]
    for key in r.choices(keys, k=r.randrange(9)):
        kind = r.randrange(5)
        if kind == 0:
            rows = r.choice([3, 1, 4, 0, -1, 17, 10**6])
            cols = r.choice([3, 4, 5, 1, 0, 17, 10**6])
            data = [_number(r) for _ in range(r.choice([9, 12, 5, 0, r.randrange(20)]))]
            lines += [
                f"{key}: !!opencv-matrix",
                f"   rows: {rows}",
                f"   cols: {cols}",
                f"   dt: {r.choice('dfiux')}",
                f"   data: [ {', '.join(map(str, data))} ]",
            ]
        elif kind == 1:
            lines.append(f"{key}: {_number(r)}")
        elif kind == 2:
            lines.append(f"{key}: {json.dumps(_text(r))}")
        elif kind == 3:
            lines.append(f"{key}: [ {', '.join(str(_number(r)) for _ in range(r.randrange(12)))} ]")
        else:
            n = r.choice([1, 20, 500])
            lines.append(f"{key}: " + "[" * n + "]" * n)
    return "\n".join(lines) + "\n"


def _check_calibration(data: bytes) -> None:
    p = _write("cal.yaml", data)
    try:
        cal = read_calibration(p)
    except KbError:
        return
    for m in (cal.K, cal.D, cal.R, cal.P):
        assert np.all(np.isfinite(m))
    assert cal.K[0, 0] > 0 and cal.K[1, 1] > 0 and cal.width > 0 and cal.height > 0


def calibration_file(r: random.Random) -> bytes:
    kind = r.choice(["yaml", "yaml", "raw", "opencv", "opencv_raw"])
    if kind == "yaml":
        return _yaml_text(_mutate(CAMERA_INFO, r)).encode()
    if kind == "raw":
        return _raw_mutation(_yaml_text(CAMERA_INFO), r)
    text = _filestorage(r)
    return text.encode() if kind == "opencv" else _raw_mutation(text, r)


calibration_files = seeds.map(calibration_file)


@FAST
@given(calibration_files)
def test_fuzz_calibration_reader(data):
    _check_calibration(data)


@pytest.mark.slow
@SLOW
@given(calibration_files)
def test_fuzz_calibration_reader_slow(explicit_slow, data):
    _check_calibration(data)


# --- scene_camera.json and scene_gt.json ------------------------------------------------

CAM_ENTRY = {
    "cam_K": K,
    "depth_scale": 0.1,
    "cam_R_w2c": [1, 0, 0, 0, 1, 0, 0, 0, 1],
    "cam_t_w2c": [0, 0, 1000],
}
GT_ENTRY = {
    "obj_id": 1,
    "instance": "cup",
    "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1],
    "cam_t_m2c": [10, 20, 800],
}


def bop_scene_file(r: random.Random) -> tuple[str, bytes]:
    which = r.choice(["scene_camera.json", "scene_gt.json"])
    doc: dict = {}
    for _ in range(r.randrange(5)):
        k = r.choice([str(r.randrange(-5, 10**6)), _text(r, 6), "0", "1", "2", "3"])
        k = "9" * 5000 if r.random() < 0.02 else k
        if which == "scene_camera.json":
            doc[k] = _mutate(CAM_ENTRY, r)
        else:
            doc[k] = [_mutate(GT_ENTRY, r) for _ in range(r.randrange(4))]
    kind = r.choice(["doc", "doc", "raw", "value"])
    if kind == "value":
        return which, _dump_json(_value(r))
    text = _dump_json(doc)
    return which, text if kind == "doc" else _raw_mutation(text.decode(errors="replace"), r)


bop_scene_files = seeds.map(bop_scene_file)


def _check_bop_scene(which: str, data: bytes) -> None:
    p = _write(which, data)
    try:
        if which == "scene_camera.json":
            for cam in read_scene_camera(p).values():
                assert np.all(np.isfinite(cam.K)) and cam.K[0, 0] > 0
                assert cam.T_cam_world is None or np.all(np.isfinite(cam.T_cam_world))
        else:
            for poses in read_scene_gt(p).values():
                for g in poses:
                    assert np.all(np.isfinite(g.R_m2c)) and np.all(np.isfinite(g.t_m2c))
    except KbError:
        pass


@FAST
@given(bop_scene_files)
def test_fuzz_scene_camera_and_scene_gt_readers(case):
    _check_bop_scene(*case)


@pytest.mark.slow
@SLOW
@given(bop_scene_files)
def test_fuzz_scene_camera_and_scene_gt_readers_slow(explicit_slow, case):
    _check_bop_scene(*case)


# --- BOP results CSV ------------------------------------------------------------------------

HEADER = "scene_id,im_id,obj_id,score,R,t,time"


def _field(r: random.Random) -> str:
    k = r.randrange(5)
    if k == 0:
        return str(_number(r))
    if k == 1:
        return " ".join(str(_number(r)) for _ in range(r.choice([3, 9, 2, 10, r.randrange(12)])))
    if k == 2:
        return _text(r)
    if k == 3:
        return r.choice(["nan", "inf", "-inf", "1e999", "", '"', "9" * 5000, "1 " * 70_000])
    return r.choice(["0", "1", "0.5", "-1", "1 0 0 0 1 0 0 0 1", "10 20 300"])


def bop_csv_file(r: random.Random) -> bytes:
    rows = [HEADER if r.random() < 0.9 else _text(r, 40)]
    for _ in range(r.randrange(5)):
        if r.random() < 0.3:
            rows.append(f"0,{r.randrange(10)},1,0.5,1 0 0 0 1 0 0 0 1,10 20 300,-1")
        else:
            rows.append(",".join(_field(r) for _ in range(r.choice([7, 7, 6, 8, r.randrange(10)]))))
    text = "\n".join(rows) + "\n"
    return text.encode() if r.random() < 0.5 else _raw_mutation(text, r)


bop_csv_files = seeds.map(bop_csv_file)


def _check_results(name: str, data: bytes) -> None:
    p = _write(name, data)
    try:
        for e in read_results(p):
            assert np.all(np.isfinite(e.R_m2c)) and np.all(np.isfinite(e.t_m2c))
            assert math.isfinite(e.score) and math.isfinite(e.time)
    except KbError:
        pass


@FAST
@given(bop_csv_files)
def test_fuzz_bop_csv_reader(data):
    _check_results("results.csv", data)


@pytest.mark.slow
@SLOW
@given(bop_csv_files)
def test_fuzz_bop_csv_reader_slow(explicit_slow, data):
    _check_results("results.csv", data)


# --- kbtool results JSON --------------------------------------------------------------------

OBJECT = {
    "obj_id": 1,
    "instance": "cup",
    "score": 0.9,
    "R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1],
    "t_m2c": [0.0, 0.1, 0.8],
}


def results_file(r: random.Random) -> bytes:
    frames = []
    for _ in range(r.randrange(4)):
        frame = _mutate({"im_id": 0, "time": 0.2, "objects": []}, r)
        if isinstance(frame.get("objects"), list):
            frame["objects"] = [_mutate(OBJECT, r) for _ in range(r.randrange(4))]
        frames.append(frame)
    doc = _mutate({"tool": "kbtool recognize", "frames": frames}, r)
    kind = r.choice(["doc", "doc", "raw", "value"])
    if kind == "value":
        return _dump_json(_value(r))
    text = _dump_json(doc)
    return text if kind == "doc" else _raw_mutation(text.decode(errors="replace"), r)


results_files = seeds.map(results_file)


@FAST
@given(results_files)
def test_fuzz_results_json_reader(data):
    _check_results("results.json", data)


@pytest.mark.slow
@SLOW
@given(results_files)
def test_fuzz_results_json_reader_slow(explicit_slow, data):
    _check_results("results.json", data)


# --- CLI numbers ----------------------------------------------------------------------------


def cli_case(r: random.Random) -> tuple[str, str]:
    parser = r.choice(["floats", "roi", "bins", "pose", "sigma", "name"])
    k = r.randrange(4)
    if k == 0:
        text = _text(r, 30)
    elif k == 1:
        text = ",".join(
            str(_number(r)) if r.random() < 0.8 else _text(r, 5)
            for _ in range(r.choice([3, 4, r.randrange(7)]))
        )
    elif k == 2:
        text = r.choice(
            [
                "1,2,nan,inf",
                "shape=nan",
                "1e999,0,0",
                "9" * 5000,
                "../x",
                "a b",
                "16,4,1",
                "1,2,3,4",
                "cup",
                "shape=0.01",
            ]
        )
    else:
        text = str(_number(r))
    prefix = r.choice(["", "", "cup=", "shape=", "color="])
    return parser, prefix + text


def _check_cli(parser: str, text: str) -> None:
    try:
        if parser == "floats":
            assert all(math.isfinite(v) for v in parse_floats(text, 3, "--light-dir"))
        elif parser == "roi":
            x, y, w, h = parse_roi(text)
            assert x >= 0 and y >= 0 and w > 0 and h > 0
        elif parser == "bins":
            assert all(1 <= b <= 256 for b in parse_bins(text))
        elif parser == "pose":
            _, v = parse_pose(text)
            assert len(v) == 4 and all(math.isfinite(x) for x in v)
        elif parser == "sigma":
            assert all(math.isfinite(v) and v > 0 for v in parse_sigmas([text]).values())
        else:
            assert check_name(text, "--condition") == text and "/" not in text
    except UsageError as e:
        assert e.key and e.code and e.exit_code == 2


cli_cases = seeds.map(cli_case)


@FAST
@given(cli_cases)
def test_fuzz_cli_numbers(case):
    _check_cli(*case)


@pytest.mark.slow
@SLOW
@given(cli_cases)
def test_fuzz_cli_numbers_slow(explicit_slow, case):
    _check_cli(*case)
