"""Sensors: cameras, calibration files, image sets, BOP datasets and ROS bags."""
