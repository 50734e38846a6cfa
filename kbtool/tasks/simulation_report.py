"""What ``simulate`` is asked and what it reports: requests, step outcomes, the JSON.

:class:`SimulateRequest` says what to simulate; :class:`SimulationReport` holds
each step's :class:`StepOutcome`; :func:`simulation_json` is ``simulation.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from kbtool.simulation.record_json import check_json, sample_json, stabiliser_json
from kbtool.simulation.simulator import StepRecord
from kbtool.simulation.verdict import Check


@dataclass
class SimulateRequest:
    """What to simulate.

    Attributes:
        robot: the robot profile.
        kb: the knowledge folder.
        plans: a plan folder, or a folder of step folders (``plan --scenario --out``).
        scenario: a scenario file, planned step by step here (instead of ``plans``).
        with_vision: recognise through the simulated cameras before each with_vision step.
        out: folder for simulation.json, videos, camera images and the plans made.
        video: write a video per step (needs ``out``).
        seed: recognition seed.
    """

    robot: Path
    kb: Path
    plans: Path | None = None
    scenario: Path | None = None
    with_vision: bool = False
    out: Path | None = None
    video: bool = True
    seed: int = 0


@dataclass
class StepOutcome:
    """One step: its checks, or why it could not be simulated.

    Attributes:
        name: the step.
        checks: every measure's check (empty if not simulated).
        record: what the simulation measured.
        error: why the step was not simulated (planning failed, the robot fell before).
        recognised: instance -> how far vision put it from its simulated pose [m].
        video: the step's video file.
        plan_dir: the plan that was simulated.
        replay: the simulated motion as a plan folder (``kbtool view --plan``).
        transition: what the simulation measured of the planned transition into
            the step (a scenario's steps after the first), or None.
    """

    name: str
    checks: list[Check] = field(default_factory=list)
    record: StepRecord | None = None
    error: str | None = None
    recognised: dict[str, float] = field(default_factory=dict)
    video: Path | None = None
    plan_dir: Path | None = None
    replay: Path | None = None
    transition: StepRecord | None = None

    @property
    def ok(self) -> bool:
        """Whether the step ran and every check held."""
        return self.error is None and bool(self.checks) and all(c.ok for c in self.checks)

    @property
    def reasons(self) -> list[str]:
        """Why the step failed: the error, or each failed check's reason."""
        if self.error is not None:
            return [self.error]
        return [f"{c.name}: {c.reason}" for c in self.checks if not c.ok]


@dataclass
class SimulationReport:
    """Every step's outcome, and the cost.

    Attributes:
        robot: the robot's name.
        steps: in order.
        simulated_seconds: simulated time [s].
        physics_seconds: wall time of the physics and measures [s].
        files: the files written.
    """

    robot: str
    steps: list[StepOutcome] = field(default_factory=list)
    simulated_seconds: float = 0.0
    physics_seconds: float = 0.0
    files: list[Path] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether every step succeeded."""
        return bool(self.steps) and all(s.ok for s in self.steps)


def simulation_json(report: SimulationReport) -> dict[str, Any]:
    """The report as JSON-ready data: per step its checks and its samples."""
    steps = []
    for s in report.steps:
        rec = s.record
        samples = [sample_json(x) for x in rec.samples] if rec else []
        steps.append(
            {
                "step": s.name,
                "ok": bool(s.ok),
                "error": s.error,
                "reasons": s.reasons,
                "plan": str(s.plan_dir) if s.plan_dir else None,
                "video": str(s.video) if s.video else None,
                "replay": str(s.replay) if s.replay else None,
                "recognised_error_m": s.recognised,
                "fell": bool(rec.fell) if rec else None,
                "grasps": rec.grasps if rec else {},
                "simulated_s": rec.t_end if rec else 0.0,
                "wall_s": rec.wall_seconds if rec else 0.0,
                "stabiliser": stabiliser_json(rec.stabiliser) if rec else None,
                "checks": [check_json(c) for c in s.checks],
                "final_poses": {
                    k: [[float(v) for v in row] for row in T]
                    for k, T in (rec.end.items() if rec else [])
                },
                "samples": samples,
            }
        )
    return {
        "tool": "kbtool simulate",
        "robot": report.robot,
        "ok": bool(report.ok),
        "steps_ok": int(sum(s.ok for s in report.steps)),
        "steps": steps,
        "simulated_s": report.simulated_seconds,
        "physics_wall_s": report.physics_seconds,
    }
