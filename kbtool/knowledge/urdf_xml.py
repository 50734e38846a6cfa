"""Reading robot XML (URDF, SRDF) safely: bounded, no entities, no DTDs, no network.

lxml parses with entity resolution, DTD loading and network access off, and
without ``huge_tree`` (so libxml2's own depth and size limits stay on); a
DOCTYPE that declares entities or names an external DTD is refused with its
line.  The file is read through :mod:`kbtool.io` (regular files only, size
checked before reading).
"""

from __future__ import annotations

import re
from pathlib import Path

from lxml import etree

from kbtool.errors import InputFileError, UnsafeInputError
from kbtool.io.bounded_read import read_bytes_bounded
from kbtool.io.limits import DEFAULT_LIMITS, Limits

_UNSAFE = re.compile(rb"<!ENTITY|<!DOCTYPE[^>\[]*\b(SYSTEM|PUBLIC)\b")


def _secure_parser() -> etree.XMLParser:
    return etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_comments=True,
    )


def _doctype_line(data: bytes) -> int:
    m = re.search(rb"<!DOCTYPE", data)
    return data.count(b"\n", 0, m.start()) + 1 if m else 1


def _unsafe(path: Path, data: bytes, what: str) -> UnsafeInputError:
    return UnsafeInputError(
        f"{what} declares XML entities or an external DTD, which kbtool refuses to resolve",
        path=path,
        line=_doctype_line(data),
        column=1,
        hint="remove the <!DOCTYPE ...> declaration; it is not needed",
    )


def read_xml(
    path: Path, limits: Limits = DEFAULT_LIMITS, what: str = "URDF"
) -> tuple[etree._Element, bytes]:
    """The root element of a robot XML file, and the file's bytes.

    Args:
        path: the file.
        limits: ``max_urdf_bytes`` caps its size.
        what: "URDF" or "SRDF", for messages.

    Raises:
        InputFileError: missing, not a regular file, too large, or not
            well-formed XML (at the line and column of the fault).
        UnsafeInputError: the file declares entities or an external DTD.
    """
    data = read_bytes_bounded(path, limits.max_urdf_bytes, what=what)
    if _UNSAFE.search(data):
        raise _unsafe(path, data, what)
    try:
        tree = etree.ElementTree(etree.fromstring(data, parser=_secure_parser()))
    except etree.XMLSyntaxError as e:
        line, col = e.position if e.position else (e.lineno, 0)
        raise InputFileError(
            f"{what} is not well-formed XML: {e.msg}",
            path=path,
            line=line,
            column=col or None,
            hint="fix the XML near this place",
        ) from e
    docinfo = tree.docinfo
    dtd = docinfo.internalDTD
    if (dtd is not None and list(dtd.iterentities())) or docinfo.system_url:
        raise _unsafe(path, data, what)
    return tree.getroot(), data
