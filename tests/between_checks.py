"""An independent check of a plan between its rows, played as ``kbtool simulate`` plays them.

``kbtool simulate`` reads ``trajectory.csv`` and, at every physics step
(1 ms), sets each joint servo's target to the rows interpolated in time by a
shape-preserving cubic (PCHIP: through every row, no overshoot, continuous
velocity); the base is not driven, it goes where the feet carry it.  A real
robot's trajectory controller plays rows in one of two ways: such a cubic, or
straight lines (constant velocity between two rows, a velocity jump at each
row).  So a plan holds only if the motion through its rows holds at every
instant, not only at the rows.

This module resamples the rows on an even grid at :data:`PLAYED_RATE`
(100 Hz; each joint and the base position by PCHIP, as the simulator does, or
by ``np.interp`` with ``linear``; the base quaternion likewise with its sign
made continuous, then normalised) and runs the two per-row checkers on what
is played:
:func:`tests.dynamics_checks.check_dynamics` (the ZMP from the CoM's motion,
joint accelerations and velocities by finite differences on the grid) and
:func:`tests.physical_checks.check_plan_contacts` (exact meshes).  Nothing of
kbtool's planning code is used; rows already on a 100 Hz grid are their own
resampling.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .dynamics_checks import DynamicsFigures, RobotDynamics, check_dynamics, read_csv
from .physical_checks import ContactReport, RobotShapes, check_plan_contacts, truth_poses

#: The rate the rows are played at [Hz].
PLAYED_RATE = 100.0

#: A grid time closer than this to the last row's is left out: the last row is played [s].
LAST_GAP = 2e-3


def played_times(times: np.ndarray, rate: float = PLAYED_RATE) -> np.ndarray:
    """(P,) the instants rows at ``times`` (T,) [s] are played at: an even grid, then the last."""
    times = np.asarray(times, dtype=float)
    n = int(np.floor((times[-1] - times[0]) * rate + 1e-9))
    grid = times[0] + np.arange(n + 1) / rate
    grid = grid[grid < times[-1] - LAST_GAP]
    return np.concatenate([grid, times[-1:]])


def played(
    times: np.ndarray, qs: np.ndarray, rate: float = PLAYED_RATE, linear: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """The rows ``qs`` (T, 7 + J) at ``times`` (T,) [s] as played: ``(grid (P,), rows (P, 7 + J))``.

    Columns: base xyz [m], base quaternion xyzw, joints [rad] or [m]; every
    column interpolated in time (PCHIP, or straight lines with ``linear``), the
    quaternion's sign made continuous first and the result normalised.
    """
    times = np.asarray(times, dtype=float)
    qs = np.array(qs, dtype=float)
    for i in range(1, len(qs)):  # the shorter way round, as slerp would
        if float(qs[i, 3:7] @ qs[i - 1, 3:7]) < 0:
            qs[i, 3:7] = -qs[i, 3:7]
    grid = played_times(times, rate)
    if linear or len(times) < 3:
        out = np.column_stack([np.interp(grid, times, qs[:, c]) for c in range(qs.shape[1])])
    else:
        from scipy.interpolate import PchipInterpolator

        keep = np.append(np.diff(times) > 1e-12, True)  # a repeated time keeps its last row
        out = PchipInterpolator(times[keep], qs[keep], axis=0)(np.clip(grid, times[0], times[-1]))
    out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    return grid, out


def played_dynamics(
    robot: RobotDynamics, folder: Path, rate: float = PLAYED_RATE, linear: bool = False
) -> DynamicsFigures:
    """:func:`~tests.dynamics_checks.check_dynamics` of a plan folder's rows as played."""
    times, qs, names = read_csv(folder / "trajectory.csv")
    assert names == robot.names
    plan = json.loads((folder / "plan.json").read_text())
    grid, rows = played(times, qs, rate, linear)
    return check_dynamics(robot, grid, rows, plan.get("footsteps"))


def played_contacts(
    robot: RobotShapes,
    kb,
    folder: Path,
    poses: dict[str, np.ndarray] | None = None,
    joints: dict[str, dict[str, float]] | None = None,
    rate: float = PLAYED_RATE,
    centre: bool = False,
    linear: bool = False,
) -> tuple[ContactReport, dict[str, np.ndarray]]:
    """:func:`~tests.physical_checks.check_plan_contacts` of a plan folder's rows as played.

    ``centre``: the objects' true poses differ from the plan's (vision; see there).
    """
    times, qs, _ = read_csv(folder / "trajectory.csv")
    return check_plan_contacts(
        robot,
        kb,
        folder / "plan.json",
        poses,
        joints,
        frozenset({"water_flow"}),
        centre=centre,
        trajectory=played(times, qs, rate, linear),
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m tests.between_checks ROBOT.yaml [--linear] [--truth render_info.json] DIR...``.

    Each plan's figures as played; ``--linear``: straight lines between the rows
    (else PCHIP, as ``kbtool simulate``); ``--truth``: the objects stand where an
    image set's renderer put them (plans made with vision).

    The plans are checked in order (a scenario's steps: each starts where the
    last left the objects).  Exit 1 when one goes deeper than 1 mm into
    anything, or misses :func:`~tests.dynamics_checks.assert_executable`.
    """
    import sys

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot

    from .dynamics_checks import assert_executable

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2:
        print("usage: python -m tests.between_checks ROBOT.yaml PLAN_DIR...", file=sys.stderr)
        return 2
    profile = Path(args.pop(0))
    linear = bool(args) and args[0] == "--linear"
    args = args[1:] if linear else args
    shapes, dyn = RobotShapes(load_robot(profile)), RobotDynamics(profile)
    kb = load_knowledge(Path("knowledge/kitchen"))
    joints: dict[str, dict[str, float]] = {}
    truth = bool(args) and args[0] == "--truth"
    poses, args = truth_poses(args)
    failed = 0
    for folder in map(Path, args):
        report, left = played_contacts(
            shapes, kb, folder, poses, joints, centre=truth, linear=linear
        )
        data = json.loads((folder / "plan.json").read_text())
        if data["object_joints"]:
            joints[data["instance"]] = data["object_joints"]
        poses.update(left)
        f = played_dynamics(dyn, folder, linear=linear)
        depth, pair, t = report.worst()
        times, _, _ = read_csv(folder / "trajectory.csv")
        ok = depth <= 1e-3
        try:
            assert_executable(f)
        except AssertionError:
            ok = False
        failed += not ok
        print(
            f"{folder}: {'ok' if ok else 'FAILS'} as played at {PLAYED_RATE:.0f} Hz "
            f"({'linear' if linear else 'PCHIP'}) "
            f"({len(times)} rows, {f.samples} instants, {times[-1] - times[0]:.2f} s): "
            f"deepest {depth * 1000:.1f} mm {pair} at t = {t:.2f} s; "
            f"ZMP >= {f.zmp_margin * 100:.2f} cm inside the soles (t = {f.zmp_worst_t:.2f} s); "
            f"peak acceleration {f.peak_acceleration:.2f} = {f.peak_acceleration_ratio:.3f} "
            f"of its limit; step-to-step {f.velocity_ratio:.3f} of the velocity limit"
        )
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
