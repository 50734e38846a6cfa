"""The documented examples run as written: the library script (docs/howto/library.md) and the
README's quick start (`kbtool`)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

import pytest

from .conftest import REPO

README = (REPO / "README.md").read_text()
LIBRARY = (REPO / "docs" / "howto" / "library.md").read_text()


def _section(title: str, text: str = README) -> str:
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else None]


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_the_library_script_is_about_fifteen_lines_through_the_facade():
    script = _blocks(LIBRARY, "python")[0]
    code = [ln for ln in script.splitlines() if ln.strip()]
    assert len(code) <= 16
    assert "import kbtool\n" in script and "from kbtool." not in script


@pytest.mark.slow
def test_the_library_script_recognises_the_cup_and_plans_the_pour(tmp_path):
    script = _blocks(LIBRARY, "python")[0]
    path = tmp_path / "library_use.py"
    path.write_text(script)
    r = subprocess.run(
        [sys.executable, str(path)], cwd=REPO, capture_output=True, text=True, timeout=900
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "cup recognised: True" in r.stdout
    labels = [ln.split()[0] for ln in r.stdout.splitlines()[1:]]
    assert labels[0] == "stand" and "manipulate[0]" in labels and labels[-1] == "hold:retreat"


@pytest.mark.slow
def test_the_quick_start_runs_through_the_installed_command(tmp_path):
    exe = shutil.which("kbtool")
    assert exe is not None, "the kbtool command is installed by `pip install -e .`"
    (command,) = [b for b in _blocks(_section("Quick start"), "bash") if "kbtool validate" in b]
    steps = command.strip().split(" && ")
    assert steps[0].startswith("pip install")  # installing is the test environment's job
    work = tmp_path / "repo"
    work.mkdir()
    for name in ("knowledge", "robots", "examples", "schemas"):
        shutil.copytree(REPO / name, work / name)
    env = {**os.environ, "KBTOOL_DEBUG": "1"}
    for step in steps[1:]:
        r = subprocess.run(
            step, shell=True, cwd=work, capture_output=True, text=True, timeout=900, env=env
        )
        assert r.returncode == 0, (step, r.stdout, r.stderr)
    assert (work / "out" / "recognize" / "results.json").is_file()
    assert (work / "out" / "plan" / "plan.json").is_file()
    assert any((work / "out" / "plan" / "snapshots").glob("*.png"))
