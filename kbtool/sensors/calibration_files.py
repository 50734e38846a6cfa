"""One camera's calibration file in any form kbtool reads: the single entry point.

- ROS ``camera_calibration`` YAML (``camera_matrix``, ``image_width``...) and OpenCV
  FileStorage (``%YAML:1.0``, ``!!opencv-matrix``):
  :func:`kbtool.sensors.calibration.read_calibration`;
- a CameraInfo message dump (``K``/``D``/``R``/``P``, or ROS 2's ``k``/``d``/``r``/``p``):
  :func:`kbtool.sensors.camera_info_msg.calibration_from_msg`.
"""

from __future__ import annotations

from pathlib import Path

from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.io.yaml_source import read_yaml
from kbtool.sensors.calibration import CameraCalibration, is_opencv_storage, read_calibration
from kbtool.sensors.camera_info_msg import calibration_from_msg, is_camera_info_msg


def read_camera_calibration(path: Path, limits: Limits = DEFAULT_LIMITS) -> CameraCalibration:
    """Read one camera's calibration, whichever of the forms above it has.

    Raises:
        InputFileError: missing, unreadable or not YAML.
        KnowledgeError: a key is missing or malformed; the error names it.
    """
    if not path.is_file():  # missing, a folder, a FIFO: read_calibration says which
        return read_calibration(path, limits)
    if not is_opencv_storage(path):
        doc = read_yaml(path, limits)
        if is_camera_info_msg(doc.data):
            return calibration_from_msg(doc.data, path, doc)
    return read_calibration(path, limits)
