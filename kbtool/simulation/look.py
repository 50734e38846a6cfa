"""Turning the simulated robot's head to look at points before its cameras are read.

:func:`head_joints` finds the last two joints on the chain from the base to
the profile's ``head_frame`` (a neck's yaw and pitch); :func:`look_at` solves
their angles so the first camera's optical axis points at a world point (a few
Gauss-Newton steps on MuJoCo's kinematics, in a scratch copy of the state) and
then drives the head there with its servos in simulated time, the rest of the
body holding still; :func:`turn_head` turns it back after the pictures.
"""

from __future__ import annotations

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.simulation.mjcf_robot import R_OPTICAL_MJCAM
from kbtool.simulation.mujoco_import import import_mujoco
from kbtool.simulation.sim_model import Simulation

#: Gauss-Newton iterations of the head solve.
ITERATIONS = 12


def head_joints(sim: Simulation) -> list[int]:
    """Servo indices of the last two joints from the base to the head frame (neck yaw, pitch).

    Raises:
        KnowledgeError: the profile has no head_frame or cameras, or no joint moves the head.
    """
    profile = sim.robot.profile
    if profile.head_frame is None or not profile.cameras:
        raise KnowledgeError(
            f"robot '{profile.name}' has no head_frame or no cameras to look with",
            path=sim.robot.path,
            key="head_frame",
        )
    m = sim.model
    body = int(m.body(profile.head_frame).id)
    chain = []
    while body > 0:
        for j in range(m.body_jntnum[body]):
            chain.append(int(m.body_jntadr[body] + j))
        body = int(m.body_parentid[body])
    index = {int(m.joint(s.joint).id): i for i, s in enumerate(sim.servos)}
    servos = [index[j] for j in chain if j in index]
    if not servos:
        raise KnowledgeError("no joint moves the head", path=sim.robot.path, key="head_frame")
    return servos[:2][::-1]


def _axis_error(sim: Simulation, data: object, cam: int, target: np.ndarray) -> np.ndarray:
    """(2,) the target's direction in the camera's optical frame, x and y (0, 0 on the axis)."""
    R = np.asarray(data.cam_xmat[cam]).reshape(3, 3) @ R_OPTICAL_MJCAM  # type: ignore[attr-defined]
    d = R.T @ (target - np.asarray(data.cam_xpos[cam]))  # type: ignore[attr-defined]
    return d[:2] / max(float(d[2]), 1e-3)


def solve_head(sim: Simulation, target: np.ndarray) -> dict[int, float]:
    """Servo index -> angle that points the first camera at ``target`` (3,) world [m]."""
    mujoco = import_mujoco()
    m = sim.model
    scratch = mujoco.MjData(m)
    scratch.qpos[:] = sim.data.qpos
    cam = int(m.camera(sim.cameras[sim.robot.profile.cameras[0].name]).id)
    joints = head_joints(sim)
    adr = [int(sim.joint_qpos[i]) for i in joints]
    lo = [float(m.jnt_range[m.joint(sim.servos[i].joint).id][0]) for i in joints]
    hi = [float(m.jnt_range[m.joint(sim.servos[i].joint).id][1]) for i in joints]
    for _ in range(ITERATIONS):
        mujoco.mj_kinematics(m, scratch)
        mujoco.mj_camlight(m, scratch)
        e = _axis_error(sim, scratch, cam, target)
        J = np.zeros((2, len(adr)))
        for k, a in enumerate(adr):
            scratch.qpos[a] += 1e-4
            mujoco.mj_kinematics(m, scratch)
            mujoco.mj_camlight(m, scratch)
            J[:, k] = (_axis_error(sim, scratch, cam, target) - e) / 1e-4
            scratch.qpos[a] -= 1e-4
        step = np.linalg.lstsq(J, -e, rcond=None)[0]
        for k, a in enumerate(adr):
            scratch.qpos[a] = float(np.clip(scratch.qpos[a] + step[k], lo[k], hi[k]))
    return {i: float(scratch.qpos[a]) for i, a in zip(joints, adr, strict=True)}


def turn_head(sim: Simulation, goal: dict[int, float], duration: float = 1.0) -> dict[int, float]:
    """Drive the head servos to ``goal`` (servo index -> angle) over ``duration`` [s] of physics.

    Returns:
        Where they were before (to turn back with).
    """
    mujoco = import_mujoco()
    start = {i: float(sim.data.ctrl[i]) for i in goal}
    n = max(1, int(duration / sim.model.opt.timestep))
    for k in range(n):
        u = min(1.0, (k + 1) / (0.6 * n))  # there after 60 % of the time, then still
        for i, q in goal.items():
            sim.data.ctrl[i] = start[i] + u * (q - start[i])
        mujoco.mj_step(sim.model, sim.data)
    return start


def look_at(sim: Simulation, target: np.ndarray, duration: float = 1.0) -> dict[int, float]:
    """Turn the head to look at ``target`` (3,) world [m] over ``duration`` [s] of physics.

    Returns:
        The head servos' targets before, for :func:`turn_head` to turn it back.
    """
    return turn_head(sim, solve_head(sim, target), duration)
