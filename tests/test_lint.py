"""The code passes ruff (lint and format), so CI enforces the style through pytest."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from .conftest import REPO


def _ruff(*args: str) -> subprocess.CompletedProcess:
    exe = shutil.which("ruff")
    cmd = [exe] if exe else [sys.executable, "-m", "ruff"]
    return subprocess.run([*cmd, *args], cwd=REPO, capture_output=True, text=True)


@pytest.mark.skipif(shutil.which("ruff") is None and sys.modules.get("ruff") is None
                    and subprocess.run([sys.executable, "-m", "ruff", "--version"],
                                       capture_output=True).returncode != 0,
                    reason="ruff is in the test extra")
def test_ruff_check_and_format():
    check = _ruff("check", "kbtool", "robots", "knowledge", "benchmarks")
    assert check.returncode == 0, check.stdout + check.stderr
    fmt = _ruff("format", "--check", "kbtool")
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr
