"""kbtool.simulation.stabiliser and the simulator's target interpolation."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.knowledge.robot_loading import load_robot
from kbtool.knowledge.schema.robot import Stabiliser as StabiliserSettings

from .conftest import KITCHEN, ROBOTS

os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is imported
mujoco = pytest.importorskip("mujoco")


def test_smooth_track_passes_through_the_samples_and_never_overshoots():
    from kbtool.simulation.simulator import smooth_track

    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.02, 0.3, 12))
    values = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    values[4:7, 0] = values[4, 0]  # a hold
    assert np.allclose(smooth_track(times, values, times), values)
    t = np.linspace(times[0] - 0.1, times[-1] + 0.1, 3000)
    out = smooth_track(times, values, t)
    lo = np.minimum(values[:-1], values[1:])
    hi = np.maximum(values[:-1], values[1:])
    k = np.clip(np.searchsorted(times, t) - 1, 0, len(times) - 2)
    inside = (t >= times[0]) & (t <= times[-1])
    assert np.all(out[inside] >= lo[k[inside]] - 1e-9)  # the straight line's bounds
    assert np.all(out[inside] <= hi[k[inside]] + 1e-9)
    held = (t >= times[4]) & (t <= times[6])
    assert np.allclose(out[held, 0], values[4, 0])
    assert np.allclose(out[t < times[0]], values[0]) and np.allclose(out[t > times[-1]], values[-1])
    v = np.diff(out[inside], axis=0) / np.diff(t[inside])[:, None]
    assert np.max(np.abs(np.diff(v, axis=0))) < 0.05 * np.max(np.abs(v))  # no velocity jump


def test_a_foot_in_the_air_is_steered_to_its_planned_world_pose():
    """Kinematically (no physics): the stabiliser's leg offsets move the left foot, off the
    floor, onto where the plan has it, and fade once both feet are down."""
    from kbtool.simulation.sim_model import build_simulation
    from kbtool.simulation.stabiliser import Stabiliser

    robot = load_robot(ROBOTS / "kbhumanoid.yaml")
    sim = build_simulation(load_knowledge(KITCHEN), robot, Path(tempfile.mkdtemp()))
    names = [s.joint for s in sim.servos]
    ref = robot.reference_joints()
    q = np.array([0.0, 0.0, robot.base_height(), 0, 0, 0, 1, *[ref.get(n, 0.0) for n in names]])
    sim.set_configuration(names, q)
    planned = q.copy()
    for name, d in (("l_hip_pitch", -0.05), ("l_knee", 0.08), ("l_hip_roll", 0.03)):
        planned[7 + names.index(name)] += d
    settings = StabiliserSettings(foot_placement_gain=100.0)
    st = Stabiliser(sim, names, np.array([0.0]), planned[None], settings)
    sole = sim.body_id("l_sole")
    p_soles = st.plan_soles[0]
    start = np.linalg.norm(sim.data.xpos[sole] - p_soles[0])
    assert start > 0.01
    down = np.array([False, True])
    for _ in range(40):
        soles, rot = st.plan_at(0.0)
        st.place_feet(down, soles, rot)
        sim.data.qpos[sim.joint_qpos] = q[7:] + st.offsets
        mujoco.mj_kinematics(sim.model, sim.data)
    assert np.linalg.norm(sim.data.xpos[sole] - p_soles[0]) < 0.05 * start
    assert np.allclose(st.offsets[[names.index("r_knee")]], 0.0)  # the stance leg is left
    peak = np.max(np.abs(st.offsets))
    st.place_feet(np.array([True, True]), soles, rot)
    assert np.max(np.abs(st.offsets)) < peak  # both feet down: the offsets fade


def test_leg_joints_run_from_the_sole_to_the_base():
    from kbtool.simulation.sim_model import build_simulation
    from kbtool.simulation.stabiliser import leg_joints

    robot = load_robot(ROBOTS / "kbhumanoid.yaml")
    sim = build_simulation(load_knowledge(KITCHEN), robot, Path(tempfile.mkdtemp()))
    leg = [sim.servos[a].joint for a in leg_joints(sim, sim.body_id("r_sole"))]
    assert leg == [
        "r_ankle_roll",
        "r_ankle_pitch",
        "r_knee",
        "r_hip_pitch",
        "r_hip_roll",
        "r_hip_yaw",
    ]
