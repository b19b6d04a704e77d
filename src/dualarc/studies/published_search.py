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

A sensitivity table (4.10-4.13, 4.16-4.19, 4.22-4.25: study ``sensitivity:bias=B:slope=S``
of the reference file) runs the thesis's sensors at each bias and slope, 30 cases, on the
smaller grid ``ekf_sensitivity``.  Each case is flown and sensed once per flight
(:func:`~.feasibility.flight_hypotheses`): the configurations that share it run one after
the other.

``dualarc study as-published-search`` runs it and writes the ranking; with ``--save`` it
rewrites the shipped file ``dualarc/data/as_published.json`` that ``dualarc study
--as-published`` reads (:mod:`dualarc.studies.as_published`), so that command need not search.
Why a table misses the target, from every configuration tried: per row the smallest and
largest value (the *envelope*: a thesis value outside it is produced by no tested
configuration), how many configurations bring the row within 1.5 and which comes closest;
the rows no configuration reaches and the most rows one configuration reaches at once
(:func:`coverage`); and the turbulent / calm ratios no configuration gives
(:func:`turbulence_ratios`).
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from ..units import DEG, HOUR
from .feasibility import CaseConfig, StudyConfig, flight_hypotheses, run_case
from .hypotheses import DEFAULT, ThesisHypotheses, describe
from .reference import PublishedValue, published

__all__ = ["GRIDS", "SearchResult", "TableMatch", "coverage", "distance", "evaluate", "grid",
           "grid_name", "search_table", "searchable_tables", "study_case", "turbulence_ratios",
           "why_text"]

#: the sensor preset of each study of the reference file
STUDY_SENSORS = {"nominal": "thesis", "alt_noise_part1": "table-4.26",
                 "study_a": "adxrs450-adxl326-a", "study_b": "adxrs450-adxl326-b",
                 "study_c": "adxrs450-adxl326-c"}
SCENARIO = {"I": "phase1", "II": "phase2", "III": "phase3"}
#: the study of a sensitivity cell (Tables 4.10-4.13, 4.16-4.19, 4.22-4.25): the thesis's
#: sensors with the gyro bias B deg/s and bias slope S deg/s/hr
SENSITIVITY = re.compile(r"sensitivity:bias=([0-9.]+):slope=([0-9.]+)")
TARGET = 1.5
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
    # the sensitivity tables repeat the nominal EKF cases at 15 biases and slopes (30 cases
    # per phase, 90 in all): the EKF grid without ``density`` (64 configurations), which,
    # flipped in the closest configuration of each nominal EKF table (4.8-4.21, 10 runs),
    # changed the distance by 0.12 at most
    "ekf_sensitivity": {"reference_delay": (0, 1), "ekf_model": ("table-2.5", "euler-axes"),
                        "ekf_noise": ("table-4.7", "matched"),
                        "ekf_bias_initial_deg_s": (0.0, 0.1), "ekf_r_scale": (1.0, 10.0),
                        "gyro_noise_as_psd": (False, True)},
    "dead_reckoning": {"_ekf": _EKF_VARIANTS, "dr_attitude": ("ekf", "truth"),
                       "dr_bias": ("ekf", "none", "truth"), "dr_inputs": ("sensors", "truth"),
                       "dr_velocity0": ("truth", "airspeed"),
                       "dr_truth": ("inertial", "air-relative"),
                       "dr_integrator": ("heun", "euler")},
}


def grid(name: str, *, quick: bool = False) -> list[ThesisHypotheses]:
    """The corrected default, then every other configuration of the grid ``name`` (a key of
    :data:`GRIDS`; ``quick``: the first two values of each field)."""
    fields_ = GRIDS[name]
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


def study_case(study: str, base: StudyConfig) -> tuple[str, float, float] | None:
    """``(sensor preset, gyro bias deg/s, bias slope deg/s/hr)`` of a study of the reference
    file (a nominal study takes ``base``'s bias and slope), or ``None`` if it cannot run."""
    if study in STUDY_SENSORS:
        return STUDY_SENSORS[study], base.gyro_bias_deg_s, base.bias_slope_deg_s_hr
    m = SENSITIVITY.fullmatch(study)
    if m is not None:
        return "thesis", float(m[1]), float(m[2])
    return None


def _runnable(r: PublishedValue) -> bool:
    return ((r.study in STUDY_SENSORS or SENSITIVITY.fullmatch(r.study) is not None)
            and r.estimator in GRIDS)


def searchable_tables() -> list[str]:
    """Table ids of the reference file whose study this package can run, in file order."""
    seen: list[str] = []
    for r in published():
        if _runnable(r) and r.table not in seen:
            seen.append(r.table)
    return seen


def grid_name(table: str) -> str:
    """The grid a table is searched on: its estimator's, or ``ekf_sensitivity`` for a table
    with sensitivity cells."""
    rows = table_values(table)
    if any(SENSITIVITY.fullmatch(r.study) for r in rows):
        return "ekf_sensitivity"
    return rows[0].estimator


def table_values(table: str) -> list[PublishedValue]:
    """The published rows of one table."""
    rows = [r for r in published() if r.table == table and _runnable(r)]
    if not rows:
        raise ValueError(f"no published table {table!r}; tables: {searchable_tables()}")
    return rows


def table_cases(table: str, hyp: ThesisHypotheses, base: StudyConfig) -> list[CaseConfig]:
    """The cases (one per study, phase and turbulence) that produce a table's rows."""
    cases = []
    for study, phase, turb, est in table_values_keys(table):
        sensors, bias, slope = study_case(study, base)  # type: ignore[misc]
        cases.append(CaseConfig(scenario=SCENARIO[phase], turbulence=turb, runs=base.runs,
                                seed=base.seed, seed_stream=base.seed_stream,
                                sensors=sensors, gyro_bias=bias * DEG,
                                bias_slope=slope * DEG / HOUR, duration=base.duration,
                                study=study, estimators=(est,), cf_tau=base.cf_tau,
                                hypotheses=hyp))
    return cases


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
        return self.max_ratio <= TARGET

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
    #: :func:`coverage` of every configuration tried
    coverage: dict[str, Any] = field(default_factory=dict)
    #: :func:`turbulence_ratios` of every configuration tried
    turbulence: list[dict[str, Any]] = field(default_factory=list)

    @property
    def best(self) -> TableMatch:
        return self.ranking[0]

    @property
    def default(self) -> TableMatch:
        return next(m for m in self.ranking if m.hypotheses.is_default)


def _prefill(table: str, configs: list[ThesisHypotheses], base: StudyConfig, cache: Cache,
             progress: Callable[[str], None] | None) -> None:
    """Run the table's cases under every configuration into ``cache``, case by case: the
    configurations that share a flight (:func:`~.feasibility.flight_hypotheses`) run one
    after the other, so each case is flown and sensed once per flight, however many cases the
    table has (a sensitivity table has 30)."""
    groups: dict[ThesisHypotheses, list[ThesisHypotheses]] = {}
    for h in configs:
        groups.setdefault(flight_hypotheses(h), []).append(h)
    n = len(table_values_keys(table))
    for flight, hyps in groups.items():
        per_config = [table_cases(table, h, base) for h in hyps]
        for i in range(n):
            todo = [cases[i] for cases in per_config if cases[i] not in cache]
            if not todo:
                continue
            if progress is not None:
                c = todo[0]
                progress(f"table {table}: case {i + 1}/{n} ({c.study}, {c.scenario}, "
                         f"{'turbulence' if c.turbulence else 'calm'}), {len(todo)} "
                         f"configuration(s) [{describe(flight)}]")
            for case in todo:
                cache[case] = run_case(case).rows


def table_values_keys(table: str) -> list[tuple[str, str, bool, str]]:
    """The distinct (study, phase, turbulence, estimator) of a table's rows: one case each."""
    keys: list[tuple[str, str, bool, str]] = []
    for r in table_values(table):
        k = (r.study, r.phase, r.turbulence, r.estimator)
        if k not in keys:
            keys.append(k)
    return keys


def _factor(thesis: float, ours: float) -> float:
    """``max(ours/thesis, thesis/ours)``, or ``inf`` where either is not positive."""
    if not (thesis > 0 and math.isfinite(ours) and ours > 0):
        return math.inf
    return math.exp(abs(math.log(ours / thesis)))


def _envelope(matches: list[TableMatch]) -> list[dict[str, Any]]:
    """Per row: the smallest and largest value over every tried configuration, whether the
    thesis's value lies inside, how many configurations bring the row within the factor 1.5,
    and the configuration that comes closest with its value and factor."""
    out = []
    for i, row in enumerate(matches[0].rows):
        vals = [m.rows[i]["ours"] for m in matches if math.isfinite(m.rows[i]["ours"])]
        lo, hi = (min(vals), max(vals)) if vals else (math.nan, math.nan)
        factors = [_factor(row["thesis"], m.rows[i]["ours"]) for m in matches]
        k = min(range(len(matches)), key=factors.__getitem__)
        out.append({**{c: row[c] for c in ("table", "study", "phase", "turbulence",
                                          "estimator", "quantity", "statistic", "unit",
                                          "thesis")},
                    "tried_min": lo, "tried_max": hi, "configurations": len(vals),
                    "thesis_inside": bool(vals) and lo <= row["thesis"] <= hi,
                    "within_1_5": sum(f <= TARGET for f in factors),
                    "closest": matches[k].rows[i]["ours"], "closest_factor": factors[k],
                    "closest_configuration": matches[k].configuration})
    return out


def coverage(matches: list[TableMatch]) -> dict[str, Any]:
    """Why a table misses the factor 1.5, from every configuration tried on it.

    ``unreachable``: the rows that no configuration brings within 1.5; ``joint``: the most
    rows one configuration brings within 1.5 at once, and ``joint_configuration`` that one;
    ``rows``: the rows compared.  A table with no unreachable row but ``joint < rows`` has
    rows that ask for different configurations."""
    n = len(matches[0].rows)
    within = [[_factor(r["thesis"], r["ours"]) <= TARGET for r in m.rows] for m in matches]
    compared = [i for i in range(n) if matches[0].rows[i]["thesis"] > 0]
    unreachable = [i for i in compared if not any(w[i] for w in within)]
    counts = [sum(w[i] for i in compared) for w in within]
    best = max(range(len(matches)), key=lambda k: (counts[k], -matches[k].distance))
    return {"rows": len(compared), "unreachable": len(unreachable),
            "unreachable_rows": [_row_name(matches[0].rows[i]) for i in unreachable],
            "joint": counts[best], "joint_configuration": matches[best].configuration,
            "configurations": len(matches)}


def turbulence_ratios(matches: list[TableMatch]) -> list[dict[str, Any]]:
    """Per row of a table that has it both in calm air and in turbulence: the ratio
    turbulent / calm of the thesis's values, the smallest and largest such ratio any tried
    configuration gives, and whether some configuration comes within the factor 1.5 of the
    thesis's ratio (``reached``).  A ratio not reached is a pattern (turbulence making an
    error five times smaller, say) that no configuration produces, whatever its level."""
    first = matches[0].rows
    calm = {(r["study"], r["phase"], r["quantity"], r["statistic"]): i
            for i, r in enumerate(first) if not r["turbulence"]}
    out = []
    for j, r in enumerate(first):
        i = calm.get((r["study"], r["phase"], r["quantity"], r["statistic"]))
        if not r["turbulence"] or i is None or not first[i]["thesis"] > 0:
            continue
        ours = [m.rows[j]["ours"] / m.rows[i]["ours"] for m in matches
                if m.rows[i]["ours"] > 0 and math.isfinite(m.rows[j]["ours"])]
        thesis = r["thesis"] / first[i]["thesis"]
        lo, hi = (min(ours), max(ours)) if ours else (math.nan, math.nan)
        out.append({"study": r["study"], "phase": r["phase"], "quantity": r["quantity"],
                    "statistic": r["statistic"], "thesis_ratio": thesis, "tried_min": lo,
                    "tried_max": hi,
                    "reached": bool(ours) and lo / TARGET <= thesis <= hi * TARGET})
    return out


def _row_name(r: dict[str, Any]) -> str:
    study = "" if r["study"] in STUDY_SENSORS else r["study"].removeprefix("sensitivity:") + " "
    return (f"{study}Phase {r['phase']} {'turbulence' if r['turbulence'] else 'calm'} "
            f"{r['quantity']} {r['statistic']}")


def why_text(cov: dict[str, Any]) -> str:
    """One line from :func:`coverage`: what keeps the table from the factor 1.5."""
    if cov["joint"] == cov["rows"]:
        return f"every row within 1.5 under {cov['joint_configuration']}"
    parts = []
    if cov["unreachable"]:
        parts.append(f"{cov['unreachable']} of {cov['rows']} rows within 1.5 under none of "
                     f"the {cov['configurations']} configurations tried")
    parts.append(f"at most {cov['joint']} of {cov['rows']} rows within 1.5 at once "
                 f"({cov['joint_configuration']})")
    return "; ".join(parts)


def search_table(table: str, base: StudyConfig, *, quick: bool = False,
                 cache: Cache | None = None,
                 progress: Callable[[str], None] | None = None) -> SearchResult:
    """Try every configuration of the table's grid (``quick``: the default and three others,
    a smoke test); rank as the module says."""
    cache = {} if cache is None else cache
    configs = grid(grid_name(table), quick=quick)[: 4 if quick else None]
    _prefill(table, configs, base, cache, progress)
    matches = [evaluate(table, hyp, base, cache) for hyp in configs]
    ranking = sorted(matches, key=lambda m: (not m.within, m.distance, m.max_ratio))
    return SearchResult(table, ranking, _envelope(matches), coverage(matches),
                        turbulence_ratios(matches))
