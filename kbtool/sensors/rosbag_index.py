"""Indexing a bag's frames: header stamps of every image message, the TF tree, and joins.

One pass over the image, ``/tf`` and ``/tf_static`` messages records each image
message's header stamp and bag time, and builds the transform tree.  A message
that cannot be deserialised (a damaged message, a length field that lies) or a
transform that cannot be trusted is recorded with its error, at its topic, and
the pass goes on: one bad message never loses the other frames.

:func:`join_frames` then makes the frames: each colour message is a frame,
joined to the right and depth messages whose stamps are nearest to it within
the tolerance.  A partner may be shared: depth at 5 Hz serves colour at 10 Hz
when the tolerance allows.  A colour message that was damaged is a frame that
reports its error; a frame whose only partner near it was damaged reports that
partner's error; a frame with no partner at all is skipped and counted.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.errors import InputFileError, KbError, UsageError
from kbtool.sensors.rosbag_topics import BagTopics
from kbtool.sensors.tf_tree import TfTree, transform_from_msg

TF_TOPICS = ("/tf", "/tf_static")


@dataclass(frozen=True)
class BagEntry:
    """One frame: its id, header stamp [s], the bag times [ns] of its messages, any error.

    Attributes:
        im_id: index of the colour message in the bag.
        stamp: the colour message's header stamp [s] (its bag time when it was damaged).
        color: bag time of the colour message [ns].
        right: bag time of the joined right message [ns], if any.
        depth: bag time of the joined depth message [ns], if any.
        error: why the frame cannot be loaded (a damaged message), found while indexing.
    """

    im_id: int
    stamp: float
    color: int
    right: int | None = None
    depth: int | None = None
    error: KbError | None = None


@dataclass
class BagIndex:
    """What one pass over a bag found.

    Attributes:
        stamps: image topic -> (header stamp [s], bag time [ns]) of each readable message.
        bad: topic -> (bag time [ns], error) of each message that could not be read.
        frame_ids: image topic -> the header frame id of its first message.
        tf: the transforms of ``/tf`` and ``/tf_static`` (refused ones recorded in it).
        unreadable: records the reader could not read (their topic unknown).
    """

    stamps: dict[str, list[tuple[float, int]]] = field(default_factory=dict)
    bad: dict[str, list[tuple[int, KbError]]] = field(default_factory=dict)
    frame_ids: dict[str, str] = field(default_factory=dict)
    tf: TfTree = field(default_factory=TfTree)
    unreadable: list[KbError] = field(default_factory=list)


def stamp_of(msg: Any) -> float:
    """A message's header stamp [s]."""
    s = msg.header.stamp
    return float(s.sec) + float(s.nanosec) * 1e-9


def message_error(e: Exception, topic: str, t: int, path: Path) -> KbError:
    """The located error of a message that could not be read (``bad-message``)."""
    if isinstance(e, KbError):
        return e
    return InputFileError(
        f"the message at bag time {t * 1e-9:.9f} s cannot be read: {e}",
        path=path,
        key=topic,
        code="bad-message",
        hint="the message is damaged (a length field may lie); the other messages are read",
    )


def deserialize(reader: Any, conn: Any, t: int, raw: bytes, path: Path) -> Any:
    """One message, deserialised, or its located error (returned, not raised)."""
    try:
        return reader.deserialize(raw, conn.msgtype)
    except Exception as e:  # rosbags raises its own serde errors for damaged messages
        return message_error(e, conn.topic, t, path)


def index_bag(reader: Any, image_topics: list[str], tolerance: float, path: Path) -> BagIndex:
    """Read every image message's stamp and the TF tree, recording bad messages.

    Args:
        reader: an open ``rosbags`` AnyReader.
        image_topics: the image topics used.
        tolerance: the TF tree's lookup tolerance [s].
        path: the bag, for errors.
    """
    types = {c.topic for c in reader.connections}
    tf_topics = [t for t in TF_TOPICS if t in types]
    index = BagIndex(tf=TfTree(tolerance=tolerance))
    conns = [c for c in reader.connections if c.topic in image_topics + tf_topics]
    for conn, t, raw in messages(reader, conns, errors=index.unreadable, path=path):
        msg = deserialize(reader, conn, t, raw, path)
        if not isinstance(msg, KbError):
            try:
                _add(index, conn.topic, msg, t, path)
                continue
            except (AttributeError, TypeError, ValueError, OverflowError) as e:
                msg = message_error(e, conn.topic, t, path)
        index.bad.setdefault(conn.topic, []).append((t, msg))
    return index


def _add(index: BagIndex, topic: str, msg: Any, t: int, path: Path) -> None:
    if topic not in TF_TOPICS:
        index.stamps.setdefault(topic, []).append((stamp_of(msg), t))
        index.frame_ids.setdefault(topic, msg.header.frame_id)
        return
    static = topic == "/tf_static"
    for tr in msg.transforms:
        parent, child, stamp = tr.header.frame_id, tr.child_frame_id, stamp_of(tr)
        try:
            T = transform_from_msg(tr.transform, topic, child)
        except KbError as e:
            e.path = path
            index.tf.refuse(parent, child, stamp, e, static)
            continue
        index.tf.add(parent, child, stamp, T, static=static)


def messages(
    reader: Any,
    conns: list[Any],
    start: int | None = None,
    stop: int | None = None,
    errors: list[KbError] | None = None,
    path: Path | None = None,
) -> Iterator[tuple[Any, int, bytes]]:
    """``(connection, bag time [ns], raw bytes)`` of these connections, in time order.

    rosbags reads every topic for an empty list of connections; here it means none.
    A record the reader itself cannot read (a record length that lies, a damaged
    chunk) stops rosbags' iteration; here it is recorded in ``errors`` and the
    iteration resumes just after it: the first readable start time after the
    last message read is searched for (doubling, then halving), so only
    messages stamped in the same nanosecond as the bad record are lost.
    """
    if not conns:
        return
    lo = reader.start_time if start is None else start
    hi = reader.end_time + 1 if stop is None else stop
    while lo < hi:
        it = iter(reader.messages(connections=conns, start=lo, stop=hi))
        try:
            for conn, t, raw in it:
                yield conn, t, raw
                lo = t + 1
            return
        except Exception as e:  # rosbags raises its own classes for damaged records
            if errors is None:
                raise
            errors.append(
                InputFileError(
                    f"a record after bag time {lo * 1e-9:.9f} s cannot be read: {e}",
                    path=path,
                    code="bad-record",
                    hint="the bag is damaged there (a record length may lie); "
                    "the records after it are read",
                )
            )
        lo = _resume_after(reader, conns, lo, hi)


def _readable_from(reader: Any, conns: list[Any], start: int, stop: int) -> bool:
    """Whether iteration from ``start`` reads its first message (or none) without failing."""
    try:
        next(iter(reader.messages(connections=conns, start=start, stop=stop)), None)
    except Exception:  # the damaged record is still in the span
        return False
    return True


def _resume_after(reader: Any, conns: list[Any], lo: int, hi: int) -> int:
    """The smallest start time after ``lo`` whose first message reads, or ``hi``."""
    step = 1
    while lo + step < hi and not _readable_from(reader, conns, lo + step, hi):
        step *= 2
    bad, good = lo + step // 2, min(lo + step, hi)
    while good - bad > 1:
        mid = (bad + good) // 2
        bad, good = (bad, mid) if _readable_from(reader, conns, mid, hi) else (mid, good)
    return good


def _nearest(stamps: np.ndarray, t: float, tol: float) -> int | None:
    if len(stamps) == 0:
        return None
    k = int(np.searchsorted(stamps, t))
    best = min((i for i in (k - 1, k) if 0 <= i < len(stamps)), key=lambda i: abs(stamps[i] - t))
    return best if abs(stamps[best] - t) <= tol else None


def join_frames(
    index: BagIndex, topics: BagTopics, tolerance: float, span: tuple[Any, ...], t0: float
) -> tuple[list[BagEntry], int]:
    """The frames: colour messages joined to their right and depth partners.

    Args:
        index: the bag's index.
        topics: the topics used.
        tolerance: largest stamp difference of joined messages [s].
        span: ``(every, start, end)``: keep every N-th frame, from ``start`` to ``end``
            seconds after ``t0`` (None: no bound).
        t0: the bag's first message time [s].

    Returns:
        The frames, and how many colour frames were skipped for want of a partner.

    Raises:
        UsageError: ``every`` below 1.
    """
    every, start, end = span
    if every < 1:
        raise UsageError("--every must be at least 1", key="--every")
    left = topics.left or ""
    colors: list[tuple[float, int, KbError | None]] = [
        (s, t, None) for s, t in index.stamps.get(left, [])
    ]
    colors += [(t * 1e-9, t, e) for t, e in index.bad.get(left, [])]
    colors.sort(key=lambda x: x[1])
    others = {}
    for name in ("right", "depth"):
        topic = getattr(topics, name)
        if topic is None:
            continue
        rows = sorted(index.stamps.get(topic, []))
        bad = sorted(index.bad.get(topic, []), key=lambda x: x[0])
        others[name] = (
            np.array([s for s, _ in rows]),
            [t for _, t in rows],
            np.array([tb for tb, _ in bad], dtype=np.int64),
            [e for _, e in bad],
        )
    entries, skipped = [], 0
    for im_id, (stamp, t, error) in enumerate(colors):
        rel = stamp - t0
        if im_id % every or (start is not None and rel < start) or (end is not None and rel > end):
            continue
        if error is not None:
            entries.append(BagEntry(im_id, stamp, t, error=error))
            continue
        parts: dict[str, int | None] = {"right": None, "depth": None}
        missing = False
        for name, (ss, ts, bad_times, bad_errors) in others.items():
            k = _nearest(ss, stamp, tolerance)
            if k is not None:
                parts[name] = ts[k]
                continue
            missing = True
            # a damaged message near it in bag time [ns] was probably its partner
            kb = _nearest(bad_times, t, tolerance * 1e9)
            error = error or (None if kb is None else bad_errors[kb])
        if error is not None:
            entries.append(BagEntry(im_id, stamp, t, error=error))
        elif missing:
            skipped += 1
        else:
            entries.append(BagEntry(im_id, stamp, t, parts["right"], parts["depth"]))
    return entries, skipped
