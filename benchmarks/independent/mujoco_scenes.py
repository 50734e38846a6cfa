"""Table scenes rendered by MuJoCo (not by kbtool): a handled mug, a green bottle, a red box.

Each scene is drawn at random and on its own (independent frames): the three
objects stand at random positions and headings on a speckled table, and the
camera looks at them from a random pose 0.55-0.95 m away, 30-60 degrees
above the table.  Two lights: ``normal`` (white) and ``dim`` (dim and warm).
Each scene is written as a kbtool RGB-D set (BOP layout, depth with noise) and
a stereo set (left/right, 6 cm baseline, ROS calibration files), both with
the camera poses and the ground truth.

MuJoCo renders headless through EGL (``MUJOCO_GL=egl``) or OSMesa.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
if os.environ["MUJOCO_GL"] == "osmesa":
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

HERE = Path(__file__).resolve().parent
MUG_MESH = HERE / "knowledge" / "meshes" / "mug.obj"

W, H, FOVY = 640, 480, 50.0
BASELINE = 0.06
TABLE_TOP = 0.75
TABLE_HALF = (0.5, 0.35)
MUG_RGBA = "0.75 0.12 0.10 1"
BOTTLE_RADIUS, BOTTLE_HEIGHT = 0.041, 0.20
BOX_SIZE = (0.07, 0.09, 0.11)

LIGHTS = {
    "normal": dict(diffuse="0.75 0.75 0.75", ambient="0.30 0.30 0.30", head="0.25 0.25 0.25"),
    "dim": dict(diffuse="0.33 0.25 0.15", ambient="0.12 0.09 0.06", head="0.08 0.06 0.04"),
}


#: The unmodelled table of ``detail`` scenes: its top slab's thickness, the apron's inset
#: under it, the legs' half width, the groove's half width and depth [m].
SLAB, INSET, LEG, GROOVE = 0.04, 0.06, 0.025, (0.004, 0.012)


def table_xml(detail: bool) -> str:
    """The table's geoms: the modelled box, or a table the knowledge models only in outline.

    With ``detail`` the top slab keeps the modelled outline and height, but the
    rest is what the knowledge does not model: the slab overhangs an apron
    ``INSET`` in from its edge (an undercut, its lower edge a second outline),
    four legs, a groove across the top, a wall behind the table and floor tiles
    with dark joints.  These are the unmodelled edges and planes self-localisation
    must not lock onto.
    """
    hx, hy = TABLE_HALF
    if not detail:
        return (
            f'<geom name="table" type="box" size="{hx} {hy} {TABLE_TOP / 2}" '
            f'pos="0 0 {TABLE_TOP / 2}" material="table"/>'
        )
    gw, gd = GROOVE
    top = TABLE_TOP - SLAB / 2
    # the top slab in two halves with a groove between them (at x = 0.1), over a filler
    xa, xb = -hx, 0.1 - gw
    xc, xd = 0.1 + gw, hx
    geoms = [
        f'<geom name="table" type="box" size="{(xb - xa) / 2} {hy} {SLAB / 2}" '
        f'pos="{(xa + xb) / 2} 0 {top}" material="table"/>',
        f'<geom type="box" size="{(xd - xc) / 2} {hy} {SLAB / 2}" '
        f'pos="{(xc + xd) / 2} 0 {top}" material="table"/>',
        f'<geom type="box" size="{gw} {hy} {(SLAB - gd) / 2}" '
        f'pos="0.1 0 {TABLE_TOP - SLAB + (SLAB - gd) / 2}" rgba="0.2 0.15 0.1 1"/>',
        f'<geom type="box" size="{hx - INSET} {hy - INSET} 0.04" '
        f'pos="0 0 {TABLE_TOP - SLAB - 0.04}" rgba="0.45 0.34 0.22 1"/>',
    ]
    for sx in (-1, 1):
        for sy in (-1, 1):
            geoms.append(
                f'<geom type="box" size="{LEG} {LEG} {(TABLE_TOP - SLAB) / 2}" '
                f'pos="{sx * (hx - INSET)} {sy * (hy - INSET)} {(TABLE_TOP - SLAB) / 2}" '
                'rgba="0.3 0.22 0.15 1"/>'
            )
    geoms.append('<geom type="box" size="0.02 2.0 1.2" pos="1.1 0 1.2" rgba="0.8 0.8 0.75 1"/>')
    for k in range(-8, 9):  # tile joints: dark lines on the floor, 0.3 m apart
        geoms.append(
            f'<geom type="box" size="0.004 4 0.0005" pos="{0.3 * k} 0 0.0005" '
            'rgba="0.15 0.15 0.15 1" contype="0" conaffinity="0"/>'
        )
        geoms.append(
            f'<geom type="box" size="4 0.004 0.0005" pos="0 {0.3 * k} 0.0005" '
            'rgba="0.15 0.15 0.15 1" contype="0" conaffinity="0"/>'
        )
    return "\n    ".join(geoms)


def scene_xml(light: str, detail: bool = False) -> str:
    """The MuJoCo model: floor, textured table, mug, bottle and box as mocap bodies.

    Args:
        light: a key of ``LIGHTS``.
        detail: the table with unmodelled detail (:func:`table_xml`).
    """
    li = LIGHTS[light]
    bx, by, bz = (s / 2 for s in BOX_SIZE)
    return f"""
<mujoco model="kbtool_independent">
  <compiler meshdir="{MUG_MESH.parent}"/>
  <visual>
    <headlight ambient="{li["head"]}" diffuse="{li["head"]}" specular="0 0 0"/>
    <quality shadowsize="2048"/>
    <map znear="0.01" zfar="20"/>
  </visual>
  <asset>
    <mesh name="mug" file="{MUG_MESH.name}" inertia="shell"/>
    <texture name="wood" type="2d" builtin="flat" width="512" height="512"
             rgb1="0.62 0.48 0.33" mark="random" random="0.08" markrgb="0.35 0.25 0.15"/>
    <material name="table" texture="wood" texrepeat="3 3"/>
    <texture name="floor" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.45 0.45 0.47" rgb2="0.38 0.38 0.40"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.4 -0.6 2.6" dir="-0.15 0.25 -1" directional="false"
           diffuse="{li["diffuse"]}" ambient="{li["ambient"]}" specular="0.1 0.1 0.1"
           castshadow="true"/>
    <geom type="plane" size="4 4 0.1" material="floor"/>
    {table_xml(detail)}
    <body name="mug" mocap="true">
      <geom name="mug" type="mesh" mesh="mug" rgba="{MUG_RGBA}" contype="0" conaffinity="0"/>
    </body>
    <body name="bottle" mocap="true">
      <geom name="bottle" type="cylinder" size="{BOTTLE_RADIUS} {BOTTLE_HEIGHT / 2 - 0.01}"
            pos="0 0 {BOTTLE_HEIGHT / 2 - 0.01}" rgba="0.15 0.55 0.20 1" group="1"
            contype="0" conaffinity="0"/>
      <geom type="cylinder" size="0.015 0.01" pos="0 0 {BOTTLE_HEIGHT - 0.01}"
            rgba="0.9 0.9 0.9 1" group="1" contype="0" conaffinity="0"/>
    </body>
    <body name="box" mocap="true">
      <geom name="box" type="box" size="{bx} {by} {bz}" pos="0 0 {bz}" rgba="{MUG_RGBA}"
            group="1" contype="0" conaffinity="0"/>
    </body>
    <camera name="left" pos="0 0 1" xyaxes="1 0 0 0 1 0" fovy="{FOVY}"/>
    <camera name="right" pos="0 0 1" xyaxes="1 0 0 0 1 0" fovy="{FOVY}"/>
  </worldbody>
</mujoco>
"""


@dataclass
class Scene:
    """One drawn scene.

    Attributes:
        poses: object name -> (4, 4) world pose [m].
        T_world_cam: (4, 4) left camera pose, OpenCV optical frame (z forward, y down).
    """

    poses: dict[str, np.ndarray]
    T_world_cam: np.ndarray


def intrinsics() -> np.ndarray:
    """(3, 3) K of MuJoCo's symmetric-frustum camera (pixel centres at integers)."""
    f = (H / 2) / np.tan(np.radians(FOVY) / 2)
    return np.array([[f, 0, (W - 1) / 2], [0, f, (H - 1) / 2], [0, 0, 1.0]])


def _yaw_pose(x: float, y: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = [x, y, TABLE_TOP]
    return T


def _look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], axis=1)
    T[:3, 3] = eye
    return T


def draw_scene(rng: np.random.Generator) -> Scene:
    """Random object poses (12 cm apart at least) and a random camera looking at them."""
    while True:
        xy = np.column_stack([rng.uniform(-0.25, 0.25, 3), rng.uniform(-0.2, 0.2, 3)])
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)[np.triu_indices(3, 1)]
        if d.min() > 0.12:
            break
    yaws = rng.uniform(-np.pi, np.pi, 3)
    poses = {n: _yaw_pose(*xy[k], yaws[k]) for k, n in enumerate(("mug", "bottle", "box"))}
    target = np.array([*xy.mean(axis=0), TABLE_TOP + 0.05]) + rng.normal(0, 0.03, 3)
    dist = rng.uniform(0.55, 0.95)
    elev = np.radians(rng.uniform(30, 60))
    azim = np.radians(180 + rng.uniform(-45, 45))  # from the table's -x side
    eye = target + dist * np.array(
        [np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)]
    )
    return Scene(poses, _look_at(eye, target))


class Renderer:
    """MuJoCo renderer of the benchmark scene under one light."""

    def __init__(self, light: str, detail: bool = False) -> None:
        import mujoco

        self.mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(scene_xml(light, detail))
        self.data = mujoco.MjData(self.model)
        self.r = mujoco.Renderer(self.model, H, W)
        self.opt = mujoco.MjvOption()

    def _place(self, scene: Scene, right: bool) -> None:
        mj = self.mj
        for k, name in enumerate(("mug", "bottle", "box")):
            T = scene.poses[name]
            self.data.mocap_pos[k] = T[:3, 3]
            q = np.zeros(4)
            mj.mju_mat2Quat(q, T[:3, :3].reshape(-1))
            self.data.mocap_quat[k] = q
        for cam, offset in (("left", 0.0), ("right", BASELINE)):
            T = scene.T_world_cam.copy()
            T[:3, 3] += offset * T[:3, 0]
            cid = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_CAMERA, cam)
            self.model.cam_pos[cid] = T[:3, 3]
            R_mj = T[:3, :3] @ np.diag([1.0, -1.0, -1.0])  # optical -> MuJoCo (y up, -z forward)
            q = np.zeros(4)
            mj.mju_mat2Quat(q, R_mj.reshape(-1))
            self.model.cam_quat[cid] = q
        mj.mj_forward(self.model, self.data)

    def render(
        self, scene: Scene, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, float]]:
        """Left BGR, right BGR, depth [m] (noisy), visible masks and visible fractions."""
        self._place(scene, False)
        out = []
        for cam in ("left", "right"):
            self.r.update_scene(self.data, cam)
            out.append(self.r.render()[..., ::-1].copy())
        self.r.enable_depth_rendering()
        self.r.update_scene(self.data, "left")
        depth = self.r.render().astype(np.float32)
        self.r.disable_depth_rendering()
        # Kinect-like noise: 1.5 mm at 1 m, growing with the square of the distance
        depth = depth + rng.normal(0, 1, depth.shape).astype(np.float32) * 0.0015 * depth**2
        depth[depth > 5] = 0
        self.r.enable_segmentation_rendering()
        self.r.update_scene(self.data, "left")
        seg = self.r.render()[..., 0]
        self.opt.geomgroup[1] = 0
        self.r.update_scene(self.data, "left", scene_option=self.opt)
        seg_alone = self.r.render()[..., 0]
        self.opt.geomgroup[1] = 1
        self.r.disable_segmentation_rendering()
        masks, fractions = {}, {}
        for name in ("mug", "bottle", "box"):
            gid = self.mj.mj_name2id(self.model, self.mj.mjtObj.mjOBJ_GEOM, name)
            masks[name] = seg == gid
        mug_alone = seg_alone == self.mj.mj_name2id(self.model, self.mj.mjtObj.mjOBJ_GEOM, "mug")
        fractions["mug"] = float(masks["mug"].sum() / max(mug_alone.sum(), 1))
        noisy = [np.clip(im + rng.normal(0, 2.0, im.shape), 0, 255).astype(np.uint8) for im in out]
        return noisy[0], noisy[1], depth, masks, fractions

    def close(self) -> None:
        """Free the GL context."""
        self.r.close()
