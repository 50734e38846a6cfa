"""Property-based fuzzing of the knowledge readers: YAML knowledge files, URDFs, meshes.

Every input, however hostile, either reads or raises a :class:`KbError`
diagnostic; never another exception.  The default run tries 1,000 examples
per reader; the ``slow``-marked variants try 10,000 each.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kbtool.errors import KbError
from kbtool.io.limits import Limits
from kbtool.io.yaml_source import read_yaml
from kbtool.knowledge.mesh_files import load_mesh_file
from kbtool.knowledge.shapes import urdf_link_meshes
from kbtool.knowledge.urdf import parse_urdf
from kbtool.knowledge.validate import validate

#: Small caps, so that the fuzzer reaches them with small inputs.
LIMITS = Limits(max_yaml_nodes=2_000, max_mesh_faces=5_000, max_mesh_vertices=5_000)

_DIR = Path(tempfile.mkdtemp(prefix="kbtool-fuzz-"))

NUMBERS = st.sampled_from(
    [
        "0",
        "1",
        "-1",
        "0.5",
        "1e3",
        "1.0e+999",
        ".nan",
        ".inf",
        "-.inf",
        "nan",
        "9" * 120,
        "0x1F",
        "1_000",
        "2e-320",
        "",
        "abc",
        "1 2",
        "0 0 0",
        "1 2 3",
        "nan 0 0",
        "1 inf 0",
    ]
)

YAML_TOKENS = st.sampled_from(
    [
        "kind: object\n",
        "kind: environment\n",
        "kind: [object]\n",
        "kind: robot\n",
        "name: x\n",
        "mobility: movable\n",
        "shape: {type: box, size: [1, 1, 1]}\n",
        "shape: {type: mesh, file: ",
        "&a ",
        "*a",
        "<<: *a\n",
        "<<: [*a, *a]\n",
        "? ",
        ": ",
        "- ",
        "[",
        "]",
        "{",
        "}",
        ",",
        "\n",
        "  ",
        "\t",
        "!!python/tuple [1, 2]",
        "!!python/object/apply:os.system ['true']",
        "!x ",
        "'",
        '"',
        "#",
        "%YAML 1.1\n",
        "---\n",
        "...\n",
        "|\n",
        ">\n",
        "\ufeff",
        "\x00",
        "\xe9",
        "instances:\n  - {name: a, object: ../../etc/passwd}\n",
        "on: 1\n",
        "a: &a {b: 1}\n",
        "a: &a [*a]\n",
        "&a {b: *a}",
    ]
)


def _yaml_text() -> st.SearchStrategy[str]:
    pieces = st.lists(st.one_of(YAML_TOKENS, NUMBERS, st.text(max_size=8)), max_size=40)
    return st.one_of(pieces.map("".join), st.text(max_size=200))


def _write(name: str, data: bytes) -> Path:
    p = _DIR / name
    p.write_bytes(data)
    return p


def check_yaml(text: str) -> None:
    p = _write("fuzz.yaml", text.encode("utf-8", "surrogatepass"))
    try:
        read_yaml(p, LIMITS)
    except KbError:
        pass
    report = validate(p, limits=LIMITS)  # validate never raises for bad knowledge
    assert all(d.line >= 0 for d in report.diagnostics)


_NAMES = st.sampled_from(["a", "b", "c", "", "a b", "&lt;"])
_ATTRS = st.sampled_from(
    [
        "xyz",
        "rpy",
        "size",
        "radius",
        "length",
        "scale",
        "lower",
        "upper",
        "value",
        "multiplier",
        "offset",
        "filename",
    ]
)


@st.composite
def _urdf(draw: st.DrawFn) -> bytes:
    parts = ['<robot name="r">']
    for _ in range(draw(st.integers(0, 5))):
        geom = draw(st.sampled_from(["box", "cylinder", "sphere", "mesh", "nothing"]))
        attrs = " ".join(
            f'{draw(_ATTRS)}="{draw(NUMBERS)}"' for _ in range(draw(st.integers(0, 3)))
        )
        origin = f'<origin xyz="{draw(NUMBERS)}" rpy="{draw(NUMBERS)}"/>'
        parts.append(
            f'<link name="{draw(_NAMES)}"><collision>{origin}<geometry><{geom} {attrs}/>'
            "</geometry></collision></link>"
        )
    for _ in range(draw(st.integers(0, 5))):
        jtype = draw(
            st.sampled_from(["fixed", "revolute", "prismatic", "continuous", "floating", "x"])
        )
        extra = draw(
            st.sampled_from(
                [
                    "",
                    '<axis xyz="0 0 0"/>',
                    '<mimic joint="j"/>',
                    '<limit lower="nan" upper="1" effort="1" velocity="1"/>',
                ]
            )
        )
        parts.append(
            f'<joint name="{draw(_NAMES)}" type="{jtype}"><parent link="{draw(_NAMES)}"/>'
            f'<child link="{draw(_NAMES)}"/><origin xyz="{draw(NUMBERS)}"/>{extra}</joint>'
        )
    parts.append("</robot>")
    text = "\n".join(parts).encode()
    if draw(st.booleans()):
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.binary(max_size=8)) + text[i + 1 :]
    return text


def check_urdf(data: bytes) -> None:
    p = _write("fuzz.urdf", data)
    try:
        info = parse_urdf(p, LIMITS)
        info.link_transforms({name: 0.3 for name in info.joints})
        if not info.problems:
            urdf_link_meshes(info, lambda f: _DIR / "missing" / f, LIMITS)
    except KbError:
        pass


_MESH_LINES = st.sampled_from(
    [
        "solid x",
        "facet normal 0 0 1",
        "outer loop",
        "vertex 0 0 0",
        "vertex 1 0 0",
        "vertex nan 0 0",
        "endloop",
        "endfacet",
        "endsolid",
        "v 0 0 0",
        "v 1 0 0",
        "v 0 1 0",
        "v nan 1 0",
        "f 1 2 3",
        "f 1 1 1",
        "f 5 6 7",
        "f -1 -2 -3",
        "vn 0 0 1",
        "ply",
        "format ascii 1.0",
        "format binary_little_endian 1.0",
        "element vertex 3",
        "element vertex 99999999",
        "element face 1",
        "property float x",
        "property float y",
        "property float z",
        "property list uchar int vertex_indices",
        "end_header",
        "0 0 0",
        "3 0 1 2",
        "1 2",
    ]
)


@st.composite
def _mesh(draw: st.DrawFn) -> tuple[str, bytes]:
    ext = draw(st.sampled_from(["stl", "obj", "ply", "glb"]))
    if draw(st.integers(0, 4)) == 0:
        return ext, draw(st.binary(max_size=300))
    lines = draw(st.lists(st.one_of(_MESH_LINES, NUMBERS), max_size=30))
    return ext, ("\n".join(lines) + "\n").encode()


def check_mesh(item: tuple[str, bytes]) -> None:
    ext, data = item
    try:
        load_mesh_file(_write(f"fuzz.{ext}", data), LIMITS)
    except KbError:
        pass


CASES: dict[str, tuple[Callable[[], st.SearchStrategy], Callable]] = {
    "yaml": (_yaml_text, check_yaml),
    "urdf": (_urdf, check_urdf),
    "mesh": (_mesh, check_mesh),
}


def _run(reader: str, examples: int) -> None:
    strategy, check = CASES[reader]
    run = settings(
        max_examples=examples,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )(given(strategy())(check))
    run()


@pytest.mark.parametrize("reader", sorted(CASES))
def test_knowledge_reader_fuzz(reader):
    """1,000 examples per reader: every outcome is a result or a KbError."""
    _run(reader, 1_000)


@pytest.mark.slow
@pytest.mark.parametrize("reader", sorted(CASES))
def test_knowledge_reader_fuzz_10000(reader, explicit_slow):
    """10,000 examples per reader (``pytest -m slow -k fuzz``)."""
    _run(reader, 10_000)
