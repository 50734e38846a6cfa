"""kbtool.simulation.mjcf_appearance: objects look in MuJoCo as kbtool's own renderer shows them."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")

from kbtool.knowledge.knowledge_base import load_knowledge  # noqa: E402
from kbtool.scene.shading import image_albedo  # noqa: E402
from kbtool.sensors.images import write_color  # noqa: E402
from kbtool.simulation.mjcf_appearance import (  # noqa: E402
    WHITE,
    add_material,
    add_textured_mesh,
    triplanar_uv,
)
from kbtool.simulation.mjcf_robot import COLLISION_GROUP, quat_wxyz  # noqa: E402
from kbtool.simulation.mjcf_scene import add_scene  # noqa: E402
from kbtool.simulation.pictures import srgb  # noqa: E402

from .conftest import texture_the_counter  # noqa: E402

#: Ambient light only: every lit texel is shaded by this gain.
AMBIENT = 0.6


def lit_spec():
    """An empty spec lit by ambient light only (no headlight)."""
    s = mujoco.MjSpec()
    s.visual.headlight.ambient = [0.0] * 3
    s.visual.headlight.diffuse = [0.0] * 3
    s.visual.headlight.specular = [0.0] * 3
    light = s.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1])
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    light.diffuse, light.specular, light.ambient = [0.0] * 3, [0.0] * 3, [AMBIENT] * 3
    light.castshadow = False
    return s


def look_along_minus_x(spec, distance: float, target=(0.0, 0.1, 0.1), fovy: float = 30.0):
    """A camera ``distance`` [m] in front of ``target`` on +x, image right = world +y, up = +z."""
    cam = spec.worldbody.add_camera(name="c", pos=[target[0] + distance, target[1], target[2]])
    cam.quat = quat_wxyz(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    cam.fovy = fovy


def render(spec, size: int = 64) -> np.ndarray:
    """(size, size, 3) uint8 sRGB RGB picture of camera "c"."""
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    r = mujoco.Renderer(m, size, size)
    try:
        opt = mujoco.MjvOption()
        opt.geomgroup[COLLISION_GROUP] = 0
        r.update_scene(d, camera="c", scene_option=opt)
        return srgb(np.asarray(r.render()))
    finally:
        r.close()


def test_a_grain_textured_object_has_its_colour_as_kbtool_renders_it():
    # kbtool's renderer: sRGB(albedo * light); the grain scales the albedo, so the
    # hue and saturation of every pixel are the colour's (the colour histograms' cue)
    import cv2

    color = [0.15, 0.55, 0.20, 1.0]  # the tea bottle's
    s = lit_spec()
    rgba = add_material(s, "box", color, extent=0.2, seed=3)
    assert rgba == WHITE  # the geom must not multiply the texture by its colour again
    s.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1], pos=[0, 0.1, 0.1], rgba=rgba,
        material="mat/box",
    )  # fmt: skip
    look_along_minus_x(s, 1.0)
    img = render(s)[24:40, 24:40].reshape(-1, 3)
    expected = np.power(np.asarray(color[:3]) * AMBIENT, 1 / 2.2) * 255.0
    hsv = cv2.cvtColor(img[None].astype(np.uint8), cv2.COLOR_RGB2HSV)[0].astype(float)
    want = cv2.cvtColor(np.rint(expected)[None, None].astype(np.uint8), cv2.COLOR_RGB2HSV)[0, 0]
    assert np.all(np.abs(hsv[:, 0] - want[0]) <= 2)
    assert np.all(np.abs(hsv[:, 1] - want[1]) <= 8), (np.median(hsv[:, 1]), want[1])
    assert abs(np.median(hsv[:, 2]) - want[2]) < 0.2 * want[2]  # grain: +-35 % of the albedo


def test_triplanar_coordinates_sample_the_image_as_kbtools_renderer_does():
    # each face's interpolated (u, v), looked up as MuJoCo does (first row at v = 0),
    # gives image_albedo's texel at random points of random faces
    import trimesh

    rng = np.random.default_rng(5)
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=24)
    image = rng.uniform(size=(16, 32, 3))
    size = (0.07, 0.05)
    uv, index = triplanar_uv(mesh.vertices, mesh.faces, size)
    faces = rng.integers(0, len(mesh.faces), 200)
    w = rng.dirichlet(np.ones(3), size=200) * 0.98 + 0.02 / 3  # off the edges
    points = np.einsum("ij,ijk->ik", w, mesh.vertices[mesh.faces[faces]])
    uv_at = np.einsum("ij,ijk->ik", w, uv[index[faces]])
    h, wd = image.shape[:2]
    col = np.floor((uv_at[:, 0] % 1.0) * wd).astype(int) % wd
    row = np.floor((uv_at[:, 1] % 1.0) * h).astype(int) % h
    reference = image_albedo(points, mesh.face_normals[faces], image, size)
    same = np.all(np.isclose(image[row, col], reference), axis=1)
    assert same.mean() > 0.97  # a texel boundary may fall between the two roundings


def test_a_texture_image_is_drawn_upright_and_unmirrored():
    import trimesh

    s = lit_spec()
    img = np.zeros((64, 64, 3), np.uint8)
    img[:32, :, 2] = 230  # BGR: red top half
    img[32:, :, 0] = 230  # blue bottom half
    img[:, :16, 1] = 230  # a green strip on the left (+y grows to the right)
    add_material(s, "box", [0.5, 0.5, 0.5, 1.0], image=img)
    body = s.worldbody.add_body(name="b")
    mesh = trimesh.creation.box(extents=[0.2, 0.2, 0.2])
    mesh.apply_translation([0.0, 0.1, 0.1])  # the face x = 0.1 spans y, z in [0, 0.2]
    add_textured_mesh(s, body, "box", mesh, (0.2, 0.2), 0)
    look_along_minus_x(s, 1.0)
    px = render(s).astype(int)
    top, bottom, left, right = px[24, 38], px[40, 38], px[28, 22], px[28, 40]
    assert top[0] > top[2] + 100 and bottom[2] > bottom[0] + 100
    assert left[1] > 100 and right[1] < 60


def test_the_knowledges_texture_image_is_mapped_in_the_scene(tmp_path, kitchen_copy):
    # the bar counter given a blue tile image (as kbtool render shows it): its top is blue
    kb_dir = kitchen_copy
    texture_the_counter(kb_dir)
    tiles = np.zeros((32, 32, 3), np.uint8)
    tiles[..., 0] = 230  # blue in BGR
    write_color(kb_dir / "tiles.png", tiles)
    kb = load_knowledge(kb_dir)
    s = lit_spec()
    add_scene(s, kb, tmp_path)
    top = kb.instance("bar_counter").T_world_object[:3, 3]
    lo, hi = kb.geometry("bar_counter").bounds()
    z = top[2] + hi[2]
    cam = s.worldbody.add_camera(name="c", pos=[top[0], top[1], z + 0.5])  # looking down
    cam.fovy = 20.0
    m_geoms = [g for g in s.geoms if g.material == "mat/bar_counter"]
    textured = [g for g in m_geoms if g.group != COLLISION_GROUP]
    assert len(textured) == 1 and list(textured[0].rgba) == WHITE
    px = render(s)[32, 32].astype(int)
    assert px[2] > px[0] + 60  # blue, not the counter's brown
