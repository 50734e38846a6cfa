"""kbtool recognize through CliRunner: outputs, per-frame errors, the world state, bad input."""

from __future__ import annotations

import json
import shutil

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app

from .conftest import SAMPLE

runner = CliRunner()


@pytest.fixture
def small_set(tmp_path):
    """The first three frames of the sample set."""
    dst = tmp_path / "set"
    shutil.copytree(SAMPLE, dst)
    for folder in ("left", "right", "depth"):
        for p in (dst / folder).iterdir():
            if int(p.stem) > 2:
                p.unlink()
    for name in ("scene_gt.json", "scene_camera.json", "scene_gt_info.json"):
        data = json.loads((dst / name).read_text())
        (dst / name).write_text(json.dumps({k: v for k, v in data.items() if int(k) <= 2}))
    return dst


def test_outputs_and_world_state(small_set, kitchen_copy, tmp_path):
    out = tmp_path / "out"
    before = {p: p.read_bytes() for p in kitchen_copy.rglob("*.yaml")}
    r = runner.invoke(
        app,
        [
            "recognize",
            str(small_set),
            "--kb",
            str(kitchen_copy),
            "--objects",
            "cup,tea_bottle",
            "--out",
            str(out),
            "--update",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "cup" in r.stdout and "updated the world state" in r.stdout
    data = json.loads((out / "results.json").read_text())
    assert len(data["frames"]) == 3 and data["errors"] == []
    cup = data["frames"][0]["objects"][0]
    assert cup["instance"] == "cup" and len(cup["R_m2c"]) == 9 and "shape" in cup["likelihoods"]
    assert (out / "results_bop.csv").read_text().startswith("scene_id,im_id,obj_id")
    assert len(list((out / "overlays").glob("*.png"))) == 3
    assert len(list((out / "plots").glob("*.png"))) == 3
    state = kitchen_copy / "state" / "world_state.yaml"
    assert "cup" in state.read_text()
    assert {p: p.read_bytes() for p in kitchen_copy.rglob("*.yaml") if p != state} == before
    ev = runner.invoke(
        app,
        [
            "evaluate",
            str(out / "results.json"),
            "-g",
            str(small_set),
            "--kb",
            str(kitchen_copy),
            "--objects",
            "cup",
            "--format",
            "json",
        ],
    )
    assert json.loads(ev.stdout)["overall"]["n_gt"] == 3
    assert json.loads(ev.stdout)["overall"]["success_rate"] >= 2 / 3


def test_bad_frame_is_reported_and_the_rest_processed(small_set, tmp_path):
    (small_set / "left" / "000001.jpg").write_bytes(b"\xff\xd8\xff garbage")
    out = tmp_path / "out"
    r = runner.invoke(
        app, ["recognize", str(small_set), "--objects", "cup", "--out", str(out), "--no-pictures"]
    )
    assert r.exit_code == 1
    assert "000001.jpg" in r.stderr and "1 of 3 frames could not be read" in r.stderr
    data = json.loads((out / "results.json").read_text())
    assert [f["im_id"] for f in data["frames"]] == [0, 2] and data["errors"][0]["im_id"] == 1


def test_missing_calibration(small_set):
    (small_set / "left.yaml").unlink()
    r = runner.invoke(app, ["recognize", str(small_set), "--objects", "cup"])
    assert r.exit_code == 1 and "missing calibration 'left.yaml'" in r.stderr


def test_set_and_knowledge_mismatch(small_set):
    r = runner.invoke(app, ["recognize", str(small_set), "--objects", "plate"])
    assert r.exit_code == 1 and "no instance 'plate'" in r.stderr


def test_object_without_usable_cue(small_set):
    r = runner.invoke(app, ["recognize", str(small_set), "--objects", "cup", "--cues", ""])
    assert r.exit_code == 1
    assert "'cup' has no usable visual cue" in r.stderr and "cup.yaml" in r.stderr


def test_usage_errors(small_set):
    r = runner.invoke(app, ["recognize", str(small_set), "--cues", "smell"])
    assert r.exit_code == 2 and "unknown cue 'smell'" in r.stderr
    r = runner.invoke(app, ["recognize", str(small_set), "--sigma", "shape=-1"])
    assert r.exit_code == 2


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--frames", "video"], "--frames must be auto, independent or sequence"),
        (["--self-localize", "--camera-prior-offset", "0.03,0.02"], "takes six numbers"),
        (["--self-localize", "--camera-prior-offset", "0,0,0,0,0,nan"], "takes six numbers"),
        (["--camera-prior-offset", "0.03,0,0,0,0,2"], "needs self-localisation"),
    ],
)
def test_frames_and_camera_prior_offset_are_checked(small_set, kitchen_copy, args, text):
    r = runner.invoke(app, ["recognize", str(small_set), "--kb", str(kitchen_copy), *args])
    assert r.exit_code == 2, r.output
    assert text in r.output


def test_help_says_cues_only_narrow():
    r = runner.invoke(app, ["recognize", "--help"], env={"COLUMNS": "200"})
    assert "only narrows" in r.stdout and "--frames" in r.stdout


@pytest.mark.parametrize(
    "value",
    [
        "shape=nan",
        "shape=inf",
        "shape=-1",
        "shape=1e999",
        "shape",
        "colour=1",
        "shape=" + "1" * 5000,
    ],
)
def test_issue12_item9_bad_sigma_is_a_usage_error(small_set, value):
    r = runner.invoke(
        app, ["recognize", str(small_set), "--objects", "cup", "--sigma", value, "--format", "json"]
    )
    assert r.exit_code == 2, r.output
    err = json.loads(r.stdout)["error"]
    assert err["key"] == "--sigma" and err["code"] and "Traceback" not in r.output


def test_issue12_item9_full_disk_with_pictures_on(small_set, tmp_path, monkeypatch):
    import kbtool.tasks.recognize_batch as recognize_batch  # writes the pictures

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(recognize_batch, "write_color", full)
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    r = runner.invoke(
        app,
        [
            "recognize",
            str(small_set),
            "--objects",
            "cup",
            "--out",
            str(out),
            "--iterations",
            "2",
            "--particles",
            "50",
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 1, r.output
    err = json.loads(r.stdout)["error"]
    assert err["code"] == "write-failed" and "No space left" in err["problem"]
    assert [p.name for p in out.iterdir()] == ["mine.txt"]
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_issue12_item9_read_only_out(small_set, tmp_path, monkeypatch):
    import errno
    import os

    real_mkdtemp = __import__("tempfile").mkdtemp

    def read_only(*a, **k):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr("tempfile.mkdtemp", read_only)
    r = runner.invoke(
        app,
        [
            "recognize",
            str(small_set),
            "--objects",
            "cup",
            "--out",
            str(tmp_path / "out"),
            "--iterations",
            "2",
            "--particles",
            "50",
        ],
    )
    monkeypatch.setattr("tempfile.mkdtemp", real_mkdtemp)
    assert r.exit_code == 1, r.output
    assert "Read-only file system" in r.stderr and "[write-failed]" in r.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_self_localisation_reports_the_correction_its_spread_and_the_error(
    small_set, kitchen_copy, tmp_path
):
    out = tmp_path / "out"
    r = runner.invoke(
        app,
        [
            "recognize",
            str(small_set),
            "--kb",
            str(kitchen_copy),
            "--self-localize",
            "--camera-prior-offset",
            "0.03,-0.02,0,0,0,1",
            "--out",
            str(out),
            "--no-pictures",
        ],
    )
    assert r.exit_code == 0, r.output
    assert r.stdout.count("camera localised against kitchen_counter: corrected by") == 3
    assert "from the set's pose" in r.stdout  # the sample set records its camera poses
    loc = json.loads((out / "results.json").read_text())["frames"][0]["localization"][0]
    assert len(loc["std"]) == 6 and isinstance(loc["reason"], str)
    assert loc["error_position"] is not None and loc["correction_position"] > 0.0
    assert (loc["reason"] == "") == loc["recognized"]
