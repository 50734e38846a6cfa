"""Differential IK that follows the hands' poses sample by sample, the feet held.

One :class:`Tracker` per standing segment of a dense trajectory
(:mod:`kbtool.planning.trajectory`): each sample takes a few pink IK steps from
the previous one (or a given start) with the feet as hard equality constraints,
the CoM barrier of the support polygon and joint limits active, and stops as
soon as the feet and hands are within the sample tolerances below.

The feet's equality is linearised: it holds to first order in the step, and a
large step (an arm near a singularity, as G1's hanging arms are) leaves the
soles off by its second-order term, up to centimetres.  So after a step that
leaves them off by more than :data:`SAMPLE_FOOT_TOLERANCE`, the soles are put
back by Newton steps on the feet alone (:meth:`Tracker.hold_feet`: the
smallest joint change that zeroes the feet's linearised error, joint limits
kept); each such step is as small as the error it corrects, so its own
second-order term is negligible and a few converge.  The hands are not slowed:
the next IK step starts from where the feet hold.
:func:`feet_newton_step_reference` is the plain pseudo-inverse step the QP
must equal when no joint limit binds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.barriers.support_polygon_barrier import SupportPolygonBarrier
from kbtool.planning.ik import IkSettings, posture_costs
from kbtool.planning.linearised_barrier import LinearisedBarrier
from kbtool.planning.robot_model import RobotModel, grasp_frame
from kbtool.planning.sample_budget import SampleBudget
from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon

#: Most IK steps per trajectory sample.
STEPS_PER_SAMPLE = 8

#: A sample's hands are close enough to their interpolated poses within these [m], [rad]:
#: the key postures' own tolerances (:class:`~kbtool.planning.ik.IkSettings`).  An object
#: held in a hand moves with the hand's error, and what it may move in the hand over a
#: hold (1 mm) is two such errors: at 1 mm and 1 deg Talos's wash moved the cup 1.6 mm in
#: its hand, and its pour pressed the cup it held still 1.3 mm into the counter.
SAMPLE_POSITION_TOLERANCE = 5e-4
SAMPLE_ROTATION_TOLERANCE = np.radians(0.5)

#: Weight of the posture task pulling each sample towards the joint-space
#: interpolation of its key postures (so a segment ends where the next starts).
GUIDE_COST = 1e-2

#: A sample's soles are corrected until they are this close to their stance poses [m]
#: (and turned by at most this many radians).
SAMPLE_FOOT_TOLERANCE = 1e-4

#: Most Newton steps on the feet alone after one IK step (:meth:`Tracker.hold_feet`).
FEET_NEWTON_STEPS = 6


class Tracker:
    """Differential IK that follows hand poses sample by sample with the feet held."""

    def __init__(self, rm: RobotModel, settings: IkSettings, feet: list[np.ndarray]) -> None:
        import pink
        import pinocchio as pin
        from pink.limits import ConfigurationLimit, VelocityLimit
        from pink.tasks import FrameTask, PostureTask

        self.rm, self.settings, self._pin, self._pink = rm, settings, pin, pink
        self.index = rm.reduced_index
        model = rm.model
        self.data, self._com_data = model.createData(), model.createData()
        self.config = pink.Configuration(model, self.data, rm.q_ref.copy())
        self.feet = []
        self.foot_targets = [np.asarray(T, dtype=float) for T in feet]
        corners = []
        for foot, T in zip(rm.robot.profile.feet, feet, strict=True):
            task = FrameTask(foot.frame, position_cost=1.0, orientation_cost=1.0)
            task.set_target(pin.SE3(T[:3, :3], T[:3, 3]))
            self.feet.append(task)
            corners.append(foot_corners(T, (foot.size[0], foot.size[1]), foot.offset.matrix()))
        self.planes = support_polygon(np.concatenate(corners))
        self.hands: dict[str, Any] = {
            h.name: FrameTask(grasp_frame(h.name), position_cost=1.0, orientation_cost=1.0)
            for h in rm.robot.profile.hands
        }
        self.posture = PostureTask(cost=posture_costs(rm, GUIDE_COST))
        self.limits = [ConfigurationLimit(model), VelocityLimit(model)]
        self.joint_limits = [ConfigurationLimit(model)]  # the feet's Newton steps
        self.budget = SampleBudget(model)  # a sample's joint changes, all its steps together
        self.com_barrier = SupportPolygonBarrier(self.planes, settings.com_margin, gain=0.3)

    def _at(self, q: np.ndarray) -> None:
        """The pink configuration (its kinematics) at ``q``, updated only when it moved."""
        if not np.array_equal(self.config.q, q):
            self.config.update(q)

    def frames(self, q: np.ndarray) -> tuple[dict[str, np.ndarray], list[np.ndarray]]:
        """(4, 4) world poses at ``q``: each hand's grasp frame, and each foot frame."""
        self._at(q)
        get = self.config.get_transform_frame_to_world
        hands = {n: get(grasp_frame(n)).homogeneous for n in self.hands}
        return hands, [get(f.frame).homogeneous for f in self.rm.robot.profile.feet]

    def feet_error(self, q: np.ndarray) -> float:
        """Largest sole error at ``q``: position [m] or rotation [rad] off the stance poses."""
        self._at(q)
        return max(float(np.max(np.abs(task.compute_error(self.config)))) for task in self.feet)

    def hold_feet(self, q: np.ndarray, steps: int = FEET_NEWTON_STEPS) -> np.ndarray:
        """(nq,) ``q`` with the soles brought back onto their stance poses (see the module doc).

        Newton steps on the feet alone, each the smallest joint change (in the
        tangent space, free flyer included) that zeroes the feet's linearised error
        within the joint limits, until the error is within
        :data:`SAMPLE_FOOT_TOLERANCE` or :data:`FEET_NEWTON_STEPS` were taken.
        """
        from pink.exceptions import NoSolutionFound

        for _ in range(steps):
            if self.feet_error(q) <= SAMPLE_FOOT_TOLERANCE:  # updates the configuration
                break
            try:  # no task: the cost is the damping, |dq|^2
                dq = self._pink.solve_ik(
                    self.config,
                    [],
                    1.0,
                    solver=self.settings.solver,
                    damping=1.0,
                    constraints=self.feet,
                    limits=self.joint_limits,
                    safety_break=False,
                )
            except NoSolutionFound:
                break
            q = self._pin.integrate(self.rm.model, q, dq)
        return q

    def margin(self, q: np.ndarray) -> float:
        """The CoM margin inside the support polygon at ``q`` [m]."""
        self._pin.centerOfMass(self.rm.model, self._com_data, q)  # not the IK's data
        return com_margin(self.planes, self._com_data.com[0][:2])

    def follow(
        self,
        q: np.ndarray,
        targets: dict[str, np.ndarray],
        guide: np.ndarray,
        collision: CollisionBarrier | None,
        budget: np.ndarray | None = None,
    ) -> np.ndarray:
        """(nq,) from ``q``, a few IK steps towards the hands' ``targets`` (4, 4 each).

        ``guide`` (nq,) is the posture the redundancy is pulled towards.
        ``budget`` (nv,) bounds each joint's change over the sample, all steps
        together [rad] or [m] (:class:`~kbtool.planning.sample_budget.SampleBudget`;
        ``inf`` for a free coordinate); None leaves only the per-step limits.
        """
        from pink.exceptions import NoSolutionFound

        pin, st = self._pin, self.settings
        self.posture.set_target(guide)
        for name, T in targets.items():
            self.hands[name].set_target(pin.SE3(T[:3, :3], T[:3, 3]))
        barriers: list[Any] = [self.com_barrier]
        if collision is not None:  # measured once, at the sample's start (see the class)
            self._at(q)
            barriers.append(LinearisedBarrier(collision, self.config, self.rm.model))
        limits = self.limits
        if budget is not None:
            self.budget.set(q, budget)
            limits = [*self.limits, self.budget]
        for _ in range(STEPS_PER_SAMPLE):
            frames, feet = self.frames(q)
            feet_off = max(
                float(np.linalg.norm(F[:3, 3] - T[:3, 3]))
                for F, T in zip(feet, self.foot_targets, strict=True)
            )
            if feet_off <= SAMPLE_FOOT_TOLERANCE and all(
                np.linalg.norm(frames[n][:3, 3] - T[:3, 3]) <= SAMPLE_POSITION_TOLERANCE
                and np.linalg.norm(pin.log3(frames[n][:3, :3].T @ T[:3, :3]))
                <= SAMPLE_ROTATION_TOLERANCE
                for n, T in targets.items()
            ):
                break
            try:
                v = self._pink.solve_ik(
                    self.config,
                    [self.hands[n] for n in targets] + [self.posture],
                    st.dt,
                    solver=st.solver,
                    constraints=self.feet,
                    limits=limits,
                    barriers=barriers,
                    safety_break=False,
                )
            except NoSolutionFound:
                break
            q = self.hold_feet(pin.integrate(self.rm.model, q, v * st.dt))
        return q


def feet_newton_step_reference(rm: RobotModel, q: np.ndarray, feet: list[np.ndarray]) -> np.ndarray:
    """(nv,) the plain reference of one Newton step on the feet, no joint limits.

    ``q`` (nq,) is a reduced configuration, ``feet`` the stance poses (4, 4 each, world).
    With each foot's error ``e = log(T_foot^-1 T_target)`` (a body twist, linear
    first [m, rad]) and ``de/dq = -Jlog6(T_target^-1 T_foot) J_foot`` (``J_foot``
    the body Jacobian), the step is the least-norm solution of ``de/dq dq = -e``
    by the pseudo-inverse.
    """
    import pinocchio as pin

    model = rm.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rows, errors = [], []
    for foot, T in zip(rm.robot.profile.feet, feet, strict=True):
        fid = model.getFrameId(foot.frame)
        target = pin.SE3(T[:3, :3], T[:3, 3])
        now = data.oMf[fid]
        J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)
        rows.append(-pin.Jlog6(target.actInv(now)) @ J)
        errors.append(pin.log(now.actInv(target)).vector)
    return np.linalg.pinv(np.vstack(rows)) @ -np.concatenate(errors)


__all__ = [
    "FEET_NEWTON_STEPS",
    "SAMPLE_FOOT_TOLERANCE",
    "STEPS_PER_SAMPLE",
    "Tracker",
    "feet_newton_step_reference",
]
