"""An independent check of a plan's dynamics, from its files and the robot's URDF alone.

Nothing of kbtool's planning code is used: the model is built by pinocchio from
the profile's URDF, the limits are read from the profile as the schema documents
them, and each sample's figures come from ``trajectory.csv`` by finite
differences:

- joint velocities between samples and accelerations at each sample (central
  differences on the uneven sample times; the trajectory starts and ends at rest);
- the zero-moment point of the cart-table model, ``p = c_xy - c_z / (g + ddc_z) ddc_xy``
  with the CoM ``c`` from pinocchio and its acceleration by finite differences,
  against the convex hull of the soles on the floor (by FK; a foot between its
  ``t_lift`` and ``t_land`` in ``plan.json`` is off the floor);
- continuity: no joint moves farther between two samples than its velocity limit
  times their interval.
"""

from __future__ import annotations

import fnmatch
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

GRAVITY = 9.81


@dataclass(frozen=True)
class DynamicsFigures:
    """What the check measured over a trajectory.

    Attributes:
        zmp_margin: smallest distance of the ZMP inside the support polygon [m]
            (negative: outside).
        zmp_worst_t: the time of that sample [s].
        peak_acceleration_ratio: largest |joint acceleration| / its limit.
        peak_acceleration: the largest |joint acceleration| [rad/s^2].
        velocity_ratio: largest |dq| / (velocity limit * dt) between two samples.
        samples: how many samples were checked.
    """

    zmp_margin: float
    zmp_worst_t: float
    peak_acceleration_ratio: float
    peak_acceleration: float
    velocity_ratio: float
    samples: int


def read_csv(path: Path) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """``(times (T,), q (T, nq_full), joint names)`` of a ``trajectory.csv``."""
    lines = Path(path).read_text().splitlines()
    header = lines[0].split(",")
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return rows[:, 0], rows[:, 1:], header[8:]


def _pattern_values(names: list[str], patterns: dict, default: np.ndarray) -> np.ndarray:
    out = default.copy()
    for i, name in enumerate(names):
        for pattern, value in patterns.items():
            if fnmatch.fnmatchcase(name, pattern):
                out[i] = value
    return out


class RobotDynamics:
    """The robot as the check sees it: pinocchio's model of the URDF and the profile's limits.

    Args:
        profile_path: the robot profile (YAML).
    """

    def __init__(self, profile_path: Path) -> None:
        import pinocchio as pin

        from kbtool.knowledge.robot_loading import load_robot

        robot = load_robot(Path(profile_path))
        self.profile = robot.profile
        self.model = pin.buildModelFromUrdf(str(robot.files.urdf), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        self.names = [self.model.names[j] for j in range(2, self.model.njoints)]
        urdf_v = np.asarray(self.model.velocityLimit[6:], dtype=float)
        self.vmax = _pattern_values(self.names, self.profile.velocity_limits, urdf_v)
        default = np.full(len(self.names), float(self.profile.acceleration_limit))
        self.amax = _pattern_values(self.names, self.profile.acceleration_limits, default)
        self.feet = [
            (self.model.getFrameId(f.frame), f.size, f.offset.matrix()) for f in self.profile.feet
        ]
        self.foot_names = [f.name for f in self.profile.feet]

    def tangent(self, qs: np.ndarray) -> np.ndarray:
        """(T-1, nv) the tangent differences between consecutive configurations."""
        import pinocchio as pin

        pairs = zip(qs, qs[1:], strict=False)
        return np.array([pin.difference(self.model, a, b) for a, b in pairs])

    def com_and_soles(self, q: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """(3,) CoM [m] and each sole rectangle's (4, 3) corners in the world [m]."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, q)
        com = pin.centerOfMass(self.model, self.data, q).copy()
        corners = []
        for fid, size, offset in self.feet:
            T = self.data.oMf[fid].homogeneous @ offset
            lx, ly = size[0] / 2, size[1] / 2
            local = np.array([[lx, ly, 0, 1], [-lx, ly, 0, 1], [-lx, -ly, 0, 1], [lx, -ly, 0, 1]])
            corners.append((local @ T.T)[:, :3])
        return com, corners


def accelerations(times: np.ndarray, x: np.ndarray, dx: np.ndarray | None = None) -> np.ndarray:
    """(T, D) accelerations at the samples by central differences on uneven times.

    ``x`` (T, D) positions (or ``dx`` (T-1, D) their differences); the motion is at
    rest before the first sample and after the last.
    """
    d = np.diff(x, axis=0) if dx is None else dx
    h = np.diff(times)
    v = d / h[:, None]  # (T-1, D) the velocity over each interval
    v_ext = np.vstack([np.zeros((1, v.shape[1])), v, np.zeros((1, v.shape[1]))])
    h_ext = np.concatenate([[h[0]], h, [h[-1]]])
    return (v_ext[1:] - v_ext[:-1]) / ((h_ext[1:] + h_ext[:-1]) / 2)[:, None]


def support_margin(points_xy: np.ndarray, p: np.ndarray) -> float:
    """Distance of ``p`` (2,) inside the convex hull of ``points_xy`` (N, 2) [m]."""
    eq = ConvexHull(points_xy).equations
    return float(-np.max(eq[:, :2] @ p + eq[:, 2]))


def check_dynamics(
    robot: RobotDynamics,
    times: np.ndarray,
    qs: np.ndarray,
    footsteps: list[dict] | None = None,
    contact_height: float = 2e-3,
) -> DynamicsFigures:
    """The figures of one trajectory (see the module doc); asserts nothing itself."""
    dq = robot.tangent(qs)
    h = np.diff(times)
    assert np.all(h > 0), "sample times must increase"
    vel_ratio = float(np.max(np.abs(dq[:, 6:]) / (robot.vmax * h[:, None])))
    acc = accelerations(times, qs[:, 7:], dq[:, 6:])
    ratio = np.abs(acc) / robot.amax
    coms, soles = zip(*(robot.com_and_soles(q) for q in qs), strict=True)
    com = np.asarray(coms)
    ddc = accelerations(times, com)
    worst, worst_t = np.inf, float(times[0])
    for i, t in enumerate(times):
        up = {s["foot"] for s in footsteps or [] if s["t_lift"] < t < s["t_land"]}
        floor = min(float(np.min(c[:, 2])) for c in soles[i])
        down = [
            c
            for name, c in zip(robot.foot_names, soles[i], strict=True)
            if name not in up and float(np.max(c[:, 2])) - floor <= contact_height
        ]
        z = com[i, 2] - floor
        zmp = com[i, :2] - z / (GRAVITY + ddc[i, 2]) * ddc[i, :2]
        m = support_margin(np.concatenate(down)[:, :2], zmp)
        if m < worst:
            worst, worst_t = m, float(t)
    k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return DynamicsFigures(
        worst, worst_t, float(ratio[k]), float(np.abs(acc[k])), vel_ratio, len(times)
    )


def check_plan_folder(robot: RobotDynamics, folder: Path) -> DynamicsFigures:
    """:func:`check_dynamics` on a plan's ``trajectory.csv`` and ``plan.json``."""
    times, qs, names = read_csv(folder / "trajectory.csv")
    assert names == robot.names
    plan = json.loads((folder / "plan.json").read_text())
    return check_dynamics(robot, times, qs, plan.get("footsteps"))


def assert_executable(figures: DynamicsFigures, margin: float = 0.01, tol: float = 0.02) -> None:
    """The targets: ZMP >= ``margin`` inside the soles at every sample, joint accelerations
    within their limits and no sample-to-sample jump beyond the velocity limits (``tol``
    for the files' rounding: times to 0.1 ms, joints to 1e-6)."""
    assert figures.zmp_margin >= margin, figures
    assert figures.peak_acceleration_ratio <= 1 + tol, figures
    assert figures.velocity_ratio <= 1 + tol, figures


def main(argv: list[str] | None = None) -> int:
    """``python -m tests.dynamics_checks PROFILE PLAN_DIR...``: print each plan's figures.

    Exit 1 when a plan misses the targets of :func:`assert_executable`.
    """
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2:
        print("usage: python -m tests.dynamics_checks PROFILE PLAN_DIR...", file=sys.stderr)
        return 2
    robot, failed = RobotDynamics(Path(args[0])), 0
    for folder in map(Path, args[1:]):
        f = check_plan_folder(robot, folder)
        try:
            assert_executable(f)
            verdict = "ok"
        except AssertionError:
            verdict, failed = "FAILS", failed + 1
        print(
            f"{folder}: {verdict}: ZMP >= {f.zmp_margin * 100:.2f} cm inside the soles "
            f"(worst at t = {f.zmp_worst_t:.2f} s), peak acceleration {f.peak_acceleration:.2f} "
            f"= {f.peak_acceleration_ratio:.3f} of its limit, sample-to-sample "
            f"{f.velocity_ratio:.3f} of the velocity limit, {f.samples} samples"
        )
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
