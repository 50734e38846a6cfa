"""Rigid-body geometry on numpy arrays: rotations and homogeneous transforms."""

from kbtool.geometry.transforms import (
    axis_rotation,
    invert_transform,
    make_transform,
    matrix_to_quat,
    matrix_to_rpy,
    quat_to_matrix,
    rotation_angle,
    rpy_to_matrix,
)

__all__ = [
    "axis_rotation",
    "invert_transform",
    "make_transform",
    "matrix_to_quat",
    "matrix_to_rpy",
    "quat_to_matrix",
    "rotation_angle",
    "rpy_to_matrix",
]
