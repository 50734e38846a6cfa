"""kbtool plan through CliRunner."""

from __future__ import annotations

import json
import os

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app

runner = CliRunner()


def test_plan_pour_writes_json_and_csv(tmp_path):
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--out", str(tmp_path), "--no-pictures"])
    assert r.exit_code == 0, r.output
    assert "manipulate[4]" in r.stdout
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["hand"] == "left" and len(data["keyframes"]) == 14  # lift, bring, return added
    assert (tmp_path / "trajectory.csv").read_text().startswith("time,base_x")
    # the dynamic figures, in the summary as in plan.json
    tr = data["trajectory"]
    assert tr["min_zmp_margin_m"] >= 0.01 and tr["max_acceleration_ratio"] <= 1.005
    assert f"ZMP at least {tr['min_zmp_margin_m'] * 100:.1f} cm inside the feet" in r.stdout
    assert f"{tr['max_acceleration']:.2f} rad/s²" in r.stdout
    played = tr["played"]  # and as the rows are played, what they miss said as in plan.json
    assert played["min_zmp_margin_m"] >= 0.01 and played["max_acceleration_ratio"] <= 1.005
    assert f"as played (PCHIP at 100 Hz): ZMP at least {played['min_zmp_margin_m'] * 100:.1f}" in (
        r.stdout
    )
    said = [line for line in r.stdout.splitlines() if line.startswith("NOT EXECUTABLE")]
    assert said == [f"NOT EXECUTABLE as played: {m}" for m in played["misses"]]
    assert played["executable"] == (not played["misses"])


def test_unreachable_exits_1_with_the_reason():
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--spot", "home"])
    assert r.exit_code == 1
    assert "key posture reach:pregrasp of 'pour' cannot be reached" in r.stderr


def test_json_format():
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--format", "json"])
    data = json.loads(r.stdout)
    assert r.exit_code == 0 and data["spot"] == "bar_counter/front"
    assert "q" not in data["trajectory"] and data["trajectory"]["min_zmp_margin_m"] >= 0.01


def test_with_vision_recovers_a_wrong_prior(kitchen_copy, tmp_path):
    from kbtool.knowledge.schema import Pose
    from kbtool.knowledge.schema.state import InstanceState
    from kbtool.knowledge.world_state import update_world_state

    from .conftest import SAMPLE

    # the robot believes the cup is 7 cm away from where it is
    update_world_state(
        kitchen_copy / "state" / "world_state.yaml",
        "kitchen",
        {"cup": InstanceState(pose=Pose(xyz=[0.90, 0.72, 0.9]))},
    )
    r = runner.invoke(
        app,
        [
            "plan",
            "cup",
            "wash",
            "--kb",
            str(kitchen_copy),
            "--with-vision",
            str(SAMPLE),
            "--update",
            "--out",
            str(tmp_path),
            "--no-pictures",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "recognised cup in frame 9" in r.stdout
    import yaml

    state = yaml.safe_load((kitchen_copy / "state" / "world_state.yaml").read_text())
    x, y, _ = state["instances"]["cup"]["pose"]["xyz"]
    assert abs(x - 0.95) < 0.02 and abs(y - 0.66) < 0.02  # the truth of the sample set


def test_with_vision_refuses_a_hidden_object(kitchen_kb, humanoid, tmp_path):
    from kbtool.tasks.render_set import RenderOptions, render_image_set

    out = render_image_set(
        kitchen_kb,
        humanoid,
        RenderOptions(frames=1, seed=4, hide=["cup"], look_at=["cup", "tea_bottle"]),
        tmp_path / "hidden",
    ).out
    r = runner.invoke(app, ["plan", "cup", "wash", "--with-vision", str(out)])
    assert r.exit_code == 1 and "was not recognised confidently" in r.stderr


def test_snapshots_and_glb(tmp_path):
    import trimesh

    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    pngs = sorted((tmp_path / "snapshots").glob("*.png"))
    glbs = sorted((tmp_path / "scenes").glob("*.glb"))
    assert len(glbs) == 14 and len(pngs) == 28  # a close-up and a wide view per key posture
    assert len([p for p in pngs if p.stem.endswith("_wide")]) == 14
    scene = trimesh.load(glbs[5])
    assert len(scene.geometry) > 20  # the environment and the robot's links


def test_off_balance_exits_1_and_writes_nothing(tmp_path):
    out = tmp_path / "plan"
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--com-margin", "0.2", "--out", str(out)])
    assert r.exit_code == 1
    assert "key posture stand is off balance" in r.stderr and "20.0 cm required" in r.stderr
    assert "Traceback" not in r.output and not out.exists()


def test_com_margin_out_of_range_is_usage():
    r = runner.invoke(app, ["plan", "tea_bottle", "pour", "--com-margin", "-1"])
    assert r.exit_code == 2


def test_carry_with_place_and_bring(tmp_path):
    r = runner.invoke(
        app,
        [
            "plan",
            "cup",
            "--place",
            "kitchen_counter/top:-0.1,0.3",
            "--place-spot",
            "kitchen_counter/sink_front",
            "--format",
            "json",
            "--out",
            str(tmp_path),
            "--no-pictures",
        ],
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert (data["spot"], data["end_spot"]) == ("bar_counter/front", "kitchen_counter/sink_front")
    assert data["motion"] == "place" and data["handle"] == "body"
    labels = [k["label"] for k in data["keyframes"]]
    assert "place:walk" in labels and labels[-1] == "retreat"
    assert all(k["checks"]["clearance_m"] > 0 for k in data["keyframes"])
    r = runner.invoke(app, ["plan", "cup", "wash", "--bring", "cup:0.05,0,0.1"])
    assert r.exit_code == 0, r.output
    assert "bring:lift" in r.stdout and "'body'" in r.stdout


def test_bad_place_and_bring_are_usage_errors():
    for args, message in [
        (["--place", "kitchen_counter/top:1,2,3,4"], "expected SURFACE[:X,Y[,YAW]]"),
        (["wash", "--bring", "water_flow:0,0"], "expected INSTANCE:X,Y,Z"),
        (["wash", "--bring", "Bad Name:0,0,0"], "should match pattern"),
        (["--place", "kitchen_counter/top:2,0"], "off the support surface"),
    ]:
        r = runner.invoke(app, ["plan", "cup", *args])
        assert r.exit_code == 2, (args, r.output)
        assert message in r.stderr and "Traceback" not in r.output
    r = runner.invoke(app, ["plan", "cup"])
    assert r.exit_code == 2 and "give OBJECT and MOTION (or --place)" in r.stderr


def _plan_out(out, *extra):
    return runner.invoke(app, ["plan", "tea_bottle", "pour", "--out", str(out), *extra])


def test_plan_out_on_a_disk_that_fills_at_the_snapshots_leaves_nothing(tmp_path, monkeypatch):
    import errno

    import kbtool.reports.snapshots as snapshots

    def full_disk(path, img, *a, **k):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"\x89PNG half")  # half a picture, then the disk is full
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(snapshots, "write_color", full_disk)
    out = tmp_path / "plan"
    r = _plan_out(out)
    assert r.exit_code == 1, r.output
    assert "write-failed" in r.stderr or "cannot write" in r.stderr
    assert str(out) in r.stderr and "No space left" in r.stderr
    assert "Traceback" not in r.output and "internal error" not in r.output
    assert not out.exists() and list(tmp_path.iterdir()) == []  # no hidden folder either


def test_plan_out_into_an_existing_folder_keeps_it_as_it_was_on_a_full_disk(tmp_path, monkeypatch):
    import errno

    import kbtool.planning.plan_output as plan_output

    def full_disk(path, text, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(plan_output, "write_text_atomic", full_disk)
    out = tmp_path / "plan"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    r = _plan_out(out, "--no-pictures")
    assert r.exit_code == 1 and str(out) in r.stderr and "internal error" not in r.output
    assert [p.name for p in out.iterdir()] == ["mine.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan"]


@pytest.mark.parametrize("code", ["EROFS", "ENOSPC"])
def test_plan_out_on_a_read_only_or_full_disk_is_write_failed(tmp_path, monkeypatch, code):
    import errno

    import kbtool.io.staged_output as staged_output

    def refused(path):
        raise OSError(getattr(errno, code), os.strerror(getattr(errno, code)))

    monkeypatch.setattr(staged_output, "make_temp_dir", refused)
    r = _plan_out(tmp_path / "plan", "--no-pictures")
    assert r.exit_code == 1, r.output
    assert str(tmp_path / "plan") in r.stderr and "internal error" not in r.output
    assert list(tmp_path.iterdir()) == []


def test_plan_out_in_a_read_only_folder_is_write_failed(tmp_path):
    parent = tmp_path / "ro"
    parent.mkdir()
    os.chmod(parent, 0o555)
    try:
        if os.access(parent, os.W_OK):
            pytest.skip("running as root: folder modes are not enforced")
        r = _plan_out(parent / "plan", "--no-pictures")
        assert r.exit_code == 1, r.output
        assert str(parent / "plan") in r.stderr and "internal error" not in r.output
        assert list(parent.iterdir()) == []
    finally:
        os.chmod(parent, 0o755)
