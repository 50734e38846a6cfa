"""kbtool.cli.progress: a live bar on a terminal, a line per step elsewhere; -v logs each phase."""

from __future__ import annotations

import io
import re
import time

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.cli.progress import progress_bar

from .conftest import SAMPLE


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
    assert [x.split(" (")[0] for x in frames] == [f"kbtool: recognising: {i}/3" for i in (1, 2, 3)]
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
