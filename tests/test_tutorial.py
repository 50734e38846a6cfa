"""docs/tutorial/own-object.md runs as written: its shell blocks, in order, in a scratch folder.

The commands are read from the page itself, so the tutorial cannot drift from
what kbtool does.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import KITCHEN, ROBOTS

REPO = Path(__file__).resolve().parents[1]
TUTORIAL = REPO / "docs" / "tutorial" / "own-object.md"


def shell_blocks(markdown: str) -> list[str]:
    """The ```bash fenced blocks of a markdown page, in order."""
    return re.findall(r"^```bash\n(.*?)^```$", markdown, flags=re.M | re.S)


def test_blocks_are_found():
    blocks = shell_blocks(TUTORIAL.read_text())
    assert len(blocks) >= 7
    assert any("kbtool plan" in b for b in blocks) and any("learn-histogram" in b for b in blocks)


@pytest.mark.slow
def test_the_tutorial_runs_as_written(tmp_path):
    (tmp_path / "knowledge").mkdir()
    (tmp_path / "knowledge" / "kitchen").symlink_to(KITCHEN)
    (tmp_path / "robots").symlink_to(ROBOTS)
    bin_dir = tmp_path / "bin"  # `kbtool` and `python` are this interpreter and this checkout
    bin_dir.mkdir()
    (bin_dir / "kbtool").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m kbtool "$@"\n')
    (bin_dir / "kbtool").chmod(0o755)
    # a wrapper, not a symlink: a venv's python found through a link elsewhere does not
    # see its venv (pyvenv.cfg is looked up beside the path it was started by)
    (bin_dir / "python").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    (bin_dir / "python").chmod(0o755)
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = f"{REPO}{os.pathsep}{env.get('PYTHONPATH', '')}"
    outputs = []
    for block in shell_blocks(TUTORIAL.read_text()):
        r = subprocess.run(
            ["bash", "-e", "-c", block],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert r.returncode == 0, f"{block}\n--- stdout\n{r.stdout}\n--- stderr\n{r.stderr}"
        outputs.append(r.stdout + r.stderr)
    text = "\n".join(outputs)
    # what the page says happens, happens
    assert "awaits its first histogram" in text
    assert "learned 'tea_caddy' under 'normal'" in text
    results = json.loads((tmp_path / "results" / "results.json").read_text())
    found = [o for f in results["frames"] for o in f["objects"] if o["instance"] == "tea_caddy"]
    assert found and all(o["recognized"] for o in found)
    plan = json.loads((tmp_path / "plan" / "plan.json").read_text())
    assert plan["instance"] == "tea_caddy" and plan["motion"] == "lift"
    assert plan["world"]["instances"]["tea_caddy"]["source"] == "vision"
