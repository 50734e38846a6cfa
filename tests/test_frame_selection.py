"""kbtool.sensors.frame_selection: --frames-select and --first for folders, BOP sets and bags."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.errors import UsageError
from kbtool.sensors.frame_selection import MAX_ID, parse_selection
from kbtool.tasks.open_input import InputOptions, open_input

from .bop_fixtures import make_bop_dataset
from .conftest import SAMPLE


def test_ids_and_ranges():
    sel = parse_selection("0, 3-5,9")
    assert [i for i in range(12) if i in sel] == [0, 3, 4, 5, 9]
    assert parse_selection(None).everything and parse_selection("  ").everything


def test_huge_ranges_cost_nothing():
    sel = parse_selection(f"0-{MAX_ID}")
    assert sel.ranges == ((0, MAX_ID),) and 123_456_789 in sel


@pytest.mark.parametrize(
    ("text", "first", "match"),
    [
        ("a", None, "image ids"),
        ("1-", None, "image ids"),
        ("-3", None, "image ids"),
        ("5-2", None, "backwards"),
        (str(MAX_ID + 1), None, "image ids"),
        ("1" * 5000, None, "characters long"),
        ("1,,2", None, "image ids"),
        (None, 0, "at least 1"),
    ],
)
def test_bad_selections_are_usage_errors(text, first, match):
    with pytest.raises(UsageError, match=match) as e:
        parse_selection(text, first)
    assert e.value.key in ("--frames-select", "--first")


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80))
def test_any_text_parses_or_is_a_usage_error(text):
    try:
        sel = parse_selection(text)
    except UsageError:
        return
    assert all(0 <= lo <= hi <= MAX_ID for lo, hi in sel.ranges)


def test_a_folder_set():
    s = open_input(SAMPLE, InputOptions(selection=parse_selection("1,3-4")))
    assert s.im_ids == [1, 3, 4]
    assert open_input(SAMPLE, InputOptions(selection=parse_selection(None, 2))).im_ids == [0, 1]
    with pytest.raises(UsageError, match="no frame matches") as e:
        open_input(SAMPLE, InputOptions(selection=parse_selection("500-600")))
    assert "image ids are 0-" in e.value.hint


def test_a_bop_dataset_counts_first_across_scenes(tmp_path):
    root = make_bop_dataset(tmp_path / "bop", SAMPLE)  # scene 48: images 0-2, scene 49: 0-1
    ds = open_input(root, InputOptions(selection=parse_selection(None, 4)))
    assert [(sid, [e.im_id for e in s.entries]) for sid, s in ds.scenes()] == [
        (48, [0, 1, 2]),
        (49, [0]),
    ]
    ds = open_input(root, InputOptions(selection=parse_selection("1")))
    assert [(sid, [e.im_id for e in s.entries]) for sid, s in ds.scenes()] == [(48, [1]), (49, [1])]
    ds = open_input(root, InputOptions(selection=parse_selection("2")))
    assert [sid for sid, _ in ds.scenes()] == [48]  # scene 49 has no image 2


def test_a_bag(tmp_path):
    pytest.importorskip("rosbags")
    from .rosbag_fixtures import write_sample_bag

    bag = write_sample_bag(tmp_path / "rec.bag", SAMPLE, ros1=True, frames=3)
    s = open_input(bag, InputOptions(selection=parse_selection("0,2")))
    assert s.im_ids == [0, 2]
    frames = list(s)
    assert [f.im_id for f in frames] == [0, 2]
    s = open_input(bag, InputOptions(selection=parse_selection(None, every=2)))
    assert s.im_ids == [0, 2]  # --every is the same selection for a bag


def test_every_thins_the_selected_frames_of_a_folder():
    def ids(text, every, first=None):
        return open_input(
            SAMPLE, InputOptions(selection=parse_selection(text, first, every))
        ).im_ids

    assert ids(None, 3) == [0, 3, 6, 9]
    assert ids("1-6", 2) == [1, 3, 5]  # every 2nd of the selected, from the first selected
    assert ids("1-6", 2, first=2) == [1, 3]  # then the first N
    assert ids("2,7-9", 2) == [2, 8]
    with pytest.raises(UsageError, match="at least 1") as e:
        parse_selection(None, None, 0)
    assert e.value.key == "--every"


def test_every_counts_across_the_scenes_of_a_bop_dataset(tmp_path):
    root = make_bop_dataset(tmp_path / "bop", SAMPLE)  # scene 48: images 0-2, scene 49: 0-1
    ds = open_input(root, InputOptions(selection=parse_selection(None, every=2)))
    assert [(sid, [e.im_id for e in s.entries]) for sid, s in ds.scenes()] == [
        (48, [0, 2]),
        (49, [1]),
    ]


def test_a_selection_narrows_the_ground_truth_too():
    s = open_input(SAMPLE, InputOptions(selection=parse_selection("2-3")))
    assert sorted(s.gt) == [2, 3]


def test_every_on_a_folder_in_the_cli():
    r = CliRunner().invoke(
        app,
        ["recognize", str(SAMPLE), "--objects", "cup", "--particles", "40", "--iterations", "1"]
        + ["--frames-select", "1-5", "--every", "2", "--format", "json"],
    )
    assert r.exit_code == 0, r.output
    assert [f["im_id"] for f in json.loads(r.stdout)["frames"]] == [1, 3, 5]


def test_the_cli_recognises_only_the_selected_frames():
    r = CliRunner().invoke(
        app,
        ["recognize", str(SAMPLE), "--objects", "cup", "--particles", "40", "--iterations", "1"]
        + ["--frames-select", "1,3", "--format", "json"],
    )
    assert r.exit_code == 0, r.output
    assert [f["im_id"] for f in json.loads(r.stdout)["frames"]] == [1, 3]
    r = CliRunner().invoke(app, ["recognize", str(SAMPLE), "--frames-select", "3-1"])
    assert r.exit_code == 2 and "backwards" in r.output
