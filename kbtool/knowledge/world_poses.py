"""World poses of instances as an immutable value.

A :class:`WorldPoses` maps instance names to read-only (4, 4) ``T_world_object``
matrices [m].  Changing one gives a new value; recognition results and planned
motions travel as such values (or as a new knowledge base from
:meth:`~kbtool.knowledge.knowledge_base.KnowledgeBase.with_pose`), never by
overwriting a pose in place.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np

from kbtool.errors import UsageError
from kbtool.io.frozen import FrozenDict


def frozen_pose(T: np.ndarray, name: str = "") -> np.ndarray:
    """A read-only float64 copy of a (4, 4) homogeneous transform.

    Raises:
        UsageError: not (4, 4), or not finite.
    """
    out = np.array(T, dtype=np.float64)
    if out.shape != (4, 4) or not np.isfinite(out).all():
        raise UsageError(
            f"pose of '{name}' is not a finite (4, 4) transform",
            code="bad-pose",
            hint="pass a homogeneous transform T_world_object [m]",
        )
    out.flags.writeable = False
    return out


class WorldPoses(Mapping[str, np.ndarray]):
    """Instance name -> read-only (4, 4) ``T_world_object`` [m]; immutable."""

    __slots__ = ("_poses",)

    def __init__(self, poses: Mapping[str, np.ndarray] | None = None) -> None:
        self._poses = FrozenDict({n: frozen_pose(T, n) for n, T in (poses or {}).items()})

    def __getitem__(self, name: str) -> np.ndarray:
        return self._poses[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._poses)

    def __len__(self) -> int:
        return len(self._poses)

    def __setattr__(self, name: str, value: object) -> None:
        if name == "_poses" and not hasattr(self, "_poses"):
            object.__setattr__(self, name, value)
            return
        raise AttributeError("WorldPoses is immutable; use with_pose()")

    def __reduce__(self) -> tuple[object, ...]:
        return (WorldPoses, (dict(self._poses),))

    def with_pose(self, name: str, T: np.ndarray) -> WorldPoses:
        """A copy with ``name`` at ``T`` (4, 4) [m]."""
        return WorldPoses({**self._poses, name: T})

    def __repr__(self) -> str:
        return f"WorldPoses({sorted(self._poses)})"
