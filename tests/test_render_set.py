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
        render_image_set(
            kitchen_kb,
            humanoid,
            RenderOptions(layout="mono", frames=2),
            tmp_path / "y",
            progress=boom,
        )
    assert list(tmp_path.iterdir()) == []


def test_defaults(kitchen_kb):
    assert sorted(default_targets(kitchen_kb)) == ["cup", "tea_bottle"]
    target = kitchen_kb.instance("cup").T_world_object[:3, 3]
    assert nearest_spot(kitchen_kb, target) == "bar_counter/front"


def test_texture_image_is_projected(tmp_path, kitchen_copy, humanoid):

    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.validate import validate
    from kbtool.sensors.images import read_color, write_color

    from .conftest import texture_the_counter

    kb_dir = kitchen_copy
    texture_the_counter(kb_dir)
    report = validate(kb_dir)
    assert [d.code for d in report.errors] == ["missing-file"]
    tiles = np.zeros((64, 64, 3), np.uint8)
    tiles[..., 0] = 230  # blue in BGR
    write_color(kb_dir / "tiles.png", tiles)
    kb = load_knowledge(kb_dir)
    out = render_image_set(
        kb,
        humanoid,
        RenderOptions(layout="mono", frames=1, hide=["cup", "tea_bottle"]),
        tmp_path / "set",
    ).out
    img = read_color(out / "images" / "000000.png", 10**7)
    centre = img[240, 320].astype(int)
    assert centre[0] > centre[2] + 40  # the counter top is blue now, not brown


_RENDER = """
import sys
from pathlib import Path
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.knowledge.robot_loading import load_robot
from kbtool.tasks.render_set import RenderOptions, render_image_set

kb = load_knowledge(Path(sys.argv[1]))
robot = load_robot(Path(sys.argv[2]))

def progress(done, total):
    print("frame", done, flush=True)

render_image_set(kb, robot, RenderOptions(layout="mono", frames=50), Path(sys.argv[3]),
                 progress=progress)
"""


def _start_render(tmp_path):
    import subprocess
    import sys

    from .conftest import KITCHEN, ROBOTS

    p = subprocess.Popen(
        [
            sys.executable,
            "-c",
            _RENDER,
            str(KITCHEN),
            str(ROBOTS / "kbhumanoid.yaml"),
            str(tmp_path / "set"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline().startswith("frame"), p.stderr.read()
    assert [x.name for x in tmp_path.iterdir() if x.name.startswith(".set.")]  # the hidden set
    return p


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_issue12_item13_signal_during_render_leaves_no_partial_set(tmp_path, sig):
    import signal

    p = _start_render(tmp_path)
    p.send_signal(getattr(signal, sig))
    p.communicate(timeout=60)
    assert p.returncode != 0
    assert list(tmp_path.iterdir()) == []


def test_issue12_item13_sigkill_leftovers_are_cleaned_by_the_next_render(
    tmp_path, kitchen_kb, humanoid
):
    p = _start_render(tmp_path)
    p.kill()
    p.wait(timeout=60)
    assert [x.name for x in tmp_path.iterdir()][0].startswith(".set.")
    render_image_set(
        kitchen_kb, humanoid, RenderOptions(layout="mono", frames=1), tmp_path / "next"
    )
    assert [x.name for x in tmp_path.iterdir()] == ["next"]


def test_issue12_item9_full_disk_is_a_clear_error_and_no_half_set(
    tmp_path, kitchen_kb, humanoid, monkeypatch
):
    import kbtool.render.set_writer as sw
    from kbtool.errors import WriteError

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sw, "write_mask", full)
    with pytest.raises(WriteError) as e:
        render_image_set(
            kitchen_kb, humanoid, RenderOptions(layout="mono", frames=1), tmp_path / "set"
        )
    assert e.value.code == "write-failed" and "No space left" in e.value.problem
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "kw,key",
    [
        ({"direction": (0.0, 0.0, 0.0)}, "--light-dir"),
        ({"direction": (float("nan"), 0.0, 1.0)}, "--light-dir"),
        ({"intensity": 0.0, "ambient": 0.0}, "--light-intensity"),
        ({"color": (0.0, 0.0, 0.0)}, "--light-intensity"),
        ({"color": (1.0, -1.0, 1.0)}, "--light-color"),
        ({"ambient": float("inf")}, "--ambient"),
    ],
)
def test_issue12_item10_degenerate_render_light_is_refused(kw, key):
    from kbtool.scene.shading import Lighting

    with pytest.raises(UsageError) as e:
        Lighting(**kw)
    assert e.value.key == key and e.value.code in ("degenerate-light", "not-finite")
