"""Vision: camera calibration, image sets, the three visual cues and the particle filter."""
