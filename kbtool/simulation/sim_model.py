"""The compiled simulation: robot and scene in one MuJoCo model, and where things are in it.

:func:`build_simulation` compiles the robot (:mod:`~kbtool.simulation.mjcf_robot`)
and the knowledge's scene (:mod:`~kbtool.simulation.mjcf_scene`) into one model
with the physics options below, and indexes it: each servo's joint address,
the profile's foot, hand and camera frames as bodies, every instance's body.
It also sets and reads the robot's configuration in the planner's order
(base xyz, quaternion xyzw, joints by name).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.robot_files import LoadedRobot
from kbtool.simulation.mjcf_robot import FREE_JOINT, JointServo, robot_spec
from kbtool.simulation.mjcf_scene import SceneBody, add_scene, initial_joints
from kbtool.simulation.mujoco_import import import_mujoco

#: Physics time step [s] (the servos run at this rate).
TIMESTEP = 0.001
#: Contact softness: MuJoCo's solref (time constant [s], damping ratio) and solimp.
SOLREF = (0.005, 1.0)
SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
#: Time the robot stands in its first posture before the first step, unmeasured [s]
#: (placed exactly on the floor, the contacts take a moment to carry it).
SETTLE_START = 0.5


@dataclass
class Simulation:
    """A compiled model, its data and its index.

    Attributes:
        model: the ``mujoco.MjModel``.
        data: the ``mujoco.MjData``.
        robot: the robot profile and files.
        servos: the servos, in actuator order.
        joint_qpos: (nu,) qpos address of each servo's joint.
        joint_dof: (nu,) dof address of each servo's joint.
        scene: instance -> its body in the model.
        cameras: profile camera name -> MuJoCo camera name.
        robot_bodies: ids of the robot's bodies.
        welds: (hand, instance) -> equality id of the declared weld grasp (fingerless hands).
    """

    model: Any
    data: Any
    robot: LoadedRobot
    servos: list[JointServo]
    joint_qpos: np.ndarray
    joint_dof: np.ndarray
    scene: dict[str, SceneBody]
    cameras: dict[str, str]
    robot_bodies: frozenset[int]
    welds: dict[tuple[str, str], int] = field(default_factory=dict)

    def body_id(self, name: str) -> int:
        """The id of a MuJoCo body by name."""
        return int(self.model.body(name).id)

    def body_pose(self, body: int) -> np.ndarray:
        """(4, 4) a body's pose in the world [m]."""
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[body]
        return T

    def instance_pose(self, name: str) -> np.ndarray:
        """(4, 4) an instance's object frame in the world [m]."""
        body = self.scene[name].body
        assert body is not None
        return self.body_pose(self.body_id(body))

    def set_configuration(self, names: list[str], q: np.ndarray) -> None:
        """Put the robot at ``q`` (7 + J,) (planner order), at rest; then forward kinematics."""
        mujoco = import_mujoco()
        adr = int(self.model.joint(FREE_JOINT).qposadr[0])
        vadr = int(self.model.joint(FREE_JOINT).dofadr[0])
        self.data.qpos[adr : adr + 3] = q[:3]
        self.data.qpos[adr + 3 : adr + 7] = [q[6], q[3], q[4], q[5]]  # xyzw -> wxyz
        self.data.qvel[vadr : vadr + 6] = 0.0
        index = {s.joint: i for i, s in enumerate(self.servos)}
        for name, value in zip(names, q[7:], strict=True):
            if name in index:
                i = index[name]
                self.data.qpos[self.joint_qpos[i]] = value
                self.data.qvel[self.joint_dof[i]] = 0.0
                self.data.ctrl[i] = value
        mujoco.mj_forward(self.model, self.data)

    def settle(self, duration: float = SETTLE_START) -> None:
        """Let the robot land on its feet holding its posture, ``duration`` [s] of physics."""
        mujoco = import_mujoco()
        for _ in range(int(duration / self.model.opt.timestep)):
            mujoco.mj_step(self.model, self.data)

    def configuration(self, names: list[str]) -> np.ndarray:
        """(7 + J,) the robot's configuration now, planner order (joints named ``names``)."""
        adr = int(self.model.joint(FREE_JOINT).qposadr[0])
        w, x, y, z = self.data.qpos[adr + 3 : adr + 7]
        index = {s.joint: i for i, s in enumerate(self.servos)}
        joints = [
            float(self.data.qpos[self.joint_qpos[index[n]]]) if n in index else 0.0 for n in names
        ]
        return np.array([*self.data.qpos[adr : adr + 3], x, y, z, w, *joints])

    def base_pose(self) -> np.ndarray:
        """(4, 4) the robot's base in the world [m]."""
        return self.body_pose(self.body_id(self.robot.profile.base_link))


def _add_welds(spec: Any, robot: LoadedRobot, scene: dict[str, SceneBody]) -> list[tuple[str, str]]:
    """An inactive weld between each fingerless hand and each free object; their keys."""
    mujoco = import_mujoco()
    keys: list[tuple[str, str]] = []
    for hand in robot.profile.hands:
        if hand.gripper is not None:
            continue  # fingers close by contact
        for name, body in scene.items():
            if body.kind == "free" and body.body is not None:
                eq = spec.add_equality(name=f"weld/{hand.name}/{name}")
                eq.type = mujoco.mjtEq.mjEQ_WELD
                eq.objtype = mujoco.mjtObj.mjOBJ_BODY
                eq.name1, eq.name2 = hand.frame, body.body
                eq.active = False
                keys.append((hand.name, name))
    return keys


def build_simulation(kb: KnowledgeBase, robot: LoadedRobot, workdir: Path) -> Simulation:
    """Compile the robot and the knowledge's scene into one MuJoCo model.

    Raises:
        KnowledgeError: MuJoCo refuses the model, or a profile frame is missing.
        InputFileError: a URDF or mesh cannot be read.
    """
    mujoco = import_mujoco()
    rs = robot_spec(robot, workdir)
    spec = rs.spec
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 3
    scene = add_scene(spec, kb, workdir)
    for geom in spec.geoms:
        geom.solref = list(SOLREF)
        geom.solimp = list(SOLIMP)
    weld_keys = _add_welds(spec, robot, scene)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    try:
        model = spec.compile()
    except ValueError as e:
        raise KnowledgeError(f"MuJoCo cannot compile the scene: {e}", path=kb.path) from e
    data = mujoco.MjData(model)
    for joint, value in initial_joints(kb, scene).items():
        data.qpos[model.joint(joint).qposadr[0]] = value
    names = [s.joint for s in rs.servos]
    qadr = np.array([model.joint(n).qposadr[0] for n in names], dtype=int)
    dadr = np.array([model.joint(n).dofadr[0] for n in names], dtype=int)
    root = model.body(robot.profile.base_link).id
    bodies = frozenset(b for b in range(model.nbody) if b == root or _descends(model, b, root))
    for frame in [*(f.frame for f in robot.profile.feet), *(h.frame for h in robot.profile.hands)]:
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, frame) < 0:
            raise KnowledgeError(f"frame '{frame}' is not a link of the URDF", path=robot.path)
    welds = {k: int(model.equality(f"weld/{k[0]}/{k[1]}").id) for k in weld_keys}
    mujoco.mj_forward(model, data)
    return Simulation(model, data, robot, rs.servos, qadr, dadr, scene, rs.cameras, bodies, welds)


def _descends(model: Any, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False
