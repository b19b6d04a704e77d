"""Summaries of a sweep's tidy rows: per cell and metric (mean, standard deviation, n, the
95 % confidence interval of the mean), and the trend tables of error against a swept geometry
parameter with power-law fits (:func:`summarise_arc_count`, :func:`summarise_arc_radius`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..provenance import TRUTH_FED
from ..units import INCH
from .schema import GROUP_FIELDS, ROW_NAMES, SUMMARY_COLUMNS, read_table

__all__ = ["TRUTH_FED_MARK", "TrendTable", "is_truth_fed", "marked_estimator", "summarise",
           "summarise_arc_count", "summarise_arc_radius", "summarise_trend"]

#: Appended to the estimator name in the console tables for rows whose estimator is fed the
#: truth (the report's TRUTH-FED badge; ``truth_fed`` true or the label says TRUTH-FED).
TRUTH_FED_MARK = f"[{TRUTH_FED}]"
TRUTH_FED_NOTE = (f"{TRUTH_FED_MARK}: the estimator is fed the true attitude or acceleration "
                  "(the thesis pipeline, an upper bound), not a flight estimate")

_ROW_NAMES = ROW_NAMES
_GROUP_FIELDS = GROUP_FIELDS


class _Acc:
    __slots__ = ("label", "m2", "max", "mean", "min", "n", "nonfinite", "static")

    def __init__(self, static: tuple, label: str) -> None:
        self.static, self.label = static, label
        self.n, self.nonfinite = 0, 0
        self.mean = self.m2 = 0.0
        self.min, self.max = math.inf, -math.inf

    def add(self, x: float) -> None:
        if not math.isfinite(x):
            self.nonfinite += 1
            return
        self.n += 1
        d = x - self.mean
        self.mean += d / self.n
        self.m2 += d * (x - self.mean)
        self.min = min(self.min, x)
        self.max = max(self.max, x)

    def row(self) -> tuple:
        from scipy.stats import t as student_t

        n = self.n
        nan = float("nan")
        mean = self.mean if n else nan
        std = math.sqrt(self.m2 / (n - 1)) if n > 1 else nan
        sem = std / math.sqrt(n) if n > 1 else nan
        half = float(student_t.ppf(0.975, n - 1)) * sem if n > 1 else nan
        return (*self.static, n, self.nonfinite, mean, std, sem, mean - half, mean + half,
                self.min if n else nan, self.max if n else nan, self.label)


def is_truth_fed(row: Mapping[str, Any]) -> bool:
    """Whether a tidy or summary row (or trend row) comes from an estimator fed the truth:
    its ``truth_fed`` field is true (a bool, or ``"true"``/``"1"`` as read back from CSV) or
    its ``label`` says ``TRUTH-FED``."""
    v = row.get("truth_fed")
    fed = v.strip().lower() in ("true", "1", "yes") if isinstance(v, str) else bool(v)
    return fed or TRUTH_FED in str(row.get("label") or "")


def marked_estimator(row: Mapping[str, Any]) -> str:
    """The row's estimator name, with :data:`TRUTH_FED_MARK` appended when truth-fed."""
    name = str(row["estimator"])
    return f"{name} {TRUTH_FED_MARK}" if is_truth_fed(row) else name


def summarise(rows: Iterable[Sequence[Any] | Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per cell and metric: n, mean, std (n-1), sem, the 95 % confidence interval of the mean
    (Student t with n-1 degrees of freedom), min, max; non-finite values are counted in
    ``n_nonfinite`` and left out.  ``rows``: tidy rows (tuples in :data:`ROW_COLUMNS` order or
    dicts); streamed, one accumulator per group."""
    idx = {n: i for i, n in enumerate(_ROW_NAMES)}
    gi = [idx[n] for n in _GROUP_FIELDS]
    accs: dict[tuple, _Acc] = {}
    for r in rows:
        t = tuple(r[n] for n in _ROW_NAMES) if isinstance(r, Mapping) else tuple(r)
        static = tuple(t[i] for i in gi)
        acc = accs.get(static)
        if acc is None:
            acc = accs[static] = _Acc(static, t[idx["label"]])
        acc.add(float(t[idx["value"]]))
    names = [n for n, _ in SUMMARY_COLUMNS]
    return [dict(zip(names, a.row(), strict=True)) for a in accs.values()]



@dataclass
class TrendTable:
    """Error against a swept geometry parameter, per estimator, with power-law fits.

    ``rows``: one per estimator and parameter value (means and 95 % intervals of the per-run
    RMS errors, deg); ``fits``: per estimator and quantity, the exponent ``k`` of
    ``error ~ x^k`` (least squares on log-log cell means) with its 95 % interval.
    """

    param: str
    x_name: str
    fit_x: str
    rows: list[dict[str, Any]]
    fits: list[dict[str, Any]]

    def format(self) -> str:
        """A plain-text table: mean of the per-run RMS errors +/- the 95 % half-interval (deg;
        radius in inches), then the fits."""
        lines = []
        w = max([26, *(len(marked_estimator(r)) for r in self.rows)])
        head = (f"{'estimator':{w}s} {self.x_name:>9s} {'M':>3s} {'pitch rmse (deg)':>22s} "
                f"{'roll rmse (deg)':>22s} {'n':>4s}")
        lines += [head, "-" * len(head)]
        for r in self.rows:
            def cell(q: str, r: Mapping[str, Any] = r) -> str:
                m, hi = r[f"{q}_mean"], r[f"{q}_ci95_high"]
                if not math.isfinite(m):
                    return f"{'nan':>22s}"
                half = f"{hi - m:.2g}" if math.isfinite(hi) else "?"
                return f"{m:.4g} +/- {half}".rjust(22)
            lines.append(f"{marked_estimator(r):{w}s} {r[self.x_name]:9.4g} "
                         f"{r['accelerometers']:3d} {cell('pitch_error')} {cell('roll_error')} "
                         f"{r['n']:4d}")
        if any(is_truth_fed(r) for r in self.rows):
            lines.append(TRUTH_FED_NOTE)
        fed = {r["estimator"] for r in self.rows if is_truth_fed(r)}
        lines += ["", f"power-law fits: error ~ {self.fit_x}^k, k with its 95 % interval"]
        for f in self.fits:
            k = f["exponent"]
            txt = (f"k = {k:+.3f} [{f['exponent_ci95_low']:+.3f}, {f['exponent_ci95_high']:+.3f}]"
                   f" ({f['points']} points)" if math.isfinite(k) else f["note"])
            name = f"{f['estimator']} {TRUTH_FED_MARK}" if f["estimator"] in fed else f["estimator"]
            lines.append(f"  {name:{w}s} {f['quantity']:12s} {txt}")
        return "\n".join(lines)


def _summary_rows(results: Any) -> list[dict[str, Any]]:
    if hasattr(results, "summary") and hasattr(results, "blocks_total"):  # a SweepResult
        if not results.summary:
            raise ValueError("the sweep is not complete: no summary yet (resume it)")
        return results.summary
    if isinstance(results, (str, Path)):
        p = Path(results)
        if p.is_dir():
            p = p / "summary.csv"
        t = read_table(p)
        if "mean" not in t:
            raise ValueError(f"{p} is not a sweep summary table")
        names = list(t)
        return [dict(zip(names, vals, strict=True)) for vals in zip(*t.values(), strict=True)]
    rows = list(results)
    if rows and "value" in rows[0] and "mean" not in rows[0]:
        return summarise(rows)
    return rows


def _trend_rows(mine: list[dict[str, Any]], est: str, param: str, x_name: str
                ) -> list[dict[str, Any]]:
    """One trend row per value of ``param`` of the estimator ``est`` (its summary rows
    ``mine``): the pitch and roll error statistics and the number of runs."""
    rows = []
    xs = sorted({float(r[param]) for r in mine})
    for x in xs:
        at = {r["quantity"]: r for r in mine if float(r[param]) == x}
        n_arc = int(next(iter(at.values()))["n_per_arc"])
        row = {"estimator": est, "truth_fed": is_truth_fed(next(iter(at.values()))),
               x_name: float(x / INCH) if param == "radius_m" else int(x),
               "accelerometers": 2 * n_arc + 3}
        for q in ("pitch_error", "roll_error"):
            s = at.get(q)
            for k in ("mean", "ci95_low", "ci95_high", "std"):
                row[f"{q}_{k}"] = float(s[k]) if s is not None else float("nan")
        row["n"] = int(min(int(s["n"]) for s in at.values()))
        rows.append(row)
    return rows


def _trend_fit(rows: list[dict[str, Any]], est: str, q: str, param: str, x_name: str,
               fit_range: tuple[float, float] | None) -> dict[str, Any]:
    """The power-law exponent of ``q`` against the accelerometer count (or the radius) of the
    estimator ``est``'s trend rows (see :func:`summarise_trend`), with its 95 % interval."""
    from scipy import stats

    pts = [(r["accelerometers"] if param == "n_per_arc" else r[x_name],
            r[f"{q}_mean"]) for r in rows if r["estimator"] == est
           and (fit_range is None or fit_range[0] <= r[x_name] <= fit_range[1])]
    good = [(x, y) for x, y in pts if math.isfinite(y) and y > 1e-9]
    fit = {"estimator": est, "quantity": q, "points": len(good),
           "exponent": float("nan"), "exponent_ci95_low": float("nan"),
           "exponent_ci95_high": float("nan"), "note": ""}
    if len(good) >= 3:
        lx = np.log([g[0] for g in good])
        ly = np.log([g[1] for g in good])
        lr = stats.linregress(lx, ly)
        half = float(stats.t.ppf(0.975, len(good) - 2)) * lr.stderr
        fit.update(exponent=float(lr.slope), exponent_ci95_low=float(lr.slope - half),
                   exponent_ci95_high=float(lr.slope + half))
    else:
        fit["note"] = ("no fit: errors at round-off (identity)" if len(pts) >= 3
                       else "no fit: fewer than 3 points")
    return fit


def summarise_trend(results: Any, param: str = "n_per_arc", *, statistic: str = "rmse",
                    estimators: Sequence[str] | None = None,
                    fit_range: tuple[float, float] | None = None) -> TrendTable:
    """Pitch and roll RMS error (per-run ``statistic``, deg) against ``param``
    (``"n_per_arc"`` or ``"radius_m"``; shown in inches as ``radius_in``), per estimator.

    ``results``: a :class:`SweepResult`, a store folder or summary CSV, or tidy/summary rows.
    The power-law exponent ``k`` of ``error ~ x^k`` is fitted (least squares in log-log) to
    the cell means that are finite and above 1e-9 deg (the thesis's signal-differencing array
    sits at round-off and gets no fit), ``x`` being the number of accelerometers
    ``M = 2 n_per_arc + 3`` or the radius; ``fit_range=(lo, hi)`` keeps the cells with
    ``lo <= n_per_arc`` (or radius in inches) ``<= hi``.
    """

    if param not in ("n_per_arc", "radius_m"):
        raise ValueError(f"argument 'param' must be 'n_per_arc' or 'radius_m'; got {param!r}")
    summ = [r for r in _summary_rows(results) if r["statistic"] == statistic
            and r["quantity"] in ("pitch_error", "roll_error")]
    if not summ:
        raise ValueError(f"no pitch/roll '{statistic}' rows in the results")
    x_name = "radius_in" if param == "radius_m" else "n_per_arc"
    order = list(dict.fromkeys(r["estimator"] for r in summ))
    if estimators is not None:
        order = [e for e in order if e in estimators]
    rows, fits = [], []
    for est in order:
        rows.extend(_trend_rows([r for r in summ if r["estimator"] == est], est, param, x_name))
        for q in ("pitch_error", "roll_error"):
            fits.append(_trend_fit(rows, est, q, param, x_name, fit_range))
    fit_x = "M" if param == "n_per_arc" else "radius"
    return TrendTable(param, x_name, fit_x, rows, fits)


def summarise_arc_count(results: Any, **kw: Any) -> TrendTable:
    """The arc-count table: attitude error against accelerometers per arc (and the total
    M = 2 n + 3), per estimator, with the fitted exponent of ``error ~ M^k``.

    The fits leave out ``n_per_arc = 3`` by default (``fit_range=(5, inf)``; pass
    ``fit_range=None`` for every cell): with 3 sensors per arc the thesis's signal-
    differencing algorithm has no solution (NaN attitude), so its pipeline falls back to the
    gyro alone there, another regime; the rows still show that cell.  Averaging M equal
    sensors gives k = -1/2 on the specific force; a Kalman filter blending that measurement
    with a gyro gives about -1/4 on the attitude (steady state ~ (q r)^(1/4)).
    """
    kw.setdefault("fit_range", (5, math.inf))
    return summarise_trend(results, "n_per_arc", **kw)


def summarise_arc_radius(results: Any, **kw: Any) -> TrendTable:
    """The arc-radius table: attitude error against arc radius (in), per estimator."""
    return summarise_trend(results, "radius_m", **kw)


