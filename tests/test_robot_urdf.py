"""Robot-file problems found at validate time, each with the profile fix in its hint."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import yaml

from kbtool.knowledge.robot_loading import load_robot
from kbtool.knowledge.validate import validate

from .conftest import ROBOTS

URDF = (ROBOTS / "kbhumanoid" / "kbhumanoid.urdf").read_text()
PROFILE = yaml.safe_load((ROBOTS / "kbhumanoid.yaml").read_text())


def _robot(tmp_path: Path, urdf: str = URDF, **changes) -> Path:
    """A copy of kbhumanoid (URDF, cameras, profile) in tmp_path, with profile changes."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "robot.urdf").write_text(urdf)
    shutil.copytree(ROBOTS / "kbhumanoid" / "cameras", tmp_path / "cameras")
    prof = dict(PROFILE, urdf="robot.urdf", **changes)
    prof["cameras"] = [
        dict(c, calibration=c["calibration"].replace("kbhumanoid/", "")) for c in prof["cameras"]
    ]
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(prof, sort_keys=False))
    return path


def _codes(path: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    for d in validate(path).diagnostics:
        out.setdefault(d.code, []).append(d)
    return out


def _with_velocity(urdf: str, joint: str, value: str) -> str:
    pat = rf'(<joint name="{joint}"[^\n]*?velocity=")[^"]*(")'
    out, n = re.subn(pat, rf"\g<1>{value}\2", urdf)
    assert n == 1
    return out


def test_the_bundled_profile_is_clean(tmp_path):
    assert not validate(_robot(tmp_path)).diagnostics


def test_a_gripper_with_zero_velocity_limit_is_an_error_and_velocity_limits_fix_it(tmp_path):
    urdf = _with_velocity(URDF, "l_gripper", "0")
    d = _codes(_robot(tmp_path, urdf))["velocity-limit"]
    assert len(d) == 1 and "'l_gripper'" in d[0].problem and "gripper" in d[0].problem
    assert "velocity_limits: {'l_gripper': 1.0}" in d[0].hint
    fixed = _robot(tmp_path / "b", urdf, velocity_limits={"?_gripper": 1.5})
    assert "velocity-limit" not in _codes(fixed)
    from kbtool.planning.robot_model import load_robot_model

    rm = load_robot_model(load_robot(fixed))
    j = rm.full.getJointId("l_gripper")
    assert rm.full.velocityLimit[rm.full.joints[j].idx_v] == 1.5


def test_a_zero_velocity_limit_on_a_joint_the_planner_leaves_alone_is_fine(tmp_path):
    urdf = _with_velocity(URDF, "neck_yaw", "0")
    assert "velocity-limit" in _codes(_robot(tmp_path, urdf))
    locked = _robot(tmp_path / "b", urdf, locked_joints=["l_gripper", "r_gripper", "neck_*"])
    assert "velocity-limit" not in _codes(locked)


def test_a_missing_mesh_is_reported_at_its_urdf_line(tmp_path):
    urdf = URDF.replace('<box size="0.16 0.26 0.14"/>', '<mesh filename="meshes/pelvis.stl"/>', 1)
    d = _codes(_robot(tmp_path, urdf))["missing-file"][0]
    line = next(i for i, s in enumerate(urdf.splitlines(), 1) if "meshes/pelvis.stl" in s)
    assert d.path.name == "robot.urdf" and d.line == line and "pelvis.stl" in d.problem


def test_a_mesh_in_a_format_kbtool_cannot_read_is_an_error(tmp_path):
    urdf = URDF.replace('<box size="0.16 0.26 0.14"/>', '<mesh filename="pelvis.3ds"/>', 1)
    (tmp_path / "pelvis.3ds").write_bytes(b"\x4d\x4d")
    d = _codes(_robot(tmp_path, urdf))["mesh-format"][0]
    assert ".stl" in d.hint and ".dae" in d.hint


def test_a_base_height_that_leaves_the_soles_off_the_floor_is_an_error_with_the_right_value(
    tmp_path,
):
    posture = dict(PROFILE["reference_posture"], base_height=0.65263 + 0.26)
    d = _codes(_robot(tmp_path, reference_posture=posture))["sole-height"][0]
    assert "260 mm above the floor" in d.problem
    assert "base_height: 0.6526" in d.hint
    assert d.key == "reference_posture.base_height"


def test_a_base_height_left_out_puts_the_soles_on_the_floor(tmp_path):
    posture = {k: v for k, v in PROFILE["reference_posture"].items() if k != "base_height"}
    path = _robot(tmp_path, reference_posture=posture)
    assert not validate(path).errors
    assert load_robot(path).base_height() == pytest.approx(0.65263, abs=1e-5)


def test_a_foot_frame_at_the_ankle_needs_its_offset_z(tmp_path):
    # l_foot_link is 10 cm above the sole: with the offset's z the soles are on the floor
    feet = [
        dict(f, frame=f["frame"][0] + "_foot_link", offset={"xyz": [0.02, 0.0, -0.1]})
        for f in PROFILE["feet"]
    ]
    assert not validate(_robot(tmp_path, feet=feet)).diagnostics
    no_z = [dict(f, offset={"xyz": [0.02, 0.0, 0.0]}) for f in feet]
    assert "sole-height" in _codes(_robot(tmp_path / "b", feet=no_z))
    posture = {k: v for k, v in PROFILE["reference_posture"].items() if k != "base_height"}
    derived = load_robot(_robot(tmp_path / "c", feet=feet, reference_posture=posture))
    assert derived.base_height() == pytest.approx(0.65263, abs=1e-5)


def test_a_camera_frame_that_is_not_an_optical_frame_needs_an_optical_offset(tmp_path):
    cams = [dict(c, frame="head_link") for c in PROFILE["cameras"][:1]]
    d = _codes(_robot(tmp_path, cameras=cams))["camera-frame"][0]
    assert "not an optical frame" in d.problem and "optical_offset" in d.hint
    turned = [
        dict(c, optical_offset={"rpy": [-1.5707963267948966, 0.0, -1.5707963267948966]})
        for c in cams
    ]
    assert "camera-frame" not in _codes(_robot(tmp_path / "b", cameras=turned))
    wrong = [dict(c, optical_offset={"rpy": [0.0, 0.0, 1.5707963267948966]}) for c in cams]
    assert _codes(_robot(tmp_path / "c", cameras=wrong))["camera-frame"][0].key.endswith(
        "optical_offset"
    )


def test_an_own_urdf_profile_can_name_an_srdf(tmp_path):
    (tmp_path / "robot.srdf").write_text(
        '<robot name="kbhumanoid"><group_state name="bent" group="all">'
        '<joint name="neck_yaw" value="0.1"/>'
        "</group_state></robot>"
    )
    posture = dict(PROFILE["reference_posture"], srdf_state="bent")
    path = _robot(tmp_path, srdf="robot.srdf", reference_posture=posture)
    assert "unknown-name" not in _codes(path)
    assert load_robot(path).reference_joints()["neck_yaw"] == 0.1
    missing = _codes(_robot(tmp_path / "b", reference_posture=dict(posture, srdf_state="bnt")))
    assert "srdf:" in missing["missing-file"][0].hint


def test_locked_joints_take_patterns_and_a_pattern_that_matches_nothing_is_an_error(tmp_path):
    from kbtool.planning.robot_model import load_robot_model

    path = _robot(tmp_path, locked_joints=["?_gripper", "neck_*"])
    rm = load_robot_model(load_robot(path))
    assert set(rm.locked) == {"l_gripper", "r_gripper", "neck_yaw", "neck_pitch"}
    d = _codes(_robot(tmp_path / "b", locked_joints=["neck*", "gripr_*"]))["unknown-joint"][0]
    assert "gripr_*" in d.problem and d.key == "locked_joints[1]"


def test_an_unknown_frame_hint_suggests_the_closest_names(tmp_path):
    feet = [dict(f, frame="left_sole") for f in PROFILE["feet"][:1]] + PROFILE["feet"][1:]
    d = _codes(_robot(tmp_path, feet=feet))["unknown-frame"][0]
    assert "did you mean" in d.hint and "'l_sole'" in d.hint
