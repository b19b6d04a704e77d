"""Which way of running the study comes closest to each published table: a search.

For every table of the shipped reference (``dualarc/data/thesis_results.csv``) the search runs
the table's cases (phase, turbulence, sensor set) with every configuration of a grid of
:class:`~dualarc.studies.hypotheses.ThesisHypotheses` that concerns the table's estimator (the
other fields at their corrected defaults), and ranks the configurations by the distance

    d = mean over the table's rows of |ln(ours / thesis)|

(rows where the thesis prints a positive value and ours is finite and positive; ``exp(d)`` is
the geometric-mean factor between ours and the thesis) and the largest factor
``max_ratio = max over rows of max(ours/thesis, thesis/ours)``.  The target is
``max_ratio <= 1.5`` (every row within a factor 1.5): the configurations that meet it rank
first, each group by ``d``, then by ``max_ratio``.

``dualarc study as-published-search`` runs it and writes the ranking; with ``--save`` it
rewrites the shipped file ``dualarc/data/as_published.json`` that ``dualarc study
--as-published`` reads (:mod:`dualarc.studies.as_published`), so that command need not search.
The search also records, per row, the smallest and largest value any tried configuration gave
(the *envelope*): where the thesis's value lies outside it, no tested configuration produces
it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from ..units import DEG, HOUR
from .feasibility import CaseConfig, StudyConfig, run_case
from .hypotheses import DEFAULT, ThesisHypotheses, describe
from .reference import PublishedValue, published

__all__ = ["GRIDS", "SearchResult", "TableMatch", "distance", "evaluate", "grid",
           "search_table", "searchable_tables"]

#: the sensor preset of each study of the reference file
STUDY_SENSORS = {"nominal": "thesis", "alt_noise_part1": "table-4.26",
                 "study_a": "adxrs450-adxl326-a", "study_b": "adxrs450-adxl326-b",
                 "study_c": "adxrs450-adxl326-c"}
SCENARIO = {"I": "phase1", "II": "phase2", "III": "phase3"}
#: the best-matching EKF configurations of Tables 4.8-4.21 (from a search), tried by dead
#: reckoning, which integrates the EKF's attitude and bias
_EKF_VARIANTS = (
    {},
    {"reference_delay": 1, "ekf_bias_initial_deg_s": 0.1},
    {"reference_delay": 1, "ekf_bias_initial_deg_s": 0.1, "ekf_model": "euler-axes"},
)

#: Per estimator, the hypothesis fields swept and their values (every combination is tried;
#: ``_ekf`` entries are whole EKF configurations).
GRIDS: dict[str, dict[str, tuple[Any, ...]]] = {
    "array_rate_based": {"reference_delay": (0, 1), "rate_gyro_printed": (False, True),
                         "accel_noise_as_psd": (False, True), "gyro_noise_as_psd": (False, True),
                         "density": ("isa", "thesis"), "sample_rate_hz": (100.0, 50.0)},
    "array_signal_differencing": {"reference_delay": (0, 1), "density": ("isa", "thesis")},
    "ekf": {"reference_delay": (0, 1), "ekf_model": ("table-2.5", "euler-axes"),
            "ekf_noise": ("table-4.7", "matched"), "ekf_bias_initial_deg_s": (0.0, 0.1),
            "ekf_r_scale": (1.0, 10.0), "gyro_noise_as_psd": (False, True),
            "density": ("isa", "thesis")},
    "complementary_filter": {"reference_delay": (0, 1), "cf_trigger": ("g", "ft/s^2", "off"),
                             "cf_tau": (None, 0.02, 0.05, 0.1, 0.3, 3.0, 10.0),
                             "accel_noise_as_psd": (False, True),
                             "density": ("isa", "thesis")},
    "dead_reckoning": {"_ekf": _EKF_VARIANTS, "dr_attitude": ("ekf", "truth"),
                       "dr_bias": ("ekf", "none", "truth"), "dr_inputs": ("sensors", "truth"),
                       "dr_velocity0": ("truth", "airspeed"),
                       "dr_truth": ("inertial", "air-relative"),
                       "dr_integrator": ("heun", "euler")},
}


def grid(estimator: str, *, quick: bool = False) -> list[ThesisHypotheses]:
    """The corrected default, then every other configuration of the estimator's grid
    (``quick``: the first two values of each field)."""
    fields_ = GRIDS[estimator]
    names = list(fields_)
    values = [v[:2] if quick else v for v in fields_.values()]
    out: list[ThesisHypotheses] = [DEFAULT]  # always tried: the corrected study
    for combo in itertools.product(*values):
        kw: dict[str, Any] = {}
        for name, value in zip(names, combo, strict=True):
            if name == "_ekf":
                kw.update(value)
            else:
                kw[name] = value
        h = replace(DEFAULT, **kw)
        if h not in out:
            out.append(h)
    return out


def searchable_tables() -> list[str]:
    """Table ids of the reference file whose study this package can run, in file order."""
    seen: list[str] = []
    for r in published():
        if r.study in STUDY_SENSORS and r.estimator in GRIDS and r.table not in seen:
            seen.append(r.table)
    return seen


def table_values(table: str) -> list[PublishedValue]:
    """The published rows of one table."""
    rows = [r for r in published() if r.table == table and r.study in STUDY_SENSORS]
    if not rows:
        raise ValueError(f"no published table {table!r}; tables: {searchable_tables()}")
    return rows


def table_cases(table: str, hyp: ThesisHypotheses, base: StudyConfig) -> list[CaseConfig]:
    """The cases (one per study, phase and turbulence) that produce a table's rows."""
    keys: list[tuple[str, str, bool, str]] = []
    for r in table_values(table):
        k = (r.study, r.phase, r.turbulence, r.estimator)
        if k not in keys:
            keys.append(k)
    return [CaseConfig(scenario=SCENARIO[phase], turbulence=turb, runs=base.runs,
                       seed=base.seed, sensors=STUDY_SENSORS[study],
                       gyro_bias=base.gyro_bias_deg_s * DEG,
                       bias_slope=base.bias_slope_deg_s_hr * DEG / HOUR,
                       duration=base.duration, study=study, estimators=(est,), cf_tau=base.cf_tau,
                       hypotheses=hyp)
            for study, phase, turb, est in keys]


def distance(pairs: Iterable[tuple[float, float]]) -> tuple[float, float, int]:
    """``(mean |ln(ours/thesis)|, max factor, rows used)`` over (thesis, ours) pairs; pairs
    without a positive thesis value or a finite positive ``ours`` are left out."""
    logs = [abs(math.log(o / t)) for t, o in pairs
            if t > 0 and math.isfinite(o) and o > 0]
    if not logs:
        return math.inf, math.inf, 0
    return sum(logs) / len(logs), math.exp(max(logs)), len(logs)


@dataclass
class TableMatch:
    """One configuration's rows of one table: ``rows`` (dicts with the published keys,
    ``thesis``, ``ours``, ``ratio``), the distance, the largest factor."""

    table: str
    hypotheses: ThesisHypotheses
    rows: list[dict[str, Any]]
    distance: float
    max_ratio: float
    used: int

    @property
    def within(self) -> bool:
        """Every row within a factor 1.5 of the thesis."""
        return self.max_ratio <= 1.5

    @property
    def configuration(self) -> str:
        return describe(self.hypotheses)


Cache = dict[CaseConfig, list[dict[str, Any]]]


def evaluate(table: str, hyp: ThesisHypotheses, base: StudyConfig,
             cache: Cache | None = None) -> TableMatch:
    """Run (or take from ``cache``) the table's cases under ``hyp``; compare with the thesis."""
    cache = {} if cache is None else cache
    index: dict[tuple, dict[str, Any]] = {}
    for case in table_cases(table, hyp, base):
        if case not in cache:
            cache[case] = run_case(case).rows
        for r in cache[case]:
            index[(r["study"], r["phase"], bool(r["turbulence"]), r["estimator"],
                   r["quantity"], r["statistic"])] = r
    rows = []
    for pv in table_values(table):
        ours = index.get((pv.study, pv.phase, pv.turbulence, pv.estimator, pv.quantity,
                          pv.statistic))
        value = math.nan if ours is None else float(ours["value"])
        rows.append({"table": table, "study": pv.study, "phase": pv.phase,
                     "turbulence": pv.turbulence, "estimator": pv.estimator,
                     "quantity": pv.quantity, "statistic": pv.statistic, "unit": pv.unit,
                     "thesis": pv.value, "ours": value,
                     "ratio": value / pv.value if pv.value > 0 else math.nan,
                     "spread": math.nan if ours is None else float(ours["spread_std"]),
                     "runs": 0 if ours is None else int(ours["runs"]),
                     "label": "" if ours is None else ours["label"],
                     "truth_fed": True if ours is None else bool(ours["truth_fed"]),
                     "configuration": describe(hyp), "note": pv.note})
    d, m, n = distance((r["thesis"], r["ours"]) for r in rows)
    return TableMatch(table, hyp, rows, d, m, n)


@dataclass
class SearchResult:
    """The ranking of one table's configurations (best first) and the row envelope."""

    table: str
    ranking: list[TableMatch]
    envelope: list[dict[str, Any]] = field(default_factory=list)

    @property
    def best(self) -> TableMatch:
        return self.ranking[0]

    @property
    def default(self) -> TableMatch:
        return next(m for m in self.ranking if m.hypotheses.is_default)


def _envelope(matches: list[TableMatch]) -> list[dict[str, Any]]:
    """Per row: the smallest and largest value over every tried configuration, and whether
    the thesis's value lies inside."""
    out = []
    for i, row in enumerate(matches[0].rows):
        vals = [m.rows[i]["ours"] for m in matches if math.isfinite(m.rows[i]["ours"])]
        lo, hi = (min(vals), max(vals)) if vals else (math.nan, math.nan)
        out.append({**{k: row[k] for k in ("table", "study", "phase", "turbulence",
                                          "estimator", "quantity", "statistic", "unit",
                                          "thesis")},
                    "tried_min": lo, "tried_max": hi, "configurations": len(vals),
                    "thesis_inside": bool(vals) and lo <= row["thesis"] <= hi})
    return out


def search_table(table: str, base: StudyConfig, *, quick: bool = False,
                 cache: Cache | None = None,
                 progress: Callable[[str], None] | None = None) -> SearchResult:
    """Try every configuration of the table's grid (``quick``: the default and three others,
    a smoke test); rank as the module says."""
    estimator = table_values(table)[0].estimator
    cache = {} if cache is None else cache
    configs = grid(estimator, quick=quick)[: 4 if quick else None]
    matches = []
    for i, hyp in enumerate(configs):
        if progress is not None:
            progress(f"table {table}: configuration {i + 1}/{len(configs)}: {describe(hyp)}")
        matches.append(evaluate(table, hyp, base, cache))
    ranking = sorted(matches, key=lambda m: (not m.within, m.distance, m.max_ratio))
    return SearchResult(table, ranking, _envelope(matches))
