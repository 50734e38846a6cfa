"""The world a plan was made in: every instance's pose and joints, and where each pose came from.

A plan is only meaningful with the poses it was planned against: after
recognition (``plan --with-vision``) or earlier scenario steps they differ from
the knowledge files.  :class:`PlanWorld` records them; ``plan.json`` stores it
(key ``world``) so the viewer, the snapshots and scenario pictures draw the
plan's world, not the one on disk.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kbtool.io.frozen import FrozenDict
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.world_poses import WorldPoses

#: Where an instance's pose came from.
SOURCES = ("knowledge", "world_state", "vision", "earlier_step")


@dataclass(frozen=True, eq=False)
class PlanWorld:
    """Every instance's pose and joint configuration a plan used; immutable.

    Attributes:
        poses: instance -> (4, 4) read-only ``T_world_object`` [m].
        configurations: instance -> joint name -> value [rad] or [m]
            (articulated instances only).
        sources: instance -> one of :data:`SOURCES`.
    """

    poses: WorldPoses
    configurations: Mapping[str, Mapping[str, float]] = field(default_factory=FrozenDict)
    sources: Mapping[str, str] = field(default_factory=FrozenDict)

    @classmethod
    def of(
        cls,
        kb: KnowledgeBase,
        *,
        articulation: Mapping[str, Mapping[str, float]] | None = None,
        vision: Collection[str] = (),
        moved: Collection[str] = (),
    ) -> PlanWorld:
        """The world of ``kb`` as a plan uses it.

        Args:
            kb: the knowledge base the plan was made on (recognised poses applied).
            articulation: joint values earlier steps left, over the instances' own.
            vision: instances whose pose recognition found.
            moved: instances an earlier step moved (a scenario's).
        """
        cfgs: dict[str, FrozenDict] = {}
        sources: dict[str, str] = {}
        for name, e in kb.instances.items():
            cfg = {**e.instance.configuration, **((articulation or {}).get(name) or {})}
            if cfg:
                cfgs[name] = FrozenDict({j: float(v) for j, v in cfg.items()})
            sources[name] = (
                "vision"
                if name in vision
                else "earlier_step"
                if name in moved
                else "world_state"
                if e.from_world_state
                else "knowledge"
            )
        return cls(kb.poses, FrozenDict(cfgs), FrozenDict(sources))

    def apply(self, kb: KnowledgeBase) -> KnowledgeBase:
        """``kb`` with this world's poses and joint configurations (instances it knows)."""
        kb = kb.with_poses({n: T for n, T in self.poses.items() if n in kb.instances})
        for name, cfg in self.configurations.items():
            if name in kb.instances and dict(cfg) != dict(kb.instance(name).instance.configuration):
                kb = kb.with_configuration(name, cfg)
        return kb

    def to_json(self) -> dict[str, Any]:
        """JSON-ready: ``{"instances": {name: {"T_world_object", "source", "configuration"?}}}``."""
        out: dict[str, Any] = {}
        for name, T in self.poses.items():
            item: dict[str, Any] = {
                "T_world_object": [[float(v) for v in row] for row in T],
                "source": self.sources.get(name, "knowledge"),
            }
            if name in self.configurations:
                item["configuration"] = dict(self.configurations[name])
            out[name] = item
        return {"instances": out}


def world_from_json(data: Mapping[str, Any]) -> PlanWorld:
    """The inverse of :meth:`PlanWorld.to_json`, on data the viewer's reader has checked."""
    poses, cfgs, sources = {}, {}, {}
    for name, item in data["instances"].items():
        poses[name] = np.asarray(item["T_world_object"], dtype=np.float64)
        sources[name] = item["source"]
        if "configuration" in item:
            cfgs[name] = FrozenDict({j: float(v) for j, v in item["configuration"].items()})
    return PlanWorld(WorldPoses(poses), FrozenDict(cfgs), FrozenDict(sources))
