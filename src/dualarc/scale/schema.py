"""The schema of a sweep's tables: the columns of the tidy results (one row per run and
metric) and of the summary (one row per cell, estimator, quantity and statistic), their types,
and the typed reader of those tables as CSV.

:mod:`dualarc.scale.store` writes and verifies the tables; :mod:`dualarc.scale.summary`
summarises their rows; both take the columns from here.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "GROUP_FIELDS",
    "ROW_COLUMNS",
    "ROW_NAMES",
    "SUMMARY_COLUMNS",
    "SUMMARY_NAMES",
    "parse_lines",
    "read_rows",
    "read_table",
]

#: Columns of the tidy table (one row per run and metric) and their types.
ROW_COLUMNS: tuple[tuple[str, type], ...] = (
    ("sweep", str), ("cell", str), ("run", int), ("seed", int), ("study", str),
    ("scenario", str), ("phase", str), ("turbulence", bool), ("turbulence_level", str),
    ("sensors", str), ("gyro_bias_deg_s", float), ("bias_slope_deg_s_hr", float),
    ("n_per_arc", int), ("radius_m", float), ("duration_s", float), ("cf_tau_s", float),
    ("plant", str), ("estimator", str), ("truth_fed", bool), ("quantity", str),
    ("statistic", str), ("unit", str), ("value", float), ("label", str),
)
#: Their names, in order.
ROW_NAMES = tuple(n for n, _ in ROW_COLUMNS)
#: The columns that identify a group of runs (all but the run, its seed, value and label).
GROUP_FIELDS = tuple(n for n in ROW_NAMES if n not in ("run", "seed", "value", "label"))
#: Columns of the summary (one row per cell, estimator, quantity and statistic).
SUMMARY_COLUMNS: tuple[tuple[str, type], ...] = (
    *((n, t) for n, t in ROW_COLUMNS if n in GROUP_FIELDS),
    ("n", int), ("n_nonfinite", int), ("mean", float), ("std", float), ("sem", float),
    ("ci95_low", float), ("ci95_high", float), ("min", float), ("max", float), ("label", str),
)
SUMMARY_NAMES = tuple(n for n, _ in SUMMARY_COLUMNS)


def _parse(kind: type, text: str) -> Any:
    if kind is float:
        return float(text)
    if kind is int:
        return int(text)
    if kind is bool:
        if text not in ("True", "False"):
            raise ValueError(f"not a boolean: {text!r}")
        return text == "True"
    return text


def parse_lines(path: Path | str, lines: Iterable[str], columns: Sequence[tuple[str, type]]
                ) -> Iterator[tuple]:
    """Typed rows of a CSV table; every error names the file, the line and the column."""
    r = csv.reader(lines)
    names = [n for n, _ in columns]
    try:
        header = next(r, None)
    except csv.Error as exc:
        raise ValueError(f"{path}: line 1: not CSV ({exc})") from None
    if header is None:
        raise ValueError(f"{path}: empty file (expected the header {names[:3]}...)")
    if header != names:
        raise ValueError(f"{path}: unexpected columns {header}; expected {names}")
    kinds = [k for _, k in columns]
    line = 1
    try:
        for line, fields_ in enumerate(r, start=2):
            if len(fields_) != len(kinds):
                raise ValueError(f"{path}: line {line}: {len(fields_)} value(s), expected "
                                 f"{len(kinds)} (truncated or altered?)")
            out = []
            for name, kind, text in zip(names, kinds, fields_, strict=True):
                try:
                    out.append(_parse(kind, text))
                except ValueError:
                    raise ValueError(
                        f"{path}: line {line}, column '{name}': {text!r} is not "
                        f"{'an integer' if kind is int else 'a ' + kind.__name__}") from None
            yield tuple(out)
    except csv.Error as exc:
        raise ValueError(f"{path}: line {line + 1}: not CSV ({exc})") from None


def read_rows(path: Path, columns: Sequence[tuple[str, type]]) -> Iterator[tuple]:
    """Stream the typed rows of a CSV table written by the store."""
    try:
        fh = open(path, newline="", encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"table not found: {path}") from None
    with fh:
        try:
            yield from parse_lines(path, fh, columns)
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}); "
                             "is it a dualarc sweep table?") from None


def read_table(path: str | Path) -> dict[str, np.ndarray]:
    """A results or summary CSV as ``{column: numpy array}`` (no pandas needed)."""
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh), None)
    except UnicodeDecodeError:
        header = None
    except csv.Error as exc:
        raise ValueError(f"{path}: not CSV ({exc})") from None
    if header == list(ROW_NAMES):
        columns = ROW_COLUMNS
    elif header == list(SUMMARY_NAMES):
        columns = SUMMARY_COLUMNS
    else:
        raise ValueError(f"{path} is not a dualarc sweep results or summary table")
    rows = list(read_rows(path, columns))
    out = {}
    for i, (name, kind) in enumerate(columns):
        vals = [r[i] for r in rows]
        out[name] = np.array(vals, dtype=kind if kind is not str else object)
    return out
