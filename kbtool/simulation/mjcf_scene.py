"""The knowledge's scene as MuJoCo bodies: floor, fixed objects, free objects, articulations.

Fixed objects are static geometry; movable solid objects are free bodies whose
mass, inertia and friction come from the knowledge (``mass`` and ``friction``,
defaults :data:`~kbtool.knowledge.schema.object.DEFAULT_DENSITY` times the
shape's volume and :data:`~kbtool.knowledge.schema.object.DEFAULT_FRICTION`);
an articulated object (a URDF shape) keeps its joints, limits, damping and dry
friction.  Primitives stay primitives (exact contacts); a non-convex mesh of a
fixed object is split into convex parts (V-HACD) because MuJoCo collides with a
mesh's convex hull; a non-solid object (``solid: false``, a water stream) is
drawn, never touched.  Colours and texture images come from the objects'
appearance as kbtool's own renderer shows them (:mod:`~kbtool.simulation.mjcf_appearance`),
under that renderer's light (ambient 0.35, a directional 0.85).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.knowledge.knowledge_base import InstanceEntry, KnowledgeBase
from kbtool.knowledge.object_geometry import shape_file
from kbtool.knowledge.schema.object import DEFAULT_DENSITY, DEFAULT_FRICTION
from kbtool.knowledge.schema.shape import BoxShape, CylinderShape, SphereShape, UrdfShape
from kbtool.simulation.mjcf_appearance import add_material, add_textured_mesh
from kbtool.simulation.mjcf_robot import COLLISION_GROUP, quat_wxyz, urdf_for_mujoco
from kbtool.simulation.mujoco_import import import_mujoco

#: Geom group of what pictures show of the scene.
VISUAL_GROUP = 1
#: A mesh whose volume is at least this fraction of its convex hull's is treated as convex.
CONVEX_FILL = 0.97
#: Most convex parts a non-convex fixed mesh is split into.
MAX_PARTS = 24
#: Floor friction (sliding).
FLOOR_FRICTION = 1.0


@dataclass
class SceneBody:
    """One instance in the MuJoCo model.

    Attributes:
        instance: the instance name.
        body: its MuJoCo body (the object frame), or None for a non-solid object.
        kind: ``fixed``, ``free``, ``articulated`` or ``visual``.
        joints: the object's joint name -> MuJoCo joint name (articulated objects).
        mass: the free body's mass [kg] (0 otherwise).
    """

    instance: str
    body: str | None
    kind: str
    joints: dict[str, str] = field(default_factory=dict)
    mass: float = 0.0


def _pose(body_or_frame: Any, T: np.ndarray) -> None:
    body_or_frame.pos = [float(v) for v in T[:3, 3]]
    body_or_frame.quat = quat_wxyz(T[:3, :3])


def _rgba(entry: InstanceEntry) -> list[float]:
    return [*(float(c) for c in entry.knowledge.appearance.color), 1.0]


def _add_mesh(spec: Any, name: str, vertices: np.ndarray, faces: np.ndarray) -> str:
    mesh = spec.add_mesh(name=name)
    mesh.uservert = [float(v) for v in np.asarray(vertices, dtype=float).reshape(-1)]
    mesh.userface = [int(v) for v in np.asarray(faces, dtype=int).reshape(-1)]
    return name


def _primitive(body: Any, shape: BoxShape | CylinderShape | SphereShape, **kw: Any) -> None:
    mujoco = import_mujoco()
    geom = body.add_geom(**kw)
    _pose(geom, shape.origin.matrix())
    if isinstance(shape, BoxShape):
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [s / 2.0 for s in shape.size]
    elif isinstance(shape, CylinderShape):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [shape.radius, shape.length / 2.0, 0.0]
    else:
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [shape.radius, 0.0, 0.0]


#: Convex parts already computed in this process: mesh digest -> parts.
_PARTS: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}


def convex_parts(mesh: Any, fixed: bool) -> list[tuple[np.ndarray, np.ndarray]]:
    """(vertices (V, 3), faces (F, 3)) of the convex pieces MuJoCo collides with.

    A convex enough mesh (or any mesh of a movable object, whose hull is what a
    hand feels of it) is one piece; a non-convex fixed one is split by V-HACD.
    """
    import trimesh

    hull = mesh.convex_hull
    if not fixed or not mesh.is_volume or mesh.volume >= CONVEX_FILL * hull.volume:
        return [(np.asarray(mesh.vertices), np.asarray(mesh.faces))]
    key = hashlib.sha1(
        np.ascontiguousarray(mesh.vertices).tobytes() + np.ascontiguousarray(mesh.faces).tobytes()
    ).hexdigest()
    if key in _PARTS:
        return _PARTS[key]
    parts = trimesh.decomposition.convex_decomposition(mesh, maxConvexHulls=MAX_PARTS)
    if isinstance(parts, dict):
        parts = [parts]
    out = []
    for p in parts:
        v = np.asarray(p["vertices"], dtype=float)
        if len(v) >= 4 and np.linalg.matrix_rank(v - v.mean(axis=0), tol=1e-6) == 3:
            out.append((v, np.asarray(p["faces"])))  # flat slivers have no hull
    _PARTS[key] = out
    return out


def _mesh_geoms(
    spec: Any, body: Any, name: str, mesh: Any, fixed: bool, drawn: bool = True, **kw: Any
) -> None:
    """The mesh's convex parts as geoms, and its exact mesh for pictures if ``drawn``."""
    mujoco = import_mujoco()
    parts = convex_parts(mesh, fixed)
    for i, (v, f) in enumerate(parts):
        geom = body.add_geom(**kw)
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = _add_mesh(spec, f"{name}/collision{i}", v, f)
        if len(parts) > 1:
            geom.group = COLLISION_GROUP
    if drawn and len(parts) > 1:  # the exact mesh for pictures
        geom = body.add_geom(
            contype=0, conaffinity=0, group=VISUAL_GROUP, rgba=kw["rgba"], material=kw["material"]
        )
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = _add_mesh(spec, f"{name}/visual", mesh.vertices, mesh.faces)


def object_mass(kb: KnowledgeBase, name: str) -> tuple[float, np.ndarray, np.ndarray]:
    """An object's mass [kg], centre of mass (3,) and inertia (3, 3) about it, object frame.

    ``mass`` from the knowledge, else its volume times the default density; the
    inertia is the shape's at a uniform density giving that mass.
    """
    entry = kb.instance(name)
    mesh = kb.geometry(name).mesh
    volume = float(mesh.volume) if mesh.is_volume else float(mesh.convex_hull.volume)
    solid = mesh if mesh.is_volume else mesh.convex_hull
    mass = entry.knowledge.mass if entry.knowledge.mass is not None else DEFAULT_DENSITY * volume
    inertia = np.asarray(solid.moment_inertia) * (mass / max(volume, 1e-12))
    return float(mass), np.asarray(solid.center_mass), inertia


def _urdf_object(spec: Any, kb: KnowledgeBase, entry: InstanceEntry, workdir: Path) -> SceneBody:
    mujoco = import_mujoco()
    shape = entry.knowledge.shape
    assert isinstance(shape, UrdfShape)
    path = shape_file(entry.knowledge, entry.path, kb.root, allow_outside=kb.allow_outside)
    xml, _ = urdf_for_mujoco(path, lambda uri: path.parent / uri, workdir)
    child = mujoco.MjSpec.from_string(xml)
    friction = entry.knowledge.friction or DEFAULT_FRICTION
    rgba = add_material(child, entry.name, _rgba(entry))
    for geom in child.geoms:
        geom.rgba = rgba
        geom.material = f"mat/{entry.name}"
        geom.friction = [friction, 0.005, 0.0001]
        if not (geom.contype or geom.conaffinity):
            geom.group = VISUAL_GROUP
        else:
            geom.group = COLLISION_GROUP
    root = child.worldbody.first_body()
    if entry.mobility == "movable":
        root.add_freejoint()
    frame = spec.worldbody.add_frame()
    _pose(frame, entry.T_world_object)
    prefix = f"{entry.name}/"
    joints = {j.name: prefix + j.name for j in child.joints if j.name}
    body = prefix + root.name
    spec.attach(child, prefix=prefix, frame=frame)
    return SceneBody(entry.name, body, "articulated", joints)


def add_scene(spec: Any, kb: KnowledgeBase, workdir: Path) -> dict[str, SceneBody]:
    """Add the floor and every instance of ``kb`` at its pose; instance -> what was added."""
    mujoco = import_mujoco()
    floor = spec.worldbody.add_geom(name="floor", rgba=[0.55, 0.55, 0.58, 1.0])
    floor.type = mujoco.mjtGeom.mjGEOM_PLANE
    floor.size = [20.0, 20.0, 0.1]
    floor.friction = [FLOOR_FRICTION, 0.005, 0.0001]
    # The light of kbtool's own renderer: ambient 0.35 and a directional 0.85 from above
    # the robot's front-left (its --light-dir), in linear RGB; the camera encodes gamma.
    light = spec.worldbody.add_light(pos=[0.0, 0.0, 3.0], dir=[0.4, -0.3, -1.0])
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    light.castshadow = False
    light.diffuse = [0.85, 0.85, 0.85]
    light.ambient = [0.35, 0.35, 0.35]
    light.specular = [0.05, 0.05, 0.05]
    spec.visual.headlight.ambient = [0.0, 0.0, 0.0]
    spec.visual.headlight.diffuse = [0.0, 0.0, 0.0]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    out: dict[str, SceneBody] = {}
    for name, entry in kb.instances.items():
        shape = entry.knowledge.shape
        if isinstance(shape, UrdfShape):
            out[name] = _urdf_object(spec, kb, entry, workdir)
            continue
        lo, hi = kb.geometry(name).bounds()
        image = entry.texture
        rgba = add_material(
            spec, name, _rgba(entry), float(np.max(hi - lo)), len(spec.textures), image
        )
        friction = entry.knowledge.friction or DEFAULT_FRICTION
        solid = entry.knowledge.solid
        movable = entry.mobility == "movable" and solid
        body = spec.worldbody.add_body(name=f"obj/{name}")
        _pose(body, entry.T_world_object)
        kw: dict[str, Any] = {
            "rgba": rgba,
            "material": f"mat/{name}",
            "friction": [friction, 0.005, 0.0001],
        }
        if not solid:
            kw.update(contype=0, conaffinity=0, group=VISUAL_GROUP)
        if image is not None:  # the image on a visual copy of the mesh; the rest is not drawn
            size = (
                entry.knowledge.appearance.texture_size[0],
                entry.knowledge.appearance.texture_size[1],
            )
            add_textured_mesh(spec, body, name, kb.geometry(name).mesh, size, VISUAL_GROUP)
            kw["group"] = COLLISION_GROUP
        mass = 0.0
        if movable:
            body.add_freejoint()
            mass, com, inertia = object_mass(kb, name)
            body.mass = mass
            body.ipos = [float(v) for v in com]
            body.fullinertia = [
                *(float(inertia[i, i]) for i in range(3)),
                float(inertia[0, 1]),
                float(inertia[0, 2]),
                float(inertia[1, 2]),
            ]
            body.explicitinertial = True
        if isinstance(shape, BoxShape | CylinderShape | SphereShape):
            hollow = isinstance(shape, CylinderShape) and shape.wall is not None
            if hollow and image is None:  # an open vessel: drawn open, felt as its hull
                geom = body.add_geom(
                    contype=0, conaffinity=0, group=VISUAL_GROUP, rgba=rgba, material=kw["material"]
                )
                geom.type = mujoco.mjtGeom.mjGEOM_MESH
                mesh = kb.geometry(name).mesh
                geom.meshname = _add_mesh(spec, f"obj/{name}/visual", mesh.vertices, mesh.faces)
                kw["group"] = COLLISION_GROUP
            _primitive(body, shape, **kw)
        else:
            mesh = kb.geometry(name).mesh
            _mesh_geoms(spec, body, f"obj/{name}", mesh, not movable, image is None, **kw)
        kind = "free" if movable else ("fixed" if solid else "visual")
        out[name] = SceneBody(name, body.name if solid else None, kind, mass=mass)
    return out


def initial_joints(kb: KnowledgeBase, scene: Mapping[str, SceneBody]) -> dict[str, float]:
    """MuJoCo joint name -> value of every articulated object's configuration [rad] or [m]."""
    out: dict[str, float] = {}
    for name, body in scene.items():
        shape = kb.instance(name).knowledge.shape
        if isinstance(shape, UrdfShape):
            given = {**shape.configuration, **(kb.instance(name).instance.configuration or {})}
            for joint, value in given.items():
                if joint in body.joints:
                    out[body.joints[joint]] = float(value)
    return out
