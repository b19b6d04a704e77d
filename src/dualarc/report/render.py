"""Write a study run as a report folder: HTML, Markdown, CSV tables, PNG figures, JSON config.

:func:`write_report` writes, into ``out_dir``:

``index.html``
    self-contained and readable offline: inline CSS, no scripts, fonts or other external
    resources; figures embedded as base64 PNG data URIs; every link relative.
``report.md``
    the same content as Markdown (figures as relative image links).
``tables/<id>.csv``
    every table (:func:`dualarc.studies.tables.write_csv`), and ``tables/metrics.csv`` with
    every tidy metric row of the run.
``figures/*.png``
    every figure (:mod:`dualarc.report.figures`; skipped, with a note, without matplotlib).
``config.json``
    the run's configuration, case configurations, seeds, environment, timings and notes.

Both documents are rendered from one intermediate list of blocks, so they carry the same
content.  Numbers are printed by :func:`format_number` (4 significant digits, scientific for
tiny or huge values).  Every row fed by the truth (``truth_fed`` or a label containing
``TRUTH-FED``) carries a TRUTH-FED badge.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from .. import __version__
from ..outputs import json_ready
from ..provenance import TRUTH_FED
from ..studies.tables import COLUMNS, TableData, write_csv

__all__ = ["format_number", "is_truth_fed", "table_file_name", "write_report"]

NOT_TRUTH_FED = "no"

#: Order and display of the tidy metric row keys (``tables/metrics.csv``).
ROW_KEYS = ("study", "scenario", "phase", "turbulence", "sensors", "gyro_bias_deg_s",
            "bias_slope_deg_s_hr", "estimator", "truth_fed", "quantity", "statistic", "unit",
            "value", "spread_std", "run_min", "run_max", "runs", "label")

_QUANTITY_ORDER = ("pitch_error", "roll_error", "pitch_rate_bias_error", "roll_rate_bias_error")
_QUANTITY_SHORT = {"pitch_error": "pitch error", "roll_error": "roll error",
                   "pitch_rate_bias_error": "q-bias error", "roll_rate_bias_error": "p-bias error"}
_STAT_SHORT = {"max_abs": "max", "mean_abs": "mean", "rmse": "rmse"}
_RUNNERS = {"study": "run_nominal", "nominal": "run_nominal", "sensitivity": "run_sensitivity",
            "sensors": "run_sensor_studies", "extended": "run_extended"}


# --------------------------------------------------------------------------- formatting


def format_number(x: Any) -> str:
    """A number as printed in the report: 4 significant digits; scientific below 1e-3 and
    from 1e6 (e.g. ``2.8e-14``); integers as integers; NaN/None as an em dash."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int) or (hasattr(x, "dtype") and getattr(x.dtype, "kind", "") in "iu"):
        return str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "-∞"
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e6:
        s = f"{v:.4g}"
        return f"{v:.0f}" if "e" in s else s
    return f"{v:.4g}"


def is_truth_fed(row: dict[str, Any]) -> bool:
    """True for a row computed with the truth as an input (``truth_fed`` or the label)."""
    return bool(row.get("truth_fed")) or TRUTH_FED in str(row.get("label", ""))


def table_file_name(table_id: str) -> str:
    """Safe CSV file stem for a table id: ``4.8`` -> ``table_4.8``, ``estimators`` kept."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", str(table_id)).strip("._-") or "table"
    return f"table_{s}" if s[0].isdigit() else s


def _yn(turb: Any) -> str:
    if isinstance(turb, str):
        return turb
    return "yes" if turb else "no"


# --------------------------------------------------------------------------- document model


@dataclass
class _Cell:
    text: str
    cls: str = ""
    title: str = ""
    badge: bool = False


@dataclass
class _Table:
    anchor: str
    header: list[str]
    rows: list[list[_Cell]]
    row_cls: list[str] = field(default_factory=list)
    row_key: list[str] = field(default_factory=list)
    groups: list[tuple[str, int]] | None = None
    subheader: list[str] | None = None  # short column names under ``groups`` (HTML)
    files: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


# Inline content: a plain string, ("code", s), ("b", s) or ("a", text, href).
_Inline = str | tuple[str, str] | tuple[str, str, str]


def _num(x: Any, title: str = "") -> _Cell:
    return _Cell(format_number(x), "num", title)


def _fed_cell(fed: bool) -> _Cell:
    return _Cell(TRUTH_FED, "fed", badge=True) if fed else _Cell(NOT_TRUTH_FED, "fed")


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "x"


# --------------------------------------------------------------------------- files


def _write_table_csv(table: TableData, path: Path) -> Path:
    extra = _extra_keys(table)
    if not extra:
        return write_csv(table, path)
    # rows with keys beyond COLUMNS (e.g. the sensitivity grid's bias and slope) keep them
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[*COLUMNS, *extra])
        w.writeheader()
        for r in table.rows:
            w.writerow({k: r.get(k, "") for k in (*COLUMNS, *extra)})
    return path


def _write_metrics(rows: list[dict[str, Any]], path: Path) -> Path:
    keys = list(ROW_KEYS) + sorted({k for r in rows for k in r} - set(ROW_KEYS))
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    return path


def _seed_sequence(case) -> list[int] | None:
    try:
        return [int(v) for v in case.config.seed_sequence()]
    except (AttributeError, TypeError, ValueError):
        return None


def _reproduce_snippet(run) -> str:
    runner = _RUNNERS.get(run.name, "run_nominal")
    quick = any("QUICK" in str(n) for n in run.notes)
    return (
        "import json\n"
        "from dualarc.studies.feasibility import StudyConfig\n"
        f"from dualarc.studies.study import {runner}\n"
        "from dualarc.report.render import write_report\n\n"
        'cfg = json.load(open("config.json"))["config"]\n'
        "cfg = StudyConfig(**{k: tuple(v) if isinstance(v, list) else v "
        "for k, v in cfg.items()})\n"
        f"run = {runner}(cfg{', quick=True' if quick else ''})\n"
        'write_report(run, "report-again")\n'
    )


def _write_config(run, path: Path, generated: str) -> Path:
    cases = []
    for c in run.cases:
        entry = json_ready(c.config)
        cases.append(entry)
    data = {
        "name": run.name,
        "title": run.title,
        "dualarc_version": __version__,
        "generated_utc": generated,
        "config": json_ready(run.config),
        "seeds": {
            "study_seed": json_ready(run.config.get("seed") if isinstance(run.config, dict)
                                    else None),
            "cases": [{"study": c.config.study, "scenario": c.config.scenario,
                       "turbulence": bool(c.config.turbulence), "seed": int(c.config.seed),
                       "seed_sequence": _seed_sequence(c)} for c in run.cases],
            "note": "each case draws from numpy.random.default_rng(seed_sequence); the plant "
                    "and sensor streams are spawned from it",
        },
        "cases": cases,
        "environment": json_ready(run.environment),
        "timings": json_ready(run.timings),
        "notes": json_ready(run.notes),
        "statement": run.statement,
        "reproduce": _reproduce_snippet(run),
    }
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
    return path


# --------------------------------------------------------------------------- tables


def _extra_keys(table: TableData) -> list[str]:
    keys: list[str] = []
    for r in table.rows:
        for k in r:
            if k not in COLUMNS and k not in keys:
                keys.append(k)
    return keys


def _is_comparison(table: TableData) -> bool:
    if _extra_keys(table):
        return False
    return getattr(table, "kind", "thesis") == "comparison"


def _table_heading(table: TableData) -> str:
    tid = str(table.table)
    if tid[:1].isdigit():
        return f"Table {tid}: {table.title}"
    return f"{table.title} ({tid})"


def _spread(value: Any, runs: Any, title: str = "") -> _Cell:
    """The spread over the runs; with one run there is none (an em dash, not 0)."""
    try:
        one = int(runs) <= 1
    except (TypeError, ValueError):
        one = False
    if one:
        return _Cell("—", "num", "one run: no spread")
    return _num(value, title)


def _spread_text(value: Any, runs: Any) -> str:
    try:
        if int(runs) <= 1:
            return "one run, no spread"
    except (TypeError, ValueError):
        pass
    return f"± {format_number(value)} (std over {format_number(runs)} runs)"


def _long_table(table: TableData, csv_name: str, thesis_header: str = "Thesis") -> _Table:
    extra = _extra_keys(table)
    header = ["Phase", "Turbulence", *extra, "Estimator", "Quantity", "Statistic", "Unit",
              thesis_header, "Ours (mean)", "± spread (std)", "Runs", "Truth-fed?", "Label"]
    rows, cls, keys = [], [], []
    for r in table.rows:
        fed = is_truth_fed(r)
        rng = (f"min {format_number(r.get('run_min'))}, max {format_number(r.get('run_max'))}"
               f" over {format_number(r.get('runs'))} run(s)")
        rows.append([
            _Cell(str(r.get("phase", ""))), _Cell(_yn(r.get("turbulence", ""))),
            *[_num(r.get(k)) for k in extra],
            _Cell(str(r.get("estimator", ""))), _Cell(str(r.get("quantity", ""))),
            _Cell(str(r.get("statistic", ""))), _Cell(str(r.get("unit", ""))),
            _num(r.get("thesis")), _num(r.get("ours"), rng),
            _spread(r.get("spread"), r.get("runs")),
            _num(r.get("runs")), _fed_cell(fed), _Cell(str(r.get("label", "")), "label"),
        ])
        cls.append("tf" if fed else "")
        keys.append(str(r.get("estimator", "")))
    return _Table(f"tbl-{_slug(str(table.table))}", header, rows, cls, keys,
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


def _pivot_tables(table: TableData) -> list[tuple[str, _Table]]:
    """One table per (phase, turbulence): estimators as rows, quantity x statistic columns."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in table.rows:
        groups.setdefault((str(r.get("phase", "")), _yn(r.get("turbulence", ""))), []).append(r)
    out = []
    for (phase, turb), rows in groups.items():
        cols = _column_keys(rows)
        units = {r["quantity"]: str(r.get("unit", "")) for r in rows}
        header = ["Estimator", "Truth-fed?"]
        sub = list(header)
        group_hdr: list[tuple[str, int]] = [("", 2)]
        for q, s in cols:
            sub.append(_STAT_SHORT.get(s, s))
            header.append(f"{_QUANTITY_SHORT.get(q, q)} {_STAT_SHORT.get(s, s)} "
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
            row = [_Cell(est, "est", str(label)), _fed_cell(fed)]
            for c in cols:
                r = cells.get(c)
                if r is None:
                    row.append(_num(None))
                    continue
                tip = (f"{_spread_text(r.get('spread'), r.get('runs'))}; min "
                       f"{format_number(r.get('run_min'))}, max {format_number(r.get('run_max'))}")
                if r.get("thesis") is not None and not _isnan(r.get("thesis")):
                    tip += f"; thesis {format_number(r.get('thesis'))}"
                row.append(_num(r.get("ours"), tip))
            trows.append(row)
            cls.append("tf" if fed else "")
            keys.append(est)
        turb_text = "turbulence" if turb == "yes" else "no turbulence"
        title = f"Phase {phase}, {turb_text}"
        tag = "turb" if turb == "yes" else "calm"
        anchor = f"tbl-{_slug(str(table.table))}-{_slug(phase)}-{tag}"
        out.append((title, _Table(anchor, header, trows, cls, keys, group_hdr, sub)))
    return out


def _isnan(x: Any) -> bool:
    try:
        return math.isnan(float(x))
    except (TypeError, ValueError):
        return False


def _legend_table(run) -> _Table:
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
        rows.append([_Cell(k, "est"), _fed_cell(fed[k]), _Cell(v, "label")])
        cls.append("tf" if fed[k] else "")
    return _Table("tbl-estimator-legend", ["Estimator", "Truth-fed?", "Label"], rows, cls,
                  list(labels))


def _covered(tables: list[TableData]) -> set[tuple]:
    out = set()
    for t in tables:
        for r in t.rows:
            out.add((str(r.get("phase")), _yn(r.get("turbulence")), str(r.get("estimator")),
                     str(r.get("quantity")), str(r.get("statistic")), _key_float(r.get("ours"))))
    return out


def _key_float(x: Any) -> Any:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return x
    return "nan" if math.isnan(v) else v


def _further_tables(run) -> list[tuple[str, _Table]]:
    """Tidy rows that no table above shows, one table per (study, estimator)."""
    covered = _covered(run.tables)
    rest = [r for r in run.rows
            if (str(r.get("phase")), _yn(r.get("turbulence")), str(r.get("estimator")),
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
            key = (str(r.get("phase")), _yn(r.get("turbulence")),
                   *[r.get(k) for k in varying])
            cases.setdefault(key, {})[(r["quantity"], r["statistic"])] = r
        trows, cls, keys = [], [], []
        for key, cells in cases.items():
            fed = any(is_truth_fed(r) for r in cells.values())
            row = [_Cell(key[0]), _Cell(key[1]),
                   *[_Cell(str(v)) if isinstance(v, str) else _num(v) for v in key[2:]],
                   _fed_cell(fed)]
            for c in cols:
                r = cells.get(c)
                row.append(_num(None) if r is None else _num(
                    r.get("value"), _spread_text(r.get("spread_std"), r.get("runs"))))
            trows.append(row)
            cls.append("tf" if fed else "")
            keys.append(est)
        out.append((f"{est} ({study})",
                    _Table(f"tbl-further-{_slug(study)}-{_slug(est)}", header, trows, cls,
                           keys)))
    return out


def _kv_table(anchor: str, items: list[tuple[str, Any]], value_header: str = "Value"
              ) -> _Table:
    rows = []
    for k, v in items:
        if isinstance(v, float):
            rows.append([_Cell(str(k)), _num(v)])
        elif isinstance(v, list | tuple):
            rows.append([_Cell(str(k)), _Cell(", ".join(str(x) for x in v) or "(none)")])
        else:
            rows.append([_Cell(str(k)), _Cell(str(v))])
    return _Table(anchor, ["Key", value_header], rows)


# --------------------------------------------------------------------------- document


def _summary_table(run, thesis_header: str = "Thesis"):
    """The report's summary: the honest estimators of the nominal study (pitch and roll mean
    error, calm and turbulent, in the headline's phase; worst maximum over every case), with
    the thesis's published truth-fed EKF and our truth-fed reproduction above them."""
    from ..studies.summary import headline, honest_summary

    honest = honest_summary(run.rows)
    if not honest:
        return None
    h = headline(run)
    phase = honest[0]["phase"]
    cols = [("calm_pitch_mean_deg", "calm: pitch"), ("calm_roll_mean_deg", "calm: roll"),
            ("turbulence_pitch_mean_deg", "turbulence: pitch"),
            ("turbulence_roll_mean_deg", "turbulence: roll")]
    header = ["Estimator", "Truth-fed?", *[f"{c} mean (deg)" for _, c in cols],
              "worst max, any case (deg)", "Runs", "Label"]
    rows, cls, keys = [], [], []

    def published(turb: bool, q: str) -> Any:
        from ..studies.reference import published_value

        v = published_value(study="nominal", phase=phase, turbulence=turb, estimator="ekf",
                            quantity=f"{q}_error", statistic="mean_abs")
        return None if v is None else v.value

    who = "published" if thesis_header == "Thesis" else "published, the thesis's aircraft"
    rows.append([_Cell(f"thesis EKF ({who})", "est"),
                 _fed_cell(True), _num(published(False, "pitch")), _num(published(False, "roll")),
                 _num(published(True, "pitch")), _num(published(True, "roll")), _num(None),
                 _num(None), _Cell("the thesis's Tables 4.8-4.21: the EKF fed the true "
                                   "attitude", "label")])
    cls.append("tf")
    keys.append("ekf")  # the thesis's EKF (its published values)
    for e in honest:
        rows.append([_Cell(e["estimator"], "est", str(e.get("label", ""))), _fed_cell(False),
                     *[_num(e.get(k)) for k, _ in cols], _num(e.get("worst_max_deg")),
                     _num(e.get("runs")), _Cell(str(e.get("label", "")), "label")])
        cls.append("")
        keys.append(e["estimator"])
    text: list[_Inline] = [f"Phase {phase}, mean absolute pitch and roll error over the run "
                           "(the mean over the Monte Carlo runs), calm and in turbulence, and "
                           "the largest error of any case; best first. Every estimator below "
                           "the first row runs without the truth."]
    if h.get("best_honest"):
        text += [" Best honest estimator: ", ("b", h["best_honest"]["estimator"]), " — ",
                 h["best_honest"]["text"], "."]
    return text, _Table("tbl-summary", header, rows, cls, keys)


def _difference_items(run, thesis_header: str) -> list[list[_Inline]]:
    from ..studies.differences import DIFFERENCES

    items = []
    index = {(r["estimator"], r["phase"], bool(r["turbulence"]), r["quantity"],
              r["statistic"]): r for r in run.rows if r.get("study") == "nominal"}
    for d in DIFFERENCES:
        item: list[_Inline] = [("b", f"{d['topic']}: "), f"{d['what']}."]
        cmp_ = d.get("compare")
        if cmp_:
            from ..studies.reference import published_value

            r = index.get(tuple(cmp_))
            pv = published_value(study="nominal", phase=cmp_[1], turbulence=cmp_[2],
                                 estimator=cmp_[0], quantity=cmp_[3], statistic=cmp_[4])
            if r is not None and pv is not None:
                item.append(f" This run, Phase {cmp_[1]} {'turbulence' if cmp_[2] else 'calm'}"
                            f", {cmp_[3].replace('_', ' ')} {_STAT_SHORT.get(cmp_[4], cmp_[4])}"
                            f": {format_number(r['value'])} {r['unit']} against "
                            f"{format_number(pv.value)} ({thesis_header.lower()}).")
        item += [" Why: ", d["why"], " Shown by: ", d["evidence"], "."]
        items.append(item)
    return items


def _build(run, table_files: dict[int, str], figures, figure_note: str | None,
           generated: str, array_blocks: list[tuple] = ()) -> list[tuple]:
    blocks: list[tuple] = []
    n_runs = sorted({int(r["runs"]) for r in run.rows if r.get("runs")})
    runs_text = ", ".join(str(n) for n in n_runs) or "?"
    blocks.append(("h", 1, run.title, "top"))
    blocks.append(("p", [f"dualarc {__version__} · study '{run.name}' · {len(run.cases)} "
                         f"case(s) · {runs_text} Monte Carlo run(s) per case · generated "
                         f"{generated} (UTC)"]))
    quick = bool(getattr(run, "quick", False)) or any("QUICK" in str(n) for n in run.notes)
    if quick:
        blocks.append(("box", "quick", "QUICK run: a smoke test, not for conclusions", [[
            f"This report comes from a quick run ({runs_text} Monte Carlo run(s) per case, "
            "reduced grids): the means below are too uncertain to conclude from and the "
            "spreads rest on too few runs. Run ", ("code", "dualarc"), " (the full study, 20 "
            "runs per case) for numbers to quote."]], "warn"))
    plant = getattr(run, "plant", "builtin")
    if plant == "jsbsim":
        blocks.append(("box", "plant", "Plant: JSBSim's f16, not the thesis's aircraft", [[
            "The truth in this report was flown by JSBSim's f16 model (its own aerodynamics, "
            "control system and turbulence) through the thesis's manoeuvres, not by the "
            "thesis's aircraft. The Thesis column is the value the thesis published for its "
            "own aircraft: the comparison shows whether the conclusions carry over to another "
            "plant, not a reproduction. The truth-fed rows stay at round-off on any plant (the "
            "array returns the attitude fed in whatever the aircraft)."]], "warn"))
    blocks.append(("p", ["Files: ", ("a", "report.md", "report.md"), " · ",
                         ("a", "config.json", "config.json"), " · ",
                         ("a", "tables/metrics.csv", "tables/metrics.csv"),
                         " (every tidy metric row) · one CSV per table (linked under each)."]))
    thesis_header = "Thesis (its aircraft)" if plant == "jsbsim" else "Thesis"
    summary = _summary_table(run, thesis_header)
    contents = [("statement", "Finding: the array attitude returns the reference it is given")]
    if summary is not None:
        contents.append(("summary", "Summary: what each honest estimator achieves"))
    contents.append(("differences", "Why the numbers differ from the thesis"))
    if array_blocks:
        contents.append(("array-rates", "The array as a rate sensor"))
    contents += [("reading", "How to read the tables"), ("thesis-tables", "Thesis tables"),
                 ("comparison", "All estimators side by side"),
                 ("further", "Further metrics"), ("figures", "Figures"),
                 ("configuration", "Configuration, seeds, environment and timings"),
                 ("notes", "Notes")]
    blocks.append(("ul", [[("a", t, f"#{a}")] for a, t in contents]))

    # -- statement
    paras: list[list[_Inline]] = [[run.statement]]
    paras.append([("b", "What it means for the thesis's numbers: "),
                  "every published value that uses the array attitude (the array tables 4.1-4.6, "
                  "the EKF tables 4.8-4.36, the complementary filter 4.37-4.42 and dead "
                  "reckoning 4.43) was computed with the true attitude as the measurement. Such "
                  "a value measures the filter's response to a perfect attitude sensor, not what "
                  "the accelerometer array can deliver; here it is reproduced and carries the ",
                  ("b", TRUTH_FED), " badge. Rows without it (the closed-loop array and EKF, the "
                  "MEKF modes without a truth input) show what the sensors deliver honestly."])
    paras.append([("b", "Proof: "), "the property test ", ("code", "tests/test_thesis_array.py"),
                  " (hypothesis, arbitrary readings) checks that the output equals the reference "
                  "input; run it with ", ("code", "pytest tests/test_thesis_array.py"), "."])
    blocks.append(("box", "statement",
                   "Finding: the array attitude returns the reference attitude it is given",
                   paras))

    # -- summary of the honest estimators
    if summary is not None:
        text, table = summary
        blocks.append(("h", 2, "Summary: what each honest estimator achieves", "summary"))
        blocks.append(("p", text))
        blocks.append(("table", table))

    # -- why the numbers differ
    blocks.append(("h", 2, "Why the numbers differ from the thesis", "differences"))
    blocks.append(("p", ["Each difference between a regenerated table and the published one, "
                         "why it arises, and the experiment that shows it (a test of the "
                         "suite, a command, or rows and figures of this report). Equation "
                         "misprints and what is implemented instead: ",
                         ("code", "docs/thesis-deviations.md"), "."]))
    blocks.append(("ul", _difference_items(run, thesis_header)))

    # -- the array as a rate sensor
    blocks.extend(array_blocks)

    # -- how to read
    blocks.append(("h", 2, "How to read the tables", "reading"))
    blocks.append(("ul", [
        [("b", "Thesis"), " is the value published in the thesis (— where it printed none); ",
         ("b", "Ours"), f" is the mean over the Monte Carlo runs ({runs_text} per case) and ",
         ("b", "± spread"), " their standard deviation. Minimum and maximum over the runs are in "
         "the CSV files (and in the tooltip of each value)."],
        ["Each thesis table keeps the thesis's rows: phase, turbulence, quantity, statistic "
         "(max_abs = maximum absolute error over the run, mean_abs = mean absolute error, rmse), "
         "unit, then the thesis value next to ours."],
        ["Rows computed with the truth as an input are shaded and marked ", ("b", TRUTH_FED),
         " in the Truth-fed? column (truth_fed is true, or the label says TRUTH-FED); "
         "honest rows read ", ("code", NOT_TRUTH_FED), "."],
        [f"Numbers have 4 significant digits; values below 1e-3 are scientific (e.g. "
         f"{format_number(2.8e-14)}: round-off, i.e. exactly zero error). Angles in deg, rates "
         "in deg/s, positions in ft (docs/conventions.md: SI inside, these units at the edges)."],
    ]))

    # -- thesis tables
    blocks.append(("h", 2, "Thesis tables", "thesis-tables"))
    comparison = []
    n_thesis = 0
    not_run: list[int] = []
    for i, t in enumerate(run.tables):
        if _is_comparison(t):
            comparison.append((i, t))
            continue
        if not any(r.get("runs") for r in t.rows):  # published values only
            not_run.append(i)
            continue
        n_thesis += 1
        blocks.append(("h", 3, _table_heading(t), f"h-{_slug(str(t.table))}"))
        blocks.append(("table", _long_table(t, table_files[i], thesis_header)))
    if not_run:
        parts: list[_Inline] = ["Not run in this study (the CSV files hold the published "
                                "values): "]
        for j, i in enumerate(not_run):
            rel = f"tables/{table_files[i]}.csv"
            parts += [", " if j else "", ("a", f"Table {run.tables[i].table}", rel)]
        parts.append(".")
        blocks.append(("p", parts))
    elif not n_thesis:
        blocks.append(("p", ["This run has no thesis table."]))

    # -- comparison
    blocks.append(("h", 2, "All estimators side by side", "comparison"))
    blocks.append(("p", ["Every estimator ran on the same sensor logs. One table per phase and "
                         "turbulence setting: estimators as rows, the mean over the runs as "
                         "values (in the HTML report, hover a value for its spread, range and the "
                         "thesis value; the long-form CSV has them all). "
                         "The estimator keys:"]))
    blocks.append(("table", _legend_table(run)))
    for i, t in comparison:
        blocks.append(("h", 3, _table_heading(t), f"h-{_slug(str(t.table))}"))
        blocks.append(("p", ["Long form: ", ("a", f"tables/{table_files[i]}.csv",
                                             f"tables/{table_files[i]}.csv"), "."]))
        for title, pt in _pivot_tables(t):
            blocks.append(("h", 4, title, f"h-{pt.anchor}"))
            blocks.append(("table", pt))
        for note in t.notes:
            blocks.append(("p", [("b", "Note: "), note]))
    if not comparison:
        blocks.append(("p", ["This run has no comparison table."]))

    # -- further metrics
    blocks.append(("h", 2, "Further metrics", "further"))
    further = _further_tables(run)
    if further:
        blocks.append(("p", ["Metric rows of the run that no table above shows (filter "
                             "consistency: NEES and the fraction of errors inside 3σ; trigger "
                             "counts; other estimators' positions; other studies' rows), mean "
                             "over the runs. All rows are in ", ("a", "tables/metrics.csv",
                                                                  "tables/metrics.csv"), "."]))
        for title, ft in further:
            blocks.append(("h", 3, title, f"h-{ft.anchor}"))
            blocks.append(("table", ft))
    else:
        blocks.append(("p", ["Every metric row of the run is shown in a table above."]))

    # -- figures
    blocks.append(("h", 2, "Figures", "figures"))
    if figure_note:
        blocks.append(("p", [("b", "Figures were skipped: "), figure_note]))
    elif not figures:
        blocks.append(("p", ["No figure: no case of this run kept its time histories."]))
    else:
        blocks.append(("p", ["Run 0 of each case that kept its time histories; PNG files under "
                             "figures/ (linked under each figure)."]))
        kind = None
        for f in figures:
            if f.kind != kind:
                kind = f.kind
                blocks.append(("h", 3, f.section, f"fig-{_slug(kind)}"))
                blocks.append(("p", [f.caption]))
            blocks.append(("figure", f, f"figures/{f.path.name}"))

    # -- configuration
    blocks.append(("h", 2, "Configuration, seeds, environment and timings", "configuration"))
    blocks.append(("p", ["Everything below is also in ", ("a", "config.json", "config.json"),
                         " (with every case's full configuration)."]))
    blocks.append(("h", 3, "Study configuration", "h-study-config"))
    cfg = run.config if isinstance(run.config, dict) else {"config": str(run.config)}
    blocks.append(("table", _kv_table("tbl-config", list(cfg.items()))))
    blocks.append(("h", 3, "Cases and seeds", "h-cases"))
    crow = []
    for c in run.cases:
        k = c.config
        crow.append([_Cell(str(k.study)), _Cell(str(k.scenario)), _Cell(_yn(k.turbulence)),
                     _Cell(str(k.sensors)), _num(int(k.runs)), _num(int(k.seed)),
                     _Cell(" ".join(str(v) for v in (_seed_sequence(c) or []))),
                     _Cell(", ".join(k.estimators)), _num(float(c.wall_s))])
    blocks.append(("table", _Table("tbl-cases", ["Study", "Scenario", "Turbulence", "Sensors",
                                                 "Runs", "Seed", "Seed sequence",
                                                 "Estimators", "Wall (s)"], crow)))
    blocks.append(("p", ["Each case draws from numpy.random.default_rng(seed sequence); the "
                         "same configuration and seed give the same numbers. To reproduce:"]))
    blocks.append(("pre", _reproduce_snippet(run)))
    blocks.append(("h", 3, "Environment", "h-environment"))
    env = [("dualarc (package version)", __version__)]
    env += [(k, v) for k, v in run.environment.items() if k != "dualarc"]
    env.append(("matplotlib", _matplotlib_version()))
    env.append(("report generated (UTC)", generated))
    blocks.append(("table", _kv_table("tbl-environment", env)))
    blocks.append(("h", 3, "Timings", "h-timings"))
    blocks.append(("table", _kv_table("tbl-timings", list(run.timings.items()), "Seconds")))

    # -- notes
    blocks.append(("h", 2, "Notes", "notes"))
    seen: list[str] = []
    for n in [str(n) for n in run.notes] + [f"Table {t.table}: {n}" for t in run.tables
                                            for n in t.notes]:
        if n not in seen:
            seen.append(n)
    notes: list[list[_Inline]] = [[n] for n in seen]
    if figure_note:
        notes.append([f"Figures were skipped: {figure_note}"])
    for n in getattr(figures, "notes", []):
        notes.append([n])
    blocks.append(("ul", notes) if notes else ("p", ["None."]))
    return blocks


def _matplotlib_version() -> str:
    try:
        import matplotlib
    except ImportError:
        return "not installed (figures skipped)"
    return str(matplotlib.__version__)


# --------------------------------------------------------------------------- HTML

_CSS = """
:root { --tf: #b3261e; --tfbg: #fff1f0; --line: #c9cdd6; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif;
       color: #1d1d1f; background: #fff; line-height: 1.45; margin: 0; }
main { max-width: 1250px; margin: 0 auto; padding: 1.2rem 1.5rem 3rem; }
h1 { font-size: 1.7rem; margin-bottom: .3rem; }
h2 { margin-top: 2.2rem; border-bottom: 2px solid #e3e5ea; padding-bottom: .2rem; }
h3 { margin-top: 1.6rem; }
h4 { margin: 1rem 0 .2rem; font-size: .95rem; }
.meta { color: #555; font-size: .9rem; }
.statement { border: 3px solid var(--tf); background: var(--tfbg); border-radius: 6px;
             padding: .8rem 1.2rem; margin: 1.2rem 0; }
.statement h2 { margin-top: .2rem; border: none; color: var(--tf); font-size: 1.25rem; }
.warn { border: 3px solid #b26a00; background: #fff8e6; border-radius: 6px;
        padding: .5rem 1.2rem; margin: 1rem 0; }
.warn h2 { margin-top: .2rem; border: none; color: #8a5200; font-size: 1.15rem; }
.wrap { overflow-x: auto; }
table { border-collapse: collapse; font-size: .82rem; margin: .4rem 0 .3rem; }
th, td { border: 1px solid var(--line); padding: .18rem .45rem; vertical-align: top; }
th { background: #f1f3f7; text-align: left; }
th.grp { text-align: center; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.label { font-size: .74rem; color: #444; min-width: 16rem; }
td.est { white-space: nowrap; font-family: ui-monospace, Menlo, Consolas, monospace; }
tr.tf td { background: var(--tfbg); }
.badge { display: inline-block; background: var(--tf); color: #fff; font-weight: 700;
         font-size: .7rem; padding: .03rem .35rem; border-radius: 3px; letter-spacing: .03em; }
.files { font-size: .78rem; color: #555; margin: 0 0 .6rem; }
figure { margin: 1rem 0 1.6rem; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; box-sizing: border-box; }
main > p, main li, figcaption, .files { overflow-wrap: anywhere; }
figcaption { font-size: .85rem; color: #333; }
code, pre { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: .85em; }
pre { background: #f6f8fa; padding: .7rem; overflow-x: auto; border-radius: 4px; }
@media print { .wrap { overflow: visible; } h2 { break-after: avoid; } }
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _html_inline(parts: list[_Inline]) -> str:
    out = []
    for p in parts:
        if isinstance(p, str):
            out.append(_e(p))
        elif p[0] == "code":
            out.append(f"<code>{_e(p[1])}</code>")
        elif p[0] == "b":
            out.append(f"<strong>{_e(p[1])}</strong>")
        elif p[0] == "a":
            out.append(f'<a href="{_e(p[2])}">{_e(p[1])}</a>')
    return "".join(out)


def _html_cell(c: _Cell) -> str:
    attrs = f' class="{c.cls}"' if c.cls else ""
    if c.title:
        attrs += f' title="{_e(c.title)}"'
    body = f'<span class="badge">{_e(c.text)}</span>' if c.badge else _e(c.text)
    return f"<td{attrs}>{body}</td>"


def _html_table(t: _Table) -> str:
    lines = ['<div class="wrap">', f'<table id="{_e(t.anchor)}">', "<thead>"]
    if t.groups and any(g for g, _ in t.groups):
        cells = "".join(f'<th class="grp" colspan="{n}">{_e(g)}</th>' if n > 1
                        else f'<th class="grp">{_e(g)}</th>' for g, n in t.groups)
        lines.append(f'<tr class="groups">{cells}</tr>')
    if t.groups and t.subheader and len(t.subheader) == len(t.header):
        lines.append("<tr>" + "".join(f'<th title="{_e(h)}">{_e(s)}</th>'
                                      for h, s in zip(t.header, t.subheader, strict=True))
                     + "</tr>")
    else:
        lines.append("<tr>" + "".join(f"<th>{_e(h)}</th>" for h in t.header) + "</tr>")
    lines.append("</thead>")
    lines.append("<tbody>")
    for i, row in enumerate(t.rows):
        cls = t.row_cls[i] if i < len(t.row_cls) else ""
        key = t.row_key[i] if i < len(t.row_key) else ""
        attrs = (f' class="{cls}"' if cls else "") + (
            f' data-estimator="{_e(key)}"' if key else "")
        lines.append(f"<tr{attrs}>" + "".join(_html_cell(c) for c in row) + "</tr>")
    lines.append("</tbody>")
    lines.append("</table>")
    lines.append("</div>")
    if t.files:
        links = " · ".join(f'<a href="{_e(h)}">{_e(x)}</a>' for x, h in t.files)
        lines.append(f'<p class="files">CSV: {links}</p>')
    for n in t.notes:
        lines.append(f'<p class="files"><strong>Note:</strong> {_e(n)}</p>')
    return "\n".join(lines)


def _render_html(blocks: list[tuple], title: str, images: dict[str, str]) -> str:
    body = []
    for b in blocks:
        kind = b[0]
        if kind == "h":
            _, level, text, anchor = b
            body.append(f'<h{level} id="{_e(anchor)}">{_e(text)}</h{level}>')
        elif kind == "p":
            cls = ' class="meta"' if not body or body[-1].startswith("<h1") else ""
            body.append(f"<p{cls}>{_html_inline(b[1])}</p>")
        elif kind == "ul":
            items = "".join(f"<li>{_html_inline(i)}</li>" for i in b[1])
            body.append(f"<ul>{items}</ul>")
        elif kind == "box":
            _, anchor, heading, paras, *rest = b
            cls = rest[0] if rest else "statement"
            inner = "".join(f"<p>{_html_inline(p)}</p>" for p in paras)
            body.append(f'<section class="{_e(cls)}" id="{_e(anchor)}">'
                        f"<h2>{_e(heading)}</h2>{inner}</section>")
        elif kind == "table":
            body.append(_html_table(b[1]))
        elif kind == "figure":
            _, fig, rel = b
            src = images.get(rel, rel)
            body.append(f'<figure><img src="{_e(src)}" alt="{_e(fig.title)}">'
                        f"<figcaption>{_e(fig.title)} · "
                        f'<a href="{_e(rel)}">{_e(rel)}</a></figcaption></figure>')
        elif kind == "pre":
            body.append(f"<pre>{_e(b[1])}</pre>")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n<main>\n"
            + "\n".join(body) + "\n</main>\n</body>\n</html>\n")


# --------------------------------------------------------------------------- Markdown


def _md_text(text: Any) -> str:
    return str(text).replace("\n", " ").replace("|", "\\|")


def _md_inline(parts: list[_Inline]) -> str:
    out = []
    for p in parts:
        if isinstance(p, str):
            out.append(p)
        elif p[0] == "code":
            out.append(f"`{p[1]}`")
        elif p[0] == "b":  # emphasis must not end in a space in Markdown
            text = p[1].rstrip()
            out.append(f"**{text}**" + p[1][len(text):])
        elif p[0] == "a":
            out.append(f"[{p[1]}]({p[2]})")
    return "".join(out)


def _md_cell(c: _Cell) -> str:
    return f"**{c.text}**" if c.badge else _md_text(c.text)


def _md_table(t: _Table) -> str:
    lines = ["| " + " | ".join(_md_text(h) for h in t.header) + " |",
             "|" + "|".join("---:" if t.rows and t.rows[0][i].cls == "num" else "---"
                            for i in range(len(t.header))) + "|"]
    for row in t.rows:
        lines.append("| " + " | ".join(_md_cell(c) for c in row) + " |")
    if t.files:
        lines.append("")
        lines.append("CSV: " + " · ".join(f"[{x}]({h})" for x, h in t.files))
    for n in t.notes:
        lines.append("")
        lines.append(f"*Note:* {n}")
    return "\n".join(lines)


def _render_md(blocks: list[tuple]) -> str:
    out = []
    for b in blocks:
        kind = b[0]
        if kind == "h":
            out.append("#" * b[1] + " " + b[2])
        elif kind == "p":
            out.append(_md_inline(b[1]))
        elif kind == "ul":
            out.append("\n".join(f"- {_md_inline(i)}" for i in b[1]))
        elif kind == "box":
            _, _, heading, paras, *_rest = b
            lines = [f"> ### {heading}"]
            for p in paras:
                lines += [">", f"> {_md_inline(p)}"]
            out.append("\n".join(lines))
        elif kind == "table":
            out.append(_md_table(b[1]))
        elif kind == "figure":
            _, fig, rel = b
            out.append(f"![{fig.title}]({rel})\n\n*{fig.title}* ([{rel}]({rel}))")
        elif kind == "pre":
            out.append("```python\n" + b[1].rstrip("\n") + "\n```")
    return "\n\n".join(out) + "\n"


@dataclass
class _SectionFigure:
    title: str


def _inline_code(text: str) -> list[_Inline]:
    """A paragraph's text with its `code` spans."""
    parts: list[_Inline] = []
    for i, piece in enumerate(text.split("`")):
        if piece:
            parts.append(("code", piece) if i % 2 else piece)
    return parts


def _markdown_blocks(md: str, anchor: str) -> list[tuple]:
    """The document blocks of a section given as simple markdown (its ``##`` heading gets
    ``anchor``; ``###`` headings, pipe tables, ``![title](file)`` figures, paragraphs)."""
    blocks: list[tuple] = []
    for chunk in (c.strip() for c in md.split("\n\n")):
        if not chunk:
            continue
        lines = chunk.splitlines()
        if chunk.startswith("## "):
            blocks.append(("h", 2, chunk[3:].strip(), anchor))
        elif chunk.startswith("### "):
            blocks.append(("h", 3, chunk[4:].strip(), f"{anchor}-{_slug(chunk[4:])}"))
        elif all(line.startswith("|") for line in lines) and len(lines) >= 2:
            cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines]
            body = [r for r in cells[1:] if not all(set(c) <= set("-: ") for c in r)]
            blocks.append(("table", _Table(f"tbl-{anchor}-{len(blocks)}", cells[0],
                                           [[_Cell(c) for c in r] for r in body])))
        elif chunk.startswith("![") and "](" in chunk and chunk.endswith(")"):
            title, name = chunk[2:-1].split("](", 1)
            blocks.append(("figure", _SectionFigure(title), f"figures/{Path(name).name}"))
        else:
            blocks.append(("p", _inline_code(" ".join(lines))))
    return blocks


# --------------------------------------------------------------------------- entry point


class _Figures(list):
    """The figures of a report, with the notes of those that failed."""

    notes: list[str]


def write_report(run, out_dir, *, executor=None, progress=None) -> Path:
    """Write the report folder of a :class:`~dualarc.studies.study.StudyRun`.

    Creates ``out_dir`` if needed and writes ``index.html``, ``report.md``,
    ``tables/<id>.csv`` (one per table) and ``tables/metrics.csv``, ``figures/*.png`` (when
    matplotlib is installed) and ``config.json``.  Returns the path of ``index.html``.
    ``executor`` (:mod:`dualarc.scale.executors`): draw the figures in its worker processes;
    ``progress``: a :class:`~dualarc.progress.Progress` (a "report" phase with the time left).
    """
    from . import figures as F

    out = Path(out_dir)
    jobs = len(F.figure_jobs(run.cases, out / "figures")) if F.matplotlib_available() else 0
    phase = None
    if progress is not None and hasattr(progress, "phase"):
        workers = max(1, getattr(executor, "workers", 1) if executor is not None else 1)
        phase = progress.phase("report", jobs + 1, unit="steps",
                               estimate_s=1.0 + 1.4 * jobs / workers)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    generated = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S")

    # tables
    used = {"metrics"}
    table_files: dict[int, str] = {}
    for i, t in enumerate(run.tables):
        stem, n = table_file_name(t.table), 2
        base = stem
        while stem in used:
            stem, n = f"{base}_{n}", n + 1
        used.add(stem)
        table_files[i] = stem
        _write_table_csv(t, out / "tables" / f"{stem}.csv")
    _write_metrics(run.rows, out / "tables" / "metrics.csv")

    # figures
    figs = _Figures()
    figs.notes = []
    figure_note = None
    if not F.matplotlib_available():
        figure_note = ("matplotlib is not installed; install the optional extra "
                       "'dualarc[plot]' and write the report again. Tables and text are "
                       "complete.")
    else:
        made, notes = F.make_figures(run.cases, out / "figures", executor=executor,
                                     progress=phase)
        figs.extend(made)
        figs.notes = notes
    images = {}
    for f in figs:
        data = base64.b64encode(Path(f.path).read_bytes()).decode("ascii")
        images[f"figures/{f.path.name}"] = f"data:image/png;base64,{data}"

    array_blocks: list[tuple] = []
    if getattr(run, "array_rates", None) is not None:
        from ..studies.array_section import array_rate_section

        md, made = array_rate_section(out / "figures", numbers=run.array_rates)
        array_blocks = _markdown_blocks(md, "array-rates")
        for path in made:
            data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
            images[f"figures/{Path(path).name}"] = f"data:image/png;base64,{data}"

    _write_config(run, out / "config.json", generated)
    blocks = _build(run, table_files, figs, figure_note, generated, array_blocks)
    (out / "report.md").write_text(_render_md(blocks), encoding="utf-8")
    index = out / "index.html"
    index.write_text(_render_html(blocks, run.title, images), encoding="utf-8")
    if phase is not None:
        phase.advance()
        phase.finish()
    return index
