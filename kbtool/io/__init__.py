"""The bottom input/output safety layer: every kbtool reader and writer goes through it.

- :mod:`~kbtool.io.bounded_read`: regular files only, size checked before reading.
- :mod:`~kbtool.io.confine`: resolve links and stay inside a root.
- :mod:`~kbtool.io.finite`: NaN and infinity refused, numbers parsed with caps.
- :mod:`~kbtool.io.json_file`: JSON read with size, depth and number caps; written without NaN.
- :mod:`~kbtool.io.file_lock`: an exclusive lock around read–merge–write.
- :mod:`~kbtool.io.atomic_write`: temporary file + rename, modes kept, orphans cleaned.
- :mod:`~kbtool.io.staged_output`: outputs moved into place at the end, or removed.
- :mod:`~kbtool.io.yaml_source`: YAML with source locations, duplicate keys and caps.
- :mod:`~kbtool.io.strict_model`: the strict pydantic base model and finite floats.
- :mod:`~kbtool.io.limits`: the caps (and the knowledge checks' tolerances).
- :mod:`~kbtool.io.seed`: seeds checked whole (0 .. 2**32 - 1), never masked.

Nothing here knows robots, objects or images; every other package may import
it.  It imports nothing from kbtool but :mod:`kbtool.errors`, and this package
file imports nothing at all (so that ``kbtool --help`` stays light): import
the submodules.
"""
