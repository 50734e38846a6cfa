"""A calibrated stereo pair: baseline, rectification maps and the rectified camera.

Each camera has its own ROS camera_info file; the right camera's projection
matrix carries the baseline, ``P[0, 3] = -fx * B``.  Rectification maps come
from ``cv2.initUndistortRectifyMap`` with each camera's K, D, R and P.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kbtool.errors import KnowledgeError
from kbtool.sensors.calibration import CameraCalibration
from kbtool.sensors.camera import PinholeCamera


@dataclass
class StereoRig:
    """Left and right calibrations of a stereo pair.

    Attributes:
        left: the left camera's calibration.
        right: the right camera's calibration.
    """

    left: CameraCalibration
    right: CameraCalibration
    _maps: tuple | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if (self.left.width, self.left.height) != (self.right.width, self.right.height):
            raise KnowledgeError(
                "left and right calibrations have different image sizes",
                key="image_width",
                hint="calibrate both cameras at the same resolution",
            )
        if self.baseline <= 0:
            raise KnowledgeError(
                f"the right camera's projection gives a baseline of {self.baseline:.4f} m",
                key="projection_matrix",
                expected="P[0, 3] = -fx * baseline < 0 in the right camera's P",
                hint="the right camera's P[0,3] must be -fx * baseline (negative)",
            )

    @property
    def baseline(self) -> float:
        """Distance between the rectified optical centres [m]."""
        return self.right.baseline - self.left.baseline

    @property
    def rectified(self) -> PinholeCamera:
        """The rectified left camera (no distortion)."""
        return PinholeCamera.from_calibration(self.left, rectified=True)

    @property
    def is_identity(self) -> bool:
        """Whether rectification changes nothing (no distortion, R = I, P = [K | t])."""
        return all(
            not np.any(c.D) and np.allclose(c.R, np.eye(3)) and np.allclose(c.P[:, :3], c.K)
            for c in (self.left, self.right)
        ) and np.allclose(self.left.K, self.right.K)

    def maps(self) -> tuple:
        """``(left_x, left_y, right_x, right_y)`` float32 remap tables, built once."""
        if self._maps is None:
            import cv2

            size = (self.left.width, self.left.height)
            out = []
            for c in (self.left, self.right):
                mx, my = cv2.initUndistortRectifyMap(c.K, c.D, c.R, c.P[:, :3], size, cv2.CV_32FC1)
                out += [mx, my]
            self._maps = tuple(out)
        return self._maps

    def rectify(self, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rectify a raw pair so that epipolar lines are image rows."""
        if self.is_identity:
            return left, right
        import cv2

        lx, ly, rx, ry = self.maps()
        return (
            cv2.remap(left, lx, ly, cv2.INTER_LINEAR),
            cv2.remap(right, rx, ry, cv2.INTER_LINEAR),
        )

    def depth_from_disparity(self, disparity: np.ndarray) -> np.ndarray:
        """Z = f * B / d [m] for disparities [px] (rectified left camera)."""
        f = self.left.P[0, 0]
        d = np.asarray(disparity, dtype=np.float64)
        return np.where(d > 0, f * self.baseline / np.maximum(d, 1e-9), np.inf)
