"""The simulated robot's stabiliser: each swing foot steered to where the plan puts it.

A real humanoid does not play its footsteps open loop: its joints are
compliant, the stance leg gives a little under the body's weight, and a
swing foot set down by joint angles alone lands a few millimetres (and a
fraction of a degree) away from its footstep.  Over a walk of some twenty
steps those errors add up to decimetres, and the robot arrives beside the
spot it planned for.  Walking controllers correct the landing from the robot's
estimated pose.  :class:`Stabiliser` does that in the simulation, as the
profile's ``servo.stabiliser`` declares it (see
:class:`~kbtool.knowledge.schema.robot.Stabiliser`):

- a foot is *down* while the floor pushes it with more than
  :data:`MIN_FOOT_FORCE` (a foot force sensor);
- a foot off the floor is steered to its planned world pose (the plan's sole
  by forward kinematics of ``trajectory.csv``): each update adds
  ``foot_placement_gain / rate`` of its pose error, through damped least
  squares on its leg's Jacobian, to the offsets of its leg joints' servo targets;
- with every foot down, the offsets fade with the time constant ``relax_time``,
  so the body settles back into the plan's posture over the feet.

It changes servo targets only, never forces a body, and reads what a robot's
sensors and state estimate give (joint positions, the base pose, foot forces);
the simulation's state estimate is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.schema.robot import Stabiliser as StabiliserSettings
from kbtool.simulation.mjcf_robot import FREE_JOINT
from kbtool.simulation.mujoco_import import import_mujoco
from kbtool.simulation.sim_model import Simulation

#: A foot is down when the floor pushes it with more than this [N].
MIN_FOOT_FORCE = 1.0
#: Damping of the least-squares step that steers a swing foot [m^2].
PLACEMENT_DAMPING = 1e-4


@dataclass
class StabiliserStats:
    """What the stabiliser did over a step.

    Attributes:
        enabled: whether it ran.
        peak_target_offset: largest offset it added to a servo target [rad] or [m].
    """

    enabled: bool = False
    peak_target_offset: float = 0.0


def planned_soles(
    sim: Simulation, names: list[str], qs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The plan's soles, world frame: positions (S, F, 3) [m] and rotations (S, F, 3, 3).

    Of each configuration (S, 7 + J) (planner order: base xyz, quaternion xyzw,
    the joints ``names``), by forward kinematics in a scratch copy of the state.
    """
    mujoco = import_mujoco()
    m = sim.model
    d = mujoco.MjData(m)
    adr = int(m.joint(FREE_JOINT).qposadr[0])
    index = {s.joint: i for i, s in enumerate(sim.servos)}
    cols = [(sim.joint_qpos[index[n]], 7 + k) for k, n in enumerate(names) if n in index]
    soles = [sim.body_id(f.frame) for f in sim.robot.profile.feet]
    pos = np.empty((len(qs), len(soles), 3))
    rot = np.empty((len(qs), len(soles), 3, 3))
    for i, q in enumerate(qs):
        d.qpos[adr : adr + 3] = q[:3]
        d.qpos[adr + 3 : adr + 7] = [q[6], q[3], q[4], q[5]]  # xyzw -> wxyz
        for a, c in cols:
            d.qpos[a] = q[c]
        mujoco.mj_kinematics(m, d)
        pos[i] = d.xpos[soles]
        rot[i] = d.xmat[soles].reshape(-1, 3, 3)
    return pos, rot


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


def _foot_of_body(sim: Simulation, soles: list[int]) -> np.ndarray:
    """(nbody,) the foot index each body belongs to (rigidly with its sole), else -1."""
    m = sim.model

    def moving(body: int) -> int:  # the body, or its nearest ancestor with a joint
        while body > 0 and int(m.body_jntnum[body]) == 0:
            body = int(m.body_parentid[body])
        return body

    feet = [moving(b) for b in soles]
    out = np.full(m.nbody, -1, dtype=int)
    for b in range(m.nbody):
        mb = moving(b)
        if mb in feet:
            out[b] = feet.index(mb)
    return out


class Stabiliser:
    """Swing-foot placement for one planned step (see the module doc).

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
        if not settings.enabled:
            return
        self.soles = [sim.body_id(f.frame) for f in sim.robot.profile.feet]
        self.plan_soles, self.plan_sole_rot = planned_soles(sim, names, qs)
        self.foot_of_body = _foot_of_body(sim, self.soles)
        self.legs = [leg_joints(sim, s) for s in self.soles]
        self.dt = 1.0 / settings.rate

    def plan_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The plan's soles at time ``t`` [s]: positions (F, 3) [m] and rotations (F, 3, 3)."""
        ts = self.times
        if len(ts) == 1 or t <= ts[0] or t >= ts[-1]:
            k = 0 if len(ts) == 1 or t <= ts[0] else -1
            return self.plan_soles[k], self.plan_sole_rot[k]
        k = int(np.searchsorted(ts, t)) - 1
        u = (t - ts[k]) / (ts[k + 1] - ts[k])
        soles = (1 - u) * self.plan_soles[k] + u * self.plan_soles[k + 1]
        return soles, self.plan_sole_rot[k] if u < 0.5 else self.plan_sole_rot[k + 1]

    def foot_forces(self) -> np.ndarray:
        """(F,) the floor's force on each foot [N] (a foot's force sensor)."""
        mujoco = import_mujoco()
        m, d = self.sim.model, self.sim.data
        out = np.zeros(len(self.soles))
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
            foot = self.foot_of_body[b1] if b2 == 0 else self.foot_of_body[b2] if b1 == 0 else -1
            if foot >= 0:
                mujoco.mj_contactForce(m, d, i, f6)
                out[foot] += abs(float(f6[0]))  # the normal force
        return out

    def place_feet(self, down: np.ndarray, soles: np.ndarray, rot: np.ndarray) -> None:
        """Steer each foot off the floor to its planned pose; with all ``down`` (F,), relax.

        Args:
            down: (F,) which feet are on the floor.
            soles: (F, 3) the planned sole positions [m], world frame.
            rot: (F, 3, 3) the planned sole rotations.
        """
        mujoco = import_mujoco()
        m, d = self.sim.model, self.sim.data
        st = self.settings
        if down.all():
            self.offsets *= np.exp(-self.dt / st.relax_time)
            return
        step = min(1.0, st.foot_placement_gain * self.dt)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for foot in np.flatnonzero(~down):
            body = self.soles[foot]
            R = d.xmat[body].reshape(3, 3)
            quat, turn = np.zeros(4), np.zeros(3)
            mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot[foot] @ R.T).reshape(9))
            mujoco.mju_quat2Vel(turn, quat, 1.0)
            error = np.concatenate([soles[foot] - d.xpos[body], turn])  # world frame
            mujoco.mj_jacBody(m, d, jacp, jacr, body)
            cols = [int(m.jnt_dofadr[m.actuator_trnid[a, 0]]) for a in self.legs[foot]]
            J = np.vstack([jacp[:, cols], jacr[:, cols]])
            dq = J.T @ np.linalg.solve(J @ J.T + PLACEMENT_DAMPING * np.eye(6), error)
            self.offsets[self.legs[foot]] += step * dq

    def update(self, t: float) -> np.ndarray:
        """(nu,) the servo target offsets now, at plan time ``t`` [s] [rad] or [m]."""
        if self.settings.enabled:
            self.place_feet(self.foot_forces() > MIN_FOOT_FORCE, *self.plan_at(t))
            peak = float(np.max(np.abs(self.offsets), initial=0.0))
            self.stats.peak_target_offset = max(self.stats.peak_target_offset, peak)
        return self.offsets


__all__ = ["MIN_FOOT_FORCE", "Stabiliser", "StabiliserStats", "leg_joints", "planned_soles"]
