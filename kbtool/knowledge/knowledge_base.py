"""The loaded knowledge base: an environment, its objects, their geometry and world poses.

:func:`load_knowledge` validates first and refuses invalid knowledge, then
returns a frozen :class:`KnowledgeBase`: every instance's geometry is built
(by the pure builder :func:`~kbtool.knowledge.object_geometry.build_object_geometry`),
poses are read-only arrays, and no validation context is kept.  A changed pose
is a new value: :meth:`KnowledgeBase.with_pose` (or :meth:`with_poses` with a
:class:`~kbtool.knowledge.world_poses.WorldPoses`) returns a new knowledge base.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kbtool.errors import KnowledgeError, UsageError
from kbtool.io.frozen import FrozenDict
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.histogram_io import object_histograms
from kbtool.knowledge.names import lookup_named
from kbtool.knowledge.object_geometry import build_object_geometry
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.scene import world_poses
from kbtool.knowledge.schema import Environment, Instance, ObjectKnowledge, WorldState
from kbtool.knowledge.schema.base import SupportSurface
from kbtool.knowledge.shapes import ObjectGeometry
from kbtool.knowledge.spot_names import split_stepped
from kbtool.knowledge.texture_io import object_texture
from kbtool.knowledge.validate import run_checks
from kbtool.knowledge.world_poses import WorldPoses, frozen_pose
from kbtool.knowledge.world_state import read_world_state

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class InstanceEntry:
    """One placed object with its knowledge and world pose (immutable).

    Attributes:
        name: instance name.
        instance: the environment's entry.
        knowledge: the object's knowledge.
        path: the object file.
        mobility: movable or fixed (the instance's override, else the object's).
        T_world_object: (4, 4) read-only pose in the world [m].
        from_world_state: whether the pose came from the world state.
        histograms: colour condition name -> (B,) read-only normalised histogram,
            read at load time.
        texture: the object's texture image, (H, W, 3) read-only BGR uint8, read
            at load time (None: none).
    """

    name: str
    instance: Instance
    knowledge: ObjectKnowledge
    path: Path
    mobility: str
    T_world_object: np.ndarray
    from_world_state: bool = False
    histograms: Mapping[str, np.ndarray] = dataclasses.field(default_factory=FrozenDict)
    texture: np.ndarray | None = dataclasses.field(default=None, repr=False)

    def histogram(self, condition: str) -> np.ndarray:
        """The (B,) normalised histogram of one colour condition.

        Raises:
            LookupKbError: the object has no such condition.
        """
        return lookup_named(
            self.histograms,
            condition,
            f"'{self.knowledge.name}' has no colour condition '{condition}'",
            path=self.path,
            key="visual.color.conditions",
        )


@dataclass(frozen=True, eq=False)
class KnowledgeBase:
    """A validated environment and everything it places; immutable.

    Compared and hashed by identity (its arrays have no single truth value).

    Attributes:
        root: the knowledge root.
        path: the environment file.
        environment: its model.
        instances: instance name -> entry, in file order (read-only mapping).
        world_state: the world state read at load time (None if none was written yet).
        world_state_path: where the world state lives.
        geometries: instance name -> geometry at the instance's configuration.
        allow_outside: whether files outside the root were accepted.
        limits: the caps the files were read with.
    """

    root: Path
    path: Path
    environment: Environment
    instances: Mapping[str, InstanceEntry]
    world_state: WorldState | None
    world_state_path: Path | None
    geometries: Mapping[str, ObjectGeometry] = dataclasses.field(repr=False)
    allow_outside: bool = False
    limits: Limits = DEFAULT_LIMITS

    def instance(self, name: str) -> InstanceEntry:
        """The instance called ``name``.

        Raises:
            LookupKbError: no such instance; the hint suggests the closest name.
        """
        return lookup_named(
            self.instances,
            name,
            f"no instance '{name}' in environment '{self.environment.name}'",
            path=self.path,
            key="instances",
        )

    @property
    def write_root(self) -> Path | None:
        """The folder kbtool's lock files for this knowledge must stay in.

        The root, or None when files outside it were accepted (``allow_outside``):
        then each lock stays in its own file's folder.
        """
        return None if self.allow_outside else self.root

    @property
    def poses(self) -> WorldPoses:
        """Every instance's world pose, as one immutable value."""
        return WorldPoses({n: e.T_world_object for n, e in self.instances.items()})

    def with_pose(self, name: str, T_world_object: np.ndarray) -> KnowledgeBase:
        """A new knowledge base with instance ``name`` at ``T_world_object`` (4, 4) [m].

        Raises:
            LookupKbError: no such instance.
            UsageError: the pose is not a finite (4, 4) transform.
        """
        return self.with_poses({name: T_world_object})

    def with_poses(self, poses: Mapping[str, np.ndarray]) -> KnowledgeBase:
        """A new knowledge base with the instances named in ``poses`` moved there."""
        entries = dict(self.instances)
        for name, T in poses.items():
            entry = self.instance(name)
            entries[name] = dataclasses.replace(entry, T_world_object=frozen_pose(T, name))
        return dataclasses.replace(self, instances=FrozenDict(entries))

    def with_configuration(self, name: str, configuration: Mapping[str, float]) -> KnowledgeBase:
        """A new knowledge base with instance ``name``'s joints at ``configuration`` [rad or m].

        The joints named are set over the instance's own configuration and its
        geometry is rebuilt there (what :meth:`geometry` then returns by default).

        Raises:
            LookupKbError: no such instance.
            KbError: the geometry at that configuration cannot be built.
        """
        entry = self.instance(name)
        cfg = {**entry.instance.configuration, **configuration}
        inst = entry.instance.model_copy(update={"configuration": cfg})
        geom = self.geometry(name, dict(configuration))
        entries = dict(self.instances)
        entries[name] = dataclasses.replace(entry, instance=inst)
        geoms = dict(self.geometries)
        geoms[name] = geom
        return dataclasses.replace(
            self, instances=FrozenDict(entries), geometries=FrozenDict(geoms)
        )

    def geometry(self, name: str, configuration: dict[str, float] | None = None) -> ObjectGeometry:
        """The geometry of an instance in its object frame, at a joint configuration.

        Raises:
            LookupKbError: no such instance.
            KbError: the geometry at another configuration cannot be built.
        """
        entry = self.instance(name)
        if not configuration:
            return self.geometries[name]
        cfg = dict(entry.instance.configuration)
        cfg.update(configuration)
        return build_object_geometry(
            entry.knowledge,
            entry.path,
            self.root,
            allow_outside=self.allow_outside,
            limits=self.limits,
            configuration=cfg,
        )

    def spot(self, name: str) -> tuple[float, float, float]:
        """A spot's floor pose ``(x [m], y [m], yaw [rad])`` in the world.

        ``name`` is an environment spot, or ``instance/spot`` for an object's own;
        ``spot+D`` is that spot stepped ``D`` [m] forward along its heading (a
        robot whose body allows it standing nearer, see
        :func:`kbtool.knowledge.spot_names.stepped_in`).
        """
        if "+" in name:
            base, d = split_stepped(name)
            x, y, yaw = self.spot(base)
            return x + d * float(np.cos(yaw)), y + d * float(np.sin(yaw)), yaw
        if "/" in name:
            inst_name, spot_name = name.split("/", 1)
            entry = self.instance(inst_name)
            s = lookup_named(
                {s.name: s for s in entry.knowledge.spots},
                spot_name,
                f"'{inst_name}' has no spot '{spot_name}'",
                path=entry.path,
                key="spots",
            )
            T = entry.T_world_object
            xy = T[:2, :2] @ np.asarray(s.xy) + T[:2, 3]
            yaw = s.yaw + float(np.arctan2(T[1, 0], T[0, 0]))
            return float(xy[0]), float(xy[1]), float(np.arctan2(np.sin(yaw), np.cos(yaw)))
        spots = {s.name: s for s in self.environment.spots}
        s = lookup_named(
            spots,
            name,
            f"no spot '{name}'",
            path=self.path,
            key="spots",
            known=list(spots)
            + [f"{i}/{s.name}" for i, e in self.instances.items() for s in e.knowledge.spots],
        )
        return float(s.xy[0]), float(s.xy[1]), float(s.yaw)

    def support(self, ref: str) -> tuple[np.ndarray, np.ndarray]:
        """A support surface ``instance/surface``: its (4, 4) world pose and (2,) size [m]."""
        inst_name, _, surface = ref.partition("/")
        entry = self.instance(inst_name)
        surfaces: dict[str, SupportSurface] = {s.name: s for s in entry.knowledge.supports}
        surfaces.update({s.name: s for s in entry.instance.supports})
        s = lookup_named(
            surfaces, surface, f"'{inst_name}' has no support surface '{surface}'", path=entry.path
        )
        T_link = self.geometry(inst_name).link_poses[s.link]
        return entry.T_world_object @ T_link @ s.pose.matrix(), np.asarray(s.size, dtype=float)


def load_knowledge(
    path: Path | str, *, allow_outside: bool = False, limits: Limits = DEFAULT_LIMITS
) -> KnowledgeBase:
    """Validate and load a knowledge base.

    Args:
        path: a knowledge folder holding exactly one environment, or an environment file.
        allow_outside: accept files outside the knowledge root.
        limits: size caps.

    Returns:
        The frozen knowledge base, geometry built, poses read-only.

    Raises:
        UsageError: no environment, or several, under ``path``.
        KnowledgeError: the knowledge has errors; ``diagnostics`` lists them all.
    """
    path = Path(path)
    log.info("validating and loading the knowledge under %s", path)
    ctx = run_checks(path, allow_outside=allow_outside, limits=limits)
    envs = [(p, m) for p, m in ctx.models.items() if isinstance(m, Environment)]
    if ctx.report.errors:
        first = ctx.report.sorted()[0] if ctx.report.sorted() else None
        errs = ctx.report.errors
        raise KnowledgeError(
            f"the knowledge has {len(errs)} error{'s' * (len(errs) != 1)}: {errs[0].format()}",
            diagnostics=ctx.report.diagnostics,
            path=first.path if first else path,
            hint="run kbtool validate for the full list",
        )
    if len(envs) != 1:
        raise UsageError(
            f"found {len(envs)} environments under '{path}', need exactly one",
            path=path,
            hint="point at one environment file or its folder",
        )
    env_path, env = envs[0]
    assert isinstance(env, Environment)
    root = ctx.root
    ws_path = resolve_reference(env.world_state, env_path, root, allow_outside=allow_outside)
    objects: dict[str, ObjectKnowledge] = {}
    for inst in env.instances:
        model = ctx.models[
            resolve_reference(inst.object, env_path, root, allow_outside=allow_outside)
        ]
        assert isinstance(model, ObjectKnowledge)
        objects[inst.object] = model
    # validation already built each object at its default configuration: reuse it
    built = {p: g for (kind, p), g in ctx.cache.items() if kind == "geometry" and g is not None}
    del ctx
    return knowledge_from_models(
        env,
        objects,
        root=root,
        path=env_path,
        world_state=read_world_state(ws_path),
        allow_outside=allow_outside,
        limits=limits,
        _built=built,
    )


def knowledge_from_models(
    environment: Environment,
    objects: Mapping[str, ObjectKnowledge],
    *,
    root: Path | str,
    path: Path | str | None = None,
    world_state: WorldState | None = None,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    _built: Mapping[Path, ObjectGeometry] | None = None,
) -> KnowledgeBase:
    """A knowledge base from models held in memory (built or changed in code).

    The models are already valid as models (pydantic checked them); the
    cross-file checks of ``kbtool validate`` are not run here.  Mesh, URDF,
    histogram and texture files they name are read now, inside ``root``.

    Args:
        environment: the environment.
        objects: each instance's ``object`` reference, as written -> its knowledge.
        root: the knowledge root (file references resolve inside it).
        path: where the environment file is (default: ``root/environment.yaml``);
            references are relative to it.
        world_state: poses overriding the environment's (None: none).
        allow_outside: accept files outside ``root``.
        limits: size caps.

    Returns:
        The frozen knowledge base.

    Raises:
        UsageError: an instance's object is missing from ``objects``.
        KbError: a file the models name is missing, escapes ``root`` or is unreadable.
    """
    root = Path(root).resolve()
    env_path = Path(path).resolve() if path is not None else root / "environment.yaml"
    ws_path = resolve_reference(
        environment.world_state, env_path, root, allow_outside=allow_outside
    )
    located: dict[str, tuple[Path, ObjectKnowledge]] = {}
    for inst in environment.instances:
        if inst.object not in objects:
            raise UsageError(
                f"instance '{inst.name}' places '{inst.object}', which is not among the objects",
                path=env_path,
                key="instances",
                hint=f"pass objects={{'{inst.object}': ObjectKnowledge(...)}}",
            )
        opath = resolve_reference(inst.object, env_path, root, allow_outside=allow_outside)
        located[inst.name] = (opath, objects[inst.object])
    built = _built or {}
    geoms: dict[str, ObjectGeometry] = {}
    for inst in environment.instances:
        opath, model = located[inst.name]
        if not inst.configuration and opath in built:
            geoms[inst.name] = built[opath]
            continue
        geoms[inst.name] = build_object_geometry(
            model,
            opath,
            root,
            allow_outside=allow_outside,
            limits=limits,
            configuration=dict(inst.configuration) or None,
        )
    overrides = {}
    if world_state is not None:
        overrides = {n: s.pose.matrix() for n, s in world_state.instances.items()}
    poses = world_poses(
        environment, lambda n: geoms[n].link_poses if n in geoms else None, overrides
    )
    appearance: dict[Path, tuple[FrozenDict, np.ndarray | None]] = {}
    for opath, model in located.values():
        if opath not in appearance:
            appearance[opath] = (
                object_histograms(model, opath, root, allow_outside=allow_outside, limits=limits),
                object_texture(model, opath, root, allow_outside=allow_outside, limits=limits),
            )
    entries = {}
    for inst in environment.instances:
        opath, model = located[inst.name]
        entries[inst.name] = InstanceEntry(
            name=inst.name,
            instance=inst,
            knowledge=model,
            path=opath,
            mobility=inst.mobility or model.mobility,
            T_world_object=frozen_pose(poses[inst.name], inst.name),
            from_world_state=inst.name in overrides,
            histograms=appearance[opath][0],
            texture=appearance[opath][1],
        )
    return KnowledgeBase(
        root=root,
        path=env_path,
        environment=environment,
        instances=FrozenDict(entries),
        world_state=world_state,
        world_state_path=ws_path,
        geometries=FrozenDict(geoms),
        allow_outside=allow_outside,
        limits=limits,
    )
