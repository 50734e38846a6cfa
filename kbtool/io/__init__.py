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

Nothing here knows robots, objects or images; every other package may import
it.  It imports nothing from kbtool but :mod:`kbtool.errors`.
"""

from kbtool.io.atomic_write import clean_orphans, write_bytes_atomic, write_text_atomic
from kbtool.io.bounded_read import (
    check_regular_file,
    decode_utf8,
    open_regular,
    read_bytes_bounded,
    read_text_bounded,
)
from kbtool.io.confine import confine, read_confined
from kbtool.io.file_lock import file_lock
from kbtool.io.finite import finite_array, finite_float, parse_int, parse_number
from kbtool.io.json_file import dumps_json, loads_json, read_json
from kbtool.io.limits import DEFAULT_LIMITS, Limits

__all__ = [
    "DEFAULT_LIMITS",
    "Limits",
    "check_regular_file",
    "clean_orphans",
    "confine",
    "decode_utf8",
    "dumps_json",
    "file_lock",
    "finite_array",
    "finite_float",
    "loads_json",
    "open_regular",
    "parse_int",
    "parse_number",
    "read_bytes_bounded",
    "read_confined",
    "read_json",
    "read_text_bounded",
    "write_bytes_atomic",
    "write_text_atomic",
]
