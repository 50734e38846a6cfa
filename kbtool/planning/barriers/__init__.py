"""pink barriers of the whole-body IK, one class per module (as pink's own ``barriers/``)."""

from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.barriers.support_polygon_barrier import SupportPolygonBarrier

__all__ = ["CollisionBarrier", "SupportPolygonBarrier"]
