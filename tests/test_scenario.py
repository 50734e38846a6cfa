"""kbtool.planning.scenario: the bundled paper demo, and bad scenarios."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from kbtool.cli.app import app
from kbtool.errors import KnowledgeError, UsageError
from kbtool.planning.robot_model import load_robot_model
from kbtool.planning.scenario import read_scenario, run_scenario

from .conftest import KITCHEN, SAMPLE

DEMO = KITCHEN / "scenarios" / "paper_demo.yaml"


def test_paper_demo_plans_every_step(kitchen_kb, humanoid):
    from kbtool.knowledge.knowledge_base import load_knowledge

    kb = load_knowledge(KITCHEN)  # the run moves objects: use a fresh copy
    report = run_scenario(kb, load_robot_model(humanoid), read_scenario(DEMO), SAMPLE)
    assert report.ok, [s.error for s in report.steps]
    assert [s.name for s in report.steps] == ["pour_tea", "open_water", "wash_cup", "close_water"]
    for step in report.steps:
        for k in step.plan.keys[1:]:
            assert max(k.position_error.values()) < 1e-3 and k.com_margin >= 0.01
            assert k.clearance > 0


def test_scenario_errors(kitchen_kb, humanoid, tmp_path):
    with pytest.raises(UsageError, match="no --images"):
        run_scenario(kitchen_kb, load_robot_model(humanoid), read_scenario(DEMO), None)
    bad = tmp_path / "s.yaml"
    bad.write_text("kind: scenario\nname: x\nenvironment: kitchen\nsteps: []\n")
    with pytest.raises(KnowledgeError) as e:
        read_scenario(bad)
    assert e.value.line == 4 and e.value.key == "steps"
    bad.write_text("kind: scenario\nname: x\nenvironment: bathroom\n"
                   "steps: [{name: a, object: cup, motion: wash}]\n")
    with pytest.raises(UsageError, match="not 'kitchen'"):
        run_scenario(kitchen_kb, load_robot_model(humanoid), read_scenario(bad), None)


def test_cli_scenario(tmp_path):
    r = CliRunner().invoke(app, ["plan", "--scenario", str(DEMO), "--images", str(SAMPLE),
                                 "--out", str(tmp_path), "--no-pictures", "--format", "json"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "01_pour_tea" / "plan.json").is_file()
    r = CliRunner().invoke(app, ["plan"])
    assert r.exit_code == 2 and "OBJECT and MOTION, or --scenario" in r.stderr
