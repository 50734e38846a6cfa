"""Ray casting a scene of world-frame meshes: colour, depth, owner per pixel.

Shared by rendering (synthetic sets, snapshots) and recognition (occlusion
depth maps).  Knows meshes and cameras, not knowledge files.
"""
