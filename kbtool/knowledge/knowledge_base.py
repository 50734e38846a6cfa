"""The loaded knowledge base: an environment, its objects and their world poses.

:func:`load_knowledge` validates first and refuses invalid knowledge, so every
consumer (recognition, planning, rendering) works on checked data.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kbtool.errors import KnowledgeError, UsageError
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.checks.common import lookup_named
from kbtool.knowledge.checks.objects import object_geometry
from kbtool.knowledge.context import Context
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.scene import world_poses
from kbtool.knowledge.schema import Environment, Instance, ObjectKnowledge, WorldState
from kbtool.knowledge.schema.base import SupportSurface
from kbtool.knowledge.shapes import ObjectGeometry
from kbtool.knowledge.validate import run_checks
from kbtool.knowledge.world_state import read_world_state


@dataclass
class InstanceEntry:
    """One placed object with its knowledge and current world pose.

    Attributes:
        name: instance name.
        instance: the environment's entry.
        knowledge: the object's knowledge.
        path: the object file.
        mobility: movable or fixed (the instance's override, else the object's).
        T_world_object: (4, 4) current pose in the world [m].
        from_world_state: whether the pose came from the world state.
    """

    name: str
    instance: Instance
    knowledge: ObjectKnowledge
    path: Path
    mobility: str
    T_world_object: np.ndarray
    from_world_state: bool = False


@dataclass
class KnowledgeBase:
    """A validated environment and everything it places.

    Attributes:
        root: the knowledge root.
        path: the environment file.
        environment: its model.
        instances: instance name -> entry, in file order.
        world_state: the current world state (None if none was written yet).
        world_state_path: where the world state lives.
    """

    root: Path
    path: Path
    environment: Environment
    instances: dict[str, InstanceEntry] = field(default_factory=dict)
    world_state: WorldState | None = None
    world_state_path: Path | None = None
    _ctx: Context | None = None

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

    def geometry(self, name: str, configuration: dict[str, float] | None = None) -> ObjectGeometry:
        """The geometry of an instance in its object frame, at a joint configuration."""
        entry = self.instance(name)
        assert self._ctx is not None
        doc = self._ctx.docs[entry.path]
        assert isinstance(doc, SourceDoc)
        cfg = dict(entry.instance.configuration)
        cfg.update(configuration or {})
        geom = object_geometry(self._ctx, doc, entry.knowledge, cfg or None)
        if geom is None:
            raise KnowledgeError(f"geometry of '{name}' cannot be built", path=entry.path)
        return geom

    def spot(self, name: str) -> tuple[float, float, float]:
        """A spot's floor pose ``(x [m], y [m], yaw [rad])`` in the world.

        ``name`` is an environment spot, or ``instance/spot`` for an object's own.
        """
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
    path: Path, *, allow_outside: bool = False, limits: Limits = DEFAULT_LIMITS
) -> KnowledgeBase:
    """Validate and load a knowledge base.

    Args:
        path: a knowledge folder holding exactly one environment, or an environment file.
        allow_outside: accept files outside the knowledge root.
        limits: size caps.

    Raises:
        UsageError: no environment, or several, under ``path``.
        KnowledgeError: the knowledge has errors; ``diagnostics`` lists them all.
    """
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

    ws_path = resolve_reference(env.world_state, env_path, ctx.root, allow_outside=allow_outside)
    state = read_world_state(ws_path)
    kb = KnowledgeBase(
        root=ctx.root,
        path=env_path,
        environment=env,
        world_state=state,
        world_state_path=ws_path,
        _ctx=ctx,
    )
    objects: dict[str, tuple[Path, ObjectKnowledge]] = {}
    for inst in env.instances:
        opath = resolve_reference(inst.object, env_path, ctx.root, allow_outside=allow_outside)
        model = ctx.models[opath]
        assert isinstance(model, ObjectKnowledge)
        objects[inst.name] = (opath, model)
    overrides = {}
    if state is not None:
        overrides = {n: s.pose.matrix() for n, s in state.instances.items()}
    geoms = {n: ctx.cache.get(("geometry", p)) for n, (p, _) in objects.items()}
    poses = world_poses(
        env, lambda n: g.link_poses if (g := geoms.get(n)) is not None else None, overrides
    )
    for inst in env.instances:
        opath, model = objects[inst.name]
        kb.instances[inst.name] = InstanceEntry(
            name=inst.name,
            instance=inst,
            knowledge=model,
            path=opath,
            mobility=inst.mobility or model.mobility,
            T_world_object=poses[inst.name],
            from_world_state=inst.name in overrides,
        )
    return kb
