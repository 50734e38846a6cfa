"""Cameras and the files they produce: calibration, stereo rigs, images, image sets, BOP.

Pinhole cameras and their calibration formats, stereo rigs, colour/depth/mask
images, the image-set layouts a recognition run reads, and BOP ground truth and
results.  Above :mod:`kbtool.io` and :mod:`kbtool.geometry`; knows no knowledge base.
"""
