"""Scenarios: read a scenario file and plan its steps one after the other."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from kbtool.errors import KbError, UsageError
from kbtool.io.staged_output import StagedOutput
from kbtool.io.yaml_source import located_error, read_yaml
from kbtool.knowledge.knowledge_base import KnowledgeBase
from kbtool.knowledge.schema.scenario import Scenario
from kbtool.knowledge.world_poses import WorldPoses
from kbtool.planning.joined_trajectory import (
    JoinedTrajectory,
    join_plans,
    joined_json,
    write_joined,
)
from kbtool.planning.plan_types import Plan
from kbtool.planning.plan_world import PlanWorld
from kbtool.planning.robot_model import RobotModel
from kbtool.planning.transition import plan_transition
from kbtool.sensors.frame_selection import FrameSelection
from kbtool.tasks.plan import DEFAULT_RATE, PlanRequest, plan, write_plan_into

log = logging.getLogger(__name__)


@dataclass
class StepResult:
    """One step's outcome: its plan, or the error that stopped it.

    Attributes:
        transition: the planned motion into this step from where the step
            before it ended (:mod:`kbtool.planning.transition`); None for the
            first step.
    """

    name: str
    plan: Plan | None = None
    error: KbError | None = None
    world: PlanWorld | None = None
    transition: Plan | None = None


@dataclass
class ScenarioReport:
    """Every step's outcome, in order, and the object poses the steps left.

    Attributes:
        poses: every instance's world pose after the last planned step (the
            knowledge base passed in is immutable and keeps its own).
    """

    scenario: str
    steps: list[StepResult] = field(default_factory=list)
    poses: WorldPoses | None = None

    @property
    def ok(self) -> bool:
        """Whether every step was planned."""
        return all(s.plan is not None for s in self.steps)

    def joined(self) -> JoinedTrajectory:
        """The planned steps and the transitions between them as one motion."""
        parts: list[tuple[str, Plan]] = []
        for s in self.steps:
            if s.plan is None:
                break
            if s.transition is not None:
                parts.append((f"transition to {s.name}", s.transition))
            parts.append((s.name, s.plan))
        return join_plans(parts)


def read_scenario(path: Path | str) -> Scenario:
    """Read and check a scenario file.

    Raises:
        KnowledgeError: the file is not a valid scenario (with line and key).
    """
    path = Path(path)
    doc = read_yaml(path)
    try:
        return Scenario.model_validate(doc.data)
    except ValidationError as e:
        raise located_error(doc, e, "see schemas/scenario.schema.json") from e


def run_scenario(
    kb: KnowledgeBase,
    rm: RobotModel,
    scenario: Scenario,
    images: Path | str | None = None,
    progress: Callable[[int, int], None] | None = None,
    rate: float = DEFAULT_RATE,
    frames: FrameSelection | None = None,
) -> ScenarioReport:
    """Plan every step; each starts from the object poses and joints the previous steps left.

    Each step after the first is joined to the one before by a planned
    transition (:func:`~kbtool.planning.transition.plan_transition`).  A step
    (or its transition) that fails is recorded and the scenario stops there.  Each plan's
    dense trajectory is sampled at ``rate`` [Hz]; steps with vision
    recognise in the ``frames`` of ``images`` (None: all).

    Raises:
        UsageError: the scenario is for another environment, or a step needs
            images and none were given.
    """
    if scenario.environment != kb.environment.name:
        raise UsageError(
            f"scenario '{scenario.name}' is for environment "
            f"'{scenario.environment}', not '{kb.environment.name}'",
            hint="give the knowledge the scenario was written for (--kb)",
        )
    if images is None and any(s.with_vision for s in scenario.steps):
        raise UsageError(
            "the scenario has steps with_vision but no --images were given",
            hint="pass --images SET",
        )
    images = Path(images) if images is not None else None
    report = ScenarioReport(scenario.name)
    joints: dict[str, dict[str, float]] = {}  # articulated objects' joints, as the steps leave them
    moved: set[str] = set()  # instances earlier steps moved
    before: Plan | None = None
    for i, step in enumerate(scenario.steps):
        kb_before, joints_before = kb, {k: dict(v) for k, v in joints.items()}
        transition = None
        try:
            request = PlanRequest.from_step(step, images)
            done = plan(
                kb,
                rm,
                request,
                rate=rate,
                articulation=joints,
                moved=sorted(moved),
                frames=frames,
            )
            p = done.plan
            for name, seen in done.seen.items():  # the object, its target, the held one
                kb = kb.with_pose(name, seen.T_world_object)
                moved.add(name)  # later steps start from what this step saw
            if before is not None:  # from where the step before ended, objects as it left them
                transition = plan_transition(
                    kb_before, rm, (before, p), rate=rate, articulation=joints_before
                )
        except KbError as e:
            report.steps.append(StepResult(step.name, error=e))
            log.info("step %s failed: %s", step.name, e.format())
            break
        report.steps.append(StepResult(step.name, plan=p, world=done.world, transition=transition))
        before = p
        log.info("step %s planned: %d key postures", step.name, len(p.keys))
        last = p.keys[-1].T_world_object
        if last is not None and kb.instance(step.object).mobility == "movable":
            kb = kb.with_pose(step.object, last)  # the object stays where the motion left it
            moved.add(step.object)
        if p.object_joints:
            joints[step.object] = dict(p.object_joints)  # and its joints where they were left
        if progress is not None:
            progress(i + 1, len(scenario.steps))
    report.poses = kb.poses
    return report


def scenario_figures(rm: RobotModel, report: ScenarioReport) -> dict[str, Any] | None:
    """The whole motion's spans and figures (``scenario.json``'s), None with no step planned."""
    if not report.steps or report.steps[0].plan is None:
        return None
    return joined_json(rm, report.joined())


def write_scenario_files(
    kb: KnowledgeBase,
    rm: RobotModel,
    report: ScenarioReport,
    out: Path | str,
    rate: float = DEFAULT_RATE,
    pictures: bool = True,
) -> list[Path]:
    """Write each planned step into its own folder ``out/NN_<step>`` (as ``plan`` writes one).

    All steps go through one hidden folder moved into place at the end, so a
    full or read-only disk leaves ``out`` as it was. Each step's files record
    and draw that step's world (where earlier steps left the objects), not
    ``kb``'s. The whole motion, the steps joined by their transitions, goes to
    ``out/trajectory.csv`` with its spans and figures in ``out/scenario.json``.

    Raises:
        WriteError: ``out`` cannot be written (``write-failed``, naming ``out``).
    """
    out = Path(out)
    files: list[Path] = []
    with StagedOutput(out) as stage:
        for i, step in enumerate(report.steps):
            if step.plan is not None:
                folder = stage.tmp / f"{i + 1:02d}_{step.name}"
                files += write_plan_into(
                    kb, rm, step.plan, folder, rate, pictures, world=step.world
                )
        if report.steps and report.steps[0].plan is not None:
            names = report.steps[0].plan.joint_names
            files += write_joined(rm, report.joined(), names, stage.tmp, "scenario")
    return [out / f.relative_to(stage.tmp) for f in files]
