"""kbtool.sensors.bop_results: malformed results are located diagnostics, never crashes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.errors import FileTooLargeError, InputFileError
from kbtool.io.limits import Limits
from kbtool.sensors.bop import read_bop_csv, read_kbtool_results, read_results

HEAD = "scene_id,im_id,obj_id,score,R,t,time\n"
R = "1 0 0 0 1 0 0 0 1"
GOOD_ROW = f"0,3,1,0.9,{R},10 20 300,0.5\n"


def test_good_csv(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text(HEAD + "\n" + GOOD_ROW)
    (e,) = read_bop_csv(p)
    assert (e.im_id, e.obj_id, e.score, e.time) == (3, 1, 0.9, 0.5)
    np.testing.assert_allclose(e.t_m2c, [0.01, 0.02, 0.3])


CSV_CASES = {
    "t_of_two_numbers": (f"0,3,1,0.9,{R},10 20,0.5\n", "bad-shape", "t"),
    "nan_score": (f"0,3,1,nan,{R},10 20 30,0.5\n", "not-finite", "score"),
    "nan_in_R": ("0,3,1,0.9,1 0 0 0 nan 0 0 0 1,10 20 30,0.5\n", "not-finite", "R"),
    "inf_t": (f"0,3,1,0.9,{R},10 1e999 30,0.5\n", "not-finite", "t"),
    "huge_field": (f"0,3,1,0.9,{R},10 20 30,{'1' * 200_000}\n", "csv-syntax", None),
    "long_field": (f"0,3,1,0.9,{R},10 20 30,{'1' * 5000}\n", "too-long", "time"),
    "endless_integer": (f"0,{'9' * 5001},1,0.9,{R},10 20 30,0.5\n", "too-long", "im_id"),
    "few_fields": ("0,3,1\n", "bad-shape", None),
    "not_a_rotation": ("0,3,1,0.9,2 0 0 0 1 0 0 0 1,10 20 30,0.5\n", "not-a-rotation", "R"),
}


@pytest.mark.parametrize("case", sorted(CSV_CASES))
def test_issue12_item9_malformed_bop_csv(tmp_path, case):
    row, code, key = CSV_CASES[case]
    p = tmp_path / "r.csv"
    p.write_text(HEAD + GOOD_ROW + row)
    with pytest.raises(InputFileError) as e:
        read_results(p)
    assert (e.value.code, e.value.key, e.value.path, e.value.line) == (code, key, p, 3)
    assert e.value.hint


def test_issue12_item9_bad_bytes_in_csv(tmp_path):
    p = tmp_path / "r.csv"
    p.write_bytes((HEAD + GOOD_ROW).encode() + b"0,3,1,0.\xff9,x\n")
    with pytest.raises(InputFileError) as e:
        read_bop_csv(p)
    assert (e.value.code, e.value.line, e.value.column) == ("encoding", 3, 9)


def test_csv_size_cap(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text(HEAD + GOOD_ROW * 100)
    with pytest.raises(FileTooLargeError):
        read_bop_csv(p, Limits(max_csv_bytes=1000))


def _obj(**kw):
    o = {
        "obj_id": 1,
        "instance": "cup",
        "score": 0.5,
        "R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1],
        "t_m2c": [0, 0, 1],
    }
    o.update(kw)
    return {k: v for k, v in o.items() if v is not ...}


JSON_CASES = {
    "frames_not_a_list": ({"frames": {"a": 1}}, "bad-entry", "frames"),
    "im_id_text": ({"frames": [{"im_id": "x", "objects": []}]}, "bad-entry", "frames[0].im_id"),
    "missing_im_id": ({"frames": [{"objects": []}]}, "bad-entry", "frames[0].im_id"),
    "R_of_four": (
        {"frames": [{"im_id": 0, "objects": [_obj(R_m2c=[1, 0, 0, 1])]}]},
        "bad-entry",
        "frames[0].objects[0].R_m2c",
    ),
    "t_missing": (
        {"frames": [{"im_id": 0, "objects": [_obj(t_m2c=...)]}]},
        "missing-key",
        "frames[0].objects[0].t_m2c",
    ),
    "score_text": (
        {"frames": [{"im_id": 0, "objects": [_obj(score="high")]}]},
        "bad-entry",
        "frames[0].objects[0].score",
    ),
    "objects_not_list": (
        {"frames": [{"im_id": 0, "objects": 3}]},
        "bad-entry",
        "frames[0].objects",
    ),
    "top_level_list": ([1, 2], "missing-key", None),
}


@pytest.mark.parametrize("case", sorted(JSON_CASES))
def test_issue12_item9_malformed_results_json(tmp_path, case):
    data, code, key = JSON_CASES[case]
    p = tmp_path / "results.json"
    p.write_text(json.dumps(data))
    with pytest.raises(InputFileError) as e:
        read_kbtool_results(p)
    assert (e.value.code, e.value.key, e.value.path) == (code, key, p)


def test_issue12_item8_nan_in_results_json_is_refused(tmp_path):
    p = tmp_path / "results.json"
    p.write_text(
        '{"frames": [{"im_id": 0, "objects": [{"obj_id": 1, "R_m2c": '
        '[1,0,0,0,1,0,0,0,1], "t_m2c": [NaN, 0, 1]}]}]}'
    )
    with pytest.raises(InputFileError) as e:
        read_results(p)
    assert e.value.code == "not-finite"


def test_good_json(tmp_path):
    p = tmp_path / "results.json"
    p.write_text(
        json.dumps({"frames": [{"im_id": 2, "time": 0.1, "objects": [_obj(), _obj(obj_id=None)]}]})
    )
    (e,) = read_kbtool_results(p)
    assert (e.im_id, e.obj_id, e.instance, e.time) == (2, 1, "cup", 0.1)
