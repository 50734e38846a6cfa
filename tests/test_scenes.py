"""kbtool.reports.scenes: a render scene as GLB that trimesh reads back, nodes and colours."""

from __future__ import annotations

import io

import numpy as np
import trimesh

from kbtool.reports.scenes import scene_glb, write_glb
from kbtool.scene.renderables import Renderable, merge


def _scene():
    box = Renderable(
        "box", trimesh.creation.box((0.1, 0.2, 0.3)), np.array([1.0, 0.0, 0.0]), np.eye(4)
    )
    ball = Renderable(
        "ball", trimesh.creation.icosphere(1, 0.05), np.array([0.0, 0.5, 0.0]), np.eye(4)
    )
    return merge([box, ball])


def test_glb_round_trip_keeps_nodes_and_colours(tmp_path):
    back = trimesh.load(io.BytesIO(scene_glb(_scene())), file_type="glb")
    assert sorted(back.graph.nodes_geometry) == ["ball_1", "box_0"]
    colors = {n: back.geometry[back.graph[n][1]].visual.face_colors[0] for n in ("box_0", "ball_1")}
    assert tuple(colors["box_0"]) == (255, 0, 0, 255)
    assert colors["ball_1"][1] == round(0.5 ** (1 / 2.2) * 255) and colors["ball_1"][0] == 0
    path = tmp_path / "scenes" / "s.glb"
    write_glb(path, _scene())
    assert path.read_bytes()[:4] == b"glTF"
