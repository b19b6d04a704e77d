"""Output folders of the command line: checked before computing, written atomically, marked.

Every folder a ``dualarc`` command writes into holds a marker file, :data:`MARKER`
(``.dualarc-output.json``), listing the files dualarc wrote there and the input each belongs
to.  The rules (``dualarc study``, ``estimate``, ``simulate``, ``measure``, ``design``):

* ``--out`` naming an existing file, or a folder that cannot be created, fails at once, before
  any computing (:func:`check_out`).
* A non-empty folder without the marker (one dualarc did not make) is refused unless
  ``--force``; with ``--force`` dualarc writes its files there and leaves the others alone.
* dualarc never deletes a file it did not write; it overwrites only its own outputs of the
  same name.
* Every file is written to a temporary name in the same folder and renamed into place
  (:class:`Staging`), so an interrupted run (Ctrl-C) leaves either the previous file or the
  new one, never a partial file; the temporary files are removed.
* :meth:`Staging.claim` gives each input its own output names: two logs with the same stem
  (``a/flight.csv`` and ``b/flight.csv``) get ``flight-...`` and ``flight-2-...``.

:func:`json_ready` turns what a command writes as JSON (reports, ``--json`` output, the
configuration of a study) into plain JSON data.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any

from . import __version__

__all__ = ["MARKER", "OutputError", "Staging", "check_out", "json_ready"]

MARKER = ".dualarc-output.json"


class OutputError(ValueError):
    """An output path that cannot be used (a usage error: exit code 2)."""


def json_ready(obj: Any, *, drop_private: bool = False) -> Any:
    """``obj`` as plain JSON data, for ``json.dumps(..., allow_nan=False)``.

    Recursively: a dataclass instance becomes the dict of its fields
    (:func:`dataclasses.asdict`); a dict a dict with ``str`` keys; a list, tuple, set or
    frozenset a list; a :class:`~pathlib.Path` its string; numpy scalars and arrays Python
    numbers and lists (``tolist()``); NaN and infinities ``None`` (JSON has no NaN); ``bool``,
    ``str``, ``int``, finite ``float`` and ``None`` stay; anything else becomes its ``str``.

    ``drop_private``: leave out, at every level, the dict entries whose key starts with ``_``
    (the design report keeps the objects of its figures under ``"_objects"``).
    """
    if is_dataclass(obj) and not isinstance(obj, type):
        return json_ready(asdict(obj), drop_private=drop_private)
    if isinstance(obj, dict):
        return {str(k): json_ready(v, drop_private=drop_private) for k, v in obj.items()
                if not (drop_private and str(k).startswith("_"))}
    if isinstance(obj, list | tuple | set | frozenset):
        return [json_ready(v, drop_private=drop_private) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, bool | str) or obj is None:
        return obj
    if hasattr(obj, "tolist"):  # numpy scalars and arrays
        return json_ready(obj.tolist(), drop_private=drop_private)
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return str(obj)


def _marker(folder: Path) -> dict[str, Any] | None:
    path = folder / MARKER
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {"files": {}}
    if not isinstance(data, dict):
        return {"files": {}}
    data.setdefault("files", {})
    return data


def check_out(out: Path, *, force: bool = False, flag: str = "--out") -> Path:
    """Check an output folder before computing; returns it (not created yet).

    Raises :class:`OutputError` when ``out`` is an existing file, when it is a non-empty
    folder that dualarc did not make and ``force`` is false, or when its nearest existing
    parent is not a writable folder.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{flag} {out} is an existing file; {flag} names a folder")
    if out.is_dir():
        if not os.access(out, os.W_OK | os.X_OK):
            raise OutputError(f"{flag} {out}: the folder is not writable")
        if any(out.iterdir()) and _marker(out) is None and not force:
            raise OutputError(
                f"{flag} {out} is a folder that dualarc did not make and it is not empty; "
                f"choose another {flag}, or add --force to write dualarc's files into it "
                "(files of other names are left alone)")
        return out
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{flag} {out}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{flag} {out}: cannot create it ({parent} is not writable)")
    return out


class Staging:
    """Write the files of one command into ``out`` atomically.

    ``path(name)`` gives a temporary path inside a hidden staging folder next to ``out`` (so
    that renaming is atomic); :meth:`commit` creates ``out`` if needed, renames every staged
    file into place and updates the marker.  Used as a context manager, the staging folder is
    removed whatever happens (an exception or Ctrl-C leaves ``out`` as it was)."""

    def __init__(self, out: Path, *, command: str) -> None:
        self.out = Path(out)
        self.command = command
        self.tmp = self.out.parent / f".{self.out.name}.dualarc-tmp-{os.getpid()}"
        self.sources: dict[str, str] = {}
        self._made = False

    def __enter__(self) -> Staging:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cleanup()

    def _ensure(self) -> None:
        if not self._made:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            if self.tmp.exists():
                shutil.rmtree(self.tmp)
            self.tmp.mkdir()
            self._made = True

    @property
    def folder(self) -> Path:
        """The staging folder (write whole trees here: e.g. a report)."""
        self._ensure()
        return self.tmp

    def path(self, name: str, source: str | None = None) -> Path:
        """Where to write the output ``name`` (relative to ``out``); ``source``: the input it
        belongs to (recorded in the marker)."""
        self._ensure()
        p = self.tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        self.sources[name] = str(Path(source).resolve()) if source else ""
        return p

    def claim(self, stem: str, source: str, suffixes: tuple[str, ...]) -> str:
        """A stem for the outputs ``stem + suffix`` of ``source`` that does not collide with
        the outputs another input wrote into ``out`` (``stem``, ``stem-2``, ...)."""
        files = (_marker(self.out) or {}).get("files", {}) if self.out.is_dir() else {}
        src = str(Path(source).resolve())
        n = 1
        while True:
            cand = stem if n == 1 else f"{stem}-{n}"
            owners = {files.get(cand + s) for s in suffixes} - {None, ""}
            taken_by_other = bool(owners - {src})
            foreign = any((self.out / (cand + s)).exists() and (cand + s) not in files
                          for s in suffixes)
            staged = any(self.sources.get(cand + s, src) != src for s in suffixes)
            if not (taken_by_other or foreign or staged):
                return cand
            n += 1

    def check_free(self, names) -> None:
        """Fail (before computing) when ``out`` holds a file of one of these names that
        dualarc did not write (a folder given with --force keeps its own files)."""
        if not self.out.is_dir():
            return
        files = (_marker(self.out) or {}).get("files", {})
        taken = [n for n in names if (self.out / n).exists() and n not in files]
        if taken:
            raise OutputError(f"{self.out} already holds {', '.join(taken)}, which dualarc did "
                              "not write; move it or choose another --out")

    def commit(self, *, prune: bool = False) -> list[Path]:
        """Move every staged file into ``out`` (creating it), update the marker; returns the
        final paths.  ``prune``: also remove the files an earlier dualarc run listed in the
        marker that this one did not write again (a report folder rewritten whole); files
        dualarc did not write are never touched."""
        self._ensure()
        self.out.mkdir(parents=True, exist_ok=True)
        marker = _marker(self.out) or {"files": {}}
        written = {p.relative_to(self.tmp).as_posix() for p in self.tmp.rglob("*")
                   if p.is_file()}
        if prune:
            for rel in sorted(set(marker["files"]) - written):
                old = self.out / rel
                if old.is_file():
                    old.unlink()
                marker["files"].pop(rel, None)
        done = []
        staged = sorted(p for p in self.tmp.rglob("*") if p.is_file())
        for src in staged:  # first check every destination: never replace a foreign file
            rel = src.relative_to(self.tmp).as_posix()
            dst = self.out / rel
            if dst.is_dir():
                raise OutputError(f"cannot write {dst}: a folder of that name is in the way")
            if dst.exists() and rel not in marker["files"]:
                raise OutputError(f"{dst} exists and dualarc did not write it: not replaced "
                                  "(move it or choose another --out)")
        for src in staged:
            rel = src.relative_to(self.tmp).as_posix()
            dst = self.out / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
            marker["files"][rel] = self.sources.get(rel, "")
            done.append(dst)
        marker.update({"tool": "dualarc", "version": __version__, "last_command": self.command,
                       "note": "folder written by dualarc; it overwrites only the files "
                               "listed here"})
        tmp_marker = self.out / f".{MARKER}.tmp-{os.getpid()}"
        tmp_marker.write_text(json.dumps(marker, indent=1, sort_keys=True) + "\n")
        os.replace(tmp_marker, self.out / MARKER)
        self.cleanup()
        return done

    def cleanup(self) -> None:
        """Remove the staging folder (idempotent)."""
        if self._made and self.tmp.exists():
            shutil.rmtree(self.tmp, ignore_errors=True)
        self._made = False
