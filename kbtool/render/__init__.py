"""Synthetic image sets from the knowledge base: ray-cast colour, depth and stereo with truth."""
