"""Cameras and the files they produce: calibration, stereo rigs, images, image sets, BOP, bags.

Pinhole cameras and their calibration formats, stereo rigs, colour/depth/mask
images, the image-set layouts a recognition run reads, BOP ground truth, results
and dataset roots, and ROS bags (rosbags).  Above :mod:`kbtool.io` and
:mod:`kbtool.geometry`; knows no knowledge base.
"""
