"""The file side of the logs read block by block (``dualarc.readers.read_log_in_blocks``):
the file offsets of the data messages of the topics a PX4 ULog log needs, found by pyulog's
own parse (:func:`ulog_offsets`: each record it accepts kept as its offset, not its bytes),
those records read back a block at a time (:class:`UlogRecords`), a walk over the file's
message framing for what pyulog does not say (:func:`walk_ulog`: a last message cut short,
an unknown message type, where pyulog's read stops), and the rows of an HDF5 dataset read a
block at a time (:class:`H5Rows`).

The walk follows the message framing of the ULog format (PX4 docs, "ULog File Format": a
16-byte header, then messages of a 2-byte size, a 1-byte type and their payload) as pyulog's
parse (version 1.3) takes it: the definitions end at the first subscription or logged
string; after a message of a type pyulog does not parse where it stands, the walk reads on
where pyulog does (one byte on after a corrupt header, else after the message, or after a
sync sequence pyulog searches for); at a message pyulog's parse fails on with an error that
ends its read, the walk ends too.
"""

from __future__ import annotations

import struct
import zlib
from array import array
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["H5_CHUNK_CACHE_MAX", "H5_STREAM_ROWS", "ULOG_FIELD_TYPES", "ULOG_SPAN",
           "ULOG_WALK_BLOCK", "H5Rows", "UlogRecords", "UlogTopic", "record_dtype", "ulog_offsets",
           "walk_ulog"]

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
    """One topic instance of a ULog file as pyulog holds it (an item of its ``data_list``):
    the file offsets of its records (where each begins, after its message id) in the order
    pyulog accepted them."""

    name: str
    multi_id: int
    msg_id: int
    offsets: np.ndarray

    @property
    def count(self) -> int:
        return int(self.offsets.shape[0])


class _Offsets(bytearray):
    """A subscription's buffer in pyulog's parse (:func:`ulog_offsets`): for each record
    pyulog appends to it (its ``+=``, after its own checks), the file offset where the
    record begins (``tell`` is the position just after it) instead of its bytes.  It stays
    empty: pyulog's topic array of it (``numpy.frombuffer``) holds no record; ``len`` is
    the records' count, which pyulog asks to keep a topic instance with data."""

    def __init__(self, tell: Callable[[], int]) -> None:
        super().__init__()
        self.offsets = array("q")
        self._tell = tell

    def __iadd__(self, record: Any) -> _Offsets:
        self.offsets.append(self._tell() - len(record))
        return self

    def __len__(self) -> int:
        return len(self.offsets)


def _offsets_parser(ULog: Any) -> Any:
    """pyulog's ``ULog`` with each subscription's buffer an :class:`_Offsets` (pyulog 1.3
    makes a subscription with ``self._MessageAddLogged(...)`` and appends each accepted
    record to its ``buffer``; its file is ``self._file_handle``)."""

    class Subscription(ULog._MessageAddLogged):  # type: ignore[name-defined]
        owner: Any = None

        def __init__(self, *args: Any) -> None:
            super().__init__(*args)
            self.buffer = _Offsets(Subscription.owner._file_handle.tell)

    class OffsetsULog(ULog):  # type: ignore[misc, valid-type]
        _MessageAddLogged = Subscription

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            Subscription.owner = self
            super().__init__(*args, **kwargs)

    return OffsetsULog


def ulog_offsets(ULog: Any, path: Path, topics: list[str]) -> tuple[Any, Callable[[Any],
                                                                                  UlogTopic]]:
    """pyulog's own parse of the ULog file ``path`` with ``topics`` as its filter, as
    ``ULog(str(path), topics)`` (``ULog``: pyulog's class), every decision pyulog's (which
    data message it accepts, skips or stops at, which subscription and which appended
    section it reads), each record it accepts kept as its file offset (8 bytes) instead of
    its bytes (:class:`_Offsets`).  Returns the ``ULog`` (its ``data_list`` the topic
    instances pyulog would hold, in its order, their arrays empty; its metadata, dropouts
    and corruption flag pyulog's) and ``topic(item)``: the :class:`UlogTopic` of one of its
    ``data_list`` items.  pyulog's exceptions pass; ``TypeError`` where its parse is not
    pyulog 1.3's (no subscription class or buffer to replace)."""
    if not isinstance(getattr(ULog, "_MessageAddLogged", None), type):
        raise TypeError("pyulog's ULog has no _MessageAddLogged subscription class")
    ulog = _offsets_parser(ULog)(str(path), list(topics))

    def topic(item: Any) -> UlogTopic:
        base: Any = next(iter(item.data.values()), None)
        while isinstance(base, np.ndarray):
            base = base.base
        sink = base.obj if isinstance(base, memoryview) else base
        if not isinstance(sink, _Offsets):
            raise TypeError(f"pyulog's topic {item.name} is not held by its offsets")
        return UlogTopic(item.name, int(item.multi_id), int(item.msg_id),
                         np.frombuffer(sink.offsets, dtype=np.int64))
    return ulog, topic


@dataclass
class _Walk:
    """The walk's state (:func:`walk_ulog`), carried across its blocks: whether it is in
    the data section, whether pyulog would still search for a sync sequence, the first
    message of an unknown type and where pyulog's read stops."""

    data_section: bool = False
    has_sync: bool = True
    unknown_at: int | None = None
    stopped_at: int | None = None


def walk_ulog(path: Path) -> dict[str, Any]:
    """Walk the messages of the ULog file ``path`` as pyulog's parse does (module
    docstring): ``file_bytes``, ``truncated_bytes`` (bytes of a last message cut short),
    ``unknown_type_at`` (the offset of the first message of a type the format does not
    have), ``unread_from`` (where pyulog's parse stops reading, a message it fails on;
    None), ``messages``, or ``bad_header``.  :data:`ULOG_WALK_BLOCK` bytes at a time; it
    keeps nothing per message."""
    size = path.stat().st_size
    out: dict[str, Any] = {"file_bytes": size, "truncated_bytes": 0, "unknown_type_at": None,
                           "unread_from": None, "messages": 0}
    walk = _Walk()
    with path.open("rb") as fh:
        data = fh.read(max(16, ULOG_WALK_BLOCK))
        if len(data) < 16 or not data.startswith(_MAGIC):
            out["bad_header"] = True
            return out
        _walk_blocks(fh, data, walk, out)
    out.update(unknown_type_at=walk.unknown_at, unread_from=walk.stopped_at)
    return out


def _walk_blocks(fh: Any, data: bytes, walk: _Walk, out: dict[str, Any]) -> None:
    """The message loop of :func:`walk_ulog` (the Python loop over every message: kept
    lean; a data message of the data section is stepped over here, any other message taken
    by :func:`_message`)."""
    unpack = struct.Struct("<HB").unpack_from
    base, pos, n, eof, in_data = 0, 16, 0, False, False
    while walk.stopped_at is None:
        end = len(data)
        if pos + 3 <= end:
            length, kind = unpack(data, pos)
            if pos + 3 + length <= end:
                n += 1
                if kind == 68 and in_data and length >= 2:  # 'D'
                    pos += 3 + length
                    continue
                at = _message(walk, fh, data, pos, base)
                in_data = walk.data_section
                if at <= base + end:
                    pos = at - base
                else:  # past a sync sequence beyond this block
                    fh.seek(at)
                    data, base, pos, eof = fh.read(ULOG_WALK_BLOCK), at, 0, False
                continue
        if eof:  # what is left is a cut message (or nothing)
            out["truncated_bytes"] = end - pos
            break
        more = fh.read(ULOG_WALK_BLOCK)
        eof = not more
        data, base, pos = data[pos:] + more, base + pos, 0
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


#: The largest chunk (bytes, as float64) of an HDF5 dataset that :class:`H5Rows` keeps
#: inflated (one at a time); a dataset of larger chunks inflates a chunk again for every
#: read in it.
H5_CHUNK_CACHE_MAX = 1 << 27
#: Rows inflated at a time from a chunk read as a stream (:class:`_DeflateStream`); twice as
#: many are kept before the stream's position, for a read that starts a little before it.
H5_STREAM_ROWS = 1 << 16
#: Compressed bytes read from the file at a time by :class:`_DeflateStream`.
_STREAM_READ = 1 << 20
#: HDF5's filter id of deflate (gzip), fixed by the file format (``H5Z_FILTER_DEFLATE``).
_H5_DEFLATE = 1


class H5Rows:
    """Rows ``s0:s1:step`` of an HDF5 dataset (``width`` columns) as float64, NaN beyond its
    ``rows`` (a reference shorter than the IMU data); read errors raise ``ValueError``
    naming the file.

    A dataset whose chunks are larger than the file's chunk cache (HDF5 keeps a cache per
    dataset of the size the file was opened with, 8 MiB by default with HDF5 2.0) and no
    larger than :data:`H5_CHUNK_CACHE_MAX` (``chunk_cache``) is read a chunk at a time,
    the last chunk read kept as float64 and the rows asked for taken from it: HDF5 keeps an
    inflated chunk only if it fits its cache, so every read of a block, or of a few rows,
    in a larger chunk inflated the whole chunk again (reading one in chunks of 2,097,152
    rows took minutes per thousand small reads); and a cache of one chunk given to HDF5
    (its dataset access list) held memory beyond that chunk after reads out of order
    (1,218 MiB at 10 M samples, the benchmark's ``cli-hdf5-big-chunks``).  A dataset of
    larger chunks (a BROAD trial is one chunk per dataset: 240-320 MB at 10 M samples) whose
    only filter is deflate is inflated from the file as a stream (:class:`_DeflateStream`:
    each chunk once per pass in order, with a few rows held).  Any other dataset is read by
    h5py request by request."""

    def __init__(self, path: Path, dataset: Any, width: int, chunk_cache: bool = True
                 ) -> None:
        self.path, self.dataset, self.width = path, dataset, width
        self.rows = int(dataset.shape[0])
        self.chunk_rows = 0
        self._chunk: tuple[int, np.ndarray] | None = None
        self.stream: _DeflateStream | None = None
        chunks = getattr(dataset, "chunks", None)
        if chunk_cache and chunks:
            nbytes = int(np.prod(chunks)) * 8
            if dataset.file.id.get_access_plist().get_cache()[2] < nbytes <= H5_CHUNK_CACHE_MAX:
                self.chunk_rows = int(chunks[0])
            elif nbytes > H5_CHUNK_CACHE_MAX and _streams(dataset, width):
                self.stream = _DeflateStream(path, dataset, width)

    def read(self, s0: int, s1: int, step: int = 1) -> np.ndarray:
        count = len(range(s0, s1, step))
        stop = min(s1, self.rows)
        try:
            part = (self._rows(s0, stop, step) if stop > s0
                    else np.empty((0, self.width)))
        except (OSError, KeyError, RuntimeError, zlib.error) as exc:
            raise ValueError(f"{self.path}: the HDF5 file cannot be read, truncated or "
                             f"corrupted ({type(exc).__name__}: {exc})") from None
        if part.shape[0] == count:
            return part
        out = np.full((count, self.width), np.nan)
        out[: part.shape[0]] = part
        return out

    def _rows(self, s0: int, stop: int, step: int) -> np.ndarray:
        """Rows ``s0:stop:step`` (within the dataset) as float64: by h5py, or from the
        chunks they lie in, each read whole once (:meth:`_chunk_at`), or inflated as a
        stream (:class:`_DeflateStream`)."""
        if self.stream is not None:
            return self.stream.rows(s0, stop, step)
        if not self.chunk_rows:
            return np.asarray(self.dataset[s0:stop:step], dtype=float)
        out = np.empty((len(range(s0, stop, step)), self.width))
        j, r = 0, s0
        while r < stop:
            c0, chunk = self._chunk_at(r)
            c1 = min(stop, c0 + chunk.shape[0])
            rows = chunk[r - c0 : c1 - c0 : step]
            out[j : j + rows.shape[0]] = rows
            j += rows.shape[0]
            r += rows.shape[0] * step
        return out

    def _chunk_at(self, r: int) -> tuple[int, np.ndarray]:
        """The first row and the rows (float64) of the chunk row ``r`` lies in: the one
        kept, or read (the one kept dropped first)."""
        c0 = r - r % self.chunk_rows
        if self._chunk is None or self._chunk[0] != c0:
            self._chunk = None
            self._chunk = (c0, np.asarray(self.dataset[c0 : c0 + self.chunk_rows],
                                          dtype=float).reshape(-1, self.width))
        return self._chunk


def _streams(dataset: Any, width: int) -> bool:
    """Whether :class:`_DeflateStream` can read ``dataset``: a file on disk, rows of
    ``width`` numeric values, chunks that span whole rows, deflate its only filter."""
    shape, chunks = tuple(dataset.shape), tuple(dataset.chunks)
    if len(shape) != 2 or shape[1] != width or chunks[1:] != shape[1:]:
        return False
    if dataset.dtype.kind not in "fiub" or dataset.dtype.fields is not None:
        return False
    if not Path(str(dataset.file.filename)).is_file():
        return False
    plist = dataset.id.get_create_plist()
    return plist.get_nfilters() == 1 and plist.get_filter(0)[0] == _H5_DEFLATE


class _DeflateStream:
    """The rows of an HDF5 dataset stored in deflate (gzip) chunks too large to keep
    inflated (:class:`H5Rows`), inflated from the file as a stream (``zlib``, from each
    chunk's file offset, ``get_chunk_info_by_coord``; :class:`_ChunkStream`): a read goes on
    from where the last one in its chunk stopped, :data:`H5_STREAM_ROWS` rows at a time,
    and the last two such pieces stay inflated (a read that starts a little before where the
    last one ended, the estimate's context, when that one went just into a new piece); the
    streams of the last two chunks read are kept (the context across a chunk's end); a read
    before what a stream keeps starts its chunk's stream again.  One pass in order inflates
    each chunk once; h5py inflated the whole chunk for every read in it (2.2 s a read in a
    chunk of 240 MB on the 2-core machine).  A chunk not stored deflated (never written,
    or its filter skipped) is read by h5py."""

    def __init__(self, path: Path, dataset: Any, width: int) -> None:
        self.path, self.dataset, self.width = path, dataset, width
        self.file = Path(str(dataset.file.filename))
        self.chunk_rows = int(dataset.chunks[0])
        self._streams: dict[int, _ChunkStream | None] = {}  # by first row; None: by h5py

    def rows(self, s0: int, stop: int, step: int) -> np.ndarray:
        """Rows ``s0:stop:step`` (within the dataset) as float64."""
        out = np.empty((len(range(s0, stop, step)), self.width))
        j, r = 0, s0
        with self.file.open("rb") as fh:
            while r < stop:
                c0 = r - r % self.chunk_rows
                c1 = min(stop, c0 + self.chunk_rows)
                stream = self._stream(c0, r)
                while r < c1:
                    got = (np.asarray(self.dataset[r:c1:step], dtype=float) if stream is None
                           else stream.rows(fh, r, c1, step)).reshape(-1, self.width)
                    out[j : j + got.shape[0]] = got  # none: r lies past this piece
                    j += got.shape[0]
                    r += got.shape[0] * step
        return out

    def _stream(self, c0: int, r: int) -> _ChunkStream | None:
        """The stream of the chunk whose first row is ``c0`` that can give row ``r`` (kept,
        or started; the streams of the last two chunks kept); None where h5py reads it."""
        stream = self._streams.pop(c0, None)
        if stream is None or r < stream.first_kept:
            info = self.dataset.id.get_chunk_info_by_coord((c0, 0))
            stream = (_ChunkStream(self, c0, info) if info.byte_offset is not None
                      and info.filter_mask == 0 else None)
        self._streams[c0] = stream
        while len(self._streams) > 2:
            del self._streams[next(iter(self._streams))]
        return stream


class _ChunkStream:
    """One chunk of a :class:`_DeflateStream`, inflated from its beginning (``info``: its
    ``StoreInfo``): the rows inflated last (two pieces) and the stream's state."""

    def __init__(self, owner: _DeflateStream, c0: int, info: Any) -> None:
        self.owner, self.c0 = owner, c0
        self.dtype = owner.dataset.dtype
        self.end_row = min(c0 + owner.chunk_rows, int(owner.dataset.shape[0]))
        self._z = zlib.decompressobj()
        self._src, self._end = int(info.byte_offset), int(info.byte_offset) + int(info.size)
        self.at = c0  # the first row not inflated yet
        self._tail = np.empty((0, owner.width))  # the rows just before it

    @property
    def first_kept(self) -> int:
        return self.at - self._tail.shape[0]

    def rows(self, fh: Any, r: int, c1: int, step: int) -> np.ndarray:
        """Rows ``r:c1:step`` of the chunk that it keeps or inflates next (at least one
        where ``r`` is inflated next; none where ``r`` lies past the next piece)."""
        if r >= self.at:
            self._advance(fh)
        return self._tail[r - self.first_kept : min(c1, self.at) - self.first_kept : step]

    def _advance(self, fh: Any) -> None:
        """Inflate the next :data:`H5_STREAM_ROWS` rows of the chunk (fewer at its end),
        kept with the rows before them up to twice :data:`H5_STREAM_ROWS` in all."""
        width = self.owner.width
        k = min(H5_STREAM_ROWS, self.end_row - self.at)
        nbytes = k * width * self.dtype.itemsize
        data = bytearray()
        while len(data) < nbytes:
            raw = self._z.unconsumed_tail
            if not raw:
                if self._src >= self._end or self._z.eof:
                    name = self.owner.dataset.name.lstrip("/")
                    raise ValueError(f"{self.owner.path}: the HDF5 file cannot be read, "
                                     f"truncated or corrupted (dataset '{name}': its chunk "
                                     f"at row {self.c0} inflates to fewer rows than it holds)")
                fh.seek(self._src)
                raw = fh.read(min(_STREAM_READ, self._end - self._src))
                self._src = self._src + len(raw) if raw else self._end
            data += self._z.decompress(raw, nbytes - len(data))
        new = np.frombuffer(bytes(data), dtype=self.dtype).astype(float).reshape(k, width)
        keep = self._tail[max(0, self._tail.shape[0] + k - 2 * H5_STREAM_ROWS):]
        self._tail = np.concatenate([keep, new]) if keep.shape[0] else new
        self.at += k
