"""Recognition: the colour, shape and edge cues, their models, and the particle filter.

Cameras, calibration and image sets live in :mod:`kbtool.sensors`; the
recognition job that reads a set and writes results is :mod:`kbtool.tasks.recognize_set`.
"""
