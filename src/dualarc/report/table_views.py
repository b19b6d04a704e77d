"""How the report lays out its tables: study tables and tidy metric rows as document tables.

* :func:`long_table`: a thesis table in long form, the thesis value next to ours, one row
  per published row.
* :func:`pivot_tables`: a comparison table as one table per (phase, turbulence), estimators as
  rows and quantity x statistic as columns.
* :func:`legend_table`: every estimator key with its label.
* :func:`further_tables`: the tidy metric rows no other table shows.
* :func:`kv_table`: key / value pairs (configuration, environment, timings).

Each returns :class:`~dualarc.report.document.Table` objects for
:mod:`dualarc.report.sections`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from ..studies.tables import COLUMNS, TableData
from .document import (
    STAT_SHORT,
    TRUTH_FED,
    Cell,
    Table,
    fed_cell,
    format_number,
    is_truth_fed,
    num_cell,
    ratio_cell,
    ratio_tag,
    slug,
    yes_no,
)

if TYPE_CHECKING:
    from ..studies.study import StudyRun

__all__ = ["extra_keys", "further_tables", "is_comparison", "kv_table", "legend_table",
           "long_table", "pivot_tables", "table_heading"]

_QUANTITY_ORDER = ("pitch_error", "roll_error", "pitch_rate_bias_error", "roll_rate_bias_error")
_QUANTITY_SHORT = {"pitch_error": "pitch error", "roll_error": "roll error",
                   "pitch_rate_bias_error": "q-bias error", "roll_rate_bias_error": "p-bias error"}


def extra_keys(table: TableData) -> list[str]:
    """The row keys of ``table`` beyond :data:`~dualarc.studies.tables.COLUMNS` (e.g. the
    sensitivity grid's bias and slope), in order of appearance."""
    keys: list[str] = []
    for r in table.rows:
        for k in r:
            if k not in COLUMNS and k not in keys:
                keys.append(k)
    return keys


def is_comparison(table: TableData) -> bool:
    """True for a comparison table (shown pivoted), false for a thesis table."""
    if extra_keys(table):
        return False
    return getattr(table, "kind", "thesis") == "comparison"


def table_heading(table: TableData) -> str:
    """``Table 4.8: title`` for a thesis table, ``title (id)`` otherwise."""
    tid = str(table.table)
    if tid[:1].isdigit():
        return f"Table {tid}: {table.title}"
    return f"{table.title} ({tid})"


def _spread(value: Any, runs: Any, title: str = "") -> Cell:
    """The spread over the runs; with one run there is none (an em dash, not 0)."""
    try:
        one = int(runs) <= 1
    except (TypeError, ValueError):
        one = False
    if one:
        return Cell("—", "num", "one run: no spread")
    return num_cell(value, title)


def _spread_text(value: Any, runs: Any) -> str:
    try:
        if int(runs) <= 1:
            return "one run, no spread"
    except (TypeError, ValueError):
        pass
    return f"± {format_number(value)} (std over {format_number(runs)} runs)"


def long_table(table: TableData, csv_name: str, thesis_header: str = "Thesis") -> Table:
    """A thesis table in long form (the thesis value next to ours), linking
    ``tables/<csv_name>.csv``."""
    extra = extra_keys(table)
    header = ["Phase", "Turbulence", *extra, "Estimator", "Quantity", "Statistic", "Unit",
              thesis_header, "Ours (mean)", "± spread (std)", "Ours / thesis", "Runs",
              "Truth-fed?", "Label"]
    rows, cls, keys = [], [], []
    for r in table.rows:
        fed = is_truth_fed(r)
        rng = (f"min {format_number(r.get('run_min'))}, max {format_number(r.get('run_max'))}"
               f" over {format_number(r.get('runs'))} run(s)")
        rows.append([
            Cell(str(r.get("phase", ""))), Cell(yes_no(r.get("turbulence", ""))),
            *[num_cell(r.get(k)) for k in extra],
            Cell(str(r.get("estimator", ""))), Cell(str(r.get("quantity", ""))),
            Cell(str(r.get("statistic", ""))), Cell(str(r.get("unit", ""))),
            num_cell(r.get("thesis")), num_cell(r.get("ours"), rng),
            _spread(r.get("spread"), r.get("runs")), ratio_cell(r.get("ours"), r.get("thesis")),
            num_cell(r.get("runs")), fed_cell(fed), Cell(str(r.get("label", "")), "label"),
        ])
        cls.append("tf" if fed else "")
        keys.append(str(r.get("estimator", "")))
    return Table(f"tbl-{slug(str(table.table))}", header, rows, cls, keys,
                  files=[(f"tables/{csv_name}.csv", f"tables/{csv_name}.csv")],
                  notes=list(table.notes))


def _column_keys(rows: list[dict[str, Any]], qkey: str = "quantity", skey: str = "statistic"):
    cols: list[tuple[str, str]] = []
    for r in rows:
        k = (str(r[qkey]), str(r[skey]))
        if k not in cols:
            cols.append(k)
    qorder = {q: i for i, q in enumerate(_QUANTITY_ORDER)}
    first = {k: i for i, k in enumerate(cols)}
    return sorted(cols, key=lambda k: (qorder.get(k[0], len(qorder)),
                                       min(first[c] for c in cols if c[0] == k[0]), first[k]))


def pivot_tables(table: TableData) -> list[tuple[str, Table]]:
    """One table per (phase, turbulence): estimators as rows, quantity x statistic columns."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in table.rows:
        groups.setdefault((str(r.get("phase", "")), yes_no(r.get("turbulence", ""))), []).append(r)
    out = []
    for (phase, turb), rows in groups.items():
        cols = _column_keys(rows)
        units = {r["quantity"]: str(r.get("unit", "")) for r in rows}
        header = ["Estimator", "Truth-fed?"]
        sub = list(header)
        group_hdr: list[tuple[str, int]] = [("", 2)]
        for q, s in cols:
            sub.append(STAT_SHORT.get(s, s))
            header.append(f"{_QUANTITY_SHORT.get(q, q)} {STAT_SHORT.get(s, s)} "
                          f"({units.get(q, '')})".replace(" ()", ""))
            label = f"{_QUANTITY_SHORT.get(q, q)} ({units.get(q, '')})".replace(" ()", "")
            if group_hdr[-1][0] == label:
                group_hdr[-1] = (label, group_hdr[-1][1] + 1)
            else:
                group_hdr.append((label, 1))
        by_est: dict[str, dict[tuple[str, str], dict[str, Any]]] = {}
        for r in rows:
            by_est.setdefault(str(r.get("estimator", "")), {})[(r["quantity"],
                                                                r["statistic"])] = r
        trows, cls, keys = [], [], []
        for est, cells in by_est.items():
            fed = any(is_truth_fed(r) for r in cells.values())
            label = next(iter(cells.values())).get("label", "")
            row = [Cell(est, "est", str(label)), fed_cell(fed)]
            for c in cols:
                r = cells.get(c)
                if r is None:
                    row.append(num_cell(None))
                    continue
                tip = (f"{_spread_text(r.get('spread'), r.get('runs'))}; min "
                       f"{format_number(r.get('run_min'))}, max {format_number(r.get('run_max'))}")
                if r.get("thesis") is not None and not _isnan(r.get("thesis")):
                    tip += f"; thesis {format_number(r.get('thesis'))}"
                row.append(ratio_tag(num_cell(r.get("ours"), tip), r.get("ours"),
                                     r.get("thesis")))
            trows.append(row)
            cls.append("tf" if fed else "")
            keys.append(est)
        turb_text = "turbulence" if turb == "yes" else "no turbulence"
        title = f"Phase {phase}, {turb_text}"
        tag = "turb" if turb == "yes" else "calm"
        anchor = f"tbl-{slug(str(table.table))}-{slug(phase)}-{tag}"
        out.append((title, Table(anchor, header, trows, cls, keys, group_hdr, sub)))
    return out


def _isnan(x: Any) -> bool:
    try:
        return math.isnan(float(x))
    except (TypeError, ValueError):
        return False


def legend_table(run: StudyRun) -> Table:
    """Every estimator key of the run with its label and whether it is fed the truth."""
    labels: dict[str, str] = {}
    for c in run.cases:
        for k, v in (c.labels or {}).items():
            labels.setdefault(k, v)
    for r in run.rows:
        labels.setdefault(str(r.get("estimator", "")), str(r.get("label", "")))
    fed = {k: TRUTH_FED in v for k, v in labels.items()}
    for r in run.rows:
        if is_truth_fed(r):
            fed[str(r.get("estimator", ""))] = True
    rows, cls = [], []
    for k, v in labels.items():
        rows.append([Cell(k, "est"), fed_cell(fed[k]), Cell(v, "label")])
        cls.append("tf" if fed[k] else "")
    return Table("tbl-estimator-legend", ["Estimator", "Truth-fed?", "Label"], rows, cls,
                  list(labels))


def _covered(tables: list[TableData]) -> set[tuple]:
    out = set()
    for t in tables:
        for r in t.rows:
            out.add((str(r.get("phase")), yes_no(r.get("turbulence")), str(r.get("estimator")),
                     str(r.get("quantity")), str(r.get("statistic")), _key_float(r.get("ours"))))
    return out


def _key_float(x: Any) -> Any:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return x
    return "nan" if math.isnan(v) else v


def further_tables(run: StudyRun) -> list[tuple[str, Table]]:
    """Tidy rows that no table above shows, one table per (study, estimator)."""
    covered = _covered(run.tables)
    rest = [r for r in run.rows
            if (str(r.get("phase")), yes_no(r.get("turbulence")), str(r.get("estimator")),
                str(r.get("quantity")), str(r.get("statistic")),
                _key_float(r.get("value"))) not in covered]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rest:
        groups.setdefault((str(r.get("study")), str(r.get("estimator"))), []).append(r)
    out = []
    for (study, est), rows in groups.items():
        cols = _column_keys(rows)
        units = {r["quantity"]: str(r.get("unit", "")) for r in rows}
        varying = [k for k in ("sensors", "gyro_bias_deg_s", "bias_slope_deg_s_hr")
                   if len({str(r.get(k)) for r in rows}) > 1]
        header = ["Phase", "Turbulence", *varying, "Truth-fed?"] + [
            f"{q} {s} ({units.get(q, '')})".replace(" ()", "") for q, s in cols]
        cases: dict[tuple, dict[tuple[str, str], dict[str, Any]]] = {}
        for r in rows:
            key = (str(r.get("phase")), yes_no(r.get("turbulence")),
                   *[r.get(k) for k in varying])
            cases.setdefault(key, {})[(r["quantity"], r["statistic"])] = r
        trows, cls, keys = [], [], []
        for key, cells in cases.items():
            fed = any(is_truth_fed(r) for r in cells.values())
            row = [Cell(key[0]), Cell(key[1]),
                   *[Cell(str(v)) if isinstance(v, str) else num_cell(v) for v in key[2:]],
                   fed_cell(fed)]
            for c in cols:
                r = cells.get(c)
                row.append(num_cell(None) if r is None else num_cell(
                    r.get("value"), _spread_text(r.get("spread_std"), r.get("runs"))))
            trows.append(row)
            cls.append("tf" if fed else "")
            keys.append(est)
        out.append((f"{est} ({study})",
                    Table(f"tbl-further-{slug(study)}-{slug(est)}", header, trows, cls,
                           keys)))
    return out


def _kv_value(v: Any) -> Cell:
    """A value of a key / value table, left-aligned next to its key."""
    if isinstance(v, float):
        return Cell(format_number(v), "val")
    if isinstance(v, list | tuple):
        return Cell(", ".join(str(x) for x in v) or "(none)", "val")
    if v is None:
        return Cell("(none)", "val")
    return Cell(str(v), "val")


def kv_table(anchor: str, items: list[tuple[str, Any]], value_header: str = "Value"
              ) -> Table:
    """Key / value rows (floats as numbers, lists joined by commas), each value beside its
    key; a dict value (e.g. the study's ``hypotheses``) as one row per entry, named
    ``key: entry``, under a row that says how many there are."""
    rows, cls = [], []
    for k, v in items:
        if isinstance(v, dict):
            rows.append([Cell(str(k), "key"), Cell(f"{len(v)} settings:", "val")])
            cls.append("kv-group")
            for sub, sv in v.items():
                rows.append([Cell(f"{k}: {sub}", "key sub"), _kv_value(sv)])
                cls.append("")
        else:
            rows.append([Cell(str(k), "key"), _kv_value(v)])
            cls.append("")
    return Table(anchor, ["Key", value_header], rows, cls)
