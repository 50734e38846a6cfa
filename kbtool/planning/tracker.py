"""Differential IK that follows the hands' poses sample by sample, the feet held.

One :class:`Tracker` per standing segment of a dense trajectory
(:mod:`kbtool.planning.trajectory`): each sample takes a few pink IK steps from
the previous one (or a given start) with the feet as hard equality constraints,
the CoM barrier of the support polygon and joint limits active, and stops as
soon as the feet and hands are within the sample tolerances below.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.planning.barriers.collision_barrier import CollisionBarrier
from kbtool.planning.barriers.support_polygon_barrier import SupportPolygonBarrier
from kbtool.planning.ik import IkSettings, posture_costs
from kbtool.planning.robot_model import RobotModel, grasp_frame
from kbtool.planning.support_polygon import com_margin, foot_corners, support_polygon

#: Most IK steps per trajectory sample.
STEPS_PER_SAMPLE = 8

#: A sample's hands are close enough to their interpolated poses within these [m], [rad].
SAMPLE_POSITION_TOLERANCE = 1e-3
SAMPLE_ROTATION_TOLERANCE = np.radians(1.0)

#: Weight of the posture task pulling each sample towards the joint-space
#: interpolation of its key postures (so a segment ends where the next starts).
GUIDE_COST = 1e-2

#: A sample's soles are corrected until they are this close to their stance poses [m].
SAMPLE_FOOT_TOLERANCE = 1e-4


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
        self.data = model.createData()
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
        self.com_barrier = SupportPolygonBarrier(self.planes, settings.com_margin, gain=0.3)

    def frames(self, q: np.ndarray) -> tuple[dict[str, np.ndarray], list[np.ndarray]]:
        """(4, 4) world poses at ``q``: each hand's grasp frame, and each foot frame."""
        self.config.update(q)
        get = self.config.get_transform_frame_to_world
        hands = {n: get(grasp_frame(n)).homogeneous for n in self.hands}
        return hands, [get(f.frame).homogeneous for f in self.rm.robot.profile.feet]

    def margin(self, q: np.ndarray) -> float:
        """The CoM margin inside the support polygon at ``q`` [m]."""
        self._pin.centerOfMass(self.rm.model, self.data, q)
        return com_margin(self.planes, self.data.com[0][:2])

    def follow(
        self,
        q: np.ndarray,
        targets: dict[str, np.ndarray],
        guide: np.ndarray,
        collision: CollisionBarrier | None,
    ) -> np.ndarray:
        """(nq,) from ``q``, a few IK steps towards the hands' ``targets`` (4, 4 each).

        ``guide`` (nq,) is the posture the redundancy is pulled towards.
        """
        from pink.exceptions import NoSolutionFound

        pin, st = self._pin, self.settings
        self.posture.set_target(guide)
        for name, T in targets.items():
            self.hands[name].set_target(pin.SE3(T[:3, :3], T[:3, 3]))
        barriers = [self.com_barrier] + ([collision] if collision is not None else [])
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
                    limits=self.limits,
                    barriers=barriers,
                    safety_break=False,
                )
            except NoSolutionFound:
                break
            q = pin.integrate(self.rm.model, q, v * st.dt)
        return q


__all__ = ["STEPS_PER_SAMPLE", "Tracker"]
