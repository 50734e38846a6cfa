"""Shared fixtures: repository paths and a scratch copy of the bundled kitchen."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"
KITCHEN = REPO / "knowledge" / "kitchen"
ROBOTS = REPO / "robots"


@pytest.fixture
def kitchen_copy(tmp_path: Path) -> Path:
    """A writable copy of knowledge/kitchen (the root is the copy itself)."""
    dst = tmp_path / "kitchen"
    shutil.copytree(KITCHEN, dst, ignore=shutil.ignore_patterns("state"))
    return dst


def erd_available() -> bool:
    """Whether the `robots` extra (example-robot-data) is installed."""
    from kbtool.errors import MissingExtraError
    from kbtool.knowledge.robot_files import example_robot_data_root

    try:
        example_robot_data_root()
    except MissingExtraError:
        return False
    return True
