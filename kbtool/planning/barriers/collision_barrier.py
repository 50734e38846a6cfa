"""A collision-avoidance barrier for the IK: keep the robot off itself and the fixed objects.

pink's own ``SelfCollisionBarrier`` computes every registered pair's distance at
every step, which is too slow for a mesh humanoid (Talos has 1112 checked
pairs).  :class:`CollisionBarrier` watches only the pairs that can matter: at
each step it places the robot's collision shapes, keeps the pairs whose world
bounding boxes are within :data:`WATCH_DISTANCE` of each other (robot part to
robot part among the checker's self-collision pairs, and robot part to fixed
obstacle), computes their distances with coal (a mesh part as its convex
hull, which holds it), and constrains the closest :data:`MAX_PAIRS` of them:

``h_k(q) = d_k(q) - MIN_DISTANCE >= 0``, with ``dd_k/dq = n_k^T (J(p_b) - J(p_a))``

where ``p_a, p_b`` are the pair's nearest points, ``n_k`` the unit vector from
``p_a`` to ``p_b`` and ``J(p)`` the Jacobian of a point fixed to its part (zero
for an obstacle).  Unused slots hold ``h = 1`` with a zero Jacobian.  The final
check of every key posture (:class:`~kbtool.planning.collision.CollisionChecker`)
is unchanged; :func:`pair_distances` is the plain all-pairs reference.

With a limit on the pairs wanted, a pair's box gap is raised to the bound its
last measured distance gives (:class:`~kbtool.planning.pair_bounds.MeasuredPairs`:
it cannot have come closer than its shapes moved), so consecutive IK steps and
samples measure the few pairs that may be closest instead of every pair whose
boxes are nearer than them; the closest pairs found are the same.
"""

from __future__ import annotations

import bisect

import numpy as np
from pink.barriers import Barrier

from kbtool.planning.collision import CollisionChecker
from kbtool.planning.pair_bounds import MeasuredPairs
from kbtool.planning.robot_model import RobotModel

#: Pairs whose bounding boxes are farther apart than this are not watched [m].
WATCH_DISTANCE = 0.04

#: The barrier keeps every watched pair at least this far apart [m].
MIN_DISTANCE = 0.005

#: The closest this many watched pairs are constrained at each step.
MAX_PAIRS = 8


def box_gaps(c_a: np.ndarray, h_a: np.ndarray, c_b: np.ndarray, h_b: np.ndarray) -> np.ndarray:
    """Lower bounds of the distances between axis-aligned boxes (centre, half extent) [m].

    All arrays (N, 3); returns (N,).
    """
    return np.linalg.norm(np.maximum(np.abs(c_a - c_b) - h_a - h_b, 0.0), axis=1)


class CollisionBarrier(Barrier):
    """Keeps the closest robot-robot and robot-obstacle pairs apart (see the module doc).

    Args:
        rm: the robot model; the barrier acts on its reduced model.
        checker: the collision checker whose geometry, self pairs and obstacles are watched.
        gain: a watched distance may shrink by at most ``gain * dt`` of what is left
            of it per IK step.
    """

    def __init__(self, rm: RobotModel, checker: CollisionChecker, gain: float = 6.0) -> None:
        import pinocchio as pin

        self.rm, self.checker = rm, checker
        geom = checker.geom
        self._pin = pin
        self._gdata = geom.createData()
        self._fdata = rm.full.createData()
        self._jdata = rm.model.createData()  # for the Jacobians, reused at every evaluation
        names = set(rm.model.names)
        parent = []  # each shape moves with the nearest joint of the reduced model at or above it
        for obj in geom.geometryObjects:
            j = obj.parentJoint
            while j > 0 and rm.full.names[j] not in names:
                j = rm.full.parents[j]
            parent.append(rm.model.getJointId(rm.full.names[j]) if j > 0 else 0)
        self._parent = np.asarray(parent)
        self._box_c, self._box_h = checker.box_centres, checker.box_halves
        # meshes as their convex hulls: GJK on a hull is some 100x faster than a
        # BVH walk, and keeping hulls apart keeps the meshes inside them apart
        self._shapes = []
        for obj in geom.geometryObjects:
            shape = obj.geometry
            if hasattr(shape, "buildConvexHull"):
                if shape.convex is None:  # built once per robot model's geometry
                    # the true hull (qhull): buildConvexRepresentation keeps the mesh's
                    # own triangles, whose support function misses non-convex parts
                    shape.buildConvexHull(False, "Qt")
                shape = shape.convex
            self._shapes.append(shape)
        self._pairs = np.asarray(checker.self_pairs, dtype=int).reshape(-1, 2)
        self._obstacles = [
            (bvh, (mesh.bounds[0] + mesh.bounds[1]) / 2, (mesh.bounds[1] - mesh.bounds[0]) / 2)
            for _, bvh, mesh in checker.obstacles
        ]
        self._exempt = [np.asarray(sorted(e), dtype=int) for e in checker.exempt]
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.seen = MeasuredPairs(
            len(self._pairs) + len(self._obstacles) * len(self._shapes),
            np.linalg.norm(self._box_h, axis=1),
        )
        self.watched = 0  #: pairs whose exact distance the last evaluation computed
        super().__init__(dim=MAX_PAIRS, gain=gain)

    def _world_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shapes' world boxes: (G, 3) centres, (G, 3) half extents, (G, 3, 3) rotations."""
        H = np.array([M.homogeneous for M in self._gdata.oMg])  # (G, 4, 4), one pass
        R = H[:, :3, :3]
        centres = np.einsum("nij,nj->ni", R, self._box_c) + H[:, :3, 3]
        halves = np.einsum("nij,nj->ni", np.abs(R), self._box_h)
        return centres, halves, R

    def closest_pairs(
        self, q: np.ndarray, limit: int | None = None, q_full: np.ndarray | None = None
    ) -> list[tuple[float, int, int | None, object, object]]:
        """The watched pairs at the reduced configuration ``q``, closest first.

        Pairs are measured nearest bounding boxes first.  With a ``limit``, the
        measuring stops once ``limit`` pairs are measured and the next pair's
        boxes are farther apart than the ``limit``-th closest distance so far
        (a box gap is a lower bound of the distance): the first ``limit``
        entries are the same as without it, the rest are left out.  ``q_full``
        (nq_full,), when given, is the full configuration of ``q`` with the
        locked joints (grippers) where they are, not at their reference values.

        Returns:
            ``(distance [m], shape a, shape b or None for an obstacle, p_a, p_b)``
            with the nearest points in the world frame.
        """
        import coal

        pin, rm, geom, gdata = self._pin, self.rm, self.checker.geom, self._gdata
        qf = rm.full_configuration(q) if q_full is None else q_full
        pin.forwardKinematics(rm.full, self._fdata, qf)
        pin.updateGeometryPlacements(rm.full, self._fdata, geom, gdata)
        c, h, R = self._world_boxes()
        oMg = gdata.oMg
        request = coal.DistanceRequest()
        found: list[tuple[float, int, int | None, object, object]] = []
        tfs: dict[int, object] = {}

        def tf(i: int) -> object:
            if i not in tfs:
                M = oMg[i]
                tfs[i] = coal.Transform3s(M.rotation, M.translation)
            return tfs[i]

        # candidates (gap, shape a, shape b, or -1 - obstacle index), nearest first
        gaps: list[np.ndarray] = []
        firsts: list[np.ndarray] = []
        seconds: list[np.ndarray] = []
        ids: list[np.ndarray] = []  # each candidate's slot in self.seen
        n_pairs, n_shapes = len(self._pairs), len(self._shapes)
        if n_pairs:
            a, b = self._pairs[:, 0], self._pairs[:, 1]
            g = box_gaps(c[a], h[a], c[b], h[b])
            close = np.flatnonzero(g < WATCH_DISTANCE)
            gaps.append(g[close])
            firsts.append(a[close])
            seconds.append(b[close])
            ids.append(close)
        for k, (_, oc, oh) in enumerate(self._obstacles):
            g = box_gaps(c, h, oc[None], oh[None])
            near = np.flatnonzero(g < WATCH_DISTANCE)
            if len(self._exempt[k]):  # the hand that holds it
                near = near[~np.isin(near, self._exempt[k])]
            gaps.append(g[near])
            firsts.append(near)
            seconds.append(np.full(len(near), -1 - k))
            ids.append(n_pairs + k * n_shapes + near)
        gap = np.concatenate(gaps) if gaps else np.zeros(0)
        first = np.concatenate(firsts) if firsts else np.zeros(0, dtype=int)
        second = np.concatenate(seconds) if seconds else np.zeros(0, dtype=int)
        slot = np.concatenate(ids) if ids else np.zeros(0, dtype=int)
        if limit is not None:  # tighter lower bounds: a pair moves little between calls
            gap = np.maximum(gap, self.seen.bounds(slot, first, second, c, R))
        best: list[float] = []  # the measured distances, sorted
        identity = coal.Transform3s()
        for j in np.argsort(gap, kind="stable"):
            # (a penetration depth is below any gap: boxes that touch are always measured)
            if limit is not None and len(best) >= limit and 0 < best[limit - 1] <= gap[j]:
                break
            ia, ib = int(first[j]), int(second[j])
            res = coal.DistanceResult()
            if ib >= 0:
                d = coal.distance(self._shapes[ia], tf(ia), self._shapes[ib], tf(ib), request, res)
            else:
                bvh = self._obstacles[-1 - ib][0]
                d = coal.distance(self._shapes[ia], tf(ia), bvh, identity, request, res)
            self.seen.record(int(slot[j]), float(d), ia, ib, c, R)
            found.append(
                (d, ia, ib if ib >= 0 else None, res.getNearestPoint1(), res.getNearestPoint2())
            )
            bisect.insort(best, float(d))
        self.watched = len(found)
        found.sort(key=lambda f: f[0])
        return found

    def _evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._cache is not None and np.array_equal(self._cache[0], q):
            return self._cache[1], self._cache[2]
        pin, rm = self._pin, self.rm
        found = self.closest_pairs(q, MAX_PAIRS)
        h = np.ones(MAX_PAIRS)
        J = np.zeros((MAX_PAIRS, rm.model.nv))
        if found:
            data = self._jdata
            pin.computeJointJacobians(rm.model, data, q)
            for k, (d, ia, ib, pa, pb) in enumerate(found[:MAX_PAIRS]):
                gap = np.asarray(pb) - np.asarray(pa)
                n = gap / max(float(np.linalg.norm(gap)), 1e-9)
                if d <= 1e-6:  # touching: push the parts' origins apart
                    M = self._gdata.oMg
                    other = M[ib].translation if ib is not None else np.asarray(pb)
                    away = np.asarray(other) - M[ia].translation
                    n = away / max(float(np.linalg.norm(away)), 1e-9)
                h[k] = d - MIN_DISTANCE
                J[k] = n @ (self._point_jacobian(data, ib, pb) - self._point_jacobian(data, ia, pa))
        self._cache = (q.copy(), h, J)
        return h, J

    def _point_jacobian(self, data, i: int | None, p) -> np.ndarray:
        """(3, nv) Jacobian of the world point ``p`` fixed to shape ``i`` (None: the world)."""
        nv = self.rm.model.nv
        if i is None or self._parent[i] == 0:
            return np.zeros((3, nv))
        pin = self._pin
        j = int(self._parent[i])
        Jj = pin.getJointJacobian(self.rm.model, data, j, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = np.asarray(p) - data.oMi[j].translation
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        return Jj[:3] - skew @ Jj[3:]

    def compute_barrier(self, configuration) -> np.ndarray:
        """h(q): each watched pair's distance less :data:`MIN_DISTANCE` [m]."""
        return self._evaluate(configuration.q)[0]

    def compute_jacobian(self, configuration) -> np.ndarray:
        """dh/dq of the watched pairs, (MAX_PAIRS, nv)."""
        return self._evaluate(configuration.q)[1]


def pair_distances(checker: CollisionChecker, q_full: np.ndarray) -> list[float]:
    """The plain way: every self pair's and every shape-obstacle distance at ``q_full`` [m]."""
    import coal
    import pinocchio as pin

    rm, geom = checker.rm, checker.geom
    data, gdata = rm.full.createData(), geom.createData()
    pin.forwardKinematics(rm.full, data, q_full)
    pin.updateGeometryPlacements(rm.full, data, geom, gdata)

    def tf(i: int):
        return coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)

    out = []
    for a, b in checker.self_pairs:
        res = coal.DistanceResult()
        g = geom.geometryObjects
        out.append(
            coal.distance(g[a].geometry, tf(a), g[b].geometry, tf(b), coal.DistanceRequest(), res)
        )
    for k, (_, bvh, _) in enumerate(checker.obstacles):
        for i, obj in enumerate(geom.geometryObjects):
            if i in checker.exempt[k]:
                continue
            res = coal.DistanceResult()
            out.append(
                coal.distance(
                    obj.geometry, tf(i), bvh, coal.Transform3s(), coal.DistanceRequest(), res
                )
            )
    return out


__all__ = ["MAX_PAIRS", "MIN_DISTANCE", "WATCH_DISTANCE", "CollisionBarrier", "pair_distances"]
