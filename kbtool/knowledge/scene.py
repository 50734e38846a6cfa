"""World poses of object instances: resolving the chain of parent frames.

An instance's pose is written in the world frame or in another instance's
frame (or one of its links).  A movable instance's pose from the world state,
which is always in the world frame, replaces the written one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from kbtool.knowledge.schema.environment import Environment


def find_parent_cycles(env: Environment) -> list[list[str]]:
    """Cycles in the parent chain, each as the list of instance names around it."""
    parent = {i.name: i.parent.instance for i in env.instances if i.parent is not None}
    cycles: list[list[str]] = []
    done: set[str] = set()
    for start in parent:
        path: list[str] = []
        cur: str | None = start
        while cur is not None and cur not in done and cur not in path:
            path.append(cur)
            cur = parent.get(cur)
        if cur is not None and cur in path:
            cyc = path[path.index(cur) :]
            if not any(set(cyc) == set(c) for c in cycles):
                cycles.append(cyc)
        done.update(path)
    return cycles


def world_poses(
    env: Environment,
    link_poses: Callable[[str], Mapping[str, np.ndarray] | None],
    overrides: Mapping[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """The world pose of every instance whose parent chain resolves.

    Args:
        env: the environment.
        link_poses: instance name -> its links' poses ``T_object_link`` (None if unknown).
        overrides: instance name -> (4, 4) world pose from the world state.

    Returns:
        instance name -> (4, 4) float64 ``T_world_object``.  Instances in a cycle,
        or whose parent or parent link is unknown, are left out.
    """
    by_name = {i.name: i for i in env.instances}
    overrides = overrides or {}
    out: dict[str, np.ndarray] = {}
    visiting: set[str] = set()

    def resolve(name: str) -> np.ndarray | None:
        if name in out:
            return out[name]
        if name in overrides:
            out[name] = np.asarray(overrides[name], dtype=np.float64)
            return out[name]
        inst = by_name.get(name)
        if inst is None or name in visiting:
            return None
        visiting.add(name)
        T = inst.pose.matrix()
        if inst.parent is not None:
            T_parent = resolve(inst.parent.instance)
            if T_parent is None:
                visiting.discard(name)
                return None
            if inst.parent.link is not None:
                links = link_poses(inst.parent.instance)
                if links is None or inst.parent.link not in links:
                    visiting.discard(name)
                    return None
                T_parent = T_parent @ links[inst.parent.link]
            T = T_parent @ T
        visiting.discard(name)
        out[name] = T
        return T

    for inst in env.instances:
        resolve(inst.name)
    return out
