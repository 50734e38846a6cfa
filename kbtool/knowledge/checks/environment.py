"""Checks of an environment: instances, references, the parent chain, spots and the world state."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.checks.common import check_known, check_unique_names
from kbtool.knowledge.checks.footprint import footprint_contains, footprint_of
from kbtool.knowledge.checks.objects import check_object, link_names
from kbtool.knowledge.checks.units import check_units, size_problem
from kbtool.knowledge.context import Context
from kbtool.knowledge.scene import find_parent_cycles, world_poses
from kbtool.knowledge.schema.environment import Environment
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.state import WorldState
from kbtool.knowledge.shapes import ObjectGeometry


def check_environment(ctx: Context, doc: SourceDoc, env: Environment) -> None:
    """Check an environment and every object file it places."""
    check_unique_names(ctx, doc, ("spots",), env.spots, "spot")
    check_unique_names(ctx, doc, ("instances",), env.instances, "instance")
    check_units(ctx, doc, env)
    objects: dict[str, ObjectKnowledge] = {}
    geoms: dict[str, ObjectGeometry] = {}
    links: dict[str, set[str] | None] = {}
    for i, inst in enumerate(env.instances):
        path = ctx.reference(doc, ("instances", i, "object"), inst.object, "object file")
        if path is None:
            continue
        odoc, obj = ctx.model(path, expect="object")
        if obj is None or odoc is None:
            continue
        assert isinstance(obj, ObjectKnowledge)
        objects[inst.name] = obj
        geom = check_object(ctx, odoc, obj)
        if geom is not None:
            geoms[inst.name] = geom
        links[inst.name] = link_names(ctx, odoc, obj)
        if inst.configuration:
            if links[inst.name] is not None and obj.shape.type != "urdf":
                ctx.add(
                    "unknown-joint",
                    doc,
                    ("instances", i, "configuration"),
                    f"'{obj.name}' has no joints to configure",
                    "remove 'configuration'",
                )
    names = {i.name for i in env.instances}
    for i, inst in enumerate(env.instances):
        _check_parent(ctx, doc, i, inst, names, links)
        _check_rests_on(ctx, doc, i, inst, objects, env)
    for cycle in find_parent_cycles(env):
        first = min(cycle, key=lambda n: [x.name for x in env.instances].index(n))
        idx = [x.name for x in env.instances].index(first)
        ctx.add(
            "parent-cycle",
            doc,
            ("instances", idx, "parent", "instance"),
            f"the parent chain is a cycle: {' -> '.join(cycle + [cycle[0]])}",
            "one instance of the cycle must be placed in the world frame",
        )
    overrides = _check_world_state(ctx, doc, env, objects)
    poses = world_poses(env, lambda n: geoms[n].link_poses if n in geoms else None, overrides)
    _check_spots(ctx, doc, env, objects, geoms, poses)


def _check_parent(
    ctx: Context,
    doc: SourceDoc,
    i: int,
    inst: Any,
    names: set[str],
    links: dict[str, set[str] | None],
) -> None:
    if inst.parent is None:
        return
    loc = ("instances", i, "parent")
    if not check_known(
        ctx,
        doc,
        loc + ("instance",),
        inst.parent.instance,
        names - {inst.name},
        "parent instance",
        "unknown-instance",
    ):
        return
    plinks = links.get(inst.parent.instance)
    if inst.parent.link is not None and plinks is not None:
        check_known(ctx, doc, loc + ("link",), inst.parent.link, plinks, "link", "unknown-link")


def _check_rests_on(
    ctx: Context,
    doc: SourceDoc,
    i: int,
    inst: Any,
    objects: dict[str, ObjectKnowledge],
    env: Environment,
) -> None:
    if inst.rests_on is None:
        return
    target, surface = inst.rests_on.split("/", 1)
    loc = ("instances", i, "rests_on")
    by_name = {x.name: x for x in env.instances}
    if not check_known(
        ctx, doc, loc, target, set(by_name) - {inst.name}, "instance", "unknown-instance"
    ):
        return
    if target not in objects:
        return
    surfaces = {s.name for s in objects[target].supports} | {
        s.name for s in by_name[target].supports
    }
    check_known(
        ctx, doc, loc, surface, surfaces, f"support surface of '{target}'", "unknown-support"
    )


def _check_world_state(
    ctx: Context, doc: SourceDoc, env: Environment, objects: dict[str, ObjectKnowledge]
) -> dict[str, np.ndarray]:
    path = ctx.reference(doc, ("world_state",), env.world_state, "world state", must_exist=False)
    if path is None or not path.is_file():
        return {}
    sdoc, state = ctx.model(path, expect="world_state")
    if state is None or sdoc is None:
        return {}
    assert isinstance(state, WorldState)
    if state.environment != env.name:
        ctx.add(
            "world-state",
            sdoc,
            ("environment",),
            f"world state belongs to '{state.environment}', not '{env.name}'",
            "delete the file to start from the environment's nominal poses",
        )
    out = {}
    mobility = {
        i.name: i.mobility or objects[i.name].mobility for i in env.instances if i.name in objects
    }
    for name, st in state.instances.items():
        if not check_known(
            ctx, sdoc, ("instances", name), name, objects, "instance", "unknown-instance"
        ):
            continue
        if mobility.get(name) == "fixed":
            ctx.add(
                "world-state-fixed",
                sdoc,
                ("instances", name),
                f"the world state moves '{name}', which is fixed",
                "only movable instances have a world-state pose; remove this entry",
                at_key=True,
            )
            continue
        out[name] = st.pose.matrix()
    return out


def _check_spots(
    ctx: Context,
    doc: SourceDoc,
    env: Environment,
    objects: dict[str, ObjectKnowledge],
    geoms: dict[str, ObjectGeometry],
    poses: dict[str, np.ndarray],
) -> None:
    names, hulls, boxes = [], [], []
    for name, geom in geoms.items():
        if name in poses:
            v = geom.mesh.vertices @ poses[name][:3, :3].T + poses[name][:3, 3]
            names.append(name)
            hulls.append(footprint_of(v))
            boxes.append(np.concatenate([v[:, :2].min(axis=0), v[:, :2].max(axis=0)]))
    box_arr = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    spots: list[tuple[SourceDoc | Path, tuple[Any, ...], str, np.ndarray, str | None]] = []
    for i, s in enumerate(env.spots):
        spots.append((doc, ("spots", i, "xy"), s.name, np.asarray(s.xy), None))
    for inst_name, obj in objects.items():
        if inst_name not in poses:
            continue
        T = poses[inst_name]
        for s in obj.spots:
            xy = (T @ np.array([s.xy[0], s.xy[1], 0.0, 1.0]))[:2]
            idx = [x.name for x in env.instances].index(inst_name)
            spots.append((doc, ("instances", idx, "name"), f"{inst_name}.{s.name}", xy, inst_name))
    for where, loc, name, xy, owner in spots:
        # Only the footprints whose bounding box holds the spot need the exact test.
        near = np.flatnonzero(
            np.all(box_arr[:, :2] <= xy, axis=1) & np.all(xy <= box_arr[:, 2:], axis=1)
        )
        for k in near:
            inst_name, hull = names[k], hulls[k]
            if inst_name == owner:
                continue
            depth = footprint_contains(hull, xy)
            if depth > ctx.tol.spot_footprint_margin:
                assert isinstance(where, SourceDoc)
                scale = size_problem(objects[inst_name], geoms[inst_name])
                ctx.add(
                    "spot-in-footprint",
                    where,
                    loc,
                    f"spot '{name}' at ({xy[0]:.3f}, {xy[1]:.3f}) is {depth:.3f} m inside "
                    f"the footprint of '{inst_name}'",
                    "the robot cannot stand there; move the spot in front of the object"
                    if scale is None
                    else f"first fix the scale of '{inst_name}': {scale[0]} ({scale[1]})",
                )
