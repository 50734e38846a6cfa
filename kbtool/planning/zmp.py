"""The zero-moment point of a sampled trajectory, and its joint accelerations.

The ZMP is the cart-table model's: with the centre of mass ``c`` [m] and its
acceleration ``ddc`` [m/s^2], ``p = c_xy - (c_z - z_floor) / (g + ddc_z) ddc_xy``;
and, as a second figure, the same with the rate of the centroidal angular
momentum ``L`` [kg m^2/s], ``p - (dL_y, -dL_x) / (m (g + ddc_z))`` (a trunk that
pitches fast moves it by centimetres).  Both must stay inside the support
polygon of the soles on the floor, by a margin.  Accelerations of the
samples are central finite differences on their (uneven) times, the motion at
rest before the first sample and after the last, which is what a controller
playing ``trajectory.csv`` sees.

This module measures; :mod:`kbtool.planning.retiming` times the samples so the
figures hold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kbtool.planning.plan_types import PlannedStep
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.support_polygon import foot_corners, support_polygon

#: Gravity [m/s^2].
GRAVITY = 9.81

#: The ZMP is kept at least this far inside the support polygon at every sample [m].
ZMP_MARGIN = 0.01


@dataclass(frozen=True)
class SampleSupport:
    """What holds the robot up at each sample.

    Attributes:
        planes: per sample, (F, 3) half-planes ``a x + b y + c <= 0`` (unit
            normals) of the support polygon of the soles on the floor.
        floor: (T,) the floor's height under the soles on the floor [m].
        com: (T, 3) the CoM in the world [m].
    """

    planes: list[np.ndarray]
    floor: np.ndarray
    com: np.ndarray


@dataclass(frozen=True)
class DynamicsFigures:
    """A trajectory's dynamic figures.

    Attributes:
        zmp_margin: smallest distance of the ZMP inside the support polygon [m].
        zmp_margins: (T,) that distance at each sample [m] (cart-table).
        spin_zmp_margins: (T,) the same for the ZMP with the centroidal angular momentum [m].
        static_margins: (T,) the CoM's own distance inside it [m].
        zmp_offsets: (T,) how far the ZMP is from the CoM's floor projection [m].
        peak_acceleration: largest |joint acceleration| [rad/s^2] or [m/s^2].
        acceleration_ratios: (T,) each sample's largest |acceleration| / limit.
        velocity_ratios: (T-1,) each interval's largest |dq| / (limit * dt).
    """

    zmp_margin: float
    zmp_margins: np.ndarray
    spin_zmp_margins: np.ndarray
    static_margins: np.ndarray
    zmp_offsets: np.ndarray
    peak_acceleration: float
    acceleration_ratios: np.ndarray
    velocity_ratios: np.ndarray

    @property
    def peak_acceleration_ratio(self) -> float:
        """Largest joint acceleration as a fraction of its limit (<= 1 is within)."""
        return float(np.max(self.acceleration_ratios, initial=0.0))


def finite_accelerations(times: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """(T, D) accelerations at the samples from their differences ``dx`` (T-1, D).

    Central differences on uneven ``times`` (T,) [s], at rest before the first
    sample and after the last.
    """
    h = np.diff(np.asarray(times, dtype=float))
    v = dx / h[:, None]
    zero = np.zeros((1, dx.shape[1]))
    v_ext = np.vstack([zero, v, zero])
    h_ext = np.concatenate([[h[0]], h, [h[-1]]])
    return (v_ext[1:] - v_ext[:-1]) / ((h_ext[1:] + h_ext[:-1]) / 2)[:, None]


def tangent_steps(rm: RobotModel, qs: np.ndarray) -> np.ndarray:
    """(T-1, nv_full) the tangent differences between consecutive full configurations."""
    import pinocchio as pin

    return np.array([pin.difference(rm.full, a, b) for a, b in zip(qs, qs[1:], strict=False)])


def sample_support(
    rm: RobotModel, times: np.ndarray, qs: np.ndarray, footsteps: Sequence[PlannedStep] = ()
) -> SampleSupport:
    """The CoM and the support polygon at each sample (T,) of full configurations (T, nq).

    A foot between its step's lift and landing times is off the floor; the
    others' sole rectangles (by FK) make the polygon, and the lowest of their
    centres (the frame moved by the profile's sole ``offset``) is the floor.
    """
    import pinocchio as pin

    model, data = rm.full, rm.full.createData()
    feet = rm.robot.profile.feet
    fids = [model.getFrameId(f.frame) for f in feet]
    planes, floor, com = [], [], []
    for t, q in zip(times, qs, strict=True):
        pin.framesForwardKinematics(model, data, q)
        com.append(pin.centerOfMass(model, data, q).copy())
        up = {s.foot for s in footsteps if s.t_lift < t < s.t_land}
        down = [i for i, f in enumerate(feet) if f.name not in up] or list(range(len(feet)))
        corners = [
            foot_corners(data.oMf[fids[i]].homogeneous, (f.size[0], f.size[1]), f.offset.matrix())
            for i, f in ((i, feet[i]) for i in down)
        ]
        planes.append(support_polygon(np.concatenate(corners)))
        # the soles' height, not the foot frames' (a frame may sit above its sole: offset)
        floor.append(
            min(
                float((data.oMf[fids[i]].homogeneous @ feet[i].offset.matrix())[2, 3]) for i in down
            )
        )
    return SampleSupport(planes, np.asarray(floor), np.asarray(com))


def centroidal_turns(rm: RobotModel, qs: np.ndarray) -> tuple[np.ndarray, float]:
    """(T-1, 3) the centroidal angular momentum times each interval's duration, and the mass.

    Per interval between full configurations (T, nq), ``A(q_i) dq_i`` with
    ``A`` the angular rows of the centroidal momentum map at its first sample
    and ``dq_i`` the tangent step [kg m^2]; divided by the interval's duration
    it is the angular momentum about the CoM [kg m^2/s].  Also the total mass [kg].
    """
    import pinocchio as pin

    model, data = rm.full, rm.full.createData()
    steps = tangent_steps(rm, qs)
    turns = np.array(
        [
            pin.computeCentroidalMap(model, data, q)[3:6] @ dq
            for q, dq in zip(qs[:-1], steps, strict=True)
        ]
    )
    return turns.reshape(len(steps), 3), float(pin.computeTotalMass(model))


def _spin_axes(x: np.ndarray) -> np.ndarray:
    """(N, 3) an angular quantity (x, y, z) as the ZMP's horizontal shift direction (y, -x, 0)."""
    return np.stack([x[:, 1], -x[:, 0], np.zeros(len(x))], axis=1)


def angular_momentum_terms(
    ss: np.ndarray, turns: np.ndarray, mass: float, support: SampleSupport
) -> tuple[np.ndarray, np.ndarray]:
    """What the centroidal angular momentum adds to the CoM's path derivatives for the ZMP.

    With the angular momentum ``L`` about the CoM, the ZMP is
    ``p_x = c_x - (z ddc_x + dL_y / m) / g`` and ``p_y = c_y - (z ddc_y - dL_x / m) / g``:
    the cart-table formula with the CoM's acceleration plus ``(dL_y, -dL_x) / (m z)``.
    A trunk that pitches forward fast pushes the ZMP back by ``dL_y / (m g)``,
    centimetres for a reach, which the cart-table model alone does not see.
    Along the path ``s``, ``L = A(q) q'(s) ds/dt``, differenced as the CoM is.

    Args:
        ss: (T,) the path parameter of the samples.
        turns: (T-1, 3) :func:`centroidal_turns` over the samples.
        mass: the robot's mass [kg].
        support: the samples' support (its CoM and floor).

    Returns:
        (T-1, 3) and (T, 3): the terms to add to the CoM's slope per interval and
        to its second derivative at the samples [m per unit path].
    """
    z = support.com[:, 2] - support.floor
    h = np.diff(ss)
    slopes = _spin_axes(turns / h[:, None]) / (mass * 0.5 * (z[1:] + z[:-1]))[:, None]
    second = _spin_axes(finite_accelerations(ss, turns)) / (mass * z)[:, None]
    return slopes, second


def polygon_margins(planes: Sequence[np.ndarray], points: np.ndarray) -> np.ndarray:
    """(T,) distance of each point (T, 2) inside its sample's polygon (half-planes) [m]."""
    return np.array(
        [-np.max(P[:, :2] @ p[:2] + P[:, 2]) for P, p in zip(planes, points, strict=True)]
    )


def dynamics_figures(
    rm: RobotModel,
    times: np.ndarray,
    qs: np.ndarray,
    support: SampleSupport,
    acceleration_limits: np.ndarray,
    steps: np.ndarray | None = None,
    turns: tuple[np.ndarray, float] | None = None,
) -> DynamicsFigures:
    """The ZMP, joint acceleration and velocity figures of samples (T,) at ``times`` [s].

    Args:
        rm: the robot model.
        times: (T,) increasing sample times [s].
        qs: (T, nq_full) full configurations.
        support: the samples' support (:func:`sample_support`).
        acceleration_limits: (nv_full - 6,) joint acceleration limits.
        steps: (T-1, nv_full - 6) the joints' changes between the samples, when
            known (:func:`tangent_steps` without the free flyer).
        turns: :func:`centroidal_turns` of ``qs``, when known (a retiming that
            only changes ``times`` computes it once).
    """
    dq = tangent_steps(rm, qs)[:, 6:] if steps is None else steps
    h = np.diff(times)
    vmax = np.maximum(rm.full.velocityLimit[6:], 1e-9)
    velocity_ratios = np.max(np.abs(dq) / (vmax * h[:, None]), axis=1)
    acc = finite_accelerations(times, dq)
    ddc = finite_accelerations(times, np.diff(support.com, axis=0))
    z = support.com[:, 2] - support.floor
    zmp = support.com[:, :2] - (z / (GRAVITY + ddc[:, 2]))[:, None] * ddc[:, :2]
    turn, mass = centroidal_turns(rm, qs) if turns is None else turns
    spin = (
        _spin_axes(finite_accelerations(times, turn))[:, :2]
        / (mass * (GRAVITY + ddc[:, 2]))[:, None]
    )
    margins = polygon_margins(support.planes, zmp)
    static = polygon_margins(support.planes, support.com[:, :2])
    return DynamicsFigures(
        float(np.min(margins)),
        margins,
        polygon_margins(support.planes, zmp - spin),
        static,
        np.linalg.norm(zmp - support.com[:, :2], axis=1),
        float(np.max(np.abs(acc), initial=0.0)),
        np.max(np.abs(acc) / acceleration_limits, axis=1),
        velocity_ratios,
    )


__all__ = [
    "GRAVITY",
    "angular_momentum_terms",
    "centroidal_turns",
    "ZMP_MARGIN",
    "DynamicsFigures",
    "SampleSupport",
    "dynamics_figures",
    "finite_accelerations",
    "polygon_margins",
    "sample_support",
    "tangent_steps",
]
