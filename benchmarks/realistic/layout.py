"""Scene layout of the realistic benchmark: furniture, objects, lights, camera sequence.

Pure numpy (no Blender): everything here is drawn from a seeded
``np.random.Generator`` and serialised to a JSON scene specification that
``blender_scene.py`` builds and renders.  Frames follow the kitchen knowledge
(``knowledge/kitchen``): the world frame is the kitchen's, the cup and the tea
bottle stand on the bar counter's top (z = 0.90 m) and the camera is a head
stereo pair with the kitchen sample's baseline (7 cm) and focal length
(450 px at 640 px wide), scaled to the chosen resolution.

What the knowledge does not model, and this scene has: an overhanging counter
top (4 cm) with two grooves across it and a dark edge band, a recessed cabinet
on four legs with a plinth, a tiled floor and a tiled back wall, a glossy glaze
on the cup, a dark glass tea bottle with a paper label, and unknown clutter:
pybullet_data's handled mug glazed the cup's red (the cup's colour and
silhouette: 8.2 cm across, 10 cm tall), a red can and a red bowl.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: The bar counter of knowledge/kitchen/environment.yaml: centre of its footprint [m].
COUNTER_XY = (1.05, 0.80)
#: Its modelled box (x depth, y width, height) [m] and the top the objects stand on.
COUNTER_SIZE = (0.5, 1.0, 0.9)
COUNTER_TOP = 0.90
#: Unmodelled detail: the top overhangs the modelled box and is this thick [m].
OVERHANG = 0.04
TOP_THICKNESS = 0.03
#: The kitchen sample's stereo baseline [m] and focal length at 640 px [px].
BASELINE = 0.07
FOCAL_640 = 450.0
#: The targets (kitchen instance name -> BOP obj_id, as in the knowledge).
TARGETS = {"cup": 1, "tea_bottle": 2}
#: Clutter (unknown to the knowledge): name -> footprint radius [m].
CLUTTER = {"red_mug": 0.045, "red_can": 0.033, "red_bowl": 0.07}
FOOTPRINT = {"cup": 0.045, "tea_bottle": 0.04, **CLUTTER}
#: Two lights: key area light strength [W], colour and world (ambient) strength.
LIGHTS = {
    "normal": {"power": 220.0, "color": [1.0, 1.0, 1.0], "ambient": 0.35},
    "dim": {"power": 45.0, "color": [1.0, 0.72, 0.42], "ambient": 0.06},
}
#: The wrong camera prior of the self-localisation column: translation [m] and rotation [deg].
PRIOR_ERROR = (0.05, 3.0)


@dataclass
class Scene:
    """One drawn scene: object poses and a camera sequence.

    Attributes:
        poses: instance name -> (4, 4) T_world_object [m]; the object frame sits at
            the centre of its base, +z up (as the kitchen knowledge's objects).
        cameras: (F, 4, 4) T_world_cam of the left camera per frame, OpenCV optical
            frame (x right, y down, z forward) [m].
        prior_offset: (6,) the wrong camera prior as kbtool's
            ``--camera-prior-offset``: dx, dy, dz [m], droll, dpitch, dyaw [deg].
    """

    poses: dict[str, np.ndarray]
    cameras: np.ndarray
    prior_offset: np.ndarray = field(default_factory=lambda: np.zeros(6))


def intrinsics(width: int, height: int) -> np.ndarray:
    """(3, 3) K of the head camera at this resolution (pixel centres at integers) [px]."""
    f = FOCAL_640 * width / 640.0
    return np.array([[f, 0.0, (width - 1) / 2], [0.0, f, (height - 1) / 2], [0.0, 0.0, 1.0]])


def yaw_pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """(4, 4) pose at (x, y, z) [m] turned by ``yaw`` [rad] about +z."""
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = [x, y, z]
    return T


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4, 4) T_world_cam of an optical-frame camera at ``eye`` looking at ``target`` [m]."""
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], axis=1)
    T[:3, 3] = eye
    return T


def _targets_in_sight(xy: dict[str, tuple[float, float]]) -> bool:
    """Whether nothing stands in front of a target (the camera looks along +x).

    The targets are 12 cm apart sideways, and no clutter is nearer the camera than a
    target within 11 cm of its line of sight: each target is seen mostly whole.
    """
    if abs(xy["cup"][1] - xy["tea_bottle"][1]) < 0.12:
        return False
    return not any(
        xy[c][0] < xy[t][0] and abs(xy[c][1] - xy[t][1]) < 0.11 for c in CLUTTER for t in TARGETS
    )


def place_objects(rng: np.random.Generator, min_gap: float = 0.02) -> dict[str, np.ndarray]:
    """Targets and clutter at random on the counter top, footprints ``min_gap`` [m] apart.

    The targets stay in the front 30 cm of the top (where the head camera sees them
    whole); clutter may stand anywhere on it, also behind them.
    """
    cx, cy = COUNTER_XY
    hx = COUNTER_SIZE[0] / 2
    names = [*TARGETS, *CLUTTER]
    while True:
        xy = {}
        for n in names:
            r = FOOTPRINT[n]
            x_hi = cx - hx + 0.30 if n in TARGETS else cx + hx - r
            xy[n] = (rng.uniform(cx - hx + r + 0.02, x_hi), rng.uniform(cy - 0.3, cy + 0.3))
        if _targets_in_sight(xy) and all(
            np.hypot(xy[a][0] - xy[b][0], xy[a][1] - xy[b][1])
            > FOOTPRINT[a] + FOOTPRINT[b] + min_gap
            for i, a in enumerate(names)
            for b in names[i + 1 :]
        ):
            break
    return {n: yaw_pose(x, y, COUNTER_TOP, rng.uniform(-np.pi, np.pi)) for n, (x, y) in xy.items()}


def camera_sequence(rng: np.random.Generator, target: np.ndarray, frames: int) -> np.ndarray:
    """(F, 4, 4) left-camera poses of a head moving smoothly in front of the counter.

    The head starts 0.5-0.6 m in front of the counter's front face at 1.30-1.45 m,
    walks 25 cm sideways and bobs 3 cm while looking at ``target`` (3,) [m] with a
    little gaze jitter (1 cm).
    """
    x0 = COUNTER_XY[0] - COUNTER_SIZE[0] / 2 - rng.uniform(0.45, 0.6)
    z0 = rng.uniform(1.30, 1.45)
    y0 = target[1] + rng.uniform(-0.15, 0.0)
    s = np.linspace(0.0, 1.0, frames)
    out = np.empty((frames, 4, 4))
    for k, t in enumerate(s):
        eye = np.array(
            [x0 + 0.04 * np.sin(np.pi * t), y0 + 0.25 * t, z0 + 0.03 * np.sin(2 * np.pi * t)]
        )
        out[k] = look_at(eye, target + rng.normal(0.0, 0.01, 3))
    return out


def prior_offset(rng: np.random.Generator) -> np.ndarray:
    """(6,) a camera prior exactly PRIOR_ERROR wrong: dx, dy, dz [m], droll, dpitch, dyaw [deg]."""
    d = rng.normal(size=3)
    a = rng.normal(size=3)
    t, deg = PRIOR_ERROR
    return np.concatenate([d / np.linalg.norm(d) * t, a / np.linalg.norm(a) * deg])


def draw_scene(rng: np.random.Generator, frames: int) -> Scene:
    """Objects on the counter and a camera sequence that looks at the two targets."""
    poses = place_objects(rng)
    target = (poses["cup"][:3, 3] + poses["tea_bottle"][:3, 3]) / 2 + [0.0, 0.0, 0.06]
    return Scene(poses, camera_sequence(rng, target, frames), prior_offset(rng))


def scene_spec(scene: Scene, light: str, width: int, height: int, samples: int) -> dict:
    """The JSON-able specification ``blender_scene.py`` renders (both cameras per frame)."""
    K = intrinsics(width, height)
    return {
        "width": width,
        "height": height,
        "samples": samples,
        "K": K.tolist(),
        "baseline": BASELINE,
        "light": {"name": light, **LIGHTS[light]},
        "counter": {
            "xy": list(COUNTER_XY),
            "size": list(COUNTER_SIZE),
            "overhang": OVERHANG,
            "top_thickness": TOP_THICKNESS,
        },
        "poses": {n: T.tolist() for n, T in scene.poses.items()},
        "cameras": scene.cameras.tolist(),
    }
