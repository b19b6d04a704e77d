r"""The store of a sweep: a folder with a manifest, one file per finished block of runs, and
the final tables (see :mod:`dualarc.scale.sweep` for the layout).

Integrity
---------
* Every file is written to a temporary name (``.<name>.dualarc-tmp-<pid>-<random>``) and
  renamed, so a file is complete or absent.  Only temporary files of that form, named after a
  file this store writes, are ever removed; nothing else in the folder is deleted.
* The manifest records, for every finished block, its file, its row count, its size and its
  SHA-256.  On resume each block is verified against that record (hash, size, parsed rows);
  a block that is missing, unrecorded, truncated, altered, replaced or duplicated is
  recomputed, with a note naming the file.  The final concatenation verifies every block
  again and refuses (naming the file) one that changed since.
* The manifest itself is validated field by field (format, fingerprint, block size, block
  list, records); a damaged manifest is refused with the field and what was expected.
* A folder that holds files but no manifest is not a sweep: it is refused unless
  ``force=True`` (``dualarc sweep --force``), and even then only the store's own files are
  written.

Block files are Parquet (typed, through ``pyarrow``) when ``pyarrow`` is installed, else CSV;
the manifest records which (``block_format``), and the final ``results.csv`` is the same
bytes either way.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
import secrets
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from .grid import Block, Sweep
from .schema import (
    ROW_COLUMNS,
    ROW_NAMES,
    SUMMARY_COLUMNS,
    SUMMARY_NAMES,
    parse_lines,
    read_table,
)

__all__ = [
    "BLOCK_FORMATS",
    "MANIFEST_FORMAT",
    "ROW_COLUMNS",
    "SUMMARY_COLUMNS",
    "Store",
    "check_target",
    "load_sweep",
    "read_table",
]

#: Format tag of the manifest (``/1``: the earlier store without block checksums, resumed by
#: recomputing its blocks).
MANIFEST_FORMAT = "dualarc-sweep/2"
_OLD_FORMATS = ("dualarc-sweep/1",)
#: Default number of runs per block (the unit of work and of storage).
DEFAULT_BLOCK = 20
#: Block file formats, by preference.
BLOCK_FORMATS = ("parquet", "csv")
#: Marker of the temporary files this store writes.
TMP_TAG = ".dualarc-tmp-"
#: The manifest is rewritten at most this often while blocks finish (s); always at the end.
MANIFEST_INTERVAL_S = 1.0

#: Files of the store's top folder.
OUTPUT_FILES = ("manifest.json", "results.csv", "summary.csv", "results.parquet",
                "summary.parquet")
_SHA256 = re.compile(r"^[0-9a-f]{64}$")


# --------------------------------------------------------------------------- files
def have_pyarrow() -> bool:
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def require_pyarrow(what: str = "format='parquet'") -> None:
    if not have_pyarrow():
        raise ImportError(
            f"{what} needs pyarrow: pip install pyarrow (or the dualarc extra 'dask'); CSV "
            "output needs nothing"
        )


def tmp_path(path: Path) -> Path:
    """The temporary name ``path`` is written under before the rename."""
    return path.with_name(f".{path.name}{TMP_TAG}{os.getpid()}-{secrets.token_hex(4)}")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = tmp_path(path)
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def csv_bytes(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> bytes:
    buf = io.StringIO(newline="")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue().encode()


def arrow_schema(columns: Sequence[tuple[str, type]]):
    import pyarrow as pa

    types = {str: pa.string(), int: pa.int64(), float: pa.float64(), bool: pa.bool_()}
    return pa.schema([(n, types[k]) for n, k in columns])


def arrow_table(rows: Sequence[tuple], schema):
    import pyarrow as pa

    cols = list(zip(*rows, strict=True)) if rows else [[] for _ in schema.names]
    return pa.Table.from_arrays([pa.array(list(c), type=f.type)
                                 for c, f in zip(cols, schema, strict=True)], schema=schema)


def encode_block(rows: Sequence[tuple], fmt: str) -> bytes:
    """The bytes of a block file holding ``rows`` (tuples in :data:`ROW_COLUMNS` order)."""
    if fmt == "csv":
        return csv_bytes(ROW_NAMES, rows)
    import pyarrow as pa
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(arrow_table(list(rows), arrow_schema(ROW_COLUMNS)), sink)
    return sink.getvalue().to_pybytes()


def decode_block(path: Path, data: bytes, fmt: str) -> list[tuple]:
    """The rows of a block file's bytes; ``ValueError`` naming the file when they are not a
    block."""
    if fmt == "csv":
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})"
                             ) from None
        return list(parse_lines(path, io.StringIO(text, newline=""), ROW_COLUMNS))
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(pa.BufferReader(data))
    except (pa.ArrowException, OSError) as exc:
        raise ValueError(f"{path}: not a readable Parquet block ({exc})") from None
    schema = arrow_schema(ROW_COLUMNS)
    if not table.schema.equals(schema):
        raise ValueError(f"{path}: unexpected columns {table.schema.names}; expected "
                         f"{list(ROW_NAMES)}")
    cols = [table.column(i).to_pylist() for i in range(table.num_columns)]
    if any(v is None for c in cols for v in c):
        raise ValueError(f"{path}: missing values (nulls) in a block")
    return list(zip(*cols, strict=True)) if cols and cols[0] else []


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# --------------------------------------------------------------------------- manifest
def _bad(path: Path, what: str) -> ValueError:
    return ValueError(f"{path}: {what}; the manifest is damaged: restore it, or run the sweep "
                      "into another folder")


def _validate(path: Path, man: Any) -> dict[str, Any]:
    """Check a manifest's fields (ValueError naming the field and what was expected)."""
    if not isinstance(man, dict):
        raise _bad(path, f"must be a JSON object; got {type(man).__name__}")
    fmt = man.get("format")
    if fmt not in (MANIFEST_FORMAT, *_OLD_FORMATS):
        raise ValueError(f"{path} is not a dualarc sweep manifest (format {fmt!r}, expected "
                         f"{MANIFEST_FORMAT!r}); use another folder")
    block = man.get("block")
    if isinstance(block, bool) or not isinstance(block, int) or block < 1:
        raise _bad(path, f"field 'block' must be a positive integer; got {block!r}")
    if not isinstance(man.get("histories", False), bool):
        raise _bad(path, f"field 'histories' must be true or false; got {man['histories']!r}")
    try:
        spec = Sweep.from_dict(man.get("spec"))
    except (ValueError, TypeError) as exc:
        raise _bad(path, f"field 'spec' is not a valid sweep ({exc})") from None
    if man.get("fingerprint") != spec.fingerprint():
        raise _bad(path, "field 'fingerprint' does not match its 'spec'")
    ids = [b.id for b in spec.blocks(block)]
    if man.get("blocks") != ids:
        raise _bad(path, f"field 'blocks' must list the {len(ids)} block(s) of the spec with "
                         f"block={block}")
    if man.get("columns", list(ROW_NAMES)) != list(ROW_NAMES):
        raise _bad(path, f"field 'columns' must be {list(ROW_NAMES)}")
    done = man.get("done", {})
    if fmt in _OLD_FORMATS:
        done = {}
    bfmt = man.get("block_format", "csv")
    if bfmt not in BLOCK_FORMATS:
        raise _bad(path, f"field 'block_format' must be one of {list(BLOCK_FORMATS)}; got "
                         f"{bfmt!r}")
    if not isinstance(done, dict):
        raise _bad(path, f"field 'done' must be an object; got {type(done).__name__}")
    known = set(ids)
    for bid, rec in done.items():
        if bid not in known:
            raise _bad(path, f"field 'done' records block {bid!r}, which is not in 'blocks'")
        ok = (isinstance(rec, dict) and isinstance(rec.get("rows"), int)
              and not isinstance(rec.get("rows"), bool) and rec["rows"] >= 0
              and isinstance(rec.get("bytes"), int) and rec["bytes"] >= 0
              and isinstance(rec.get("sha256"), str) and _SHA256.match(rec["sha256"])
              and rec.get("file") == f"blocks/{bid}.{bfmt}")
        if not ok:
            raise _bad(path, f"field 'done' record of block {bid!r} must be {{'file': "
                             f"'blocks/{bid}.{bfmt}', 'rows': n >= 0, 'bytes': n >= 0, "
                             f"'sha256': 64 hex digits}}; got {rec!r}")
    man = dict(man, done=done, block_format=bfmt, histories=bool(man.get("histories", False)))
    man["_spec"] = spec
    return man


def _read_manifest(path: Path) -> dict[str, Any]:
    try:
        text = path.read_bytes().decode("utf-8")
        raw = json.loads(text)
    except UnicodeDecodeError as exc:
        raise _bad(path, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except json.JSONDecodeError as exc:
        raise _bad(path, f"not valid JSON ({exc})") from None
    return _validate(path, raw)


def load_sweep(store: str | Path) -> Sweep:
    """The specification saved in a store's ``manifest.json`` (to resume it)."""
    path = Path(store) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"no sweep manifest in {Path(store)}")
    return _read_manifest(path)["_spec"]


# --------------------------------------------------------------------------- the store
def check_target(root: str | Path, *, force: bool = False) -> Path:
    """Check a sweep may write into the folder ``root`` (before anything is computed): it
    does not exist, is empty, or holds a sweep (``manifest.json``); a non-empty folder without
    a manifest only with ``force``.  ``ValueError`` otherwise (also when ``root`` is a
    file)."""
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise ValueError(f"{root} is a file, not a folder: give the sweep an output folder")
    if root.is_dir() and not (root / "manifest.json").exists() and not force:
        listing = sorted(p.name for p in root.iterdir())
        if listing:
            shown = ", ".join(listing[:5]) + (", ..." if len(listing) > 5 else "")
            raise ValueError(
                f"{root} is not empty ({shown}) and is not a sweep (no manifest.json): "
                "refusing to write results.csv, summary.csv and blocks/ there. Choose a new or "
                "empty folder, or force it (force=True, dualarc sweep --force); files dualarc "
                "did not write are never deleted"
            )
    return root


def _check_resumable(man: dict[str, Any], spec: Sweep, root: Path, block: int | None,
                     histories: bool) -> None:
    """Refuse to resume the store whose manifest is ``man`` with another sweep, block size
    or ``histories`` setting."""
    old = man["_spec"]
    if man.get("fingerprint") != spec.fingerprint():
        new = spec.to_dict()
        diff = sorted(k for k in set(old.to_dict()) | set(new)
                      if k != "description" and old.to_dict().get(k) != new.get(k))
        raise ValueError(
            f"{root} holds a different sweep ({old.name!r}; differs in "
            f"{', '.join(diff) or 'configuration'}): resume it with the same "
            "settings, or choose another output folder"
        )
    if block is not None and block != man["block"]:
        raise ValueError(f"{root} was started with block={man['block']}; got "
                         f"block={block}")
    if man["histories"] != bool(histories):
        raise ValueError(
            f"{root} was started with histories={man['histories']}; resume it with "
            "the same setting"
        )


@dataclass
class Store:
    """An open store (create it with :meth:`open`)."""

    root: Path
    spec: Sweep
    block: int
    block_format: str
    histories: bool
    manifest: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    _dirty: bool = False
    _last_write: float = 0.0

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(cls, spec: Sweep, root: str | Path, *, block: int | None = None,
             histories: bool = False, force: bool = False,
             block_format: str | None = None) -> Store:
        """Open (resume) or create the store of ``spec`` in the folder ``root``.

        Refused (``ValueError``): ``root`` is a file; ``root`` holds files but no manifest
        (not a sweep) unless ``force``; the manifest is damaged or of another sweep, block
        size or ``histories`` setting."""
        root = Path(root)
        check_target(root, force=force)
        man_path = root / "manifest.json"
        if man_path.exists():
            return cls._resume(spec, root, man_path, block, histories)
        return cls._create(spec, root, block, histories, block_format)

    @classmethod
    def _resume(cls, spec: Sweep, root: Path, man_path: Path, block: int | None,
                histories: bool) -> Store:
        """The store of ``spec`` already in ``root``, its manifest checked against the
        settings, its leftovers cleaned and its manifest rewritten."""
        notes: list[str] = []
        man = _read_manifest(man_path)
        _check_resumable(man, spec, root, block, histories)
        if man["block_format"] == "parquet":
            require_pyarrow(f"resuming {root} (its blocks are Parquet files)")
        if man.get("dualarc") != __version__:
            notes.append(f"resumed a sweep started with dualarc {man.get('dualarc')} "
                         f"(now {__version__})")
        if man["format"] in _OLD_FORMATS:
            notes.append(f"{man_path} is of the earlier format {man['format']} (no block "
                         "checksums): its blocks are recomputed")
            man["format"] = MANIFEST_FORMAT
        store = cls(root, spec, man["block"], man["block_format"], man["histories"],
                    man, notes)
        store._dirty = True
        store.cleanup()
        store.flush(force=True)
        return store

    @classmethod
    def _create(cls, spec: Sweep, root: Path, block: int | None, histories: bool,
                block_format: str | None) -> Store:
        """A new store of ``spec`` in ``root`` (created), its manifest written."""
        size = block if block is not None else min(spec.runs, DEFAULT_BLOCK)
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"argument 'block' must be a positive integer; got {block!r}")
        if block_format is None:
            block_format = "parquet" if have_pyarrow() else "csv"
        if block_format not in BLOCK_FORMATS:
            raise ValueError(f"argument 'block_format' must be one of {list(BLOCK_FORMATS)}; "
                             f"got {block_format!r}")
        if block_format == "parquet":
            require_pyarrow("block_format='parquet'")
        root.mkdir(parents=True, exist_ok=True)
        man = {
            "format": MANIFEST_FORMAT, "dualarc": __version__,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "fingerprint": spec.fingerprint(), "spec": spec.to_dict(), "block": size,
            "histories": bool(histories), "block_format": block_format,
            "cells": [{"index": c.index, "key": c.key,
                       "params": {k: list(v) if isinstance(v, tuple) else v
                                  for k, v in c.params.items()}} for c in spec.cells()],
            "blocks": [b.id for b in spec.blocks(size)],
            "columns": list(ROW_NAMES),
            "done": {},
        }
        store = cls(root, spec, size, block_format, bool(histories), man, [])
        store.cleanup()
        store._dirty = True
        store.flush(force=True)
        return store

    # ------------------------------------------------------------------ paths
    @property
    def manifest_path(self) -> Path:
        return self.root / "manifest.json"

    def block_path(self, block_id: str) -> Path:
        return self.root / "blocks" / f"{block_id}.{self.block_format}"

    def history_path(self, cell_key: str, run: int) -> Path:
        return self.root / "histories" / cell_key / f"run-{run:06d}.npz"

    def cleanup(self) -> list[Path]:
        """Remove the store's own leftover temporary files (of an interrupted write):
        ``.<name>.dualarc-tmp-*`` where ``<name>`` is a file this store writes.  Returns
        what was removed; nothing else is touched."""
        removed = []
        names = {self.root: set(OUTPUT_FILES),
                 self.root / "blocks": {self.block_path(b).name for b in self.manifest["blocks"]}}
        for folder, own in names.items():
            if not folder.is_dir():
                continue
            for p in folder.iterdir():
                name = p.name
                if not (name.startswith(".") and TMP_TAG in name):
                    continue
                target = name[1:name.index(TMP_TAG)]
                if target in own and p.is_file():
                    p.unlink(missing_ok=True)
                    removed.append(p)
        return removed

    # ------------------------------------------------------------------ manifest
    def flush(self, *, force: bool = False) -> None:
        """Write the manifest if it changed (at most every MANIFEST_INTERVAL_S unless
        ``force``)."""
        if not self._dirty:
            return
        now = time.monotonic()
        if not force and now - self._last_write < MANIFEST_INTERVAL_S:
            return
        out = {k: v for k, v in self.manifest.items() if not k.startswith("_")}
        atomic_write_bytes(self.manifest_path, json.dumps(out, indent=1).encode())
        self._dirty = False
        self._last_write = now

    # ------------------------------------------------------------------ blocks
    def write_block(self, block_id: str, rows: Sequence[tuple]) -> None:
        """Store a finished block and record its checksum and row count."""
        data = encode_block(rows, self.block_format)
        path = self.block_path(block_id)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, data)
        self.manifest["done"][block_id] = {
            "file": f"blocks/{path.name}", "rows": len(rows), "bytes": len(data),
            "sha256": _sha256(data)}
        self._dirty = True
        self.flush()

    def write_history(self, cell_key: str, run: int, data: bytes) -> None:
        path = self.history_path(cell_key, run)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, data)

    def _load_block(self, block_id: str) -> tuple[list[tuple] | None, str | None]:
        """The rows of a finished block verified against its record, or ``(None, why)``."""
        path = self.block_path(block_id)
        rec = self.manifest["done"].get(block_id)
        if rec is None:
            if path.exists():
                return None, "has no checksum in the manifest (written by an interrupted run?)"
            return None, None
        if not path.exists():
            return None, "is recorded as finished but missing"
        data = path.read_bytes()
        if len(data) != rec["bytes"] or _sha256(data) != rec["sha256"]:
            return None, (f"does not match its checksum in the manifest ({len(data)} bytes, "
                          f"recorded {rec['bytes']}): truncated, altered or replaced")
        try:
            rows = decode_block(path, data, self.block_format)
        except ValueError as exc:
            return None, f"cannot be read ({exc})"
        if len(rows) != rec["rows"]:
            return None, f"holds {len(rows)} rows, recorded {rec['rows']}"
        return rows, None

    def verify(self, block: Block) -> bool:
        """Whether a block is finished and intact; a damaged one is forgotten (to be
        recomputed) with a note naming its file."""
        rows, why = self._load_block(block.id)
        if rows is not None:
            return True
        if why is not None:
            self.notes.append(f"{self.block_path(block.id)} {why}: recomputed")
            if self.manifest["done"].pop(block.id, None) is not None:
                self._dirty = True
        return False

    def rows(self, block: Block) -> list[tuple]:
        """The verified rows of a finished block; ``ValueError`` naming the file when it
        changed since it was verified."""
        rows, why = self._load_block(block.id)
        if rows is None:
            raise ValueError(
                f"{self.block_path(block.id)} {why or 'is missing'}; it changed while the sweep "
                "ran: run the sweep again to recompute it")
        return rows

    # ------------------------------------------------------------------ final tables
    def finalise(self, blocks: list[Block], fmt: str):
        """Concatenate the blocks in canonical order (streamed, each verified) into
        ``results.csv`` (and ``results.parquet``), and write the summary.  Returns
        ``(results_csv, results_parquet, summary_csv, summary_parquet, summary rows)``."""
        res_csv, res_pq, summary, count = self._write_results(blocks, fmt)
        sha = hashlib.sha256()
        with open(res_csv, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                sha.update(chunk)
        sum_csv, sum_pq, sum_bytes = self._write_summary(summary, fmt)
        self.manifest["outputs"] = {
            "results.csv": {"rows": count, "sha256": sha.hexdigest()},
            "summary.csv": {"rows": len(summary), "sha256": _sha256(sum_bytes)},
        }
        self._dirty = True
        self.flush(force=True)
        return res_csv, res_pq, sum_csv, sum_pq, summary

    def _write_results(self, blocks: list[Block], fmt: str):
        """The blocks' rows streamed into ``results.csv`` (and ``results.parquet``), each
        written to a temporary file and moved into place, the summary accumulated as they
        pass.  Returns ``(results_csv, results_parquet, summary rows, row count)``."""
        from .summary import summarise

        pq_writer = None
        res_pq = tmp_pq = None
        if fmt == "parquet":
            import pyarrow.parquet as pq

            schema = arrow_schema(ROW_COLUMNS)
            res_pq = self.root / "results.parquet"
            tmp_pq = tmp_path(res_pq)
            pq_writer = pq.ParquetWriter(tmp_pq, schema)
        res_csv = self.root / "results.csv"
        tmp = tmp_path(res_csv)
        count = 0
        try:
            def stream() -> Iterator[tuple]:
                nonlocal count
                for b in blocks:
                    rows = self.rows(b)
                    if pq_writer is not None and rows:
                        pq_writer.write_table(arrow_table(rows, schema))
                    count += len(rows)
                    yield from rows

            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh, lineterminator="\n")
                w.writerow(ROW_NAMES)
                # the summary accumulators are fed as the rows stream past (one block held)
                summary = summarise(_Tee(stream(), w))
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, res_csv)
            if pq_writer is not None:
                pq_writer.close()
                pq_writer = None
                os.replace(tmp_pq, res_pq)
        finally:
            tmp.unlink(missing_ok=True)
            if pq_writer is not None:
                pq_writer.close()
            if tmp_pq is not None:
                tmp_pq.unlink(missing_ok=True)
        return res_csv, res_pq, summary, count

    def _write_summary(self, summary: list[dict[str, Any]], fmt: str):
        """``summary.csv`` (and ``summary.parquet``) written atomically.  Returns
        ``(summary_csv, summary_parquet, the CSV's bytes)``."""
        sum_pq = None
        sum_csv = self.root / "summary.csv"
        sum_bytes = csv_bytes(SUMMARY_NAMES, ([r[n] for n in SUMMARY_NAMES] for r in summary))
        atomic_write_bytes(sum_csv, sum_bytes)
        if fmt == "parquet":
            import pyarrow.parquet as pq

            sum_pq = self.root / "summary.parquet"
            tmp_s = tmp_path(sum_pq)
            try:
                pq.write_table(arrow_table([tuple(r[n] for n in SUMMARY_NAMES)
                                            for r in summary], arrow_schema(SUMMARY_COLUMNS)),
                               tmp_s)
                os.replace(tmp_s, sum_pq)
            finally:
                tmp_s.unlink(missing_ok=True)
        return sum_csv, sum_pq, sum_bytes


class _Tee:
    """Iterate rows while writing each to a csv writer."""

    def __init__(self, it: Iterator[tuple], writer: Any) -> None:
        self.it, self.w = it, writer

    def __iter__(self) -> Iterator[tuple]:
        for t in self.it:
            self.w.writerow(t)
            yield t
