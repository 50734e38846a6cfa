"""On-disk cache of per-object tables that are slow to build: distance fields and edge tables.

Entries live under ``$XDG_CACHE_HOME/kbtool/models`` (``~/.cache/kbtool/models``
without it), one ``.npz`` per table, named by a SHA-256 of the table kind, the
mesh (vertices and faces, bit for bit), the build settings and
:data:`CACHE_VERSION`.  Writes are atomic (temporary file, then rename), so a
crash never leaves a half-written entry.  Nothing read is trusted: an entry is
opened without blocking and only as a regular file of bounded size (a FIFO or a
folder at its path is refused, never waited on), read without pickles, and
checked — every array present with a plain dtype (no objects), every float
finite, a SHA-256 checksum of the entry's name and arrays, and the table's own
shape rules (``check``: a distance field's grid and ``step > 0``, ...).  An
entry that fails any check is logged, ignored and rebuilt.  A table read back is
bit-identical to a freshly built one.  :func:`disable_cache` (``--no-cache``)
makes every table be built afresh and nothing be written.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, WriteError
from kbtool.io.atomic_write import write_bytes_atomic
from kbtool.io.bounded_read import open_regular

log = logging.getLogger(__name__)

#: Bump when a cached table's construction or the entry format changes (2: checksums).
CACHE_VERSION = 2

#: An entry larger than this is not read [bytes] (the largest tables are ~40 MB).
MAX_ENTRY_BYTES = 128 * 1024 * 1024

#: The array holding an entry's checksum.
CHECKSUM = "__sha256__"

#: A table's own rules: the arrays -> a problem, or None when they are fine.
Check = Callable[[dict[str, np.ndarray]], str | None]

#: dtype kinds an entry may hold: bool, signed and unsigned integers, floats.
_PLAIN_KINDS = "biuf"

_enabled = True


def disable_cache() -> None:
    """Build every table afresh in this process, reading and writing no cache."""
    global _enabled
    _enabled = False


def enable_cache() -> None:
    """Use the cache again (the default)."""
    global _enabled
    _enabled = True


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/kbtool/models``, or ``~/.cache/kbtool/models``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "kbtool" / "models"


def cache_key(kind: str, mesh: Any, settings: dict[str, Any]) -> str:
    """The entry name of a table: hash of kind, mesh geometry, settings and version."""
    h = hashlib.sha256()
    h.update(f"{kind}:{CACHE_VERSION}:".encode())
    h.update(json.dumps(settings, sort_keys=True).encode())
    for a in (mesh.vertices, mesh.faces):
        arr = np.ascontiguousarray(a)
        h.update(str((arr.dtype.str, arr.shape)).encode())
        h.update(arr.tobytes())
    return f"{kind}-{h.hexdigest()[:40]}"


def checksum(key: str, arrays: dict[str, np.ndarray]) -> np.ndarray:
    """(32,) uint8 SHA-256 of an entry's name and its arrays (names, dtypes, shapes, bytes)."""
    h = hashlib.sha256(key.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape}:".encode())
        h.update(a.tobytes())
    return np.frombuffer(h.digest(), dtype=np.uint8)


def entry_problem(
    key: str, arrays: dict[str, np.ndarray], stored: np.ndarray, check: Check | None
) -> str | None:
    """What is wrong with an entry's arrays, or None (see the module docstring)."""
    for name, a in arrays.items():
        if a.dtype.kind not in _PLAIN_KINDS:
            return f"'{name}' has dtype {a.dtype}, not a plain number type"
        if a.dtype.kind == "f" and not np.isfinite(a).all():
            return f"'{name}' holds NaN or infinite values"
    if stored.dtype != np.uint8 or stored.shape != (32,):
        return "the checksum is malformed"
    if not np.array_equal(stored, checksum(key, arrays)):
        return "the checksum does not match its content"
    return check(arrays) if check is not None else None


def _read(
    path: Path, key: str, names: tuple[str, ...], check: Check | None
) -> dict[str, np.ndarray] | None:
    try:
        with open_regular(path, max_bytes=MAX_ENTRY_BYTES, what="cache entry") as fh:
            data = fh.read(MAX_ENTRY_BYTES + 1)
    except InputFileError as e:
        if e.code != "missing-file":  # a FIFO, a folder, too large, no permission
            log.warning("ignoring the cache entry %s (%s); rebuilding it", path, e.problem)
        return None
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {n: z[n] for n in names}
            stored = z[CHECKSUM]
        problem = entry_problem(key, arrays, stored, check)
    except Exception as e:  # truncated, not an npz, keys missing, pickled objects
        problem = f"unreadable: {e}"
    if problem is not None:
        log.warning("ignoring the cache entry %s (%s); rebuilding it", path, problem)
        return None
    return arrays


def cached(
    kind: str,
    mesh: Any,
    settings: dict[str, Any],
    names: tuple[str, ...],
    build: Callable[[], dict[str, np.ndarray]],
    check: Check | None = None,
) -> dict[str, np.ndarray]:
    """The arrays ``names`` of a table, from the cache or from ``build()`` (then cached).

    Args:
        kind: table kind (``distance_field``, ``edges``).
        mesh: the mesh the table is built from (anything with ``vertices`` and ``faces``).
        settings: every build setting that changes the table (JSON-serialisable).
        names: the arrays the table consists of.
        build: builds the table.
        check: the table's own rules for an entry read back (shapes, ranges):
            returns a problem, or None; an entry with a problem is rebuilt.
    """
    if not _enabled:
        return build()
    key = cache_key(kind, mesh, settings)
    path = cache_dir() / f"{key}.npz"
    hit = _read(path, key, names, check)
    if hit is not None:
        return hit
    table = build()
    buf = io.BytesIO()
    arrays: dict[str, Any] = {n: np.asarray(table[n]) for n in names}
    np.savez(buf, **{**arrays, CHECKSUM: checksum(key, arrays)})

    try:
        write_bytes_atomic(path, buf.getvalue())
    except WriteError as e:  # a read-only home is no reason to fail
        log.warning("cannot write the cache entry %s: %s", path, e.problem)
    return table
