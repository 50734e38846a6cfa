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


def test_ruff_is_installed():
    """ruff is in the test extra; without it the lint test below would prove nothing."""
    version = _ruff("--version")
    assert version.returncode == 0, "install the test extra: pip install -e '.[test]'"


@pytest.mark.pinned  # each ruff release has its own rules and style: constraints/ci.txt's decides
def test_ruff_check_and_format():
    check = _ruff("check", "kbtool", "robots", "knowledge", "benchmarks", "tests")
    assert check.returncode == 0, check.stdout + check.stderr
    fmt = _ruff("format", "--check", "kbtool", "tests")
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr
