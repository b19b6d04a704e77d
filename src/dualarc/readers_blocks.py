"""The file side of the logs read block by block (``dualarc.readers.read_log_in_blocks``):
a PX4 ULog file walked message by message to find the data messages of the topics it needs
(their file offsets, nothing else kept), those messages read back a block at a time, and the
rows of an HDF5 dataset read a block at a time.

The ULog walk follows the message framing of the ULog format (PX4 docs, "ULog File Format":
a 16-byte header, then messages of a 2-byte size, a 1-byte type and their payload) as
pyulog's parse (version 1.3) takes it, with the wanted topics as its filter: the
definitions end at the first subscription or logged string; a data message of a wanted
topic of another size than its record is skipped (pyulog then finds the file corrupted),
one of any other or of no subscription is skipped; a subscription of a wanted topic replaces
what its message id held, one of another topic leaves it; after a message of a type pyulog
does not parse where it stands, the walk reads on where pyulog does (one byte on after a
corrupt header, else after the message, or after a sync sequence pyulog searches for); at a
message pyulog's parse fails on with an error that ends its read, the walk ends too.  It
calls a file *irregular* where pyulog would read it otherwise in a way the walk does not
repeat: two subscriptions of one topic instance, a wanted topic without an 8-byte time
stamp.  The reader then reads such a file whole, as before.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["H5_CHUNK_CACHE_MAX", "ULOG_FIELD_TYPES", "ULOG_SPAN", "ULOG_WALK_BLOCK", "H5Rows",
           "UlogRecords", "UlogTopic", "h5_dataset", "record_dtype", "walk_ulog"]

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
#: The types pyulog parses in the definitions (a subscription or logged string ends them),
#: and in the data section.
_DEFINITIONS = frozenset(b"IMFPQB")
_DATA_SECTION = frozenset(b"IMPQALCDOS")
#: The least payload of a message of the data section pyulog parses without an error that
#: ends its read.
_LEAST = {ord("D"): 2, ord("A"): 3, ord("L"): 9, ord("C"): 11, ord("M"): 1, ord("Q"): 1}
#: The sync sequence (ULog format: a ``S`` message's payload) pyulog searches for.
_SYNC = b"\x2f\x73\x13\x20\x25\x0c\xbb\x12"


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
    """The walk's state (:func:`walk_ulog`), carried across its blocks: the subscriptions
    of the wanted topics (message id -> :class:`UlogTopic`), the offsets found since the
    last flush, whether pyulog would still search for a sync sequence, and what it found
    (``skipped``: data messages of a wanted topic of another size than its format's, the
    first one's offset; ``irregular``: why it stopped)."""

    wanted: Mapping[str, np.dtype] | None
    capacity: int
    topics: dict[int, UlogTopic] = field(default_factory=dict)
    found: dict[int, list[int]] = field(default_factory=dict)
    irregular: str | None = None
    data_section: bool = False
    has_sync: bool = True
    unknown_at: int | None = None
    stopped_at: int | None = None
    skipped: int = 0
    skipped_at: int | None = None

    def subscribe(self, payload: bytes, at: int) -> None:
        """A subscription message (``payload`` of 3 bytes or more) as pyulog takes it with
        the wanted topics as its filter: a wanted topic's replaces what the message id held
        (its data so far lost); any other leaves a wanted topic's subscription in place."""
        multi_id, msg_id = payload[0], struct.unpack_from("<H", payload, 1)[0]
        name = str(payload[3:], "utf-8", "ignore")
        if self.wanted is None or name not in self.wanted:
            return
        if any(t.name == name and t.multi_id == multi_id and i != msg_id
               for i, t in self.topics.items()):
            self.irregular = f"topic {name} instance {multi_id} subscribed twice (byte {at})"
            return
        dtype = self.wanted[name]
        fields = dtype.fields or {}
        if "timestamp" not in fields or fields["timestamp"][1] + 8 > dtype.itemsize:
            # pyulog reads a uint64 time stamp from each message and stops where it cannot
            self.irregular = f"topic {name} has no 8-byte timestamp field (byte {at})"
            return
        self.found.pop(msg_id, None)
        self.topics[msg_id] = UlogTopic(name, multi_id, msg_id, dtype.itemsize,
                                        np.empty(self.capacity, dtype=np.int64))

    def skip(self, at: int) -> None:
        """A wanted topic's data message of another size than its format's at ``at``:
        pyulog skips it and marks the file corrupted (its largest size accepted, counted
        after the format's trailing padding is dropped, is the record's size)."""
        self.skipped += 1
        if self.skipped_at is None:
            self.skipped_at = at

    def flush(self) -> None:
        for msg_id, offs in self.found.items():
            self.topics[msg_id].add(offs)
        self.found.clear()


def walk_ulog(path: Path, wanted: Mapping[str, np.dtype] | None = None) -> dict[str, Any]:
    """Walk the messages of the ULog file ``path`` as pyulog's parse does (module
    docstring): ``file_bytes``, ``truncated_bytes`` (bytes of a last message cut short),
    ``unknown_type_at`` (the offset of the first message of a type the format does not
    have), ``unread_from`` (where pyulog's parse stops reading, a message it fails on;
    None), ``messages``, or ``bad_header``.  With ``wanted`` (topic name -> record type,
    :func:`record_dtype`) also ``topics`` (message id -> :class:`UlogTopic` of each
    subscription of a wanted topic, as pyulog keeps it), ``skipped`` and ``skipped_at``
    (the data messages of a wanted topic pyulog skips, of another size than the record's,
    and the first one's offset: pyulog then finds the file corrupted) and ``irregular``
    (why pyulog would parse the file otherwise than the walk: the walk stops there; None).
    :data:`ULOG_WALK_BLOCK` bytes at a time; what it keeps is the offsets (8 bytes per data
    message of the wanted topics)."""
    size = path.stat().st_size
    out: dict[str, Any] = {"file_bytes": size, "truncated_bytes": 0, "unknown_type_at": None,
                           "unread_from": None, "messages": 0, "irregular": None,
                           "topics": {}, "skipped": 0, "skipped_at": None}
    least = min((d.itemsize for d in (wanted or {}).values()), default=1) + 5
    walk = _Walk(wanted, capacity=size // least + 1)
    with path.open("rb") as fh:
        data = fh.read(max(16, ULOG_WALK_BLOCK))
        if len(data) < 16 or not data.startswith(_MAGIC):
            out["bad_header"] = True
            return out
        _walk_blocks(fh, data, walk, out)
    out.update(irregular=walk.irregular, topics=walk.topics, unknown_type_at=walk.unknown_at,
               unread_from=walk.stopped_at, skipped=walk.skipped, skipped_at=walk.skipped_at)
    return out


def _walk_blocks(fh: Any, data: bytes, walk: _Walk, out: dict[str, Any]) -> None:
    """The message loop of :func:`walk_ulog` (the Python loop over every message: kept
    lean, its lookups bound to locals; a data message of the data section is taken here,
    any other by :func:`_message`)."""
    unpack = struct.Struct("<HB").unpack_from
    unpack_id = struct.Struct("<H").unpack_from
    topics, found, strict = walk.topics, walk.found, walk.wanted is not None
    base, pos, n, eof, in_data = 0, 16, 0, False, False
    while walk.irregular is None and walk.stopped_at is None:
        end = len(data)
        if pos + 3 <= end:
            length, kind = unpack(data, pos)
            if pos + 3 + length <= end:
                n += 1
                if kind == 68 and in_data and length >= 2:  # 'D'
                    if strict:
                        msg_id = unpack_id(data, pos + 3)[0]
                        topic = topics.get(msg_id)
                        if topic is None:  # another topic's, or no subscription's: skipped
                            pass
                        elif length == topic.itemsize + 2:
                            found.setdefault(msg_id, []).append(base + pos + 5)
                        else:
                            walk.skip(base + pos)
                    pos += 3 + length
                    continue
                at = _message(walk, fh, data, pos, base)
                in_data = walk.data_section
                if at <= base + end:
                    pos = at - base
                else:  # past a sync sequence beyond this block
                    walk.flush()
                    fh.seek(at)
                    data, base, pos, eof = fh.read(ULOG_WALK_BLOCK), at, 0, False
                continue
        if eof:  # what is left is a cut message (or nothing)
            out["truncated_bytes"] = end - pos
            break
        walk.flush()
        more = fh.read(ULOG_WALK_BLOCK)
        eof = not more
        data, base, pos = data[pos:] + more, base + pos, 0
    walk.flush()
    out["messages"] = n


def _message(walk: _Walk, fh: Any, data: bytes, pos: int, base: int) -> int:
    """The message at ``pos`` of ``data`` (at ``base`` in the file; complete, not a data
    message of the data section) as pyulog's parse takes it: the file offset of the message
    read next.  The definitions end at a subscription or a logged string; a type pyulog
    does not parse in the section it is in is an unknown one (:func:`_unknown`); a message
    pyulog's parse stops its read at (:func:`_stops_pyulog`) ends the walk there."""
    length, kind = struct.unpack_from("<HB", data, pos)
    at = base + pos
    if kind not in _TYPES and walk.unknown_at is None:
        walk.unknown_at = at
    payload = data[pos + 3 : pos + 3 + length]
    if not walk.data_section:
        if kind in _DEFINITIONS:
            return at + 3 + length
        if kind not in (65, 76, 67):  # 'A', 'L', 'C' begin the data section
            return _unknown(walk, fh, at, kind, payload, sync=False)
        walk.data_section = True
    if kind not in _DATA_SECTION:
        return _unknown(walk, fh, at, kind, payload, sync=True)
    if _stops_pyulog(kind, payload):
        walk.stopped_at = at
    elif kind == 65:
        walk.subscribe(payload, at)
    return at + 3 + length


def _unknown(walk: _Walk, fh: Any, at: int, kind: int, payload: bytes, sync: bool) -> int:
    """Where pyulog reads on after a message of a type it does not parse at ``at``: a
    corrupt header (type 0, size 0 or over 10,000 bytes) one byte on, else after the
    message; in the data section (``sync``), while a search has not failed, after the first
    sync sequence from there to the end of the file (corrupt header; a failed search ends
    the searches) or in the message's payload (:func:`_find_sync`)."""
    length = len(payload)
    if kind == 0 or length == 0 or length > 10000:
        if sync and walk.has_sync:
            found = _find_sync(fh, at + 1)
            if found is not None:
                return found + len(_SYNC)
            walk.has_sync = False
        return at + 1
    if sync and walk.has_sync:
        i = payload.find(_SYNC)
        if i >= 0:
            return at + 3 + i + len(_SYNC)
    return at + 3 + length


def _find_sync(fh: Any, start: int) -> int | None:
    """The file offset of the first sync sequence at ``start`` or after (None: none),
    :data:`ULOG_WALK_BLOCK` bytes read at a time; the file's position left as it was."""
    back = fh.tell()
    fh.seek(start)
    at, tail = start, b""
    try:
        while True:
            chunk = fh.read(ULOG_WALK_BLOCK)
            if not chunk:
                return None
            buf = tail + chunk
            i = buf.find(_SYNC)
            if i >= 0:
                return at - len(tail) + i
            at += len(chunk)
            tail = buf[-(len(_SYNC) - 1) :]
    finally:
        fh.seek(back)


def _stops_pyulog(kind: int, payload: bytes) -> bool:
    """Whether pyulog's parse of a message of the data section fails on ``payload`` with a
    ``struct.error``, which ends its read of the file (silently): a payload shorter than
    its fixed part, a dropout not of 2 bytes, an information or parameter value not of its
    type's size."""
    if len(payload) < _LEAST.get(kind, 0):
        return True
    if kind == 79:  # 'O'
        return len(payload) != 2
    if kind not in (73, 77, 80, 81):  # 'I', 'M', 'P', 'Q'
        return False
    p = payload[1:] if kind in (77, 81) else payload
    if not p:
        return True
    key = str(p[1 : 1 + p[0]], "utf-8", "ignore").split(" ")
    if len(key) < 2 or key[0] not in ULOG_FIELD_TYPES:  # an error pyulog catches, a string
        return False
    return len(p) - 1 - p[0] != np.dtype(ULOG_FIELD_TYPES[key[0]]).itemsize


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


#: The largest chunk (bytes, inflated) an HDF5 dataset read block by block keeps in its chunk
#: cache (:func:`h5_dataset`); a dataset of larger chunks inflates a chunk again for every
#: read in it.
H5_CHUNK_CACHE_MAX = 1 << 27


def h5_dataset(fh: Any, name: str, h5py: Any) -> Any:
    """The object ``name`` of the open HDF5 file ``fh`` (``fh[name]``); a dataset whose
    chunks are larger than the file's chunk cache (HDF5 keeps a cache per dataset, of the
    size the file was opened with: 8 MiB by default with HDF5 2.0) opened again with a
    cache that holds one of its chunks (up to :data:`H5_CHUNK_CACHE_MAX` bytes).  HDF5
    keeps an inflated chunk only if it fits the cache: without it, every read of a block,
    or of a few rows, of a dataset in larger chunks inflates the whole chunk again; with
    it, a pass over the rows in order inflates each chunk once.  It costs one chunk's
    memory per such dataset, once read."""
    obj = fh[name]
    chunks = getattr(obj, "chunks", None) if isinstance(obj, h5py.Dataset) else None
    if not chunks:
        return obj
    nbytes = int(np.prod(chunks)) * obj.dtype.itemsize
    if nbytes <= fh.id.get_access_plist().get_cache()[2] or nbytes > H5_CHUNK_CACHE_MAX:
        return obj
    obj.id.close()  # a dataset's cache is its first opening's: this one closed first
    dapl = h5py.h5p.create(h5py.h5p.DATASET_ACCESS)
    dapl.set_chunk_cache(101, nbytes, 1.0)
    return h5py.Dataset(h5py.h5d.open(fh.id, name.encode(), dapl))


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
            part = (self._rows(s0, stop, step, count) if stop > s0
                    else np.empty((0, self.width)))
        except (OSError, KeyError, RuntimeError) as exc:
            raise ValueError(f"{self.path}: the HDF5 file cannot be read, truncated or "
                             f"corrupted ({type(exc).__name__}: {exc})") from None
        if part.shape[0] == count:
            return part
        out = np.full((count, self.width), np.nan)
        out[: part.shape[0]] = part
        return out

    def _rows(self, s0: int, stop: int, step: int, count: int) -> np.ndarray:
        """Rows ``s0:stop:step`` of the dataset as float64.  Of a chunked dataset, every
        ``step``-th row is taken from contiguous reads of ``step * max(1, count // step)``
        rows (no more than ``count`` or ``step``): HDF5's strided read of a chunked dataset
        whose chunk cache holds a chunk (:func:`h5_dataset`) kept a chunk's memory for every
        chunk it crossed (64 MiB more per chunk of 2,097,152 rows of 4 float64)."""
        if step == 1 or not self.dataset.chunks:
            return np.asarray(self.dataset[s0:stop:step], dtype=float)
        out = np.empty((len(range(s0, stop, step)), self.width))
        piece = step * max(1, count // step)
        for j, p0 in enumerate(range(s0, stop, piece)):
            rows = np.asarray(self.dataset[p0 : min(stop, p0 + piece)], dtype=float)[::step]
            out[j * (piece // step) : j * (piece // step) + rows.shape[0]] = rows
        return out
