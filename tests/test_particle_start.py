"""kbtool.vision.particle_start: state spaces, settings and first particles from knowledge."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.errors import UsageError
from kbtool.vision.particle_start import (
    filter_settings,
    initial_particles,
    prior_log_ratio,
    start_mode,
    state_space,
    support_plane,
)
from kbtool.vision.recognition_types import RecognitionOptions


def test_a_movable_object_moves_on_its_support_surface(kitchen_kb):
    space, size = state_space(kitchen_kb, "cup", fixed=False)
    plane, plane_size = support_plane(kitchen_kb, "cup")
    assert space.kind == kitchen_kb.instance("cup").knowledge.recognition.state
    np.testing.assert_allclose(space.plane, plane)
    assert size is not None and plane_size is not None and np.all(size == plane_size)


def test_a_fixed_object_appears_moved_on_the_floor(kitchen_kb):
    space, size = state_space(kitchen_kb, "bar_counter", fixed=True)
    assert space.kind == "xy_yaw" and size is None
    assert space.plane[2, 3] == 0.0
    np.testing.assert_allclose(
        space.plane[:2, 3], kitchen_kb.instance("bar_counter").T_world_object[:2, 3]
    )


def test_settings_follow_the_knowledge_and_the_override(kitchen_kb):
    rec = kitchen_kb.instance("cup").knowledge.recognition
    s = filter_settings(kitchen_kb, "cup")
    assert s.iterations == rec.iterations and s.pos_sigma == rec.spread.position / 2
    assert filter_settings(kitchen_kb, "cup", iterations=3).iterations == 3


def test_uniform_start_stays_on_the_surface_and_is_seeded(kitchen_kb):
    space, size = state_space(kitchen_kb, "cup", fixed=False)
    opts = RecognitionOptions(objects=["cup"], init="uniform", particles=200)
    a = initial_particles(kitchen_kb, "cup", space, size, opts, np.random.default_rng(1))
    b = initial_particles(kitchen_kb, "cup", space, size, opts, np.random.default_rng(1))
    assert a.n == 200
    np.testing.assert_array_equal(a.positions, b.positions)
    local = (a.positions - space.plane[:3, 3]) @ space.plane[:3, :3]
    assert np.all(np.abs(local[:, 0]) <= size[0] / 2 + 1e-9)
    assert np.all(np.abs(local[:, 1]) <= size[1] / 2 + 1e-9)


def test_uniform_start_without_a_surface_is_refused(kitchen_kb):
    space, _ = state_space(kitchen_kb, "cup", fixed=False)
    opts = RecognitionOptions(objects=["cup"], init="uniform")
    with pytest.raises(UsageError, match="support surface"):
        initial_particles(kitchen_kb, "cup", space, None, opts, np.random.default_rng(0))


def test_a_camera_left_uncertain_widens_a_start_from_the_prior(kitchen_kb):
    """Self-localisation that could not correct: the object's search spreads by its spread."""
    space, size = state_space(kitchen_kb, "cup", fixed=False)
    opts = RecognitionOptions(objects=["cup"], init="prior", particles=4000)
    rec = kitchen_kb.instance("cup").knowledge.recognition
    prior = kitchen_kb.instance("cup").T_world_object[:3, 3]

    def spread(widen):
        p = initial_particles(kitchen_kb, "cup", space, size, opts, np.random.default_rng(2), widen)
        return float(np.std(p.positions[:, 0] - prior[0]))

    narrow, wide = spread((0.0, 0.0)), spread((0.05, 0.05))
    # in quadrature: sqrt(s^2 + 0.05^2) / s, sampled
    expected = np.hypot(rec.spread.position, 0.05) / rec.spread.position
    assert wide / narrow == pytest.approx(expected, rel=0.1)


def test_the_start_mode_follows_the_options_and_the_world_state(kitchen_kb):
    _, size = state_space(kitchen_kb, "cup", fixed=False)
    auto = RecognitionOptions(objects=["cup"])
    # a pose from the environment, not the world state, on a surface: uniform
    assert start_mode(kitchen_kb, "cup", size, auto) == "uniform"
    assert start_mode(kitchen_kb, "cup", None, auto) == "prior"  # no surface
    given = RecognitionOptions(objects=["cup"], priors={"cup": np.eye(4)})
    assert start_mode(kitchen_kb, "cup", size, given) == "prior"
    assert start_mode(kitchen_kb, "bar_counter", size, auto) == "prior"  # fixed


def test_the_prior_ratio_is_the_gaussians_density_ratio():
    T_prior, T_est, T_rival = np.eye(4), np.eye(4), np.eye(4)
    T_est[:3, 3] = [0.03, 0.0, 0.9]
    T_rival[:3, 3] = [0.0, 0.3, 0.5]  # z does not count in a planar state
    # (0.3^2 - 0.03^2) / (2 0.1^2) = 4.455
    assert prior_log_ratio(T_rival, T_est, T_prior, 0.1, 2) == pytest.approx(-4.455)
    assert prior_log_ratio(T_est, T_rival, T_prior, 0.1, 2) == pytest.approx(4.455)
    # 6-DoF: the height counts too
    assert prior_log_ratio(T_rival, T_est, T_prior, 0.1, 3) == pytest.approx(
        -(0.34 - 0.8109) / 0.02
    )
