"""The mesh file formats kbtool reads: file ending -> trimesh format, and what each needs.

Collada (``.dae``, common in robot descriptions) is read by trimesh through
pycollada; without it a ``.dae`` mesh fails with a message naming the package.
"""

from __future__ import annotations

import importlib.util

#: Mesh file endings kbtool loads, and trimesh's name for each.
MESH_FORMATS = {".dae": "dae", ".glb": "glb", ".obj": "obj", ".ply": "ply", ".stl": "stl"}

#: File ending -> (Python module it needs, pip package that provides it).
_NEEDS = {".dae": ("collada", "pycollada")}


def missing_format_extra(suffix: str) -> str:
    """How to install what reading ``suffix`` meshes needs, or '' when it is installed."""
    need = _NEEDS.get(suffix.lower())
    if need is None or importlib.util.find_spec(need[0]) is not None:
        return ""
    return f"pip install {need[1]} (or pip install 'kbtool[robots]')"


__all__ = ["MESH_FORMATS", "missing_format_extra"]
