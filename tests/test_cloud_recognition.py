"""Recognition in a point cloud: global start, then the particle filter, then the verdict."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from kbtool.errors import UsageError
from kbtool.geometry.transforms import rotation_angle
from kbtool.vision.cloud_recognition import CloudModel, CloudOptions, recognize_cloud
from kbtool.vision.global_start import GlobalStartParams

from .cloud_fixtures import T_TRUE, l_shape, scene

OPTIONS = CloudOptions(
    start=GlobalStartParams(voxel=0.004, runs=2, iterations=10_000),
    particles=150,
    iterations=6,
    viewpoint=(0.0, 0.0, 10.0),  # the synthetic scene is sampled all round: any side counts
    oriented=False,  # ... and its normals cannot all face one viewpoint
)


@pytest.fixture(scope="module")
def model():
    return CloudModel.build(l_shape(), OPTIONS.gate)


def test_finds_the_model_from_a_wrong_prior(model):
    pytest.importorskip("open3d")
    prior = T_TRUE[:3, 3] + [0.03, -0.03, 0.02]
    r = recognize_cloud(model, scene(model.mesh), prior, 0.06, OPTIONS, np.random.default_rng(0))
    assert np.linalg.norm(r.T_scene_model[:3, 3] - T_TRUE[:3, 3]) < 0.004
    assert np.degrees(rotation_angle(r.T_scene_model[:3, :3].T @ T_TRUE[:3, :3])) < 3.0
    assert r.recognized, r.reason
    assert r.fitness > 0.5 and r.hypotheses


def test_an_empty_region_is_not_recognised(model):
    pytest.importorskip("open3d")
    # the prior points at clutter only (the model lies 0.6 m away): whatever RANSAC
    # proposes there explains little of the model, and the verdict says so
    rng = np.random.default_rng(1)
    clutter = np.column_stack(
        [rng.uniform(-0.2, 0.2, 8000), rng.uniform(-0.2, 0.2, 8000), np.full(8000, 1.5)]
    )
    r = recognize_cloud(model, clutter, np.array([0.0, 0.0, 1.5]), 0.05, OPTIONS, rng)
    assert not r.recognized and "explains" in r.reason


def test_a_non_finite_scan_is_refused(model):
    with pytest.raises(UsageError, match="finite"):
        recognize_cloud(model, np.full((10, 3), np.inf), None, 0.05, OPTIONS,
                        np.random.default_rng(0))  # fmt: skip


def test_two_copies_are_an_ambiguity_not_an_answer(model):
    pytest.importorskip("open3d")
    one = scene(model.mesh)
    shift = np.array([0.0, 0.25, 0.0])
    copy = model.points @ T_TRUE[:3, :3].T + T_TRUE[:3, 3] + shift
    options = replace(OPTIONS, start=replace(OPTIONS.start, runs=6))
    r = recognize_cloud(model, np.concatenate([one, copy]), None, 0.0, options,
                        np.random.default_rng(5))  # fmt: skip
    assert len(r.hypotheses) >= 2
    assert not r.recognized and "second hypothesis" in r.reason
