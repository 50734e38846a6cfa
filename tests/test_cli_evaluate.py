"""kbtool.cli.evaluate through CliRunner: tables, JSON and the BOP CSV."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.sensors.bop import read_scene_gt

from .conftest import KITCHEN, SAMPLE

runner = CliRunner()


def _results(tmp_path, offset):
    gt = read_scene_gt(SAMPLE / "scene_gt.json")
    frames = [
        {
            "im_id": i,
            "time": 0.25,
            "objects": [
                {
                    "obj_id": g.obj_id,
                    "instance": g.instance,
                    "score": 1.0,
                    "R_m2c": g.R_m2c.ravel().tolist(),
                    "t_m2c": (g.t_m2c + [offset, 0, 0]).tolist(),
                }
                for g in poses
                if g.instance in ("cup", "tea_bottle")
            ],
        }
        for i, poses in gt.items()
    ]
    p = tmp_path / "results.json"
    p.write_text(json.dumps({"frames": frames}))
    return p


def test_table_and_bop_csv(tmp_path):
    res = _results(tmp_path, 0.01)
    csv = tmp_path / "out.csv"
    r = runner.invoke(
        app,
        [
            "evaluate",
            str(res),
            "-g",
            str(SAMPLE),
            "--kb",
            str(KITCHEN),
            "--objects",
            "cup,tea_bottle",
            "--bop-csv",
            str(csv),
        ],
    )
    assert r.exit_code == 0, r.output
    assert "cup" in r.stdout and "100.0%" in r.stdout and "mean time per image: 0.250 s" in r.stdout
    assert csv.read_text().startswith("scene_id,im_id,obj_id,score,R,t,time")
    r2 = runner.invoke(
        app,
        [
            "evaluate",
            str(csv),
            "-g",
            str(SAMPLE),
            "--kb",
            str(KITCHEN),
            "--objects",
            "cup,tea_bottle",
            "--format",
            "json",
        ],
    )
    data = json.loads(r2.stdout)
    assert abs(data["overall"]["te_median"] - 0.01) < 1e-9 and data["overall"]["n_gt"] == 20


def test_threshold_option(tmp_path):
    res = _results(tmp_path, 0.03)
    r = runner.invoke(
        app,
        [
            "evaluate",
            str(res),
            "-g",
            str(SAMPLE),
            "--kb",
            str(KITCHEN),
            "--objects",
            "cup",
            "--format",
            "json",
        ],
    )
    assert json.loads(r.stdout)["overall"]["success_rate"] == 0.0
    r = runner.invoke(
        app,
        [
            "evaluate",
            str(res),
            "-g",
            str(SAMPLE),
            "--kb",
            str(KITCHEN),
            "--objects",
            "cup",
            "--te",
            "0.05",
            "--format",
            "json",
        ],
    )
    assert json.loads(r.stdout)["overall"]["success_rate"] == 1.0


def test_bad_inputs(tmp_path):
    r = runner.invoke(app, ["evaluate", str(tmp_path / "none.json"), "-g", str(SAMPLE)])
    assert r.exit_code == 1 and "does not exist" in r.stderr
    (tmp_path / "set").mkdir()
    res = _results(tmp_path, 0.0)
    r = runner.invoke(app, ["evaluate", str(res), "-g", str(tmp_path / "set")])
    assert r.exit_code == 1 and "not an image set" in r.stderr


_HEAD = "scene_id,im_id,obj_id,score,R,t,time\n"
_R = "1 0 0 0 1 0 0 0 1"
MALFORMED = {
    "csv_t_of_two": ("r.csv", _HEAD + f"0,0,1,1,{_R},1 2,-1\n".encode().decode(), "bad-shape"),
    "csv_nan": ("r.csv", _HEAD + f"0,0,1,nan,{_R},1 2 3,-1\n", "not-finite"),
    "csv_bad_bytes": ("r.csv", b"scene_id,im_id\xff\n", "encoding"),
    "csv_huge_field": ("r.csv", _HEAD + "0,0,1,1," + "1 " * 100_000 + ",1 2 3,-1\n", "csv-syntax"),
    "json_wrong_type": ("r.json", '{"frames": "many"}', "bad-entry"),
    "json_missing_frames": ("r.json", '{"results": []}', "missing-key"),
    "json_nan": ("r.json", '{"frames": [{"im_id": NaN}]}', "not-finite"),
    "json_truncated": ("r.json", '{"frames": [', "json-syntax"),
    "json_folder": ("r.json", None, "not-a-file"),
}


def test_issue12_item9_malformed_results_give_json_diagnostics(tmp_path):
    for case, (name, content, code) in MALFORMED.items():
        p = tmp_path / case / name
        p.parent.mkdir()
        if content is None:
            p.mkdir()
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)
        r = runner.invoke(
            app, ["evaluate", str(p), "-g", str(SAMPLE), "--kb", str(KITCHEN), "--format", "json"]
        )
        assert r.exit_code == 1, (case, r.output)
        err = json.loads(r.stdout)["error"]
        assert err["code"] == code and err["path"] == str(p) and err["hint"], (case, err)
        assert f"[{code}]" in r.stderr


def test_issue12_item9_nan_threshold_exits_2(tmp_path):
    r = runner.invoke(
        app,
        [
            "evaluate",
            str(_results(tmp_path, 0)),
            "-g",
            str(SAMPLE),
            "--kb",
            str(KITCHEN),
            "--te",
            "nan",
        ],
    )
    assert r.exit_code == 2 and "finite" in r.output


def test_issue12_item14_unknown_instance_in_scene_gt(tmp_path):
    import shutil

    s = tmp_path / "set"
    shutil.copytree(SAMPLE, s)
    gt = json.loads((s / "scene_gt.json").read_text())
    gt["0"][0]["instance"] = "cupp"
    (s / "scene_gt.json").write_text(json.dumps(gt))
    r = runner.invoke(
        app,
        [
            "evaluate",
            str(_results(tmp_path, 0)),
            "-g",
            str(s),
            "--kb",
            str(KITCHEN),
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 1, r.output
    err = json.loads(r.stdout)["error"]
    assert err["code"] == "unknown-instance" and err["path"] == str(s / "scene_gt.json")
    assert err["key"] == "0[0].instance"
