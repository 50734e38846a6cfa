"""Surface colour and light: albedo with a procedural texture, Lambert shading, shadows, sensor.

The texture is value noise fixed in each object's own frame, so it moves with
the object and looks the same from both cameras of a stereo pair: it gives
KLT corners and stereo correlation something real to lock on to.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from kbtool.errors import UsageError
from kbtool.io.finite import finite_array, finite_float
from kbtool.scene.renderables import RenderScene

_PRIMES = np.array([73856093, 19349663, 83492791], dtype=np.uint64)


@dataclass(frozen=True)
class Lighting:
    """A directional light plus ambient light.

    Attributes:
        direction: (3,) world-frame direction towards the light (normalised on use).
        intensity: strength of the directional light.
        ambient: strength of the ambient light.
        color: (3,) linear RGB tint of both lights (e.g. warm: [1.0, 0.8, 0.55]).
        shadows: cast shadows from the directional light.
    """

    direction: tuple[float, float, float] = (-0.4, 0.3, 1.0)
    intensity: float = 0.85
    ambient: float = 0.35
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shadows: bool = True

    def __post_init__(self) -> None:
        """Refuse a light that cannot shade: non-finite, a zero direction, negative or all dark.

        Raises:
            UsageError: ``light-dir``, ``light-intensity``, ``ambient`` or
                ``light-color`` is degenerate (code ``degenerate-light``).
        """
        d = finite_array(
            self.direction, what="light direction", shape=(3,), key="--light-dir", error=UsageError
        )
        if np.linalg.norm(d) < 1e-9:
            raise _dark(
                "the light direction is the zero vector",
                "--light-dir",
                "give a direction towards the light, e.g. -0.4,0.3,1",
            )
        c = finite_array(
            self.color, what="light colour", shape=(3,), key="--light-color", error=UsageError
        )
        i = finite_float(
            self.intensity, what="light intensity", key="--light-intensity", error=UsageError
        )
        a = finite_float(self.ambient, what="ambient light", key="--ambient", error=UsageError)
        if i < 0 or a < 0 or np.any(c < 0):
            raise _dark(
                "light intensity, ambient and colour cannot be negative",
                "--light-color",
                "use values >= 0",
            )
        if i + a <= 0 or not np.any(c > 0):
            raise _dark(
                "the light is off (no intensity, no ambient or a black colour): every "
                "image would be black",
                "--light-intensity",
                "give a positive --light-intensity or --ambient and a non-black colour",
            )


def _dark(problem: str, key: str, hint: str) -> UsageError:
    return UsageError(problem, key=key, code="degenerate-light", hint=hint)


@dataclass(frozen=True)
class Sensor:
    """The camera's imperfections.

    Attributes:
        noise: std of Gaussian pixel noise [8-bit levels].
        blur: std of the Gaussian blur [px] (0 for none).
        brightness: gain applied before quantisation.
        depth_noise: std of depth noise [m].
    """

    noise: float = 2.0
    blur: float = 0.6
    brightness: float = 1.0
    depth_noise: float = 0.0


@dataclass(frozen=True)
class Texture:
    """The procedural surface texture.

    Attributes:
        amplitude: relative albedo variation (0 for plain colours).
        cell: size of the coarse noise cells [m]; a finer octave is added.
        seed: texture seed (the same texture in every frame of a set).
    """

    amplitude: float = 0.35
    cell: float = 0.012
    seed: int = 7


def _hash01(cells: np.ndarray, seed: int) -> np.ndarray:
    """Uniform [0, 1) values from integer lattice cells (N, 3)."""
    c = cells.astype(np.int64).astype(np.uint64)
    h = (c * _PRIMES).sum(axis=1, dtype=np.uint64) ^ np.uint64(
        (int(seed) * 2654435761) & 0xFFFFFFFF
    )
    h ^= h >> np.uint64(13)
    h *= np.uint64(0x5BD1E995)
    h ^= h >> np.uint64(15)
    return (h & np.uint64(0xFFFFFF)).astype(np.float64) / float(0x1000000)


@lru_cache(maxsize=16)
def _lattice(seed: int) -> np.ndarray:
    """A periodic (64, 64, 64) table of uniform values, the noise's lattice."""
    return np.random.default_rng(seed).random((_PERIOD, _PERIOD, _PERIOD), dtype=np.float32)


_PERIOD = 64


def value_noise(points: np.ndarray, cell: float, seed: int) -> np.ndarray:
    """Smooth value noise in [-1, 1] (trilinear over a periodic random lattice).

    Args:
        points: (N, 3) positions [m].
        cell: lattice spacing [m].
        seed: noise seed.

    Returns:
        (N,) float64.
    """
    table = _lattice(int(seed))
    p = points / cell
    base = np.floor(p)
    f = p - base
    f = f * f * (3 - 2 * f)
    i = base.astype(np.int64) % _PERIOD
    j = (i + 1) % _PERIOD
    fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
    x0, y0, z0 = i[:, 0], i[:, 1], i[:, 2]
    x1, y1, z1 = j[:, 0], j[:, 1], j[:, 2]
    c00 = table[x0, y0, z0] * (1 - fx) + table[x1, y0, z0] * fx
    c10 = table[x0, y1, z0] * (1 - fx) + table[x1, y1, z0] * fx
    c01 = table[x0, y0, z1] * (1 - fx) + table[x1, y0, z1] * fx
    c11 = table[x0, y1, z1] * (1 - fx) + table[x1, y1, z1] * fx
    c0 = c00 * (1 - fy) + c10 * fy
    c1 = c01 * (1 - fy) + c11 * fy
    return 2.0 * (c0 * (1 - fz) + c1 * fz) - 1.0


def _hsv_to_rgb(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """OpenCV 8-bit HSV (H 0-180, S and V 0-255) to display RGB in [0, 1]."""
    h6 = (h / 30.0) % 6.0
    s1, v1 = s / 255.0, v / 255.0
    c = v1 * s1
    x = c * (1 - np.abs(h6 % 2 - 1))
    m = v1 - c
    z = np.zeros_like(h6)
    sector = np.floor(h6).astype(int)
    table = [(c, x, z), (x, c, z), (z, c, x), (z, x, c), (x, z, c), (c, z, x)]
    rgb = np.zeros(h.shape + (3,))
    for k, (r, g, b) in enumerate(table):
        sel = sector == k
        rgb[sel] = np.stack([r[sel], g[sel], b[sel]], axis=-1)
    return rgb + m[..., None]


def histogram_albedo(
    points_obj: np.ndarray, bins: tuple[int, int, int], values: np.ndarray, cell: float, seed: int
) -> np.ndarray:
    """Linear RGB albedo whose colours follow a histogram, one colour per texture cell.

    Args:
        points_obj: (N, 3) object-frame points [m].
        bins: (h, s, v) bin counts; values may carry 2 extra achromatic bins.
        values: histogram values.
        cell: texture cell size [m].
        seed: texture seed.
    """
    hb, sb, vb = bins
    cells = np.floor(points_obj / cell)
    u = _hash01(cells, seed)
    cdf = np.cumsum(values) / np.sum(values)
    k = np.minimum(np.searchsorted(cdf, u, side="right"), len(values) - 1)
    ju, jv, jw = (_hash01(cells, seed + i) for i in (1, 2, 3))
    n_chroma = hb * sb * vb
    hi, rest = np.divmod(np.minimum(k, n_chroma - 1), sb * vb)
    si, vi = np.divmod(rest, vb)
    h = (hi + ju) * 180.0 / hb
    s = (si + jv) * 256.0 / sb
    v = (vi + jw) * 256.0 / vb
    rgb = _hsv_to_rgb(h, np.minimum(s, 255), np.minimum(v, 255))
    rgb[k == n_chroma] = 0.85  # white bin
    rgb[k > n_chroma] = 0.06  # black bin
    return np.power(np.clip(rgb, 0, 1), 2.2)


def image_albedo(
    points_obj: np.ndarray, normals_obj: np.ndarray, image: np.ndarray, size: tuple[float, float]
) -> np.ndarray:
    """Albedo sampled from a texture image by triplanar projection (repeating).

    Args:
        points_obj: (N, 3) object-frame points [m].
        normals_obj: (N, 3) object-frame normals; the dominant axis picks the plane.
        image: (H, W, 3) linear RGB texture.
        size: surface size [m] of one copy of the image (width, height).
    """
    axis = np.argmax(np.abs(normals_obj), axis=1)
    planes = np.array([[1, 2], [0, 2], [0, 1]])[axis]
    a = np.take_along_axis(points_obj, planes[:, :1], axis=1)[:, 0]
    b = np.take_along_axis(points_obj, planes[:, 1:], axis=1)[:, 0]
    h, w = image.shape[:2]
    u = np.floor((a / size[0]) % 1.0 * w).astype(int) % w
    v = np.floor((1.0 - (b / size[1]) % 1.0) * h).astype(int) % h
    return image[v, u]


def albedo(
    scene: RenderScene,
    owner: np.ndarray,
    points: np.ndarray,
    texture: Texture,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """Linear RGB albedo of hit points.

    Args:
        scene: the scene.
        owner: (N,) renderable index of each hit.
        points: (N, 3) world hit points [m].
        texture: the procedural texture.
        normals: (N, 3) world normals (needed for texture images).

    Returns:
        (N, 3) float64 in [0, 1].
    """
    out = np.zeros((len(owner), 3))
    for i in np.unique(owner):
        sel = owner == i
        item = scene.items[i]
        p_obj = points[sel] @ item.T_object_world[:3, :3].T + item.T_object_world[:3, 3]
        if item.texture is not None and normals is not None:
            n_obj = normals[sel] @ item.T_object_world[:3, :3].T
            base = image_albedo(p_obj, n_obj, item.texture, item.texture_size)
        elif item.histogram is not None:
            base = histogram_albedo(
                p_obj, item.histogram[0], item.histogram[1], texture.cell * 1.5, texture.seed + i
            )
        else:
            base = np.broadcast_to(item.color, (len(p_obj), 3))
        n = 0.65 * value_noise(p_obj, texture.cell, texture.seed + 31 * i) + 0.35 * value_noise(
            p_obj, texture.cell / 3.0, texture.seed + 17 * i
        )
        out[sel] = np.clip(base * (1.0 + texture.amplitude * n)[:, None], 0.0, 1.0)
    return out


def lambert(
    normals: np.ndarray, view_dirs: np.ndarray, lighting: Lighting, lit: np.ndarray
) -> np.ndarray:
    """Light reaching each hit, as (N, 3) linear RGB gains.

    Args:
        normals: (N, 3) unit face normals, world frame.
        view_dirs: (N, 3) unit ray directions (camera to surface).
        lighting: the lights.
        lit: (N,) bool, False where the point is in shadow.
    """
    light = np.asarray(lighting.direction, dtype=np.float64)
    light = light / np.linalg.norm(light)
    n = np.where((np.einsum("ij,ij->i", normals, view_dirs) > 0)[:, None], -normals, normals)
    diffuse = np.clip(n @ light, 0.0, None) * lit
    gain = lighting.ambient + lighting.intensity * diffuse
    return gain[:, None] * np.asarray(lighting.color, dtype=np.float64)


def to_srgb8(linear: np.ndarray, sensor: Sensor, rng: np.random.Generator) -> np.ndarray:
    """Linear RGB image (H, W, 3) to a noisy, blurred 8-bit BGR image."""
    import cv2

    srgb: np.ndarray = np.power(np.clip(linear * sensor.brightness, 0.0, 1.0), 1 / 2.2) * 255.0
    if sensor.blur > 0:
        srgb = cv2.GaussianBlur(srgb, (0, 0), sensor.blur)
    if sensor.noise > 0:
        srgb = srgb + rng.normal(0.0, sensor.noise, size=srgb.shape)
    return np.clip(np.rint(srgb), 0, 255).astype(np.uint8)[..., ::-1].copy()
