"""Pictures of the simulation: a viewpoint that shows the hands, and the robot's own cameras.

:class:`Pictures` renders offscreen with MuJoCo (EGL or OSMesa on a machine without a display,
:mod:`~kbtool.simulation.gl_backend`): :meth:`Pictures.overview` looks at
the point between the hands from the robot's front-left, :meth:`Pictures.camera`
renders one of the robot's cameras with its calibration's size and field of
view, with depth, and gives the camera's optical pose.  Collision geometry
(group 3) is hidden; visual meshes are shown.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from kbtool.errors import KbError
from kbtool.simulation.gl_backend import render_hint
from kbtool.simulation.mjcf_robot import COLLISION_GROUP, R_OPTICAL_MJCAM
from kbtool.simulation.mujoco_import import import_mujoco
from kbtool.simulation.sim_model import Simulation

#: The camera's encoding gamma: MuJoCo shades linear colours, a camera writes sRGB-like values.
GAMMA = 2.2


def srgb(linear: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 gamma-encoded image from MuJoCo's (H, W, 3) uint8 linear render."""
    lut = np.clip(np.rint(255.0 * (np.arange(256) / 255.0) ** (1.0 / GAMMA)), 0, 255)
    return lut.astype(np.uint8)[linear]


@dataclass(frozen=True)
class CameraImage:
    """One robot camera's rendered image.

    Attributes:
        name: the profile's camera name.
        bgr: (H, W, 3) uint8 colour image.
        depth: (H, W) float32 depth along the optical axis [m].
        T_world_cam: (4, 4) the optical frame (z forward, x right, y down) in the world [m].
    """

    name: str
    bgr: np.ndarray
    depth: np.ndarray
    T_world_cam: np.ndarray


class Pictures:
    """Offscreen renderers for one simulation (close them with :meth:`close`)."""

    def __init__(self, sim: Simulation, width: int = 640, height: int = 480) -> None:
        mujoco = import_mujoco()
        self.sim = sim
        self.size = (width, height)
        self._renderers: dict[tuple[int, int], Any] = {}
        self.option = mujoco.MjvOption()
        self.option.geomgroup[COLLISION_GROUP] = 0
        self.free = mujoco.MjvCamera()
        self.free.type = mujoco.mjtCamera.mjCAMERA_FREE

    def _renderer(self, width: int, height: int) -> Any:
        mujoco = import_mujoco()
        if (width, height) not in self._renderers:
            try:
                self._renderers[(width, height)] = mujoco.Renderer(self.sim.model, height, width)
            except Exception as e:  # mujoco.FatalError, or GL library errors
                raise KbError(
                    f"cannot render offscreen: {e}", code="no-gl", hint=render_hint(os.environ)
                ) from e
        return self._renderers[(width, height)]

    def overview(self) -> np.ndarray:
        """(H, W, 3) uint8 RGB: the hands seen over the robot's left shoulder, 1.5 m away."""
        sim = self.sim
        hands = [sim.data.xpos[sim.body_id(h.frame)] for h in sim.robot.profile.hands]
        base = sim.base_pose()
        yaw = float(np.degrees(np.arctan2(base[1, 0], base[0, 0])))
        self.free.lookat[:] = np.mean(hands, axis=0)
        self.free.distance = 1.5
        self.free.azimuth = yaw - 50.0  # behind the robot's left shoulder, looking forward-right
        self.free.elevation = -35.0
        r = self._renderer(*self.size)
        r.update_scene(sim.data, camera=self.free, scene_option=self.option)
        return srgb(np.asarray(r.render()))

    def camera(self, name: str, width: int, height: int) -> CameraImage:
        """One of the robot's cameras (profile name), at the calibration's size."""
        mujoco = import_mujoco()
        sim = self.sim
        mujoco.mj_forward(sim.model, sim.data)  # camera poses of the current state
        cam = sim.model.camera(sim.cameras[name]).id
        r = self._renderer(width, height)
        r.update_scene(sim.data, camera=cam, scene_option=self.option)
        rgb = srgb(np.asarray(r.render()))
        r.enable_depth_rendering()
        r.update_scene(sim.data, camera=cam, scene_option=self.option)
        depth = np.asarray(r.render(), dtype=np.float32)
        r.disable_depth_rendering()
        T = np.eye(4)
        T[:3, :3] = sim.data.cam_xmat[cam].reshape(3, 3) @ R_OPTICAL_MJCAM
        T[:3, 3] = sim.data.cam_xpos[cam]
        return CameraImage(name, np.ascontiguousarray(rgb[:, :, ::-1]), depth, T)

    def close(self) -> None:
        """Free the renderers' GL contexts."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
