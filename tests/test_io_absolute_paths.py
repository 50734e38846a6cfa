"""kbtool.io.absolute_paths: every relative path in a value made absolute, the rest shared."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

import numpy as np
from pydantic import BaseModel, ConfigDict

from kbtool.io.absolute_paths import absolute_paths


@dataclass(frozen=True)
class Entry:
    im_id: int
    color: Path
    depth: Path | None = None


@dataclass
class Set:
    root: Path
    entries: list[Entry]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    name: str = "set"


class Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    calibration: Path | None = None
    seed: int = 0


def test_relative_paths_at_any_depth_become_absolute(tmp_path):
    arr = np.zeros(3)
    s = Set(Path("set"), [Entry(1, Path("set/left/1.png"), Path("/abs/d.png"))], {"a": arr})
    job = (s, Options(calibration=Path("cal.yaml")), [PurePosixPath("x")], {"out": Path("o")})
    got = absolute_paths(job, tmp_path)
    s2, opts, pure, d = got
    assert s2.root == tmp_path / "set" and s2.entries[0].color == tmp_path / "set/left/1.png"
    assert s2.entries[0].depth == Path("/abs/d.png") and s2.arrays["a"] is arr
    assert opts.calibration == tmp_path / "cal.yaml" and opts.seed == 0
    assert pure == [PurePosixPath(tmp_path) / "x"] and d == {"out": tmp_path / "o"}
    # the original is untouched, and a path taken back relative is the path given
    assert s.root == Path("set") and s2.root.relative_to(tmp_path) == Path("set")


def test_values_without_relative_paths_are_shared_not_copied(tmp_path):
    s = Set(tmp_path, [Entry(1, tmp_path / "1.png")])
    assert absolute_paths(s) is s
    job = (s, s)  # one set referenced twice stays one object
    a, b = absolute_paths((Set(Path("r"), []),) * 2, tmp_path)
    assert a is b and absolute_paths(job) is job


def test_default_base_is_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert absolute_paths(Path("x")) == tmp_path / "x"
