"""The global 6-DoF start: hypotheses from FPFH + RANSAC, scoring, and the particles it seeds."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from kbtool.errors import MissingExtraError, UsageError
from kbtool.geometry.transforms import make_transform, rotation_angle, rpy_to_matrix
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.sensors.image_sets import Frame, open_image_set
from kbtool.tasks.render_set import RenderOptions, render_image_set
from kbtool.vision.global_start import (
    GlobalStartParams,
    Hypothesis,
    global_hypotheses,
    global_particles,
    particles_around,
    score_poses,
    score_poses_reference,
    surface_points,
)
from kbtool.vision.recognition import RecognitionOptions, Recognizer

from .cloud_fixtures import T_TRUE, l_shape, scene


def _errors(T: np.ndarray) -> tuple[float, float]:
    dt = float(np.linalg.norm(T[:3, 3] - T_TRUE[:3, 3]))
    return dt, float(np.degrees(rotation_angle(T[:3, :3].T @ T_TRUE[:3, :3])))


def test_recovers_a_known_pose_among_clutter():
    pytest.importorskip("open3d")
    mesh = l_shape()
    hyps = global_hypotheses(
        surface_points(mesh),
        scene(mesh),
        GlobalStartParams(voxel=0.004, runs=2, iterations=10_000),
        np.random.default_rng(1),
    )
    assert 1 <= len(hyps) <= 3
    assert [h.fitness for h in hyps] == sorted((h.fitness for h in hyps), reverse=True)
    dt, dr = _errors(hyps[0].T_scene_model)
    assert dt < 0.004 and dr < 3.0
    assert hyps[0].fitness > 0.5


def test_seeded_particles_sit_on_the_hypothesis():
    pytest.importorskip("open3d")
    mesh = l_shape()
    p = global_particles(
        surface_points(mesh), scene(mesh), 200, 0.002, 0.02,
        GlobalStartParams(voxel=0.004, runs=2, iterations=10_000), np.random.default_rng(2),
    )  # fmt: skip
    assert p.n == 200
    near = np.linalg.norm(p.positions - T_TRUE[:3, 3], axis=1) < 0.01
    assert near.mean() > 0.5


def test_too_sparse_a_cloud_is_refused():
    pytest.importorskip("open3d")
    mesh = l_shape()
    with pytest.raises(UsageError, match="fewer than"):
        global_hypotheses(
            surface_points(mesh), np.zeros((5, 3)), GlobalStartParams(), np.random.default_rng(0)
        )


def test_non_finite_points_are_refused():
    pytest.importorskip("open3d")
    bad = np.full((100, 3), np.nan)
    with pytest.raises(UsageError, match="finite"):
        global_hypotheses(bad, bad, GlobalStartParams(), np.random.default_rng(0))


def test_missing_open3d_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "open3d", None)  # import open3d -> ImportError
    with pytest.raises(MissingExtraError) as e:
        global_hypotheses(np.zeros((100, 3)), np.zeros((100, 3)), GlobalStartParams(),
                          np.random.default_rng(0))  # fmt: skip
    assert "kbtool[global]" in e.value.hint


def test_without_dense_depth_the_start_is_refused():
    with pytest.raises(UsageError, match="dense depth"):
        global_particles(np.zeros((10, 3)), np.zeros((10, 3)), 10, 0.01, 0.1,
                         GlobalStartParams(), np.random.default_rng(0), dense=False)  # fmt: skip


@pytest.mark.parametrize("field,value", [("voxel", 0.0), ("voxel", float("nan")), ("runs", 0)])
def test_bad_settings_are_refused(field, value):
    with pytest.raises(UsageError, match=field):
        GlobalStartParams(**{field: value})


def test_fast_scoring_matches_the_plain_one():
    rng = np.random.default_rng(3)
    model = rng.uniform(-0.05, 0.05, (150, 3))
    scan = np.concatenate([model @ T_TRUE[:3, :3].T + T_TRUE[:3, 3], rng.uniform(-1, 1, (300, 3))])
    poses = np.stack(
        [T_TRUE]
        + [T_TRUE @ make_transform(rpy_to_matrix(rng.normal(0, 0.05, 3)), rng.normal(0, 0.003, 3))
           for _ in range(6)]
    )  # fmt: skip
    fast = score_poses(poses, model, scan, 0.004)
    np.testing.assert_allclose(fast, score_poses_reference(poses, model, scan, 0.004))
    assert fast[0] == 1.0 and fast.min() < 1.0


def test_particles_are_shared_by_fitness():
    a = make_transform(None, [0.0, 0.0, 0.0])
    b = make_transform(rpy_to_matrix([0, 0, np.pi]), [1.0, 0.0, 0.0])
    hyps = [Hypothesis(a, 0.6, 0.001), Hypothesis(b, 0.2, 0.001)]
    T_world_scene = make_transform(None, [0.0, 0.0, 2.0])
    p = particles_around(hyps, T_world_scene, 400, 0.001, 0.01, np.random.default_rng(4))
    at_b = np.linalg.norm(p.positions - [1.0, 0.0, 2.0], axis=1) < 0.01
    at_a = np.linalg.norm(p.positions - [0.0, 0.0, 2.0], axis=1) < 0.01
    assert at_a.sum() == 300 and at_b.sum() == 100
    with pytest.raises(UsageError):
        particles_around([], T_world_scene, 10, 0.0, 0.0, np.random.default_rng(0))


# -- the recogniser's --init global -----------------------------------------------------


def _six_dof(kitchen: Path, name: str) -> None:
    p = kitchen / "objects" / f"{name}.yaml"
    p.write_text(re.sub(r"state: \w+", "state: 6dof", p.read_text(), count=1))


def test_init_global_is_refused_for_objects_that_are_not_6dof(kitchen_kb):
    with pytest.raises(UsageError, match="6dof") as e:
        Recognizer(kitchen_kb, RecognitionOptions(objects=["cup"], init="global"))
    assert e.value.key == "--init"


def test_init_global_is_refused_without_dense_depth(kitchen_copy, rendered_sets):
    _six_dof(kitchen_copy, "cup")
    kb = load_knowledge(kitchen_copy)
    frame = next(f for f in open_image_set(rendered_sets["stereo"]) if isinstance(f, Frame))
    rec = Recognizer(kb, RecognitionOptions(objects=["cup"], init="global", particles=50))
    with pytest.raises(UsageError, match="dense depth"):
        rec.process(frame)


@pytest.mark.slow
def test_init_global_finds_a_turned_kettle_in_rgbd(kitchen_copy, humanoid, tmp_path):
    """End to end: a 6-DoF kettle turned 2 rad from its world-state prior, one RGB-D frame.

    The kettle's body is round and its handle may face away, so rotation about its
    axis is judged by ADD-S (closest-point distance), as BOP does for such objects.
    """
    pytest.importorskip("open3d")
    _six_dof(kitchen_copy, "kettle")
    kb = load_knowledge(kitchen_copy)
    T = kb.instance("kettle").T_world_object @ make_transform(rpy_to_matrix([0, 0, 2.0]))
    render = RenderOptions(layout="rgbd", frames=1, seed=3, poses={"kettle": T}, look_at=["kettle"])
    out = render_image_set(kb, humanoid, render, tmp_path / "set").out
    frame = next(f for f in open_image_set(out) if isinstance(f, Frame))
    opts = RecognitionOptions(objects=["kettle"], init="global", seed=0, particles=200)
    obj = Recognizer(kb, opts).process(frame).objects[0]
    assert np.linalg.norm(obj.T_world_object[:3, 3] - T[:3, 3]) < 0.02
    from scipy.spatial import cKDTree

    pts = surface_points(kb.geometry("kettle").mesh, 2000)
    est = pts @ obj.T_world_object[:3, :3].T + obj.T_world_object[:3, 3]
    true = pts @ T[:3, :3].T + T[:3, 3]
    assert float(np.mean(cKDTree(true).query(est)[0])) < 0.01  # ADD-S [m]


def test_the_same_seed_gives_the_same_hypotheses():
    pytest.importorskip("open3d")
    mesh = l_shape()
    params = GlobalStartParams(voxel=0.004, runs=2, iterations=10_000)
    a, b = (
        global_hypotheses(surface_points(mesh), scene(mesh), params, np.random.default_rng(7))
        for _ in range(2)
    )
    # Open3D's RANSAC runs on several threads, so the same seed can end a few tenths of a
    # millimetre apart after the polish; the hypotheses themselves must be the same ones
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x.T_scene_model, y.T_scene_model, atol=2e-3)


# -- frame independence, symmetry-aware distinctness --------------------------------------


def test_the_same_scene_in_another_frame_gives_the_same_pose():
    """FPFH depends on the normals' sign: oriented normals make the answer frame-free."""
    pytest.importorskip("open3d")
    from kbtool.vision.global_start import surface_points_and_normals

    mesh = l_shape()
    pts, normals = surface_points_and_normals(mesh)
    T_turn = make_transform(rpy_to_matrix([np.pi, 0.0, 0.4]), [0.0, 0.0, 0.0])
    params = GlobalStartParams(voxel=0.004, runs=2, iterations=10_000)
    found = []
    for T_new_old in (np.eye(4), T_turn):
        cloud = scene(mesh) @ T_new_old[:3, :3].T + T_new_old[:3, 3]
        hyps = global_hypotheses(
            pts, cloud, params, np.random.default_rng(3), normals, T_new_old[:3, 3]
        )
        found.append(np.linalg.inv(T_new_old) @ hyps[0].T_scene_model)
    for T in found:
        dt, dr = _errors(T)
        assert dt < 0.005 and dr < 5.0


def test_a_turn_about_the_symmetry_axis_is_no_turn():
    from kbtool.geometry.transforms import axis_rotation
    from kbtool.knowledge.schema.visual import Symmetry
    from kbtool.vision.global_start import turned_apart

    R = rpy_to_matrix([0.3, -0.2, 1.0])
    about_z = R @ axis_rotation([0, 0, 1], 2.0)
    assert turned_apart(R, about_z) == pytest.approx(2.0, abs=1e-9)
    assert turned_apart(R, about_z, Symmetry(type="continuous")) == pytest.approx(0.0, abs=1e-6)
    tilted = R @ axis_rotation([1, 0, 0], 0.5)
    assert turned_apart(R, tilted, Symmetry(type="continuous")) == pytest.approx(0.5, abs=1e-6)
    square = Symmetry(type="discrete", order=4)
    assert turned_apart(R, R @ axis_rotation([0, 0, 1], np.pi / 2), square) < 1e-6
    assert turned_apart(R, R @ axis_rotation([0, 0, 1], 0.3), square) == pytest.approx(0.3)


def test_a_symmetric_copy_is_not_a_distinct_hypothesis():
    from kbtool.geometry.transforms import axis_rotation
    from kbtool.knowledge.schema.visual import Symmetry
    from kbtool.vision.global_start import distinct

    T = make_transform(rpy_to_matrix([0.2, 0.1, 0.0]), [0.1, 0.0, 0.5])
    flipped = T.copy()
    flipped[:3, :3] = T[:3, :3] @ axis_rotation([0, 0, 1], np.pi)
    kept = [Hypothesis(flipped, 0.4, 0.001)]
    assert distinct(T, kept, GlobalStartParams())  # same place, turned: another pose
    assert not distinct(T, kept, GlobalStartParams(), Symmetry(type="continuous"))
