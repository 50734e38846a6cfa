"""Where the robot stands: a frozen :class:`Stance` (spot, posture, feet, idle hands).

A stance is what every key posture at one spot shares: the reference posture
with the feet's midpoint on the spot (the posture a stuck solve restarts from),
the world poses the feet are held at, and soft targets that keep a free hand
where it hangs.  A walk makes a new stance (:meth:`Stance.moved`); nothing
rewrites one.  It holds no solver and no plan.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.spot_names import stepped_in
from kbtool.planning.collision import CollisionChecker
from kbtool.planning.collision_hints import profile_fix_hint
from kbtool.planning.feasibility import PlanningError, check_balance
from kbtool.planning.ik import HandTarget, IkSettings, grasp_frames, solve
from kbtool.planning.plan_types import KeyPosture
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.transport import moved_configuration


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Stance:
    """The robot standing at one spot.

    Attributes:
        spot: the spot's name.
        q: (nq,) reduced reference posture standing there (read-only).
        feet: (4, 4) world pose of each foot frame of the profile, in order (read-only).
        idle: soft targets keeping the free hands where they hang, world frame.
    """

    spot: str
    q: np.ndarray
    feet: tuple[np.ndarray, ...]
    idle: tuple[HandTarget, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _frozen(self.q))
        object.__setattr__(self, "feet", tuple(_frozen(T) for T in self.feet))

    def moved(self, M: np.ndarray, spot: str | None = None) -> Stance:
        """The same stance carried rigidly by ``M`` (4, 4, world frame), at ``spot``."""
        return Stance(
            spot or self.spot,
            moved_configuration(self.q, M),
            tuple(M @ T for T in self.feet),
            tuple(HandTarget(h.hand, M @ h.T_world_grasp, h.free_axis, h.soft) for h in self.idle),
        )


def stand_configuration(rm: RobotModel, spot: tuple[float, float, float]) -> np.ndarray:
    """(nq,) the reference posture with the feet's midpoint on ``spot``.

    ``spot`` is ``(x [m], y [m], yaw [rad])`` on the floor, world frame.
    """
    import pinocchio as pin

    q = rm.q_ref.copy()
    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, q)
    mid = np.mean(
        [data.oMf[rm.model.getFrameId(f.frame)].translation for f in rm.robot.profile.feet], axis=0
    )
    offset = mid[:2] - q[:2]  # feet midpoint relative to the base, base yaw 0
    x, y, yaw = spot
    c, s = np.cos(yaw), np.sin(yaw)
    q[0] = x - (c * offset[0] - s * offset[1])
    q[1] = y - (s * offset[0] + c * offset[1])
    q[3:7] = [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
    return q


def foot_poses(rm: RobotModel, q: np.ndarray) -> list[np.ndarray]:
    """(4, 4) world pose of each foot frame of the profile at the reduced configuration ``q``."""
    import pinocchio as pin

    data = rm.model.createData()
    pin.framesForwardKinematics(rm.model, data, q)
    return [data.oMf[rm.model.getFrameId(f.frame)].homogeneous for f in rm.robot.profile.feet]


def stance_at(
    rm: RobotModel, name: str, spot: tuple[float, float, float], idle_hands: tuple[str, ...] = ()
) -> Stance:
    """The stance at a spot; the hands in ``idle_hands`` keep hanging where they are."""
    q = stand_configuration(rm, spot)
    frames = grasp_frames(rm, q)
    idle = tuple(HandTarget(h, frames[h], soft=True) for h in idle_hands)
    return Stance(name, q, tuple(foot_poses(rm, q)), idle)


#: A robot stepping in from a spot keeps its reference posture this far from everything [m].
STEP_IN_KEEP = 0.05

#: Nearer than this, stepping in is not worth a try [m].
STEP_IN_LEAST = 0.02


def step_in(rm: RobotModel, kb: KnowledgeBase, checker: CollisionChecker, name: str) -> str | None:
    """Spot ``name`` stepped forward until the reference posture is :data:`STEP_IN_KEEP` clear.

    A knowledge spot is where a robot of kbhumanoid's build stands; one whose
    body (hips, torso) reaches less far forward than its reach needs can stand
    nearer the furniture.  A rigid move of ``d`` [m] brings no part more than
    ``d`` nearer anything, so stepping in by the clearance less the keep never
    touches (three rounds, as the clearance grows where the nearest part is not
    ahead of the robot).

    Returns:
        the stepped spot's name (:func:`~kbtool.knowledge.spot_names.stepped_in`), or
        None when the robot cannot come :data:`STEP_IN_LEAST` nearer.
    """
    ahead = 0.0
    for _ in range(3):
        q = stand_configuration(rm, kb.spot(stepped_in(name, ahead)))
        clear = checker.clearance(rm.full_configuration(q))
        if clear.self_collision or clear.distance - STEP_IN_KEEP < 1e-3:
            break
        ahead += clear.distance - STEP_IN_KEEP
    return stepped_in(name, ahead) if ahead >= STEP_IN_LEAST else None


def spots_to_try(
    rm: RobotModel, kb: KnowledgeBase, checker: CollisionChecker, spots: list[str], more: bool
) -> Iterator[str]:
    """``spots``, then (with ``more``) the first one stepped in (:func:`step_in`), if it can be.

    The stepped-in spot is measured only when the others have been tried.
    """
    yield from spots
    nearer = step_in(rm, kb, checker, spots[0]) if more and spots else None
    if nearer is not None:
        yield nearer


def stand_key(
    rm: RobotModel,
    checker: CollisionChecker,
    settings: IkSettings,
    stance: Stance,
    T_obj: np.ndarray,
) -> KeyPosture:
    """The first key posture: the reference posture at the spot, checked.

    ``T_obj`` is the (4, 4) object pose in the world [m] the posture starts with.

    Raises:
        PlanningError: it is off balance, or it touches the furniture.
    """
    stood = solve(rm, stance.q, [], settings)  # no target: just the stance's checks
    check_balance("stand", stood.com_margin, settings)
    q_stand = rm.full_configuration(stance.q)
    clear = checker.clearance(q_stand)
    if clear.distance <= 0:
        raise PlanningError(
            f"the robot's reference posture at '{stance.spot}' touches: {clear.robot_part} "
            f"and {clear.obstacle}",
            keyframe="stand",
            reason="collision",
            residual=0.0,
            hint="choose a spot farther from the furniture (--spot), "
            + profile_fix_hint(rm, clear.robot_part, clear.self_collision, clear.obstacle),
        )
    return KeyPosture("stand", 0.0, q_stand, {}, {}, {}, stood.com_margin, clear.distance, T_obj)


__all__ = [
    "STEP_IN_KEEP",
    "Stance",
    "foot_poses",
    "spots_to_try",
    "stance_at",
    "stand_configuration",
    "stand_key",
    "step_in",
]
