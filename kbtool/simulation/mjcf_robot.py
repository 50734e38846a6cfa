"""The robot as a MuJoCo model: its URDF, a free-floating base, joint servos and cameras.

The URDF is read as the robot profile names it; mesh references are resolved
(``package://`` and relative paths) to absolute files, and meshes MuJoCo cannot
read (Collada, PLY) are converted to OBJ with trimesh in a work folder.  Static
links are kept as bodies (the profile's sole, hand and camera frames stay
addressable) and visual geometry is kept for rendering (group 1, no contacts);
collision geometry is in group 3 (hidden in pictures).  The base gets a free
joint: the robot stands on its own feet, never welded.  Each actuated joint gets
a position servo (PD at the physics rate) whose force is capped at the URDF's
effort.  It holds no simulation loop (see :mod:`kbtool.simulation.simulator`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KnowledgeError
from kbtool.knowledge.robot_files import LoadedRobot, expand_patterns
from kbtool.knowledge.schema.robot import Servo
from kbtool.sensors.calibration import read_calibration
from kbtool.simulation.mjcf_soles import add_box_soles
from kbtool.simulation.mujoco_import import import_mujoco

#: Name of the base's free joint in the MuJoCo model.
FREE_JOINT = "floating_base"
#: Effort assumed for a joint whose URDF gives none (or 0) [N m] or [N].
UNKNOWN_EFFORT = 100.0
#: Least mass [kg] and principal inertia [kg m^2] of a body: URDFs leave frames and even a
#: floating base massless, which MuJoCo refuses for a moving body (``boundmass``, ``boundinertia``).
MIN_MASS, MIN_INERTIA = 1e-3, 1e-6
#: Mesh formats MuJoCo reads itself.
MUJOCO_MESHES = frozenset({".stl", ".obj", ".msh"})
#: Geom group of collision geometry (hidden in pictures).
COLLISION_GROUP = 3
#: Rotation from an optical frame (z forward, y down) to a MuJoCo camera (-z forward, y up).
R_OPTICAL_MJCAM = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class JointServo:
    """One joint's servo.

    Attributes:
        joint: the joint's name.
        kp: stiffness [N m/rad] or [N/m].
        kd: damping [N m s/rad] or [N s/m].
        effort: the URDF's effort limit, the servo's force cap [N m] or [N].
    """

    joint: str
    kp: float
    kd: float
    effort: float


def servo_gains(servo: Servo, efforts: dict[str, float]) -> list[JointServo]:
    """Each joint's servo: the profile's gains where a pattern matches, else from its effort.

    Args:
        servo: the profile's servo settings.
        efforts: joint name -> URDF effort limit (<= 0: unknown), in model order.
    """
    out = []
    for name, effort in efforts.items():
        cap = effort if effort > 0 else UNKNOWN_EFFORT
        kp = servo.kp_per_effort * cap
        kd = servo.kd_time * kp
        for pattern, gain in servo.gains.items():
            if expand_patterns([pattern], [name]):
                kp, kd = gain.kp, gain.kd
        out.append(JointServo(name, kp, kd, cap))
    return out


def _converted_mesh(path: Path, workdir: Path, index: int) -> Path:
    """A copy of a mesh MuJoCo cannot read, as OBJ in ``workdir``."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as e:  # trimesh raises many kinds
        raise InputFileError(f"cannot read mesh: {e}", path=path) from e
    out = workdir / f"mesh{index:03d}_{path.stem}.obj"
    mesh.export(str(out))
    return out


def urdf_for_mujoco(
    urdf: Path, resolve: Callable[[str], Path], workdir: Path
) -> tuple[str, dict[str, float]]:
    """A URDF as MuJoCo should read it, and each moving joint's effort limit.

    Args:
        urdf: the URDF file.
        resolve: a mesh reference of the URDF -> its file.
        workdir: where converted meshes go.

    Returns:
        The URDF text (absolute mesh paths, a ``<mujoco>`` compiler block) and
        joint name -> effort [N m] or [N] (0 where the URDF gives none), in file order.

    Raises:
        InputFileError: the URDF or one of its meshes cannot be read.
    """
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False)
    try:
        root = etree.parse(str(urdf), parser).getroot()
    except (OSError, etree.XMLSyntaxError) as e:
        raise InputFileError(f"cannot read the URDF: {e}", path=urdf) from e
    converted: dict[Path, Path] = {}
    for mesh in root.iter("mesh"):
        path = resolve(mesh.get("filename", "")).resolve()
        if not path.is_file():
            raise InputFileError(
                f"mesh '{mesh.get('filename')}' does not exist",
                path=urdf,
                line=mesh.sourceline,
            )
        if path.suffix.lower() not in MUJOCO_MESHES:
            if path not in converted:
                converted[path] = _converted_mesh(path, workdir, len(converted))
            path = converted[path]
        mesh.set("filename", str(path))
    for old in root.findall("mujoco"):
        root.remove(old)
    block = etree.SubElement(root, "mujoco")
    etree.SubElement(
        block,
        "compiler",
        discardvisual="false",
        fusestatic="false",
        strippath="false",
        balanceinertia="true",
        boundmass=str(MIN_MASS),
        boundinertia=str(MIN_INERTIA),
    )
    efforts: dict[str, float] = {}
    for joint in root.iter("joint"):
        if joint.get("type") in ("revolute", "continuous", "prismatic"):
            limit = joint.find("limit")
            effort = float(limit.get("effort", 0.0)) if limit is not None else 0.0
            efforts[joint.get("name", "")] = effort
    return etree.tostring(root, encoding="unicode"), efforts


def quat_wxyz(R: np.ndarray) -> list[float]:
    """(3, 3) rotation -> MuJoCo quaternion (w, x, y, z)."""
    mujoco = import_mujoco()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=np.float64).reshape(9))
    return [float(v) for v in q]


def add_cameras(spec: Any, robot: LoadedRobot) -> dict[str, str]:
    """A MuJoCo camera at each of the profile's cameras; profile name -> MuJoCo camera name.

    The field of view comes from the calibration's ``fy`` and height (MuJoCo's
    pinhole has its principal point at the image centre).
    """
    out = {}
    bodies = {b.name: b for b in spec.bodies}
    for cam in robot.profile.cameras:
        body = bodies.get(cam.frame)
        if body is None:
            raise KnowledgeError(
                f"camera '{cam.name}': frame '{cam.frame}' is not a link of the URDF",
                path=robot.path,
                key="cameras",
            )
        cal = read_calibration(robot.calibration_path(cam.name))
        T = cam.optical_in_frame().matrix()
        name = f"camera_{cam.name}"
        spec_cam = body.add_camera(name=name)
        spec_cam.pos = [float(v) for v in T[:3, 3]]
        spec_cam.quat = quat_wxyz(T[:3, :3] @ R_OPTICAL_MJCAM)
        spec_cam.fovy = float(np.degrees(2.0 * np.arctan(cal.height / 2.0 / cal.K[1, 1])))
        out[cam.name] = name
    return out


@dataclass
class RobotSpec:
    """The robot's MuJoCo spec before compiling, and what was added to it.

    Attributes:
        spec: the ``mujoco.MjSpec``.
        servos: each actuated joint's servo, in actuator order.
        cameras: profile camera name -> MuJoCo camera name.
    """

    spec: Any
    servos: list[JointServo]
    cameras: dict[str, str]


def robot_spec(robot: LoadedRobot, workdir: Path) -> RobotSpec:
    """The robot as a MuJoCo spec: free base, servos on every moving joint, its cameras.

    Raises:
        InputFileError: the URDF or a mesh cannot be read.
        KnowledgeError: MuJoCo refuses the URDF, or the profile's base link or a
            camera frame is not in it.
    """
    mujoco = import_mujoco()
    xml, efforts = urdf_for_mujoco(robot.files.urdf, robot.files.resolve_uri, workdir)
    try:
        spec = mujoco.MjSpec.from_string(xml)
    except ValueError as e:
        raise KnowledgeError(f"MuJoCo cannot read the URDF: {e}", path=robot.files.urdf) from e
    root = spec.worldbody.first_body()
    if root is None or root.name != robot.profile.base_link:
        raise KnowledgeError(
            f"the URDF's root link is '{getattr(root, 'name', None)}', "
            f"not the profile's base_link '{robot.profile.base_link}'",
            path=robot.path,
            key="base_link",
        )
    root.add_freejoint(name=FREE_JOINT)
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.group = COLLISION_GROUP
    servos = servo_gains(robot.profile.servo, efforts)
    joints = {j.name: j for j in spec.joints}
    for s in servos:
        joints[s.joint].armature = joints[s.joint].armature + robot.profile.servo.armature
        act = spec.add_actuator(name=s.joint, target=s.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=s.kp, kv=s.kd)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-s.effort, s.effort]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    add_box_soles(spec, robot, COLLISION_GROUP)
    add_finger_pads(spec, robot)
    for a, b in resting_self_contacts(robot, spec):
        spec.add_exclude(bodyname1=a, bodyname2=b)
    return RobotSpec(spec, servos, add_cameras(spec, robot))


#: MuJoCo contact dimension of finger contacts: normal, two sliding and one torsional
#: friction direction (a pad's contact patch resists twisting; a point contact does not).
PAD_CONDIM = 4
#: Torsional friction of a finger pad [m]: the patch radius (about 1 cm) times 2/3 for a
#: uniform pressure, times the sliding friction of the object (MuJoCo takes the larger).
PAD_TORSION = 0.0067


def add_finger_pads(spec: Any, robot: LoadedRobot) -> None:
    """Give the collision geoms of each hand's ``contacts`` links a pad's torsional friction.

    A parallel-jaw grasp holds a bottle tilted for a pour against the
    moment of its weight about the closing axis; two point contacts resist
    that only by their sliding friction's lever along the finger, and the
    bottle turns in the fingers.  Real finger pads touch over a patch, which
    MuJoCo models as torsional friction (``condim`` 4).
    """
    links = {name for h in robot.profile.hands for name in h.contacts}
    for body in spec.bodies:
        if body.name not in links:
            continue
        for geom in body.geoms:
            if geom.contype or geom.conaffinity:
                geom.condim = PAD_CONDIM
                geom.friction = [geom.friction[0], PAD_TORSION, geom.friction[2]]


#: Robot parts this few moving joints apart never count as colliding (a spherical wrist's
#: links, whatever fixed links lie between them), as in the planner's collision checker.
SELF_SKIP_JOINTS = 2
#: Robot parts closer than this in the reference posture never count as colliding [m]
#: (in contact by construction, e.g. a hip inside the pelvis), as in the planner's checker.
RESTING_GAP = 0.005


def _moving_body(model: Any, body: int) -> int:
    """The body itself if it has a joint, else its nearest ancestor that has one (0: the world)."""
    while body > 0 and int(model.body_jntnum[body]) == 0:
        body = int(model.body_parentid[body])
    return body


def joint_hops(model: Any, a: int, b: int) -> int:
    """Number of moving joints between bodies ``a`` and ``b`` along the kinematic tree.

    Bodies fixed to each other (URDF fixed joints) are 0 apart.
    """
    up: dict[int, int] = {}
    j, n = _moving_body(model, a), 0
    while True:
        up[j] = n
        if j == 0:
            break
        j, n = _moving_body(model, int(model.body_parentid[j])), n + 1
    j, n = _moving_body(model, b), 0
    while j not in up:
        j, n = _moving_body(model, int(model.body_parentid[j])), n + 1
    return up[j] + n


def resting_self_contacts(robot: LoadedRobot, spec: Any) -> list[tuple[str, str]]:
    """Pairs of the robot's bodies that never count as colliding with each other.

    As the planner's self-collision check leaves them out (an SRDF's disabled
    pairs say the same for planners): those at most :data:`SELF_SKIP_JOINTS`
    moving joints apart (a spherical wrist's first and last link, and the fixed
    links on them), and those closer than :data:`RESTING_GAP` in the reference
    posture (their collision shapes overlap by construction: a hip box inside
    the pelvis box).  Every other pair of the robot's colliding bodies collides.
    """
    mujoco = import_mujoco()
    try:
        model = spec.copy().compile()
    except ValueError as e:
        raise KnowledgeError(f"MuJoCo cannot read the URDF: {e}", path=robot.files.urdf) from e
    data = mujoco.MjData(model)
    data.qpos[2] = robot.base_height()
    for name, value in robot.reference_joints().items():
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j >= 0:
            data.qpos[model.jnt_qposadr[j]] = value
    model.geom_margin[:] = RESTING_GAP  # report every pair this close as a contact
    mujoco.mj_forward(model, data)
    colliding = sorted(
        {int(model.geom_bodyid[g]) for g in range(model.ngeom) if model.geom_contype[g]}
        | {int(model.geom_bodyid[g]) for g in range(model.ngeom) if model.geom_conaffinity[g]}
    )
    robot_bodies = [b for b in colliding if b > 0]
    pairs = set()
    for i, a in enumerate(robot_bodies):
        for b in robot_bodies[i + 1 :]:
            if joint_hops(model, a, b) <= SELF_SKIP_JOINTS:
                na, nb = model.body(a).name, model.body(b).name
                pairs.add((min(na, nb), max(na, nb)))
    for c in data.contact[: data.ncon]:
        a, b = (int(model.geom_bodyid[g]) for g in (c.geom1, c.geom2))
        if a > 0 and b > 0:
            na, nb = model.body(a).name, model.body(b).name
            pairs.add((min(na, nb), max(na, nb)))
    return sorted(pairs)
