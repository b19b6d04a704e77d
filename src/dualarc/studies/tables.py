"""Chapter 4 tables in the thesis's layout, each published value next to ours.

A table is a list of row dicts (``TableData.rows``) with the keys of :data:`COLUMNS`, written to
CSV and rendered in the report.  ``thesis`` is the published value (NaN where the thesis did
not print one); ``ours`` the mean over the Monte Carlo runs, ``spread`` their standard
deviation, ``run_min``/``run_max`` the extremes.  The CSV files add ``ratio`` (ours / thesis,
:func:`ratio`) after every other column, so the columns of :data:`COLUMNS` keep their places
and values.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .reference import published_value

__all__ = ["COLUMNS", "FACTOR", "RATIO_COLUMN", "ROUNDOFF", "THESIS_TABLES", "TableData",
           "TableSpec", "build_tables", "ratio", "row_match", "write_csv"]

COLUMNS = ("table", "phase", "turbulence", "estimator", "quantity", "statistic", "unit",
           "thesis", "ours", "spread", "run_min", "run_max", "runs", "truth_fed", "label")

#: The column the CSV files add after every other one: ours / thesis (:func:`ratio`).
RATIO_COLUMN = "ratio"
#: A row agrees with the thesis when ours / thesis lies within this factor of 1.
FACTOR = 1.5
#: Below this (in the row's unit) a value is round-off: the thesis's Tables 4.3/4.4 print
#: errors of 1e-15 to 4e-14 deg, i.e. exactly zero error (also :func:`.as_published.roundoff_rows`).
ROUNDOFF = 1e-10


def _finite(x: Any) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def ratio(ours: Any, thesis: Any) -> float:
    """Ours / thesis; NaN where either is missing or the thesis value is not positive (the
    same rule as the as-published search's ``ratio``)."""
    o, t = _finite(ours), _finite(thesis)
    if o is None or t is None or t <= 0:
        return math.nan
    return o / t


def row_match(ours: Any, thesis: Any) -> str | None:
    """How one row compares with the thesis: ``"round-off"`` (both values below
    :data:`ROUNDOFF`: both exactly zero error, whatever their ratio), ``"within"`` (ours /
    thesis within a factor :data:`FACTOR` of 1), ``"outside"``, or ``None`` (nothing to
    compare: no thesis value or no value of ours)."""
    o, t = _finite(ours), _finite(thesis)
    if o is None or t is None:
        return None
    if abs(o) < ROUNDOFF and abs(t) < ROUNDOFF:
        return "round-off"
    q = ratio(o, t)
    if math.isnan(q):
        return None
    return "within" if 1 / FACTOR <= q <= FACTOR else "outside"


@dataclass(frozen=True)
class TableSpec:
    """Which rows of the study make up a thesis table."""

    table: str
    title: str
    estimator: str | tuple[str, ...]
    quantities: tuple[str, ...]
    phases: tuple[str, ...] = ("I", "II", "III")
    turbulence: tuple[bool, ...] = (False, True)
    study: str = "nominal"
    statistics: tuple[str, ...] = ("max_abs", "mean_abs")
    published_study: str | None = None


_ATT = ("pitch_error", "roll_error")
_EKF = ("pitch_error", "pitch_rate_bias_error", "roll_error", "roll_rate_bias_error")
_POS = ("position_x_error", "position_y_error", "position_z_error")

THESIS_TABLES: tuple[TableSpec, ...] = (
    TableSpec("4.1", "Maximum and mean longitudinal attitude error, array with rate-gyro "
              "imposed loading", "array_rate_based", ("pitch_error",)),
    TableSpec("4.2", "Maximum and mean transverse attitude error, array with rate-gyro "
              "imposed loading", "array_rate_based", ("roll_error",)),
    TableSpec("4.3", "Signal differencing longitudinal attitude error", "array_signal_differencing",
              ("pitch_error",)),
    TableSpec("4.4", "Signal differencing transverse attitude error", "array_signal_differencing",
              ("roll_error",)),
    TableSpec("4.5", "Longitudinal array attitude: rate-gyro imposed loading against signal "
              "differencing", ("array_rate_based", "array_signal_differencing"),
              ("pitch_error",)),
    TableSpec("4.6", "Transverse array attitude: rate-gyro imposed loading against signal "
              "differencing", ("array_rate_based", "array_signal_differencing"),
              ("roll_error",)),
    TableSpec("4.8", "Phase I, no turbulence: EKF attitude and bias", "ekf", _EKF, ("I",),
              (False,)),
    TableSpec("4.9", "Phase I, turbulence: EKF attitude and bias", "ekf", _EKF, ("I",), (True,)),
    TableSpec("4.14", "Phase II, no turbulence: EKF attitude and bias", "ekf", _EKF, ("II",),
              (False,)),
    TableSpec("4.15", "Phase II, turbulence: EKF attitude and bias", "ekf", _EKF, ("II",),
              (True,)),
    TableSpec("4.20", "Phase III, no turbulence: EKF attitude and bias", "ekf", _EKF, ("III",),
              (False,)),
    TableSpec("4.21", "Phase III, turbulence: EKF attitude and bias", "ekf", _EKF, ("III",),
              (True,)),
    TableSpec("4.28", "Alternative sensor noise (Table 4.26), no turbulence: EKF", "ekf", _EKF,
              turbulence=(False,), study="alt_noise_part1"),
    TableSpec("4.29", "Alternative sensor noise (Table 4.26), turbulence: EKF", "ekf", _EKF,
              turbulence=(True,), study="alt_noise_part1"),
    TableSpec("4.37-4.42", "Complementary filter with dynamic triggering", "complementary_filter",
              _ATT),
    TableSpec("4.43", "Inertial position estimation error (dead reckoning)", "dead_reckoning",
              _POS),
)


@dataclass
class TableData:
    """A rendered table: title, rows (dicts with :data:`COLUMNS`), and notes."""

    table: str
    title: str
    rows: list[dict[str, Any]]
    notes: list[str] = field(default_factory=list)
    kind: str = "thesis"  # "thesis" (the thesis's layout) or "comparison" (estimators pivot)


def _published(spec: TableSpec, estimator: str, phase: str, turb: bool, quantity: str,
               statistic: str):
    study = spec.published_study or spec.study
    # (Table 4.14 omits its pitch row; the reference file carries it from Table 4.16, and the
    # lookup by keys finds it there)
    return published_value(study=study, phase=phase, turbulence=turb,
                           estimator=estimator, quantity=quantity, statistic=statistic)


def build_tables(rows: list[dict[str, Any]],
                 specs: tuple[TableSpec, ...] = THESIS_TABLES) -> list[TableData]:
    """Join the study's metric rows with the published values, table by table."""
    index = {}
    for r in rows:
        key = (r["study"], r["phase"], bool(r["turbulence"]), r["estimator"], r["quantity"],
               r["statistic"])
        index[key] = r
    out = []
    for spec in specs:
        estimators = (spec.estimator,) if isinstance(spec.estimator, str) else spec.estimator
        trows = []
        for phase in spec.phases:
            for turb in spec.turbulence:
                for estimator in estimators:
                    for quantity in spec.quantities:
                        for statistic in spec.statistics:
                            row = _row(spec, index, estimator, phase, turb, quantity, statistic)
                            if row is not None:
                                trows.append(row)
        if trows:
            table = TableData(spec.table, spec.title, trows)
            if len(estimators) == 2:
                table.notes.extend(_percent_decrease(trows, *estimators))
            out.append(table)
    return out


def _percent_decrease(rows, first: str, second: str) -> list[str]:
    """The "percent decrease in mean error" column of Tables 4.5/4.6, ours, as one note."""
    mean = {(r["phase"], r["turbulence"], r["estimator"]): r["ours"] for r in rows
            if r["statistic"] == "mean_abs"}
    dec = []
    for (phase, turb, est), a in mean.items():
        b = mean.get((phase, turb, second))
        if est != first or b is None or not (math.isfinite(a) and math.isfinite(b)) or a == 0:
            continue
        dec.append(100 * (a - b) / a)
    if not dec:
        return []
    lo, hi = min(dec), max(dec)
    span = f"{lo:.4g} %" if f"{lo:.4g}" == f"{hi:.4g}" else f"{lo:.4g} to {hi:.4g} %"
    return [f"Mean error {span} lower with {second} than with {first} in each of the "
            f"{len(dec)} phase and turbulence cases (thesis: about 100 %)."]


def _row(spec, index, estimator, phase, turb, quantity, statistic):
    ours = index.get((spec.study, phase, turb, estimator, quantity, statistic))
    pv = _published(spec, estimator, phase, turb, quantity, statistic)
    if ours is None and pv is None:
        return None
    return {
        "table": spec.table, "phase": phase, "turbulence": "yes" if turb else "no",
        "estimator": estimator, "quantity": quantity, "statistic": statistic,
        "unit": ours["unit"] if ours else pv.unit,
        "thesis": pv.value if pv else math.nan,
        "ours": ours["value"] if ours else math.nan,
        "spread": ours["spread_std"] if ours else math.nan,
        "run_min": ours["run_min"] if ours else math.nan,
        "run_max": ours["run_max"] if ours else math.nan,
        "runs": ours["runs"] if ours else 0,
        "truth_fed": ours["truth_fed"] if ours else True,
        "label": ours["label"] if ours else "(not run)",
    }


def comparison_table(rows: list[dict[str, Any]], *, study: str = "nominal",
                     quantities=("pitch_error", "roll_error", "pitch_rate_bias_error",
                                 "roll_rate_bias_error"),
                     statistics=("max_abs", "mean_abs", "rmse")) -> TableData:
    """Every estimator on the same logs, side by side (the project's own table)."""
    sel = [r for r in rows if r["study"] == study and r["quantity"] in quantities
           and r["statistic"] in statistics]
    trows = []
    for r in sel:
        pv = published_value(study=study, phase=r["phase"], turbulence=bool(r["turbulence"]),
                             estimator=r["estimator"], quantity=r["quantity"],
                             statistic=r["statistic"])
        trows.append({
            "table": "estimators", "phase": r["phase"],
            "turbulence": "yes" if r["turbulence"] else "no", "estimator": r["estimator"],
            "quantity": r["quantity"], "statistic": r["statistic"], "unit": r["unit"],
            "thesis": pv.value if pv else math.nan, "ours": r["value"],
            "spread": r["spread_std"], "run_min": r["run_min"], "run_max": r["run_max"],
            "runs": r["runs"], "truth_fed": r["truth_fed"], "label": r["label"],
        })
    return TableData("estimators", "All estimators on the same sensor logs", trows,
                     kind="comparison")


def write_csv(table: TableData, path: str | Path, extra: tuple[str, ...] | list[str] = ()
              ) -> Path:
    """Write a table to CSV: the columns :data:`COLUMNS`, then ``extra`` (row keys beyond
    them, e.g. the sensitivity grid's bias and slope), then :data:`RATIO_COLUMN` (ours /
    thesis, :func:`ratio`; ``nan`` where there is none)."""
    path = Path(path)
    keys = (*COLUMNS, *extra)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[*keys, RATIO_COLUMN])
        w.writeheader()
        for r in table.rows:
            w.writerow({**{k: r.get(k, "") for k in keys},
                        RATIO_COLUMN: ratio(r.get("ours"), r.get("thesis"))})
    return path
