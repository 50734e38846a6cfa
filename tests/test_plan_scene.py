"""kbtool.viewer.plan_scene: the robot, carried object, CoM and support polygon of a real plan.

Checked against what ``kbtool plan`` itself wrote: each key posture's object pose
and CoM margin in plan.json, and pinocchio's forward kinematics of the key
configurations.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from kbtool.errors import InputFileError
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.support_polygon import com_margin, support_polygon
from kbtool.viewer.plan_files import KeyInfo, read_plan
from kbtool.viewer.plan_scene import (
    check_against_model,
    object_track,
    plan_scene,
    sample_indices,
    snap_to_keys,
)
from kbtool.viewer.primitives import Label, Mesh, Segments, ViewerScene

from .conftest import ROBOTS, erd_available


@pytest.fixture(scope="module")
def rm(humanoid):
    return load_robot_model(humanoid)


@pytest.fixture(scope="module")
def built(kitchen_kb, rm, cup_wash_plan):
    plan = read_plan(cup_wash_plan)
    scene = ViewerScene()
    plan_scene(kitchen_kb, rm, plan, scene)
    data = json.loads((cup_wash_plan / "plan.json").read_text())
    return scene, plan, data


def _key_q(rm, key: dict) -> np.ndarray:
    q = np.zeros(rm.full.nq)
    q[:3], q[3:7] = key["base"]["xyz"], key["base"]["quat"]
    for name, v in key["joints"].items():
        q[rm.full.joints[rm.full.getJointId(name)].idx_q] = v
    return q


def test_links_follow_forward_kinematics_at_every_key(built, rm):
    import pinocchio as pin

    scene, _, data = built
    links = [p for p in scene.primitives if p.name.startswith("/robot/")]
    assert len(links) > 10 and all(isinstance(p, Mesh) and p.track is not None for p in links)
    d = rm.full.createData()
    for key in data["keyframes"]:
        pin.framesForwardKinematics(rm.full, d, _key_q(rm, key))
        for p in links[::5]:
            expected = d.oMf[rm.full.getFrameId(p.name.removeprefix("/robot/"))].homogeneous
            np.testing.assert_allclose(scene.pose_at(p, key["t"]), expected, atol=1e-4)


def test_the_carried_cup_is_where_the_plan_puts_it(built, kitchen_kb):
    scene, _, data = built
    cup = scene.find("/plan/carried/cup")
    rest = kitchen_kb.instance("cup").T_world_object
    np.testing.assert_allclose(scene.pose_at(cup, 0.0), rest, atol=1e-9)
    moved = 0
    for key in data["keyframes"]:
        T = np.asarray(key["T_world_object"])
        got = scene.pose_at(cup, key["t"])
        assert np.linalg.norm(got[:3, 3] - T[:3, 3]) < 0.002, key["label"]
        np.testing.assert_allclose(got[:3, :3], T[:3, :3], atol=0.01)
        moved += np.linalg.norm(T[:3, 3] - rest[:3, 3]) > 0.02
    assert moved >= 3  # the wash lifts the cup off the counter
    assert "/environment/cup/mesh" not in scene.names()  # drawn once, by the plan


def test_com_inside_the_support_polygon_with_the_plans_margin(built):
    scene, _, data = built
    com = scene.find("/plan/com")
    polys = [p for p in scene.primitives if p.name.startswith("/plan/support_polygon/")]
    assert polys and all(isinstance(p, Segments) for p in polys)
    for key in data["keyframes"]:
        t = key["t"]
        (poly,) = [p for p in polys if p.visible_at(t, None)]
        corners = poly.points[:, 0, :2]
        c = scene.pose_at(com, t)[:3, 3]
        margin = com_margin(support_polygon(corners), c[:2])
        assert margin == pytest.approx(key["checks"]["com_margin_m"], abs=0.001), key["label"]
        floor = scene.pose_at(scene.find("/plan/com_floor"), t)[:3, 3]
        np.testing.assert_allclose(floor[:2], c[:2])


def test_one_key_label_at_a_time(built):
    scene, plan, _ = built
    labels = [p for p in scene.primitives if p.name.startswith("/plan/keys/")]
    assert len(labels) == len(plan.keys) and all(isinstance(p, Label) for p in labels)
    for t in np.linspace(0, plan.times[-1], 37):
        shown = [p.text for p in labels if p.visible_at(float(t), None)]
        assert len(shown) == 1
    assert scene.keys[0] == ("stand", 0.0)
    assert labels[-1].visible_at(plan.times[-1] + 5, None)


def test_another_robots_plan_is_refused(built, rm):
    _, plan, _ = built
    other = replace(plan, joint_names=plan.joint_names[::-1])
    with pytest.raises(InputFileError, match="--robot"):
        check_against_model(other, rm)


def test_object_track_follows_the_hand_only_while_it_moves():
    times = np.linspace(0, 3, 31)
    T_hand = np.tile(np.eye(4), (31, 1, 1))
    T_hand[:, 0, 3] = times  # the hand moves along x at 1 m/s
    rest = np.eye(4)
    lifted = np.eye(4)
    lifted[0, 3] = 1.0  # moved as far as the hand
    keys = [KeyInfo("grasp", 1.0, rest), KeyInfo("lift", 2.0, lifted), KeyInfo("end", 3.0, lifted)]
    plan = type("P", (), {"keys": keys})()
    track = object_track(plan, times, T_hand, rest)  # type: ignore[arg-type]
    x = track[:, 0, 3]
    np.testing.assert_allclose(x[times < 1.0], 0.0)  # before the first key: at rest
    mid = (times >= 1.0) & (times < 2.0)
    np.testing.assert_allclose(x[mid], times[mid] - 1.0, atol=1e-9)  # rigid in the hand
    np.testing.assert_allclose(x[times >= 2.0], 1.0)  # put down where the plan says
    # a hand that turns about the grasp axis between keys: at each key the plan's pose
    turned = np.eye(4)
    turned[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    turned[0, 3] = 1.0
    keys[1] = KeyInfo("lift", 2.0, turned)
    track = object_track(plan, times, T_hand, rest)  # type: ignore[arg-type]
    np.testing.assert_allclose(track[20], turned, atol=1e-9)
    np.testing.assert_allclose(track[10], rest, atol=1e-9)
    half = track[15][:3, :3]  # halfway: turned by 45 degrees
    assert np.degrees(np.arctan2(half[1, 0], half[0, 0])) == pytest.approx(45.0)
    no_poses = object_track(type("P", (), {"keys": []})(), times, T_hand, rest)  # type: ignore
    np.testing.assert_allclose(no_poses, np.tile(rest, (31, 1, 1)))


def test_samples_snap_to_key_times():
    t = snap_to_keys(np.array([0.0, 0.5, 1.0001, 1.5]), [1.0, 1.25])
    np.testing.assert_array_equal(t, [0.0, 0.5, 1.0, 1.5])


def test_sample_indices():
    assert list(sample_indices(5, 10)) == [0, 1, 2, 3, 4]
    idx = sample_indices(10_001, 600)
    assert idx[0] == 0 and idx[-1] == 10_000 and len(idx) <= 600
    assert np.all(np.diff(idx) > 0)
    assert not math.isnan(float(idx.mean()))


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_from_its_real_meshes_carries_the_cup(kitchen_kb, tmp_path):
    """Talos (example-robot-data's URDF and STL meshes, not made by kbtool) carries the cup
    (its pour collides with itself since its fingers close for real: tests/test_planner.py)."""
    from typer.testing import CliRunner

    from kbtool.cli.app import app
    from kbtool.knowledge.robot_loading import load_robot

    args = ["plan", "cup", "wash", "--robot", str(ROBOTS / "talos.yaml")]
    r = CliRunner().invoke(app, [*args, "--out", str(tmp_path), "--no-pictures"])
    assert r.exit_code == 0, r.output
    rm = load_robot_model(load_robot(ROBOTS / "talos.yaml"))
    plan = read_plan(tmp_path)
    scene = ViewerScene()
    plan_scene(kitchen_kb, rm, plan, scene)
    links = [p for p in scene.primitives if p.name.startswith("/robot/")]
    assert sum(len(p.vertices) for p in links) > 10_000  # the real meshes, not boxes
    bottle = scene.find("/plan/carried/cup")
    for k in plan.keys:
        got = scene.pose_at(bottle, k.t)[:3, 3]
        assert np.linalg.norm(got - k.T_world_object[:3, 3]) < 0.002, k.label
