"""On-disk cache of per-object tables that are slow to build: distance fields and edge tables.

Entries live under ``$XDG_CACHE_HOME/kbtool/models`` (``~/.cache/kbtool/models``
without it), one ``.npz`` per table, named by a SHA-256 of the table kind, the
mesh (vertices and faces, bit for bit), the build settings and
:data:`CACHE_VERSION`.  Writes are atomic (temporary file, then rename), so a
crash never leaves a half-written entry; an entry that cannot be read (truncated,
not an npz, keys missing) is ignored, logged and rebuilt.  A table read back is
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

from kbtool.errors import WriteError
from kbtool.io.atomic_write import write_bytes_atomic

log = logging.getLogger(__name__)

#: Bump when a cached table's construction changes.
CACHE_VERSION = 1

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


def _read(path: Path, names: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            out = {n: z[n] for n in names}
    except FileNotFoundError:
        return None
    except Exception as e:  # truncated, not an npz, missing keys: rebuild
        log.warning("ignoring the unreadable cache entry %s (%s); rebuilding it", path, e)
        return None
    return out


def cached(
    kind: str,
    mesh: Any,
    settings: dict[str, Any],
    names: tuple[str, ...],
    build: Callable[[], dict[str, np.ndarray]],
) -> dict[str, np.ndarray]:
    """The arrays ``names`` of a table, from the cache or from ``build()`` (then cached).

    Args:
        kind: table kind (``distance_field``, ``edges``).
        mesh: the mesh the table is built from (anything with ``vertices`` and ``faces``).
        settings: every build setting that changes the table (JSON-serialisable).
        names: the arrays the table consists of.
        build: builds the table.
    """
    if not _enabled:
        return build()
    path = cache_dir() / f"{cache_key(kind, mesh, settings)}.npz"
    hit = _read(path, names)
    if hit is not None:
        return hit
    table = build()
    buf = io.BytesIO()
    arrays: dict[str, Any] = {n: np.asarray(table[n]) for n in names}
    np.savez(buf, **arrays)

    try:
        write_bytes_atomic(path, buf.getvalue())
    except WriteError as e:  # a read-only home is no reason to fail
        log.warning("cannot write the cache entry %s: %s", path, e.problem)
    return table
