"""kbtool.knowledge.scene: world poses through parent chains, and cycles."""

from __future__ import annotations

import numpy as np

from kbtool.knowledge.scene import find_parent_cycles, world_poses
from kbtool.knowledge.schema import Environment


def env(instances):
    return Environment.model_validate({"kind": "environment", "name": "e", "instances": instances})


def test_chain_with_link_and_override():
    e = env(
        [
            {
                "name": "table",
                "object": "t.yaml",
                "pose": {"xyz": [1, 0, 0], "rpy": [0, 0, 1.5707963267948966]},
            },
            {
                "name": "lamp",
                "object": "l.yaml",
                "parent": {"instance": "table", "link": "top"},
                "pose": {"xyz": [0.1, 0, 0]},
            },
            {"name": "cup", "object": "c.yaml", "pose": {"xyz": [5, 5, 5]}},
        ]
    )
    links = {
        "table": {
            "base": np.eye(4),
            "top": np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.8], [0, 0, 0, 1.0]]),
        }
    }
    override = np.eye(4)
    override[:3, 3] = [0.5, 0.5, 0.9]
    poses = world_poses(e, links.get, {"cup": override})
    np.testing.assert_allclose(poses["lamp"][:3, 3], [1.0, 0.1, 0.8], atol=1e-12)
    np.testing.assert_allclose(poses["cup"][:3, 3], [0.5, 0.5, 0.9])


def test_cycles_and_unresolvable():
    e = env(
        [
            {"name": "a", "object": "x.yaml", "parent": {"instance": "b"}},
            {"name": "b", "object": "x.yaml", "parent": {"instance": "a"}},
            {"name": "c", "object": "x.yaml", "parent": {"instance": "a"}},
            {"name": "d", "object": "x.yaml", "parent": {"instance": "ghost"}},
            {"name": "e", "object": "x.yaml"},
        ]
    )
    assert find_parent_cycles(e) == [["a", "b"]]
    assert set(world_poses(e, lambda n: None)) == {"e"}
