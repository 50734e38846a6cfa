"""The simulated robot's balance stabiliser: DCM feedback through ankle torques.

A real humanoid never plays its walking pattern open loop: a stabiliser
measures where the body is going and moves the zero-moment point (ZMP) under
the feet to correct it.  :class:`Stabiliser` does that in the simulation, as
the profile's ``servo.stabiliser`` declares it (see
:class:`~kbtool.knowledge.schema.robot.Stabiliser`):

- the divergent component of motion (DCM) ``xi = c + dc / omega`` of the
  robot's centre of mass ``c`` [m] (``omega = sqrt(g / h)``, ``h`` the CoM's
  height over the soles), measured, against the plan's (its CoM by forward
  kinematics of ``trajectory.csv``), both relative to the feet on the floor;
- the ZMP shift ``dp = (1 + dcm_gain / omega) (xi - xi_plan)``, at most
  ``max_zmp_shift`` [m]: with it the DCM error decays at ``dcm_gain`` [1/s]
  (linear inverted pendulum: ``d xi / dt = omega (xi - p)``);
- each foot on the floor, pressed with the floor force ``f_z`` [N], gets the
  ground moment ``dp x (0, 0, f_z)`` about its ankle, which its two ankle
  joints (the first two hinges above the sole) make with the torques
  ``-axis . moment`` [N m], added to their servos' targets as torque / ``kp``.

It changes servo targets only, never forces the bodies, and reads only what a
robot's sensors give (joint positions, base state, foot force sensors).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.schema.robot import Stabiliser as StabiliserSettings
from kbtool.simulation.mjcf_robot import FREE_JOINT, _moving_body
from kbtool.simulation.mujoco_import import import_mujoco
from kbtool.simulation.sim_model import Simulation

#: Gravity [m/s^2].
GRAVITY = 9.81
#: A foot carries weight when the floor pushes it with more than this [N].
MIN_FOOT_FORCE = 1.0
#: Lowest CoM height over the soles the pendulum model is used with [m].
MIN_HEIGHT = 0.1
#: MuJoCo's hinge joint type (``mjJNT_HINGE``).
HINGE = 3


@dataclass
class StabiliserStats:
    """What the stabiliser did over a step.

    Attributes:
        enabled: whether it ran.
        peak_zmp_shift: largest ZMP shift it asked for [m].
        peak_target_offset: largest offset it added to an ankle servo target [rad].
    """

    enabled: bool = False
    peak_zmp_shift: float = 0.0
    peak_target_offset: float = 0.0


def _planned_states(sim: Simulation, names: list[str], qs: np.ndarray) -> np.ndarray:
    """(S, 3 + 3F) the planned CoM and each foot's sole position at each configuration (S, 7 + J)."""
    mujoco = import_mujoco()
    m = sim.model
    d = mujoco.MjData(m)
    adr = int(m.joint(FREE_JOINT).qposadr[0])
    index = {s.joint: i for i, s in enumerate(sim.servos)}
    cols = [(sim.joint_qpos[index[n]], 7 + k) for k, n in enumerate(names) if n in index]
    root = sim.body_id(sim.robot.profile.base_link)
    soles = [sim.body_id(f.frame) for f in sim.robot.profile.feet]
    out = np.empty((len(qs), 3 + 3 * len(soles)))
    for i, q in enumerate(qs):
        d.qpos[adr : adr + 3] = q[:3]
        d.qpos[adr + 3 : adr + 7] = [q[6], q[3], q[4], q[5]]  # xyzw -> wxyz
        for a, c in cols:
            d.qpos[a] = q[c]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        out[i, :3] = d.subtree_com[root]
        out[i, 3:] = d.xpos[soles].reshape(-1)
    return out


def ankle_joints(sim: Simulation, sole: int) -> list[int]:
    """Actuator indices of the first two hinge joints above a sole body (its ankle)."""
    m = sim.model
    servo = {s.joint: i for i, s in enumerate(sim.servos)}
    out: list[int] = []
    body = sole
    while body > 0 and len(out) < 2:
        for j in range(int(m.body_jntadr[body]), int(m.body_jntadr[body] + m.body_jntnum[body])):
            name = m.joint(j).name
            if int(m.jnt_type[j]) == HINGE and name in servo and len(out) < 2:
                out.append(servo[name])
        body = int(m.body_parentid[body])
    return out


class Stabiliser:
    """DCM feedback for one planned step (see the module doc).

    Args:
        sim: the simulation.
        names: the plan's joint names.
        times: (S,) the plan's sample times [s].
        qs: (S, 7 + J) the plan's configurations.
        settings: the profile's stabiliser settings.
    """

    def __init__(
        self,
        sim: Simulation,
        names: list[str],
        times: np.ndarray,
        qs: np.ndarray,
        settings: StabiliserSettings,
    ) -> None:
        self.sim, self.settings, self.times = sim, settings, np.asarray(times, dtype=float)
        self.stats = StabiliserStats(enabled=settings.enabled)
        self.offsets = np.zeros(len(sim.servos))
        self.shift = 0.0
        if not settings.enabled:
            return
        m = sim.model
        feet = sim.robot.profile.feet
        self.soles = [sim.body_id(f.frame) for f in feet]
        self.root = sim.body_id(sim.robot.profile.base_link)
        states = _planned_states(sim, names, qs)
        self.plan_com = states[:, :3]
        self.plan_soles = states[:, 3:].reshape(len(qs), len(feet), 3)
        if len(self.times) > 1:
            self.plan_dcom = np.gradient(self.plan_com, self.times, axis=0)
        else:
            self.plan_dcom = np.zeros_like(self.plan_com)
        moving = [_moving_body(m, b) for b in self.soles]
        self.foot_of_body = np.full(m.nbody, -1, dtype=int)
        for b in range(m.nbody):
            mb = _moving_body(m, b)
            if mb in moving:
                self.foot_of_body[b] = moving.index(mb)
        self.ankles = [ankle_joints(sim, s) for s in self.soles]
        self.kp = np.array([s.kp for s in sim.servos])

    def _plan_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The plan's CoM (3,), CoM velocity (3,) and soles (F, 3) at time ``t`` [s]."""
        ts = self.times
        if len(ts) == 1 or t <= ts[0]:
            return self.plan_com[0], self.plan_dcom[0] * 0.0, self.plan_soles[0]
        if t >= ts[-1]:
            return self.plan_com[-1], self.plan_dcom[-1] * 0.0, self.plan_soles[-1]
        k = int(np.searchsorted(ts, t)) - 1
        u = (t - ts[k]) / (ts[k + 1] - ts[k])
        com = (1 - u) * self.plan_com[k] + u * self.plan_com[k + 1]
        dcom = (self.plan_com[k + 1] - self.plan_com[k]) / (ts[k + 1] - ts[k])
        soles = (1 - u) * self.plan_soles[k] + u * self.plan_soles[k + 1]
        return com, dcom, soles

    def foot_forces(self) -> np.ndarray:
        """(F,) the floor's vertical force on each foot [N] (a foot's force sensor)."""
        mujoco = import_mujoco()
        m, d = self.sim.model, self.sim.data
        out = np.zeros(len(self.soles))
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
            foot = self.foot_of_body[b1] if b2 == 0 else self.foot_of_body[b2] if b1 == 0 else -1
            if foot < 0:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            out[foot] += abs(float(c.frame.reshape(3, 3)[:, 2] @ f6[:3]))
        return out

    def update(self, t: float) -> np.ndarray:
        """(nu,) the servo target offsets now, at plan time ``t`` [s] [rad] or [m]."""
        if not self.settings.enabled:
            return self.offsets
        mujoco = import_mujoco()
        m, d = self.sim.model, self.sim.data
        forces = self.foot_forces()
        down = forces > MIN_FOOT_FORCE
        self.offsets[:] = 0.0
        self.shift = 0.0
        if not down.any():
            return self.offsets
        mujoco.mj_subtreeVel(m, d)
        com, dcom = d.subtree_com[self.root], d.subtree_linvel[self.root]
        p_com, p_dcom, p_soles = self._plan_at(t)
        soles = d.xpos[self.soles]
        drift = np.mean((soles - p_soles)[down], axis=0)  # where the feet are, against the plan
        height = max(float(com[2] - np.mean(soles[down, 2])), MIN_HEIGHT)
        omega = np.sqrt(GRAVITY / height)
        error = (com[:2] - drift[:2] + dcom[:2] / omega) - (p_com[:2] + p_dcom[:2] / omega)
        shift = (1.0 + self.settings.dcm_gain / omega) * error
        norm = float(np.linalg.norm(shift))
        if norm > self.settings.max_zmp_shift:
            shift *= self.settings.max_zmp_shift / norm
        self.shift = min(norm, self.settings.max_zmp_shift)
        for foot in np.flatnonzero(down):
            moment = np.array([shift[1], -shift[0], 0.0]) * forces[foot]
            for a in self.ankles[foot]:
                axis = d.xaxis[self.sim.model.actuator_trnid[a, 0]]
                self.offsets[a] = -float(axis @ moment) / self.kp[a]
        self.stats.peak_zmp_shift = max(self.stats.peak_zmp_shift, self.shift)
        peak = float(np.max(np.abs(self.offsets)))
        self.stats.peak_target_offset = max(self.stats.peak_target_offset, peak)
        return self.offsets


__all__ = ["Stabiliser", "StabiliserStats", "ankle_joints"]
