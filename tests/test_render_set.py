"""kbtool.render: rendered sets are consistent with the camera model and the knowledge."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kbtool.errors import UsageError
from kbtool.knowledge.spots import nearest_spot
from kbtool.sensors.image_sets import open_image_set
from kbtool.sensors.images import read_mask
from kbtool.tasks.render_set import RenderOptions, default_targets, render_image_set


@pytest.mark.parametrize("layout", ["stereo", "rgbd"])
def test_projected_surface_samples_land_in_the_rendered_mask(rendered_sets, kitchen_kb, layout):
    from kbtool.evaluation.metrics import model_points

    root = rendered_sets[layout]
    s = open_image_set(root)
    inside = total = 0
    for f in s:
        for k, g in enumerate(f.gt):
            mesh = kitchen_kb.geometry(g.instance).mesh
            pts = model_points(mesh, 2000, seed=k)
            uv, _, vis = f.camera.project_from(g.T_m2c, pts)
            mask = read_mask(root / "mask" / f"{f.im_id:06d}_{k:06d}.png", 10**7)
            px = np.rint(uv[vis]).astype(int)
            inside += int(mask[px[:, 1], px[:, 0]].sum())
            total += int(vis.sum())
    assert total > 1000
    assert inside / total >= 0.99, inside / total


def test_gt_info_and_masks(rendered_sets):
    root = rendered_sets["stereo"]
    info = json.loads((root / "scene_gt_info.json").read_text())
    gt = json.loads((root / "scene_gt.json").read_text())
    for im_id, rows in info.items():
        assert len(rows) == len(gt[im_id])
        for r in rows:
            assert 0 <= r["visib_fract"] <= 1 and r["px_count_visib"] <= r["px_count_all"]


def test_seeded_and_reproducible(tmp_path, kitchen_kb, humanoid):
    opts = RenderOptions(layout="mono", frames=1, seed=3, randomize=True)
    a = render_image_set(kitchen_kb, humanoid, opts, tmp_path / "a").out
    b = render_image_set(kitchen_kb, humanoid, opts, tmp_path / "b").out
    assert (a / "scene_gt.json").read_text() == (b / "scene_gt.json").read_text()
    assert (a / "images" / "000000.png").read_bytes() == (b / "images" / "000000.png").read_bytes()


def test_randomized_objects_stay_on_their_surface(rendered_sets, kitchen_kb):
    s = open_image_set(rendered_sets["rgbd"])
    T_surf, size = kitchen_kb.support("bar_counter/top")
    for f in s:
        for g in f.gt:
            if g.instance in ("cup", "tea_bottle"):
                T_world = f.T_world_cam @ g.T_m2c
                local = np.linalg.inv(T_surf) @ T_world
                assert abs(local[2, 3]) < 1e-6 and np.all(np.abs(local[:2, 3]) < size / 2)


def test_hidden_objects_are_not_in_the_truth(tmp_path, kitchen_kb, humanoid):
    opts = RenderOptions(layout="mono", frames=1, hide=["cup"])
    out = render_image_set(kitchen_kb, humanoid, opts, tmp_path / "h").out
    gt = json.loads((out / "scene_gt.json").read_text())
    assert "cup" not in [r.get("instance") for r in gt["0"]]


def test_existing_output_is_not_clobbered(tmp_path, kitchen_kb, humanoid):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep.txt").write_text("mine")
    with pytest.raises(UsageError, match="already exists"):
        render_image_set(kitchen_kb, humanoid, RenderOptions(frames=1), tmp_path / "x")
    assert (tmp_path / "x" / "keep.txt").read_text() == "mine"


def test_failure_leaves_nothing_behind(tmp_path, kitchen_kb, humanoid):
    def boom(done, total):
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        render_image_set(kitchen_kb, humanoid, RenderOptions(layout="mono", frames=2),
                         tmp_path / "y", progress=boom)
    assert list(tmp_path.iterdir()) == []


def test_defaults(kitchen_kb):
    assert sorted(default_targets(kitchen_kb)) == ["cup", "tea_bottle"]
    target = kitchen_kb.instance("cup").T_world_object[:3, 3]
    assert nearest_spot(kitchen_kb, target) == "bar_counter/front"


def test_texture_image_is_projected(tmp_path, humanoid):
    import shutil

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.validate import validate
    from kbtool.sensors.images import read_color, write_color

    from .conftest import KITCHEN

    kb_dir = tmp_path / "kitchen"
    shutil.copytree(KITCHEN, kb_dir, ignore=shutil.ignore_patterns("state"))
    obj = kb_dir / "objects" / "bar_counter.yaml"
    obj.write_text(obj.read_text().replace(
        "  color: [0.55, 0.38, 0.22]",
        "  color: [0.55, 0.38, 0.22]\n  texture: ../tiles.png\n  texture_size: [0.2, 0.2]"))
    report = validate(kb_dir)
    assert [d.code for d in report.errors] == ["missing-file"]
    tiles = np.zeros((64, 64, 3), np.uint8)
    tiles[..., 0] = 230  # blue in BGR
    write_color(kb_dir / "tiles.png", tiles)
    kb = load_knowledge(kb_dir)
    out = render_image_set(kb, humanoid, RenderOptions(layout="mono", frames=1, hide=["cup", "tea_bottle"]),
                           tmp_path / "set").out
    img = read_color(out / "images" / "000000.png", 10**7)
    centre = img[240, 320].astype(int)
    assert centre[0] > centre[2] + 40  # the counter top is blue now, not brown
