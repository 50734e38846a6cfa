"""kbtool.tasks.open_input and the CLI on each input: bag, BOP dataset, image set."""

from __future__ import annotations

import csv
import json

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.errors import UsageError
from kbtool.sensors.rosbag import BagOptions
from kbtool.tasks.open_input import InputOptions, open_input

from .bop_fixtures import make_bop_dataset
from .conftest import KITCHEN, SAMPLE
from .rosbag_fixtures import write_sample_bag

runner = CliRunner()
FAST = ["--particles", "60", "--iterations", "3", "--no-pictures", "--kb", str(KITCHEN)]


def test_each_kind_of_input(tmp_path):
    bag = write_sample_bag(tmp_path / "r.bag", SAMPLE, ros1=True, frames=2)
    ds = make_bop_dataset(tmp_path / "ds", SAMPLE)
    assert open_input(bag, InputOptions(BagOptions(every=2))).layout == "bag"
    assert open_input(ds, InputOptions(scenes=[49])).layout == "bop"
    assert open_input(SAMPLE, InputOptions()).layout == "stereo"
    with pytest.raises(UsageError, match="--left does not apply"):
        open_input(SAMPLE, InputOptions(bag_only=("--left",)))
    with pytest.raises(UsageError, match="--scenes does not apply"):
        open_input(bag, InputOptions(bop_only=("--scenes",)))


def test_cli_recognizes_a_bag_with_stamps(tmp_path):
    bag = write_sample_bag(tmp_path / "r2", SAMPLE, ros1=False, frames=2)
    out = tmp_path / "out"
    r = runner.invoke(
        app,
        [
            "recognize",
            str(bag),
            "--objects",
            "cup",
            "--left",
            "/stereo/left/image_raw",
            "--camera-info",
            "/stereo/left/camera_info",
            "--sync-tolerance",
            "0.005",
            "-o",
            str(out),
            *FAST,
        ],
    )
    assert r.exit_code == 0, r.output
    frames = json.loads((out / "results.json").read_text())["frames"]
    assert [f["im_id"] for f in frames] == [0, 1] and frames[1]["stamp"] > frames[0]["stamp"]


def test_cli_bop_dataset_scenes_and_evaluation(tmp_path):
    ds = make_bop_dataset(tmp_path / "ds", SAMPLE)
    out = tmp_path / "out"
    r = runner.invoke(
        app,
        [
            "recognize",
            str(ds),
            "--split",
            "test",
            "--scenes",
            "48,49",
            "--objects",
            "cup",
            "-o",
            str(out),
            *FAST,
        ],
    )
    assert r.exit_code == 0, r.output  # scene 49 has no camera pose: no --robot/--spot needed
    rows = list(csv.DictReader((out / "results_bop.csv").open()))
    assert {row["scene_id"] for row in rows} == {"48", "49"}
    assert len(rows) == 5
    r = runner.invoke(
        app,
        [
            "evaluate",
            str(out / "results_bop.csv"),
            "--ground-truth",
            str(ds),
            "--objects",
            "cup",
            "--kb",
            str(KITCHEN),
            "--format",
            "json",
        ],
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert set(data["per_scene"]) == {"48", "49"}
    assert 0.0 <= data["total"]["bop"]["AR_MSSD"] <= 1.0
    assert data["per_scene"]["48"]["overall"]["n_gt"] == 3


def test_cli_refuses_bag_options_on_a_folder():
    r = runner.invoke(app, ["recognize", str(SAMPLE), "--left", "/x", *FAST])
    assert r.exit_code == 2 and "--left" in r.output
