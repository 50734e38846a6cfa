"""What a plan is: its key postures, each with the checks it passed."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from kbtool.planning.trajectory import Trajectory


@dataclass
class KeyPosture:
    """One solved key posture.

    Attributes:
        label: phase and key frame, e.g. ``manipulate[2]``.
        t: time of the key posture in the plan [s].
        q: (nq_full,) full configuration (free flyer first).
        targets: hand -> (4, 4) grasp-frame target.
        position_error: hand -> [m].
        rotation_error: hand -> [rad] (free axis exempt).
        com_margin: CoM margin inside the support polygon [m].
        clearance: smallest robot-to-fixed-object distance [m].
        T_world_object: (4, 4) where the manipulated object is in this posture.
    """

    label: str
    t: float
    q: np.ndarray
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    position_error: dict[str, float] = field(default_factory=dict)
    rotation_error: dict[str, float] = field(default_factory=dict)
    com_margin: float = 0.0
    clearance: float = float("inf")
    T_world_object: np.ndarray | None = None


@dataclass
class PlannedStep:
    """One footstep of a walk in a plan.

    Attributes:
        walk: the walk's key-posture label, e.g. ``place:walk``.
        foot: the moving foot's name (``left`` or ``right``).
        T_world_foot: (4, 4) where its foot frame lands, world frame [m].
        t_lift: when it leaves the floor [s].
        t_land: when it lands [s].
    """

    walk: str
    foot: str
    T_world_foot: np.ndarray
    t_lift: float
    t_land: float


@dataclass
class DenseSegment:
    """Trajectory samples between two key postures, solved one by one (a stepped walk).

    Attributes:
        times: (S,) sample times [s], from the earlier key's time to the later one's.
        qs: (S, nq_full) full configurations.
        com_margins: (S,) CoM margin inside the support polygon of the feet on the floor [m].
    """

    times: np.ndarray
    qs: np.ndarray
    com_margins: np.ndarray

    def at(self, full_model: Any, t: float) -> np.ndarray:
        """(nq_full,) the configuration at time ``t`` [s], between the two samples around it."""
        import pinocchio as pin

        j = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2))
        t0, t1 = self.times[j], self.times[j + 1]
        u = 0.0 if t1 <= t0 else float(np.clip((t - t0) / (t1 - t0), 0.0, 1.0))
        return pin.interpolate(full_model, self.qs[j], self.qs[j + 1], u)


@dataclass
class Plan:
    """A whole-body plan.

    Attributes:
        robot: robot name.
        instance: the manipulated instance.
        motion: the motion's name.
        hand: the hand used.
        spot: where the robot stands at the start.
        joint_names: names of the full model's actuated joints, in ``q[7:]`` order.
        keys: the key postures in order.
        free_axis: (3,) the grasp's free axis in the grasp frame, or None.
        end_spot: where the robot stands at the end (differs from ``spot`` after a walk).
        held: the instance the other hand holds, or None.
        handle: the object's handle the plan grasps.
        held_handle: the held object's handle, or None.
        held_free_axis: (3,) the held object's grasp free axis (grasp frame), or None.
        footsteps: the footsteps of the plan's walks, in order.
        dense: trajectory samples between key postures where they were solved
            sample by sample (walks), in order.
        target: the instance the motion acts on (a pour's container), or None.
        object_joints: the manipulated object's joint values at the end [rad] or [m]
            (empty for a rigid object).
        trajectory: the whole-body trajectory between the key postures, every
            sample solved with the feet held (a
            :class:`~kbtool.planning.trajectory.Trajectory`), or None before it is made.
        grasps: hand -> its grasp fitted to the handle's geometry
            (:meth:`~kbtool.planning.hand_fit.GraspFit.as_json`).
        perception_margins: instance -> the clearance added for its recognised
            pose's uncertainty [m] (empty without vision).
    """

    robot: str
    instance: str
    motion: str
    hand: str
    spot: str
    joint_names: list[str]
    keys: list[KeyPosture] = field(default_factory=list)
    free_axis: np.ndarray | None = None
    end_spot: str | None = None
    held: str | None = None
    handle: str = ""
    held_handle: str | None = None
    held_free_axis: np.ndarray | None = None
    target: str | None = None
    object_joints: dict[str, float] = field(default_factory=dict)
    trajectory: Trajectory | None = None
    footsteps: list[PlannedStep] = field(default_factory=list)
    dense: list[DenseSegment] = field(default_factory=list)
    grasps: dict[str, dict] = field(default_factory=dict)
    perception_margins: dict[str, float] = field(default_factory=dict)

    def retime(self, new_times: np.ndarray) -> None:
        """Give the key postures new times (K,) [s]; walks and footsteps stretch with them."""
        old = np.array([k.t for k in self.keys])
        new = np.asarray(new_times, dtype=float)
        if new.shape != old.shape:
            raise ValueError(f"{len(new)} times for {len(old)} key postures")
        self.remap_times(old, new)
        for key, t in zip(self.keys, new, strict=True):  # two keys at one time may part
            key.t = float(t)

    def remap_times(self, old: np.ndarray, new: np.ndarray) -> None:
        """Move every time of the plan along a monotone map, ``old`` (S,) -> ``new`` (S,) [s].

        Key postures, walks' samples and footsteps get ``np.interp`` of their
        times (the dynamic retiming's map of the trajectory's samples).
        """

        def remap(t: np.ndarray | float) -> np.ndarray:
            return np.interp(t, old, new)

        for seg in self.dense:
            seg.times = remap(seg.times)
        for st in self.footsteps:
            st.t_lift, st.t_land = float(remap(st.t_lift)), float(remap(st.t_land))
        for key in self.keys:
            key.t = float(remap(key.t))

    def dense_between(self, t0: float, t1: float) -> DenseSegment | None:
        """The walk's solved samples that span the key times ``t0`` to ``t1`` [s], if any."""
        for seg in self.dense:
            if (
                len(seg.times) >= 2
                and abs(seg.times[0] - t0) < 1e-6
                and abs(seg.times[-1] - t1) < 1e-6
            ):
                return seg
        return None


__all__ = ["DenseSegment", "KeyPosture", "Plan", "PlannedStep"]
