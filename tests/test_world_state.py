"""kbtool.knowledge.world_state: atomic, merging updates of the world state."""

from __future__ import annotations

import os

import pytest

from kbtool.errors import KnowledgeError, WriteError
from kbtool.knowledge.schema import Pose
from kbtool.knowledge.schema.state import InstanceState, RobotState
from kbtool.knowledge.world_state import read_world_state, update_world_state


def test_update_merges_and_keeps_backup(tmp_path):
    path = tmp_path / "state" / "world_state.yaml"
    assert read_world_state(path) is None
    update_world_state(path, "kitchen", {"cup": InstanceState(pose=Pose(xyz=[1, 0, 0]))})
    update_world_state(
        path,
        "kitchen",
        {"bottle": InstanceState(pose=Pose(xyz=[2, 0, 0]))},
        robot=RobotState(base=Pose(xyz=[0, 0, 0.6])),
    )
    state = read_world_state(path)
    assert set(state.instances) == {"cup", "bottle"}
    assert state.robot.base.xyz == [0, 0, 0.6]
    backup = read_world_state(path.with_name("world_state.yaml.bak"))
    assert set(backup.instances) == {"cup"}
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]


def test_invalid_existing_state_is_left_untouched(tmp_path):
    path = tmp_path / "world_state.yaml"
    path.write_text("kind: world_state\nenvironment: kitchen\ninstances: {cup: {pose: 3}}\n")
    before = path.read_bytes()
    with pytest.raises(KnowledgeError) as e:
        update_world_state(path, "kitchen", {"x": InstanceState(pose=Pose())})
    assert e.value.line == 3
    assert path.read_bytes() == before


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write read-only folders")
def test_unwritable_folder(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    with pytest.raises(WriteError):
        update_world_state(folder / "w.yaml", "kitchen", {})


def test_crash_during_write_loses_nothing(tmp_path, monkeypatch):
    path = tmp_path / "world_state.yaml"
    update_world_state(path, "kitchen", {"cup": InstanceState(pose=Pose(xyz=[1, 0, 0]))})
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(WriteError, match="No space left"):
        update_world_state(path, "kitchen", {"cup": InstanceState(pose=Pose(xyz=[9, 9, 9]))})
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


_WRITER = """
import sys, time
from pathlib import Path
from kbtool.knowledge.schema import Pose
from kbtool.knowledge.schema.state import InstanceState
from kbtool.knowledge.world_state import update_world_state
path, tag, go = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
while not go.exists():
    time.sleep(0.005)
for i in range(15):
    update_world_state(path, "kitchen", {f"{tag}{i}": InstanceState(pose=Pose(xyz=[i, 0, 0]))})
"""


def test_issue12_item5_concurrent_updates_keep_every_pose(tmp_path):
    """Two processes read-merge-write the same world state: no pose is lost."""
    import subprocess
    import sys

    path = tmp_path / "world_state.yaml"
    go = tmp_path / "go"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _WRITER, str(path), tag, str(go)],
            stderr=subprocess.PIPE,
            text=True,
        )
        for tag in ("a", "b")
    ]
    go.touch()
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    names = set(read_world_state(path).instances)
    assert names == {f"{t}{i}" for t in "ab" for i in range(15)}
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_record_turns_recognition_results_into_stamped_entries(tmp_path):
    from dataclasses import dataclass

    import numpy as np

    from kbtool.geometry.transforms import make_transform
    from kbtool.knowledge.world_state import record

    @dataclass
    class Found:
        T_world_object: np.ndarray
        std: np.ndarray
        top_weight: float

    path = tmp_path / "world_state.yaml"
    cup = Found(make_transform(None, [0.9, 0.6, 0.9]), np.array([0.002, 0.003, 0.01]), 0.04)
    state = record(path, "kitchen", {"cup": cup}, make_transform(None, [0.1, 0.0, 0.6]))
    again = read_world_state(path)
    assert again == state
    entry = again.instances["cup"]
    assert entry.source == "recognize" and entry.stamp == again.robot.stamp
    assert entry.pose.xyz == pytest.approx([0.9, 0.6, 0.9]) and entry.top_weight == 0.04
    assert entry.std == pytest.approx([0.002, 0.003, 0.01])
    assert again.robot.base.xyz == pytest.approx([0.1, 0.0, 0.6])
    assert record(path, "kitchen").instances.keys() == {"cup"}  # nothing new: kept


def test_lock_refuses_symlinked_world_state_lock(kitchen_copy, tmp_path):
    """`recognize --update` with state/.world_state.yaml.lock linking outside the root."""
    from types import SimpleNamespace

    import numpy as np

    from kbtool.geometry.transforms import make_transform
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.tasks.recognize_set import _update_world_state

    kb = load_knowledge(kitchen_copy)
    assert kb.world_state_path is not None and kb.write_root == kitchen_copy
    kb.world_state_path.parent.mkdir(exist_ok=True)
    lock = kb.world_state_path.parent / f".{kb.world_state_path.name}.lock"
    lock.symlink_to(tmp_path / "nologin")
    cup = SimpleNamespace(
        instance="cup",
        recognized=True,
        T_world_object=make_transform(None, [0.9, 0.6, 0.9]),
        std=np.full(6, 0.01),
        top_weight=0.1,
    )
    with pytest.raises(WriteError) as e:
        _update_world_state(kb, [SimpleNamespace(objects=[cup], localization=[])])
    assert e.value.code == "lock-symlink" and str(lock.name) in str(e.value)
    assert not (tmp_path / "nologin").exists() and not kb.world_state_path.exists()
