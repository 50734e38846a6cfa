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
#: Damping of the least-squares step that places a swing foot [m^2].
PLACEMENT_DAMPING = 1e-4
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


def _planned_states(
    sim: Simulation, names: list[str], qs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The plan's CoM (S, 3), soles (S, F, 3) and sole rotations (S, F, 3, 3), world frame.

    Of each configuration (S, 7 + J) (planner order), by forward kinematics [m].
    """
    mujoco = import_mujoco()
    m = sim.model
    d = mujoco.MjData(m)
    adr = int(m.joint(FREE_JOINT).qposadr[0])
    index = {s.joint: i for i, s in enumerate(sim.servos)}
    cols = [(sim.joint_qpos[index[n]], 7 + k) for k, n in enumerate(names) if n in index]
    root = sim.body_id(sim.robot.profile.base_link)
    soles = [sim.body_id(f.frame) for f in sim.robot.profile.feet]
    com = np.empty((len(qs), 3))
    pos = np.empty((len(qs), len(soles), 3))
    rot = np.empty((len(qs), len(soles), 3, 3))
    for i, q in enumerate(qs):
        d.qpos[adr : adr + 3] = q[:3]
        d.qpos[adr + 3 : adr + 7] = [q[6], q[3], q[4], q[5]]  # xyzw -> wxyz
        for a, c in cols:
            d.qpos[a] = q[c]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        com[i] = d.subtree_com[root]
        pos[i] = d.xpos[soles]
        rot[i] = d.xmat[soles].reshape(-1, 3, 3)
    return com, pos, rot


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


def leg_joints(sim: Simulation, sole: int) -> list[int]:
    """Actuator indices of the joints between the base and a sole body, sole first."""
    m = sim.model
    servo = {s.joint: i for i, s in enumerate(sim.servos)}
    root = sim.body_id(sim.robot.profile.base_link)
    out: list[int] = []
    body = sole
    while body > 0 and body != root:
        for j in range(int(m.body_jntadr[body]), int(m.body_jntadr[body] + m.body_jntnum[body])):
            if m.joint(j).name in servo:
                out.append(servo[m.joint(j).name])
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
        self.plan_com, self.plan_soles, self.plan_sole_rot = _planned_states(sim, names, qs)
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
        self.legs = [leg_joints(sim, s) for s in self.soles]
        self.kp = np.array([s.kp for s in sim.servos])
        self.placement = np.zeros(len(sim.servos))  # the swing legs' offsets [rad] or [m]
        self.dt = 1.0 / settings.rate

    def _plan_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The plan at time ``t`` [s]: CoM (3,), its velocity (3,), soles (F, 3) and (F, 3, 3)."""
        ts = self.times
        if len(ts) == 1 or t <= ts[0] or t >= ts[-1]:
            k = 0 if len(ts) == 1 or t <= ts[0] else -1
            rest = np.zeros(3)
            return self.plan_com[k], rest, self.plan_soles[k], self.plan_sole_rot[k]
        k = int(np.searchsorted(ts, t)) - 1
        u = (t - ts[k]) / (ts[k + 1] - ts[k])
        com = (1 - u) * self.plan_com[k] + u * self.plan_com[k + 1]
        dcom = (self.plan_com[k + 1] - self.plan_com[k]) / (ts[k + 1] - ts[k])
        soles = (1 - u) * self.plan_soles[k] + u * self.plan_soles[k + 1]
        rot = self.plan_sole_rot[k] if u < 0.5 else self.plan_sole_rot[k + 1]
        return com, dcom, soles, rot

    def _place_feet(self, down: np.ndarray, soles: np.ndarray, rot: np.ndarray) -> None:
        """Steer each foot in the air to its planned world pose; relax once both are down.

        A foot off the floor gets leg-joint offsets that move it by ``gain * dt``
        of its pose error (damped least squares on its leg's Jacobian), so it
        lands where the plan puts it in the world; with every foot down the
        offsets fade with the time constant ``relax_time``.
        """
        mujoco = import_mujoco()
        m, d = self.sim.model, self.sim.data
        st = self.settings
        if down.all():
            self.placement *= np.exp(-self.dt / st.relax_time)
            return
        step = min(1.0, st.foot_placement_gain * self.dt)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for foot in np.flatnonzero(~down):
            body = self.soles[foot]
            R = d.xmat[body].reshape(3, 3)
            rv = np.zeros(3)
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot[foot] @ R.T).reshape(9))
            mujoco.mju_quat2Vel(rv, q, 1.0)
            error = np.concatenate([soles[foot] - d.xpos[body], rv])
            mujoco.mj_jacBody(m, d, jacp, jacr, body)
            cols = [int(m.jnt_dofadr[m.actuator_trnid[a, 0]]) for a in self.legs[foot]]
            J = np.vstack([jacp[:, cols], jacr[:, cols]])
            dq = J.T @ np.linalg.solve(J @ J.T + PLACEMENT_DAMPING * np.eye(6), error)
            self.placement[self.legs[foot]] += step * dq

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
        p_com, p_dcom, p_soles, p_rot = self._plan_at(t)
        self._place_feet(down, p_soles, p_rot)
        self.offsets[:] = self.placement
        peak = float(np.max(np.abs(self.offsets), initial=0.0))
        self.stats.peak_target_offset = max(self.stats.peak_target_offset, peak)
        self.shift = 0.0
        if not down.any() or self.settings.dcm_gain <= 0.0:
            return self.offsets
        mujoco.mj_subtreeVel(m, d)
        com, dcom = d.subtree_com[self.root], d.subtree_linvel[self.root]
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
                self.offsets[a] += -float(axis @ moment) / self.kp[a]
        self.stats.peak_zmp_shift = max(self.stats.peak_zmp_shift, self.shift)
        return self.offsets


__all__ = ["Stabiliser", "StabiliserStats", "ankle_joints"]
