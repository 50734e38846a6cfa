"""kbtool.cli.progress: a live bar on a terminal, a line per step elsewhere; -v logs each phase."""

from __future__ import annotations

import io
import re
import time

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.cli.progress import progress_bar, progress_until, working

from .conftest import KITCHEN, SAMPLE


def test_plain_output_is_one_line_per_step_and_phase():
    out = io.StringIO()
    with progress_bar("recognising", 3, stream=out, terminal=False) as update:
        for i in range(1, 4):
            update(i, 3)
        update(3, 3)  # no move: no line
        update(0, 1, "snapshots")
    lines = out.getvalue().splitlines()
    assert [re.sub(r" \(.*\)$", "", x) for x in lines] == [
        "kbtool: recognising: 1/3",
        "kbtool: recognising: 2/3",
        "kbtool: recognising: 3/3",
        "kbtool: snapshots: 0/1",
    ]
    assert all(re.search(r"\(\d+\.\d s\)$", x) for x in lines)


def test_the_terminal_bar_keeps_moving_during_a_long_step():
    out = io.StringIO()
    with progress_bar("planning", 1, stream=out, terminal=True) as update:
        update(0, 1, "planning key postures")
        time.sleep(0.5)  # one long step: the bar redraws itself (spinner, elapsed time)
        first = out.getvalue()
        time.sleep(0.5)
        assert len(out.getvalue()) > len(first)  # still drawing, without any call
        update(1, 1, "snapshots")
    assert "planning key postures" in out.getvalue() and "snapshots" in out.getvalue()


def test_piped_recognition_prints_a_line_per_frame_and_verbose_logs_phases():
    r = CliRunner().invoke(
        app,
        ["-v", "recognize", str(SAMPLE), "--objects", "cup", "--particles", "40"]
        + ["--iterations", "1", "--first", "3", "--frames", "independent"],
    )
    assert r.exit_code == 0, r.output
    frames = [x for x in r.stderr.splitlines() if x.startswith("kbtool: recognising: ")]
    # 0/3 while the cue models are built, then one line per frame
    assert [x.split(" (")[0] for x in frames] == [f"kbtool: recognising: {i}/3" for i in range(4)]
    assert "kbtool.tasks.recognize_set: recognising cup in 3 frames (independent)" in r.stderr


@pytest.mark.slow
def test_piped_planning_prints_each_key_posture_and_phase(tmp_path):
    r = CliRunner().invoke(app, ["plan", "cup", "wash", "--out", str(tmp_path), "--no-pictures"])
    assert r.exit_code == 0, r.output
    lines = [x.split(" (")[0] for x in r.stderr.splitlines() if x.startswith("kbtool: ")]
    keys = [x for x in lines if x.startswith("kbtool: planning key postures: ") and "?" in x]
    assert len(keys) >= 5 and keys[0].endswith(": 1/?")  # one line per key posture solved
    assert keys[0] == "kbtool: planning key postures: reach:pregrasp: 1/?"
    assert "kbtool: writing files: 0/1" in lines


def test_the_bar_of_a_server_ends_once_it_is_ready():
    out = io.StringIO()
    with progress_until("building the scene", "ready", stream=out, terminal=False) as update:
        update(0, 1, "loading the knowledge")
        update(1, 1, "ready")
        update(1, 1, "serving")  # after ready: nothing more is drawn
    assert [x.split(" (")[0] for x in out.getvalue().splitlines()] == [
        "kbtool: loading the knowledge: 0/1"
    ]


def test_a_step_of_unknown_length_prints_its_start_and_end():
    out = io.StringIO()
    with progress_bar("x", 1, stream=out, terminal=False):
        pass
    assert out.getvalue() == ""  # no call: no line
    r = CliRunner().invoke(
        app, ["evaluate", "missing.json", "-g", str(SAMPLE), "--kb", str(KITCHEN)]
    )
    assert r.exit_code == 1
    assert "kbtool: loading the knowledge: 1/1" in r.stderr  # the spinner's piped form
    with working("one long step"):
        time.sleep(0)


def test_verbose_logs_every_phase(caplog):
    out = io.StringIO()
    with caplog.at_level("INFO", logger="kbtool.cli.progress"):
        with progress_bar("learning the histogram", 1, stream=out, terminal=False) as update:
            update(0, 3, "reading frames")
            update(1, 3, "reading frames")  # the same phase: logged once
            update(0, 1, "learning")
    assert [r.getMessage() for r in caplog.records] == [
        "phase: learning the histogram",
        "phase: reading frames",
        "phase: learning",
    ]


def test_verbose_learn_histogram_logs_its_phases(kitchen_copy):
    r = CliRunner().invoke(
        app,
        ["-v", "learn-histogram", "cup", "--kb", str(kitchen_copy), "--pose-from", str(SAMPLE)]
        + ["--first", "1"],
    )
    assert r.exit_code == 0, r.output
    for phase in ("loading the knowledge", "reading frames", "learning"):
        assert f"kbtool: kbtool.cli.progress: phase: {phase}" in r.stderr


def test_each_run_in_a_process_logs_to_its_own_stderr_only(tmp_path):
    import logging

    def ours():
        return [h for h in logging.getLogger("kbtool").handlers if getattr(h, "kbtool_cli", False)]

    missing = str(tmp_path / "none")
    for _ in range(2):
        CliRunner().invoke(app, ["-v", "validate", missing])
    assert len(ours()) == 1  # not one per run, each on a closed stream
    r = CliRunner().invoke(app, ["validate", missing])
    assert not ours() and "Logging error" not in r.stderr
