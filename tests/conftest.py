"""Shared fixtures: repository paths and a scratch copy of the bundled kitchen."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"
KITCHEN = REPO / "knowledge" / "kitchen"
ROBOTS = REPO / "robots"


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Distance-field and edge-table caches go to a scratch folder, not the user's cache."""
    import os

    old = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("xdg_cache"))
    yield
    if old is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = old


@pytest.fixture
def kitchen_copy(tmp_path: Path) -> Path:
    """A writable copy of knowledge/kitchen (the root is the copy itself)."""
    dst = tmp_path / "kitchen"
    shutil.copytree(KITCHEN, dst, ignore=shutil.ignore_patterns("state"))
    return dst


def texture_the_counter(kb_dir: Path) -> None:
    """Give a kitchen copy's bar counter the texture ``../tiles.png``, 20 cm a tile (unwritten)."""
    obj = kb_dir / "objects" / "bar_counter.yaml"
    obj.write_text(
        obj.read_text().replace(
            "  color: [0.55, 0.38, 0.22]",
            "  color: [0.55, 0.38, 0.22]\n  texture: ../tiles.png\n  texture_size: [0.2, 0.2]",
        )
    )


def erd_available() -> bool:
    """Whether the `robots` extra (example-robot-data) is installed."""
    from kbtool.errors import MissingExtraError
    from kbtool.knowledge.robot_files import example_robot_data_root

    try:
        example_robot_data_root()
    except MissingExtraError:
        return False
    return True


SAMPLE = REPO / "examples" / "kitchen_sample"


@pytest.fixture(scope="session")
def kitchen_kb():
    """The bundled kitchen, loaded once."""
    from kbtool.knowledge.knowledge_base import load_knowledge

    return load_knowledge(KITCHEN)


@pytest.fixture(scope="session")
def humanoid():
    """The bundled humanoid profile, loaded once."""
    from kbtool.knowledge.robot_loading import load_robot

    return load_robot(ROBOTS / "kbhumanoid.yaml")


@pytest.fixture(scope="session")
def rendered_sets(tmp_path_factory, kitchen_kb, humanoid):
    """A small stereo set and a small RGB-D set rendered once per session."""
    from kbtool.tasks.render_set import RenderOptions, render_image_set

    root = tmp_path_factory.mktemp("sets")
    out = {}
    for layout in ("stereo", "rgbd"):
        opts = RenderOptions(layout=layout, frames=2, seed=11, randomize=True, distractors=1)
        out[layout] = render_image_set(kitchen_kb, humanoid, opts, root / layout).out
    return out


@pytest.fixture
def explicit_slow(request):
    """The 10,000-case fuzz variants take minutes each: they run when asked for with ``-m slow``.

    The default run (CI's) fuzzes every reader with 1,000 examples; ``pytest -m slow -k fuzz``
    runs the 10,000-example variants.
    """
    if "slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("10,000-case fuzzing runs with -m slow")


@pytest.fixture(scope="session")
def cup_wash_plan(tmp_path_factory):
    """``kbtool plan cup wash --out DIR`` run once (kbhumanoid at the bar counter)."""
    from typer.testing import CliRunner

    from kbtool.cli.app import app

    out = tmp_path_factory.mktemp("cup_wash_plan")
    r = CliRunner().invoke(app, ["plan", "cup", "wash", "--out", str(out), "--no-pictures"])
    assert r.exit_code == 0, r.output
    return out


@pytest.fixture(scope="session")
def cup_results(tmp_path_factory):
    """``kbtool recognize`` of the cup in the kitchen sample with ``--dump-particles``."""
    from typer.testing import CliRunner

    from kbtool.cli.app import app

    out = tmp_path_factory.mktemp("cup_results")
    args = ["recognize", str(SAMPLE), "--objects", "cup", "--particles", "300", "--out", str(out)]
    r = CliRunner().invoke(app, [*args, "--no-pictures", "--dump-particles"])
    assert r.exit_code == 0, r.output
    return out
