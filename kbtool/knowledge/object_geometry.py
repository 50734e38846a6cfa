"""Building an object's geometry from its knowledge: a pure builder that raises.

:func:`build_object_geometry` resolves the shape's file inside the knowledge
root, reads it (mesh or URDF, through the capped readers) and assembles the
geometry in the object frame.  It reports nothing: every problem is a
:class:`~kbtool.errors.KbError` whose ``code`` and ``key`` say what and where,
so the object checks turn it into a diagnostic and the loader simply raises it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from kbtool.errors import InputFileError, KbError, KnowledgeError
from kbtool.io.bounded_read import check_regular_file
from kbtool.io.limits import DEFAULT_LIMITS, Limits
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.schema.object import ObjectKnowledge
from kbtool.knowledge.schema.shape import MeshShape, UrdfShape
from kbtool.knowledge.shapes import (
    ObjectGeometry,
    mesh_shape,
    primitive_mesh,
    single_link,
    urdf_geometry,
)
from kbtool.knowledge.urdf import UrdfInfo, parse_urdf

SHAPE_FILE = "shape.file"


def _keyed(err: KbError, key: str) -> KbError:
    """``err`` with ``key`` set when it has none (it is about the shape's file)."""
    if err.key is None and err.line is None:
        err.key = key
    return err


def shape_file(obj: ObjectKnowledge, obj_path: Path, root: Path, *, allow_outside: bool) -> Path:
    """The resolved, existing regular file a mesh or URDF shape names.

    Raises:
        PathEscapeError: the path leaves the knowledge root (``path-escape``).
        InputFileError: missing (``missing-file``), a folder or special file,
            a symbolic-link loop or a bad name.
    """
    shape = obj.shape
    assert isinstance(shape, MeshShape | UrdfShape)
    what = "mesh" if isinstance(shape, MeshShape) else "URDF"
    try:
        target = resolve_reference(shape.file, obj_path, root, allow_outside=allow_outside)
        check_regular_file(target, what)
    except KbError as e:
        raise _keyed(e, SHAPE_FILE) from None
    return target


def urdf_mesh_files(info: UrdfInfo, root: Path, *, allow_outside: bool) -> list[KbError]:
    """Problems of a URDF's mesh references (escapes, missing files), each at its line."""
    out: list[KbError] = []
    for ref in info.meshes:
        try:
            target = resolve_reference(ref.filename, info.path, root, allow_outside=allow_outside)
            check_regular_file(target, "mesh")
        except KbError as e:
            problem = e.problem
            if e.code == "missing-file":
                problem = f"mesh '{ref.filename}' does not exist"
            out.append(
                InputFileError(
                    f"link {ref.link}: {problem}",
                    path=info.path,
                    line=ref.line,
                    column=ref.column,
                    code=e.code if e.code != "input-file" else "path-escape",
                    hint="fix the filename (relative to the URDF)"
                    if e.code == "missing-file"
                    else e.hint,
                )
            )
    return out


def build_object_geometry(
    obj: ObjectKnowledge,
    obj_path: Path,
    root: Path,
    *,
    allow_outside: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    configuration: dict[str, float] | None = None,
    urdf: UrdfInfo | None = None,
) -> ObjectGeometry:
    """An object's geometry in its object frame, at a joint configuration.

    Args:
        obj: the object's knowledge.
        obj_path: its file (references are relative to it).
        root: the knowledge root references must stay in.
        allow_outside: lift that rule.
        limits: size and count caps.
        configuration: joint positions [rad or m] over the shape's own.
        urdf: the URDF already parsed (else it is read here).

    Raises:
        KbError: the shape's file is missing, escapes the root, is unreadable,
            over a cap, or holds no triangles (``mesh-empty``); a URDF with
            structural problems (``urdf``, at the URDF's line).
    """
    shape = obj.shape
    if isinstance(shape, MeshShape):
        path = shape_file(obj, obj_path, root, allow_outside=allow_outside)
        try:
            geom = single_link(mesh_shape(shape, path, limits))
        except KbError as e:
            raise _keyed(e, SHAPE_FILE) from None
    elif isinstance(shape, UrdfShape):
        path = shape_file(obj, obj_path, root, allow_outside=allow_outside)
        info = urdf if urdf is not None else parse_urdf(path, limits)
        if info.problems:
            p = info.problems[0]
            raise KnowledgeError(
                f"{p.key}: {p.problem}",
                path=info.path,
                line=p.line,
                column=p.column,
                code="urdf",
                hint=p.hint,
            )
        bad = urdf_mesh_files(info, root, allow_outside=allow_outside)
        if bad:
            raise bad[0]
        resolve = _resolver(info, root, allow_outside)
        try:
            geom = urdf_geometry(shape, info, resolve, configuration, limits)
        except KbError as e:
            raise _keyed(e, SHAPE_FILE) from None
    else:
        geom = single_link(primitive_mesh(shape))
    if len(geom.mesh.faces) == 0:
        raise KnowledgeError(
            "the shape has no triangles",
            path=obj_path,
            key="shape",
            code="mesh-empty",
            hint="check that the mesh file holds geometry, and its scale",
        )
    return geom


def _resolver(info: UrdfInfo, root: Path, allow_outside: bool) -> Callable[[str], Path]:
    def resolve(filename: str) -> Path:
        return resolve_reference(filename, info.path, root, allow_outside=allow_outside)

    return resolve
