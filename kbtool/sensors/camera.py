"""Pinhole cameras with distortion, and vectorised projection of many poses at once.

Points are projected in the camera's optical frame (REP-103: z forward, x
right, y down).  Distortion follows OpenCV: ``plumb_bob`` (k1, k2, p1, p2, k3),
``rational_polynomial`` (k1, k2, p1, p2, k3, k4, k5, k6) and ``equidistant``
(fisheye k1..k4).  :func:`project_points_reference` is the slow, obvious
per-pose path through ``cv2.projectPoints`` that the tests compare against.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from kbtool.sensors.calibration import CameraCalibration

#: Points nearer than this to the camera plane are not visible [m].
NEAR = 1e-3


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of one camera.

    Attributes:
        K: (3, 3) intrinsic matrix [px].
        width: image width [px].
        height: image height [px].
        D: (N,) distortion coefficients (OpenCV order); empty or zeros for none.
        distortion_model: ``plumb_bob``, ``rational_polynomial`` or ``equidistant``.
    """

    K: np.ndarray
    width: int
    height: int
    D: np.ndarray = field(default_factory=lambda: np.zeros(0))
    distortion_model: str = "plumb_bob"

    @classmethod
    def from_calibration(cls, cal: CameraCalibration, rectified: bool = False) -> PinholeCamera:
        """The raw camera of a calibration, or its rectified one (``P[:, :3]``, no distortion)."""
        if rectified:
            return cls(np.array(cal.P[:3, :3], dtype=np.float64), cal.width, cal.height)
        return cls(
            np.array(cal.K, dtype=np.float64),
            cal.width,
            cal.height,
            np.array(cal.D, dtype=np.float64),
            cal.distortion_model,
        )

    @property
    def distorted(self) -> bool:
        """Whether any distortion coefficient is non-zero."""
        return bool(np.any(self.D != 0))

    def distort(self, xy: np.ndarray) -> np.ndarray:
        """Apply distortion to normalised image coordinates.

        Args:
            xy: (..., 2) undistorted normalised coordinates (x/z, y/z).

        Returns:
            (..., 2) distorted normalised coordinates.
        """
        if not self.distorted:
            return xy
        x, y = xy[..., 0], xy[..., 1]
        d = np.zeros(8)
        d[: min(8, len(self.D))] = self.D[:8]
        if self.distortion_model == "equidistant":
            r = np.sqrt(x * x + y * y)
            theta = np.arctan(r)
            t2 = theta * theta
            theta_d = theta * (1 + d[0] * t2 + d[1] * t2**2 + d[2] * t2**3 + d[3] * t2**4)
            scale = np.where(r > 1e-12, theta_d / np.maximum(r, 1e-12), 1.0)
            return np.stack([x * scale, y * scale], axis=-1)
        k1, k2, p1, p2, k3, k4, k5, k6 = d
        r2 = x * x + y * y
        radial = (1 + k1 * r2 + k2 * r2**2 + k3 * r2**3) / (1 + k4 * r2 + k5 * r2**2 + k6 * r2**3)
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.stack([xd, yd], axis=-1)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project points given in the camera frame.

        Args:
            points: (..., N, 3) float64, camera optical frame [m]; leading axes
                are kept (e.g. (P, N, 3) for P particle poses).

        Returns:
            uv: (..., N, 2) float64 pixel coordinates [px].
            depth: (..., N) float64 z in the camera frame [m].
            visible: (..., N) bool, in front of the camera and inside the image
                (pixel centres at integers: the image spans [-0.5, W - 0.5)).
        """
        points = np.asarray(points)
        if points.dtype not in (np.float32, np.float64):
            points = points.astype(np.float64)
        z = points[..., 2]
        safe = np.where(z > NEAR, z, 1.0)
        xy = points[..., :2] / safe[..., None]
        xy = self.distort(xy)
        K = self.K
        u = K[0, 0] * xy[..., 0] + K[0, 1] * xy[..., 1] + K[0, 2]
        v = K[1, 1] * xy[..., 1] + K[1, 2]
        uv = np.stack([u, v], axis=-1)
        # pixel centres are at integer coordinates, so the image spans [-0.5, W - 0.5)
        visible = (
            (z > NEAR)
            & (u >= -0.5)
            & (u < self.width - 0.5)
            & (v >= -0.5)
            & (v < self.height - 0.5)
        )
        return uv, z, visible

    def project_from(
        self, T_cam_world: np.ndarray, points_world: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project world points seen from one or many camera poses.

        Args:
            T_cam_world: (4, 4) or (P, 4, 4) transforms, world -> camera.
            points_world: (N, 3) or (P, N, 3) points, world frame [m].

        Returns:
            As :meth:`project`, with shapes (P, N, ...) when P poses are given.
        """
        T = np.asarray(T_cam_world, dtype=np.float64)
        pts = np.einsum("...ij,...nj->...ni", T[..., :3, :3], points_world) + T[..., None, :3, 3]
        return self.project(pts)

    def pixel_rays(self) -> np.ndarray:
        """Unit ray directions through every pixel centre, camera frame (computed once).

        Returns:
            (H, W, 3) float64 unit vectors, read-only; distortion is undone, so
            the rays are those of the real (distorted) image's pixels.
        """
        return self._rays

    @cached_property
    def _rays(self) -> np.ndarray:
        u, v = np.meshgrid(
            np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64)
        )
        d = self.rays_at(np.stack([u, v], axis=-1).reshape(-1, 2))
        d = d.reshape(self.height, self.width, 3)
        d.flags.writeable = False
        return d

    def rays_at(self, uv: np.ndarray) -> np.ndarray:
        """Unit ray directions through arbitrary pixel positions.

        Args:
            uv: (N, 2) pixel coordinates [px] (pixel centres at integers).

        Returns:
            (N, 3) float64 unit vectors in the camera frame, distortion undone.
        """
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        if self.distorted:
            import cv2

            pix = uv.reshape(-1, 1, 2)
            if self.distortion_model == "equidistant":
                xy = cv2.fisheye.undistortPoints(pix, self.K, self.D[:4]).reshape(-1, 2)
            else:
                crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
                if hasattr(cv2, "undistortPointsIter"):  # OpenCV 4: the variant with criteria
                    xy = cv2.undistortPointsIter(pix, self.K, self.D, None, None, crit)
                else:  # OpenCV 5 took the criteria into undistortPoints
                    xy = cv2.undistortPoints(pix, self.K, self.D, None, None, None, crit)
                xy = xy.reshape(-1, 2)
        else:
            Kinv = np.linalg.inv(self.K)
            xy = np.stack(
                [
                    Kinv[0, 0] * uv[:, 0] + Kinv[0, 1] * uv[:, 1] + Kinv[0, 2],
                    Kinv[1, 1] * uv[:, 1] + Kinv[1, 2],
                ],
                axis=-1,
            )
        d = np.concatenate([xy, np.ones((len(xy), 1))], axis=1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def backproject(self, uv: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixels with depth to 3D points (distortion-free cameras).

        Args:
            uv: (N, 2) pixel coordinates [px].
            depth: (N,) z [m].

        Returns:
            (N, 3) points in the camera frame [m].
        """
        Kinv = np.linalg.inv(self.K)
        hom = np.concatenate([uv, np.ones((len(uv), 1))], axis=1) @ Kinv.T
        return hom * np.asarray(depth)[:, None]


def project_points_reference(
    camera: PinholeCamera, T_cam_world: np.ndarray, points_world: np.ndarray
) -> np.ndarray:
    """The plain way: ``cv2.projectPoints`` one pose at a time.

    Args:
        camera: the camera.
        T_cam_world: (P, 4, 4) world -> camera.
        points_world: (N, 3) world points [m].

    Returns:
        (P, N, 2) pixel coordinates [px].
    """
    import cv2

    out = []
    for T in np.asarray(T_cam_world):
        rvec, _ = cv2.Rodrigues(T[:3, :3])
        D = camera.D if camera.distorted else np.zeros(5)
        if camera.distortion_model == "equidistant":
            uv, _ = cv2.fisheye.projectPoints(
                points_world.reshape(-1, 1, 3), rvec, T[:3, 3], camera.K, D[:4]
            )
        else:
            uv, _ = cv2.projectPoints(points_world, rvec, T[:3, 3], camera.K, D)
        out.append(uv.reshape(-1, 2))
    return np.asarray(out)
