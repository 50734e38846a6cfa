"""How the knowledge's objects look in MuJoCo: materials, grain and texture images.

kbtool's own renderer (:mod:`kbtool.scene.shading`) shades a linear albedo
with Lambert light and gamma-encodes the result; MuJoCo's renderer multiplies
texels, material and geom colours as they are (its sRGB colour space changes
nothing there) and :func:`kbtool.simulation.pictures.srgb` gamma-encodes its
output.  So every texel here is linear, and a textured geom carries a white
``rgba``: a geom's own colour would multiply the texture's and square the
object's colour (more saturated and darker than the colour histograms the
knowledge learned on kbtool's renderer).

An object without a texture image gets its colour with the surface grain
kbtool's renderer gives it (value noise, 35 % of the albedo, 12 mm cells) as a
cube texture.  An object with ``appearance.texture`` gets the image as a 2D
texture on a visual copy of its mesh, with texture coordinates that project it
as kbtool's renderer does (triplanar in the object frame, one copy per
``texture_size``, repeating).  This module does not build bodies or contacts
(:mod:`kbtool.simulation.mjcf_scene` does).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.scene.shading import value_noise
from kbtool.simulation.mujoco_import import import_mujoco

#: Texels along one face of an object's cube texture.
GRAIN_TEXELS = 128
#: The surface grain: relative albedo variation and its cell size [m] (as kbtool's renderer).
GRAIN_AMPLITUDE, GRAIN_CELL = 0.35, 0.012
#: The colour of a geom whose material is textured (the texture alone gives its colour).
WHITE = [1.0, 1.0, 1.0, 1.0]
#: The two object axes the image spans on a face whose normal is mostly along x, y, z.
TRIPLANAR_AXES = np.array([[1, 2], [0, 2], [0, 1]])


def grain_texels(color: np.ndarray, extent: float, seed: int) -> bytes:
    """(6 faces of W x W) linear RGB texels [0, 255]: ``color`` (3,) linear with value-noise grain.

    Args:
        color: (3,) linear RGB in [0, 1].
        extent: the object's size [m] one face of the cube texture spans.
        seed: the noise's seed.
    """
    w = GRAIN_TEXELS
    u = (np.arange(w) + 0.5) / w * extent
    uu, vv = np.meshgrid(u, u)
    faces = []
    for f in range(6):
        pts = np.stack([uu.ravel(), vv.ravel(), np.full(w * w, 0.37 * f)], axis=1)
        n = 0.65 * value_noise(pts, GRAIN_CELL, seed + f) + 0.35 * value_noise(
            pts, GRAIN_CELL / 3.0, seed + 11 * f
        )
        faces.append(np.clip(color[None, :] * (1.0 + GRAIN_AMPLITUDE * n)[:, None], 0.0, 1.0))
    return np.rint(np.concatenate(faces) * 255.0).astype(np.uint8).tobytes()


def image_texels(bgr: np.ndarray) -> bytes:
    """(H, W, 3) uint8 sRGB BGR image (as read from a file) -> linear RGB texels [0, 255]."""
    linear = np.power(np.asarray(bgr[..., ::-1], dtype=np.float64) / 255.0, 2.2)
    return np.rint(linear * 255.0).astype(np.uint8).tobytes()


def triplanar_uv(
    vertices: np.ndarray, faces: np.ndarray, size: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Texture coordinates that project an image on a mesh as kbtool's renderer does.

    Each face takes the plane of its normal's largest object-frame component
    (x: y-z, y: x-z, z: x-y); the image's width covers ``size[0]`` [m] along the
    first axis, its height ``size[1]`` along the second, top row at the high end.

    Args:
        vertices: (V, 3) object-frame vertices [m].
        faces: (F, 3) vertex indices.
        size: (width, height) [m] of one copy of the image.

    Returns:
        (3F, 2) texture coordinates (repeating past [0, 1]) and (F, 3) their indices.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    axes = TRIPLANAR_AXES[np.argmax(np.abs(normals), axis=1)]  # (F, 2)
    corners = v[f]  # (F, 3, 3)
    a = np.take_along_axis(corners, axes[:, None, :1], axis=2)[..., 0]  # (F, 3)
    b = np.take_along_axis(corners, axes[:, None, 1:], axis=2)[..., 0]
    # MuJoCo puts the image's first row at v = 0; kbtool's renderer puts it at the high end
    uv = np.stack([a / size[0], 1.0 - b / size[1]], axis=-1).reshape(-1, 2)
    return uv, np.arange(3 * len(f)).reshape(-1, 3)


def add_material(
    spec: Any,
    name: str,
    rgba: list[float],
    extent: float = 0.0,
    seed: int = 0,
    image: np.ndarray | None = None,
) -> list[float]:
    """A matt material ``mat/<name>`` (plastic and ceramic, not polished metal).

    Args:
        spec: the MuJoCo spec.
        name: the instance's name.
        rgba: its linear colour and opacity.
        extent: with a size [m] (the object's), the colour is a cube texture with
            the grain kbtool's own renderer gives surfaces; 0: plain colour.
        seed: the grain's seed.
        image: (H, W, 3) uint8 BGR texture image: a 2D texture instead (for
            geoms whose mesh has :func:`triplanar_uv` coordinates).

    Returns:
        The ``rgba`` the material's geoms must carry (white when textured).
    """
    mujoco = import_mujoco()
    mat = spec.add_material(name=f"mat/{name}")
    mat.specular = 0.1
    mat.shininess = 0.1
    if image is None and extent <= 0.0:
        mat.rgba = rgba
        return rgba
    tex = spec.add_texture(name=f"tex/{name}")
    tex.nchannel = 3
    tex.colorspace = mujoco.mjtColorSpace.mjCOLORSPACE_LINEAR
    if image is None:
        tex.type = mujoco.mjtTexture.mjTEXTURE_CUBE
        tex.width, tex.height = GRAIN_TEXELS, 6 * GRAIN_TEXELS  # six faces one above the other
        tex.data = grain_texels(np.asarray(rgba[:3]), extent, seed)
    else:
        tex.type = mujoco.mjtTexture.mjTEXTURE_2D
        tex.height, tex.width = int(image.shape[0]), int(image.shape[1])
        tex.data = image_texels(image)
    mat.rgba = WHITE
    textures = [""] * int(mujoco.mjtTextureRole.mjNTEXROLE)
    textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = tex.name
    mat.textures = textures
    return [*WHITE[:3], float(rgba[3])]


def add_textured_mesh(
    spec: Any,
    body: Any,
    name: str,
    mesh: Any,
    size: tuple[float, float],
    group: int,
) -> Any:
    """A visual-only geom of ``mesh`` (object frame) with the material ``mat/<name>``'s image.

    Args:
        spec: the MuJoCo spec.
        body: the object's body.
        name: the instance's name.
        mesh: its trimesh mesh, object frame [m].
        size: (width, height) [m] of one copy of the image.
        group: the geom group pictures show.
    """
    mujoco = import_mujoco()
    uv, index = triplanar_uv(mesh.vertices, mesh.faces, size)
    m = spec.add_mesh(name=f"obj/{name}/textured")
    m.uservert = np.asarray(mesh.vertices, dtype=float).reshape(-1).tolist()
    m.userface = np.asarray(mesh.faces, dtype=int).reshape(-1).tolist()
    m.usertexcoord = uv.reshape(-1).tolist()
    m.userfacetexcoord = index.reshape(-1).tolist()
    geom = body.add_geom(contype=0, conaffinity=0, group=group, rgba=WHITE)
    geom.type = mujoco.mjtGeom.mjGEOM_MESH
    geom.meshname = m.name
    geom.material = f"mat/{name}"
    geom.mass = 0.0
    return geom
