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
from kbtool.sensors.calibration_checks import MIN_RECTIFIED_COVERAGE, Where, check_baseline
from kbtool.sensors.camera import PinholeCamera

#: Rectified pixels sampled per image side to measure :func:`rectified_coverage`.
COVERAGE_GRID = 32


def rectified_coverage(cal: CameraCalibration, grid: int = COVERAGE_GRID) -> float:
    """Share of the rectified image whose pixels come from inside the raw image.

    The rectification (``K``, ``D``, ``R``, ``P``) is sampled on a ``grid`` x
    ``grid`` lattice of rectified pixels (``cv2.initUndistortRectifyMap`` with
    ``P`` scaled to the lattice), so the cost does not grow with the image.

    Returns:
        The share in [0, 1].
    """
    import cv2

    sx, sy = grid / cal.width, grid / cal.height
    P = np.diag([sx, sy, 1.0]) @ cal.P[:, :3]
    with np.errstate(all="ignore"):
        mx, my = cv2.initUndistortRectifyMap(cal.K, cal.D, cal.R, P, (grid, grid), cv2.CV_32FC1)
        inside = (mx >= 0) & (mx <= cal.width - 1) & (my >= 0) & (my <= cal.height - 1)
    return float(np.mean(inside))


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
                code="bad-baseline",
                expected="P[0, 3] = -fx * baseline < 0 in the right camera's P",
                hint="the right camera's P[0,3] must be -fx * baseline (negative)",
            )
        check_baseline(self.baseline, Where(None, "projection_matrix"))
        for side, cal in (("left", self.left), ("right", self.right)):
            share = rectified_coverage(cal)
            if share < MIN_RECTIFIED_COVERAGE:
                raise KnowledgeError(
                    f"the {side} camera's rectification takes {share:.0%} of the rectified "
                    "image from inside the raw image: the rectified image would be (almost) "
                    "black",
                    key="projection_matrix",
                    code="bad-rectification",
                    expected=f"at least {MIN_RECTIFIED_COVERAGE:.0%} of the rectified pixels "
                    "inside the raw image",
                    hint="R and P must come from stereo rectification of this camera "
                    "(cv2.stereoRectify); check the principal points and the image size",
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
