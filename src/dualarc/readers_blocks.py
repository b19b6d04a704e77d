"""The file side of the logs read block by block (``dualarc.readers.read_log_in_blocks``):
a PX4 ULog file walked message by message to find the data messages of the topics it needs
(their file offsets, nothing else kept), those messages read back a block at a time, and the
rows of an HDF5 dataset read a block at a time.

The ULog walk follows the message framing of the ULog format (PX4 docs, "ULog File Format":
a 16-byte header, then messages of a 2-byte size, a 1-byte type and their payload) as pyulog
parses it, and calls a file *irregular* where pyulog would take a path of its own that the
walk does not repeat: an unknown message type (pyulog then searches for a sync sequence), a
format or flag message after the definitions, a removed or re-used subscription, two
subscriptions of one topic instance, a data message of an unknown subscription or of
another size than its format's.  The reader then reads such a file whole, as before.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ULOG_FIELD_TYPES", "ULOG_SPAN", "ULOG_WALK_BLOCK", "H5Rows", "UlogRecords",
           "UlogTopic", "record_dtype", "walk_ulog"]

#: The ULog format's field types as numpy types (little endian), as pyulog reads them
#: (``bool`` and ``char`` as int8).
ULOG_FIELD_TYPES: dict[str, str] = {
    "int8_t": "<i1", "uint8_t": "<u1", "int16_t": "<i2", "uint16_t": "<u2",
    "int32_t": "<i4", "uint32_t": "<u4", "int64_t": "<i8", "uint64_t": "<u8",
    "float": "<f4", "double": "<f8", "bool": "<i1", "char": "<i1",
}
#: Bytes of the file walked at a time.
ULOG_WALK_BLOCK = 1 << 22
#: Bytes read at most at a time when the data messages of a block are read back.
ULOG_SPAN = 1 << 24
_MAGIC = b"ULog\x01\x12\x35"
#: Every ULog message type; and those pyulog handles after the definitions.
_TYPES = frozenset(b"BFIMPQARDLCSO")
_DATA_SECTION = frozenset(b"IMPQALCDOS")


def record_dtype(formats: Mapping[str, Any], topic: str) -> np.dtype:
    """The packed record of a topic's data message (after its 2-byte message id), from the
    log's formats (``pyulog.ULog.message_formats``: name -> an object whose ``fields`` are
    ``(type, array_size, name)``), flattened as pyulog flattens it: arrays as ``name[i]``,
    nested types as ``name.field``, trailing ``_padding`` fields dropped."""
    fields: list[tuple[str, str]] = []

    def flatten(prefix: str, type_name: str) -> None:
        for type_fmt, size, name in formats[type_name].fields:
            parts = [f"[{i}]" for i in range(size)] if size > 0 else [""]
            for part in parts:
                if type_fmt in ULOG_FIELD_TYPES:
                    fields.append((f"{prefix}{name}{part}", ULOG_FIELD_TYPES[type_fmt]))
                else:
                    flatten(f"{prefix}{name}{part}.", type_fmt)

    flatten("", topic)
    while fields and fields[-1][0].startswith("_padding"):
        fields.pop()
    return np.dtype(fields)


@dataclass
class UlogTopic:
    """One subscribed instance of a topic: its data messages' file offsets (where each
    record begins, after its message id), ``count`` of them."""

    name: str
    multi_id: int
    msg_id: int
    itemsize: int
    offsets: np.ndarray
    count: int = 0

    def add(self, found: list[int]) -> None:
        self.offsets[self.count : self.count + len(found)] = found
        self.count += len(found)


@dataclass
class _Walk:
    """The walk's state (:func:`walk_ulog`)."""

    wanted: Mapping[str, np.dtype] | None
    capacity: int
    subs: dict[int, str] = field(default_factory=dict)
    topics: dict[int, UlogTopic] = field(default_factory=dict)
    irregular: str | None = None
    data_section: bool = False

    def subscribe(self, payload: bytes, at: int) -> None:
        multi_id, msg_id = payload[0], struct.unpack_from("<H", payload, 1)[0]
        name = str(payload[3:], "utf-8", "ignore")
        if msg_id in self.subs:
            self.irregular = f"message id {msg_id} subscribed twice (byte {at})"
            return
        self.subs[msg_id] = name
        if self.wanted is None or name not in self.wanted:
            return
        if any(t.name == name and t.multi_id == multi_id for t in self.topics.values()):
            self.irregular = f"topic {name} instance {multi_id} subscribed twice (byte {at})"
            return
        dtype = self.wanted[name]
        self.topics[msg_id] = UlogTopic(name, multi_id, msg_id, dtype.itemsize,
                                        np.empty(self.capacity, dtype=np.int64))


def walk_ulog(path: Path, wanted: Mapping[str, np.dtype] | None = None) -> dict[str, Any]:
    """Walk the messages of the ULog file ``path``: ``file_bytes``, ``truncated_bytes``
    (bytes of a last message cut short), ``unknown_type_at`` (the offset of the first
    unknown message type: the walk stops there), ``messages``, or ``bad_header``.  With
    ``wanted`` (topic name -> record type, :func:`record_dtype`) also ``irregular`` (why
    pyulog would parse the file otherwise than the walk, module docstring: the walk stops
    there; None) and ``topics`` (message id -> :class:`UlogTopic` of each subscription of a
    wanted topic).  :data:`ULOG_WALK_BLOCK` bytes at a time; what it keeps is the offsets (8
    bytes per data message of the wanted topics)."""
    size = path.stat().st_size
    out: dict[str, Any] = {"file_bytes": size, "truncated_bytes": 0, "unknown_type_at": None,
                           "messages": 0, "irregular": None, "topics": {}}
    least = min((d.itemsize for d in (wanted or {}).values()), default=1) + 5
    walk = _Walk(wanted, capacity=size // least + 1)
    with path.open("rb") as fh:
        data = fh.read(max(16, ULOG_WALK_BLOCK))
        if len(data) < 16 or not data.startswith(_MAGIC):
            out["bad_header"] = True
            return out
        _walk_blocks(fh, data, walk, out)
    out["irregular"] = walk.irregular
    out["topics"] = walk.topics
    return out


def _walk_blocks(fh: Any, data: bytes, walk: _Walk, out: dict[str, Any]) -> None:
    """The message loop of :func:`walk_ulog` (the Python loop over every message: kept
    lean, its lookups bound to locals)."""
    unpack = struct.Struct("<HB").unpack_from
    unpack_id = struct.Struct("<H").unpack_from
    types, data_types, topics = _TYPES, _DATA_SECTION, walk.topics
    strict = walk.wanted is not None
    base, pos, n, eof = 0, 16, 0, False
    found: dict[int, list[int]] = {}
    while walk.irregular is None:
        end = len(data)
        if pos + 3 <= end:
            length, kind = unpack(data, pos)
            if kind not in types:
                out["unknown_type_at"] = base + pos
                walk.irregular = f"unknown message type at byte {base + pos}"
                break
            if pos + 3 + length <= end:
                if not strict:  # the framing only
                    pass
                elif kind == 68:  # 'D'
                    msg_id = unpack_id(data, pos + 3)[0] if length >= 2 else -1
                    topic = topics.get(msg_id)
                    if topic is not None:
                        if length != topic.itemsize + 2:
                            walk.irregular = (f"a {topic.name} message of {length - 2} bytes "
                                              f"at byte {base + pos}, its format has "
                                              f"{topic.itemsize}")
                            break
                        found.setdefault(msg_id, []).append(base + pos + 5)
                    elif msg_id not in walk.subs:
                        walk.irregular = (f"a data message of unknown subscription {msg_id} "
                                          f"at byte {base + pos}")
                        break
                elif walk.data_section and kind not in data_types:
                    walk.irregular = (f"message type {chr(kind)!r} after the definitions "
                                      f"(byte {base + pos})")
                    break
                elif kind in (65, 76, 67):  # 'A', 'L', 'C': the data section begins
                    walk.data_section = True
                    if kind == 65:
                        walk.subscribe(data[pos + 3 : pos + 3 + length], base + pos)
                pos += 3 + length
                n += 1
                continue
        if eof:  # what is left is a cut message (or nothing)
            out["truncated_bytes"] = end - pos
            break
        for msg_id, offs in found.items():
            topics[msg_id].add(offs)
        found.clear()
        more = fh.read(ULOG_WALK_BLOCK)
        eof = not more
        data, base, pos = data[pos:] + more, base + pos, 0
    for msg_id, offs in found.items():
        topics[msg_id].add(offs)
    out["messages"] = n


class UlogRecords:
    """The data messages of one topic instance at ``offsets`` (in the order given) of the
    file ``path``, read back as records of ``dtype`` for samples ``s0:s1:step`` (only the
    bytes of the ``fields`` asked for taken from each): the bytes they span read
    :data:`ULOG_SPAN` at most at a time."""

    def __init__(self, path: Path, offsets: np.ndarray, dtype: np.dtype) -> None:
        self.path, self.offsets, self.dtype = path, offsets, dtype

    def __len__(self) -> int:
        return int(self.offsets.shape[0])

    def _window(self, fields: tuple[str, ...] | None) -> tuple[int, np.dtype]:
        """Where in a record the bytes of ``fields`` begin, and their record type."""
        if not fields:
            return 0, self.dtype
        f = self.dtype.fields or {}
        lo = min(f[n][1] for n in fields)
        hi = max(f[n][1] + f[n][0].itemsize for n in fields)
        return lo, np.dtype({"names": list(fields), "formats": [f[n][0] for n in fields],
                             "offsets": [f[n][1] - lo for n in fields], "itemsize": hi - lo})

    def read(self, s0: int, s1: int, step: int = 1,
             fields: tuple[str, ...] | None = None) -> np.ndarray:
        offs = self.offsets[s0:s1:step]
        at, dtype = self._window(fields)
        k, size = offs.shape[0], dtype.itemsize
        out = np.empty(k, dtype=dtype)
        if k == 0:
            return out
        order = None if k < 2 or np.all(offs[1:] > offs[:-1]) else np.argsort(offs)
        s = (offs if order is None else offs[order]) + at
        width = np.arange(size)
        with self.path.open("rb") as fh:
            i = 0
            while i < k:
                j = int(np.searchsorted(s, s[i] + max(ULOG_SPAN - size, 0), side="right"))
                j = max(j, i + 1)
                lo, hi = int(s[i]), int(s[j - 1]) + size
                fh.seek(lo)
                raw = np.frombuffer(fh.read(hi - lo), dtype=np.uint8)
                rec = raw[(s[i:j] - lo)[:, None] + width].view(dtype).reshape(j - i)
                if order is None:
                    out[i:j] = rec
                else:
                    out[order[i:j]] = rec
                i = j
        return out

    def field(self, name: str, dtype: Any, block: int) -> np.ndarray:
        """One field of every record, as ``dtype``, read ``block`` records at a time."""
        out = np.empty(len(self), dtype=dtype)
        for s0 in range(0, len(self), block):
            s1 = min(len(self), s0 + block)
            out[s0:s1] = self.read(s0, s1, fields=(name,))[name]
        return out


class H5Rows:
    """Rows ``s0:s1:step`` of an HDF5 dataset (``width`` columns) as float64, NaN beyond its
    ``rows`` (a reference shorter than the IMU data); read errors raise ``ValueError``
    naming the file."""

    def __init__(self, path: Path, dataset: Any, width: int) -> None:
        self.path, self.dataset, self.width = path, dataset, width
        self.rows = int(dataset.shape[0])

    def read(self, s0: int, s1: int, step: int = 1) -> np.ndarray:
        count = len(range(s0, s1, step))
        stop = min(s1, self.rows)
        try:
            part = (np.asarray(self.dataset[s0:stop:step], dtype=float) if stop > s0
                    else np.empty((0, self.width)))
        except (OSError, KeyError, RuntimeError) as exc:
            raise ValueError(f"{self.path}: the HDF5 file cannot be read, truncated or "
                             f"corrupted ({type(exc).__name__}: {exc})") from None
        if part.shape[0] == count:
            return part
        out = np.full((count, self.width), np.nan)
        out[: part.shape[0]] = part
        return out
