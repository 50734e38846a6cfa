"""kbtool.viewer.plan_files: a plan folder read back, and every malformed input located."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import InputFileError
from kbtool.viewer.plan_files import read_plan, read_trajectory


def test_a_real_plan_reads_back(cup_wash_plan):
    plan = read_plan(cup_wash_plan)
    data = json.loads((cup_wash_plan / "plan.json").read_text())
    assert plan.robot == "kbhumanoid" and plan.instance == "cup" and plan.hand == data["hand"]
    assert [k.label for k in plan.keys] == [k["label"] for k in data["keyframes"]]
    np.testing.assert_allclose(plan.times, data["trajectory"]["times"], atol=1e-4)
    np.testing.assert_allclose(plan.q, data["trajectory"]["q"], atol=1e-6)
    assert plan.q.shape[1] == 7 + len(plan.joint_names)
    moved = [k for k in plan.keys if k.T_world_object is not None]
    assert moved and all(k.T_world_object.shape == (4, 4) for k in moved)


@pytest.fixture
def plan_copy(cup_wash_plan, tmp_path):
    dst = tmp_path / "plan"
    shutil.copytree(cup_wash_plan, dst)
    return dst


def _edit_csv(folder, line: int, col: int, value: str) -> None:
    p = folder / "trajectory.csv"
    lines = p.read_text().splitlines()
    cells = lines[line - 1].split(",")
    cells[col] = value
    lines[line - 1] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("value", ["nan", "inf", "x", ""])
def test_a_bad_cell_is_located(plan_copy, value):
    _edit_csv(plan_copy, 5, 3, value)
    with pytest.raises(InputFileError) as e:
        read_plan(plan_copy)
    assert e.value.line == 5 and e.value.key == "base_z"
    first = (plan_copy / "trajectory.csv").read_text().splitlines()[4]
    assert e.value.column == len(",".join(first.split(",")[:3])) + 2  # 1-based, at the cell


def test_short_rows_time_going_back_and_wrong_header(plan_copy):
    p = plan_copy / "trajectory.csv"
    good = p.read_text()
    lines = good.splitlines()
    p.write_text("\n".join([*lines[:3], lines[3].rsplit(",", 1)[0], *lines[4:]]))
    with pytest.raises(InputFileError, match="cells") as e:
        read_plan(plan_copy)
    assert e.value.line == 4
    p.write_text("\n".join([lines[0], lines[3], lines[2]]))
    with pytest.raises(InputFileError, match="time goes back") as e:
        read_plan(plan_copy)
    assert e.value.line == 3
    p.write_text(good.replace("base_x", "x", 1))
    with pytest.raises(InputFileError, match="header") as e:
        read_plan(plan_copy)
    assert e.value.line == 1


def test_plan_json_problems(plan_copy):
    js = plan_copy / "plan.json"
    data = json.loads(js.read_text())
    t = json.dumps({"t": data["keyframes"][2]["t"]})[1:-1]  # a key posture's time, as written
    assert t in json.dumps(data)
    js.write_text(json.dumps(data).replace(t, '"t": NaN', 1))
    with pytest.raises(InputFileError, match="finite"):
        read_plan(plan_copy)
    js.write_text('{\n  "tool": ')
    with pytest.raises(InputFileError, match="not JSON") as e:
        read_plan(plan_copy)
    assert e.value.line == 2
    js.write_text(json.dumps({**data, "tool": "other"}))
    with pytest.raises(InputFileError, match="not a kbtool plan"):
        read_plan(plan_copy)
    js.write_text(json.dumps({**data, "joint_names": data["joint_names"][::-1]}))
    with pytest.raises(InputFileError, match="joint_names"):
        read_plan(plan_copy)
    bad = json.loads(json.dumps(data))
    bad["keyframes"][3]["T_world_object"] = [[1, 0], [0, 1]]
    js.write_text(json.dumps(bad))
    with pytest.raises(InputFileError) as e:
        read_plan(plan_copy)
    assert e.value.key == "keyframes[3].T_world_object"
    (plan_copy / "plan.json").unlink()
    with pytest.raises(InputFileError, match="does not exist"):
        read_plan(plan_copy)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.text(max_size=400))
def test_any_text_is_a_trajectory_or_a_located_error(tmp_path, text):
    p = tmp_path / "trajectory.csv"
    p.write_text(text, encoding="utf-8")
    try:
        names, t, q = read_trajectory(p)
    except InputFileError as e:
        assert e.path == p and e.line is not None
    else:
        assert np.all(np.isfinite(q)) and np.all(np.diff(t) >= 0) and q.shape[1] == 7 + len(names)


@pytest.mark.parametrize(
    "robot", ["../../../../tmp/evil", "/etc/evil", "a/b", "..", "kb\\humanoid", "", "x" * 65]
)
def test_viewer_refuses_plan_robot_that_is_a_path(plan_copy, tmp_path, robot):
    """plan.json's robot is joined into robots/<robot>.yaml: only a plain name is accepted."""
    from typer.testing import CliRunner

    from kbtool.cli.app import app

    evil = tmp_path / "evil.yaml"
    evil.write_text("name: evil\n")
    data = json.loads((plan_copy / "plan.json").read_text())
    data["robot"] = robot
    (plan_copy / "plan.json").write_text(json.dumps(data, indent=1))
    with pytest.raises(InputFileError) as e:
        read_plan(plan_copy)
    assert e.value.key == "robot" and e.value.line is not None
    assert "not a plain profile name" in str(e.value)
    page = tmp_path / "p.html"
    r = CliRunner().invoke(app, ["view", "--plan", str(plan_copy), "--export", str(page)])
    assert r.exit_code == 1 and f"plan.json:{e.value.line}:" in r.stderr, r.output
    assert "Traceback" not in r.output and not page.exists()


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.text(max_size=80))
def test_any_robot_name_is_a_plain_name_or_a_located_error(tmp_path, robot):
    import re

    from kbtool.viewer.plan_files import read_plan_json

    p = tmp_path / "plan.json"
    data = {"tool": "kbtool plan", "robot": robot, "instance": "cup", "motion": "m", "hand": "left"}
    p.write_text(json.dumps(data | {"keyframes": []}))
    plain = re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]{0,63}", robot) is not None
    try:
        assert read_plan_json(p)["robot"] == robot and plain
    except InputFileError as e:
        assert not plain and e.key == "robot" and e.line == 1
