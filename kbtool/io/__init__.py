"""The bottom layer: writing files atomically, reading them within caps, strict models.

Nothing here knows robots, objects or images; every other package may import it.
"""
