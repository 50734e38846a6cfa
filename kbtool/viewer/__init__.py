"""The 3D web viewer: primitives built from knowledge, plans and results, shown with viser."""
