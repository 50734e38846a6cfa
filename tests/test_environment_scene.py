"""kbtool.viewer.environment_scene: meshes, handles, spots, supports and edges of the kitchen."""

from __future__ import annotations

import numpy as np
import pytest

from kbtool.viewer.environment_scene import (
    environment_primitives,
    footprint,
    gripper_glyph,
    handle_frame,
    srgb,
    transform_points,
)
from kbtool.viewer.primitives import Arrows, Label, Mesh, Segments


@pytest.fixture(scope="module")
def prims(kitchen_kb):
    return {p.name: p for p in environment_primitives(kitchen_kb)}


def test_every_instance_mesh_is_at_its_world_pose(kitchen_kb, prims):
    for name, entry in kitchen_kb.instances.items():
        m = prims[f"/environment/{name}/mesh"]
        assert isinstance(m, Mesh)
        local = np.asarray(kitchen_kb.geometry(name).mesh.vertices)
        np.testing.assert_allclose(
            m.vertices,
            local @ entry.T_world_object[:3, :3].T + entry.T_world_object[:3, 3],
            atol=1e-5,
        )
        assert m.faces.max() < len(m.vertices)


def test_cup_is_drawn_red(prims):
    r, g, b = prims["/environment/cup/mesh"].color
    assert r > 180 and g < 0.6 * r and b < 0.6 * r


def test_handle_glyph_arrow_and_free_axis(kitchen_kb, prims):
    entry = kitchen_kb.instance("cup")
    h = next(h for h in entry.knowledge.handles if h.name == "body")
    T = handle_frame(kitchen_kb, "cup", h)
    arrow = prims["/environment/cup/handles/body/approach"]
    assert isinstance(arrow, Arrows)
    tail, head = arrow.points[0]
    np.testing.assert_allclose(head, T[:3, 3], atol=1e-9)  # the arrow ends at the grasp point
    d = (head - tail) / np.linalg.norm(head - tail)
    np.testing.assert_allclose(d, T[:3, :3] @ np.asarray(h.approach.direction), atol=1e-9)
    axis = prims["/environment/cup/handles/body/free_axis"]
    a = axis.points[0, 1] - axis.points[0, 0]
    np.testing.assert_allclose(
        a / np.linalg.norm(a), T[:3, :3] @ np.asarray(h.constraint.axis), atol=1e-9
    )
    glyph = prims["/environment/cup/handles/body/gripper"]
    np.testing.assert_allclose(glyph.points, gripper_glyph(T))
    assert isinstance(prims["/environment/cup/handles/body/label"], Label)
    # the water outlet's lever is a rigid grasp: no free axis
    assert "/environment/water_outlet/handles/lever_grip/approach" in prims
    assert "/environment/water_outlet/handles/lever_grip/free_axis" not in prims


def test_spot_footprints_sit_at_the_spots(kitchen_kb, prims):
    for spot in ["home", "bar_counter/front", "kitchen_counter/sink_front"]:
        x, y, yaw = kitchen_kb.spot(spot)
        segs = prims[f"/spots/{spot}/footprint"]
        assert isinstance(segs, Segments)
        feet = segs.points[:8].reshape(-1, 3)
        np.testing.assert_allclose(feet[:, :2].mean(0), [x, y], atol=1e-9)
        heading = segs.points[8, 1] - segs.points[8, 0]
        assert np.arctan2(heading[1], heading[0]) == pytest.approx(yaw, abs=1e-9)
    np.testing.assert_allclose(footprint(1.0, 2.0, 0.0)[8], [[1, 2, 0.002], [1.25, 2, 0.002]])


def test_support_rectangles_match_their_size(kitchen_kb, prims):
    T, size = kitchen_kb.support("bar_counter/top")
    m = prims["/environment/bar_counter/supports/top"]
    c = m.vertices
    assert np.linalg.norm(c[1] - c[0]) == pytest.approx(size[0], abs=1e-6)
    assert np.linalg.norm(c[2] - c[1]) == pytest.approx(size[1], abs=1e-6)
    np.testing.assert_allclose(c.mean(0), T[:3, 3] + T[:3, 2] * 0.002, atol=1e-6)
    assert m.opacity < 1


def test_extracted_edges_lie_on_the_mesh_bounds(kitchen_kb, prims):
    with_edges = [n for n, e in kitchen_kb.instances.items() if e.knowledge.visual.edges.enabled]
    assert with_edges
    for name in with_edges:
        segs = prims[f"/environment/{name}/edges"].points.reshape(-1, 3)
        T = kitchen_kb.instance(name).T_world_object
        local = transform_points(np.linalg.inv(T), segs)
        lo, hi = kitchen_kb.geometry(name).bounds()
        assert np.all(local >= lo - 1e-6) and np.all(local <= hi + 1e-6)


def test_skipped_meshes_are_left_out(kitchen_kb):
    names = [p.name for p in environment_primitives(kitchen_kb, skip_meshes=frozenset({"cup"}))]
    assert "/environment/cup/mesh" not in names and "/environment/tea_bottle/mesh" in names
    assert "/environment/cup/handles/body/gripper" in names


def test_srgb():
    assert srgb([0, 1, 0.5]) == (0, 255, round(255 * 0.5 ** (1 / 2.2)))
    assert srgb([2.0, -1.0, 0.0]) == (255, 0, 0)
