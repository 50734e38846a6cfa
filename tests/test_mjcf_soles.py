"""kbtool.simulation.mjcf_soles: flat box soles fitted to a foot's collision mesh."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")

from kbtool.errors import KnowledgeError  # noqa: E402
from kbtool.knowledge.knowledge_base import load_knowledge  # noqa: E402
from kbtool.knowledge.robot_loading import load_robot  # noqa: E402
from kbtool.knowledge.schema.robot import SimulationProfile  # noqa: E402
from kbtool.simulation.mjcf_soles import sole_rectangle  # noqa: E402
from kbtool.simulation.sim_model import build_simulation  # noqa: E402

from .conftest import KITCHEN, ROBOTS, erd_available  # noqa: E402


def _sole_rectangle_reference(points: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
    """One point at a time: the bounds of those near the lowest."""
    lowest = min(p[2] for p in points)
    lo, hi = [np.inf, np.inf], [-np.inf, -np.inf]
    for x, y, z in points:
        if z <= lowest + band:
            lo = [min(lo[0], x), min(lo[1], y)]
            hi = [max(hi[0], x), max(hi[1], y)]
    return (np.array(lo) + np.array(hi)) / 2, np.array(hi) - np.array(lo)


def test_a_crowned_sole_is_bounded_by_its_rim_not_its_lowest_points():
    # a 20 x 12 cm sole whose middle is 2 mm lower than its rim, on an ankle 10 cm up
    x, y = np.meshgrid(np.linspace(-0.10, 0.10, 11), np.linspace(-0.06, 0.06, 7))
    z = -0.002 * (1 - (x / 0.10) ** 2) * (1 - (y / 0.06) ** 2)
    pts = np.c_[x.ravel(), y.ravel(), z.ravel()]
    pts = np.r_[pts, [[0.12, 0.0, 0.10], [-0.02, 0.09, 0.10]]]  # the ankle is no sole
    centre, size = sole_rectangle(pts, 0.003)
    assert centre == pytest.approx([0.0, 0.0], abs=1e-9)
    assert size == pytest.approx([0.20, 0.12])
    _, tip = sole_rectangle(pts, 0.0005)  # a band thinner than the crown: the middle only
    assert tip[0] < 0.15 and tip[1] < 0.10


@settings(max_examples=50, deadline=None)
@given(
    st.lists(
        st.tuples(*(st.floats(-0.3, 0.3, allow_nan=False) for _ in range(3))),
        min_size=1,
        max_size=40,
    ),
    st.floats(0.0, 0.05),
)
def test_sole_rectangle_matches_the_reference(points, band):
    pts = np.array(points, dtype=float)
    got = sole_rectangle(pts, band)
    want = _sole_rectangle_reference(pts, band)
    np.testing.assert_allclose(got[0], want[0], atol=1e-12)
    np.testing.assert_allclose(got[1], want[1], atol=1e-12)


def test_soles_default_to_the_urdfs_shapes(tmp_path):
    assert SimulationProfile().soles == "urdf"
    sim = build_simulation(
        load_knowledge(KITCHEN), load_robot(ROBOTS / "kbhumanoid.yaml"), tmp_path
    )
    names = [sim.model.geom(g).name for g in range(sim.model.ngeom)]
    assert not any(n.startswith("sole/") for n in names)


def test_a_box_foot_gets_its_own_bottom_face_as_sole(tmp_path):
    import dataclasses

    robot = load_robot(ROBOTS / "kbhumanoid.yaml")  # 22 x 13 cm foot boxes, 2 cm ahead of l_sole
    profile = robot.profile.model_copy(update={"simulation": SimulationProfile(soles="box")})
    sim = build_simulation(
        load_knowledge(KITCHEN), dataclasses.replace(robot, profile=profile), tmp_path
    )
    m = sim.model
    for foot in robot.profile.feet:
        g = m.geom(f"sole/{foot.name}")
        assert 2 * g.size[:2] == pytest.approx([0.22, 0.13])
        assert g.pos == pytest.approx([0.02, 0.0, g.size[2]])
        foot_link = m.body(foot.frame).parentid[0]
        sig = m.exclude_signature  # body1 << 16 | body2
        excluded = {(int(s >> 16), int(s & 0xFFFF)) for s in sig}
        assert (0, foot_link) in excluded or (foot_link, 0) in excluded  # its box skips the floor


@pytest.mark.robots
@pytest.mark.skipif(not erd_available(), reason="needs the robots extra")
def test_talos_box_soles_are_its_mesh_soles_bounds(tmp_path):
    robot = load_robot(ROBOTS / "talos.yaml")
    assert robot.profile.simulation.soles == "box"
    sim = build_simulation(load_knowledge(KITCHEN), robot, tmp_path)
    m = sim.model
    for foot in robot.profile.feet:
        g = m.geom(f"sole/{foot.name}")
        assert m.geom_bodyid[g.id] == m.body(foot.frame).id
        # the mesh's sole is 20.4 x 12.4 cm; the planner's rectangle is 20 x 12 cm
        assert 2 * g.size[:2] == pytest.approx(foot.size, abs=0.01)
        assert g.pos[2] == pytest.approx(g.size[2])  # bottom face on the sole plane


def test_a_foot_frame_with_its_own_shapes_cannot_carry_a_box_sole(tmp_path):
    import dataclasses

    robot = load_robot(ROBOTS / "kbhumanoid.yaml")
    feet = [f.model_copy(update={"frame": "l_foot_link"}) for f in robot.profile.feet[:1]]
    feet += robot.profile.feet[1:]
    profile = robot.profile.model_copy(
        update={"feet": feet, "simulation": SimulationProfile(soles="box")}
    )
    with pytest.raises(KnowledgeError, match="collision shapes of its own") as e:
        build_simulation(
            load_knowledge(KITCHEN), dataclasses.replace(robot, profile=profile), tmp_path
        )
    assert e.value.key == "simulation.soles" and "sole link" in e.value.hint
