"""kbtool plan through CliRunner."""

from __future__ import annotations

import json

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
    assert len(pngs) == len(glbs) == 14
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
