"""The study commands: nominal feasibility study, sensitivity, sensor and extension studies.

Each returns a :class:`StudyRun`, which :func:`dualarc.report.render.write_report` turns into a
report folder.  Configuration can be overridden from a TOML file (:func:`load_config`).
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..units import DEG, HOUR
from ..validation import describe, load_toml
from .feasibility import CaseResult, StudyConfig, run_cases
from .tables import TableData, build_tables, comparison_table

__all__ = [
    "IDENTITY_STATEMENT",
    "StudyRun",
    "load_config",
    "run_extended",
    "run_nominal",
    "run_sensitivity",
    "run_sensor_studies",
]

IDENTITY_STATEMENT = (
    "The thesis's array attitude (imposed loading by signal differencing, Eqs 4.23-4.40) "
    "returns the reference attitude it is given: once its misprints are corrected, every "
    "sensor reading cancels from the pitch and roll it outputs, noise included. "
    "tests/test_thesis_array.py proves this with a property test over arbitrary readings "
    "(hypothesis). Fed the true attitude, as the thesis ran it, it reproduces Tables 4.3/4.4 "
    "(errors at round-off); fed its own previous output it freezes at its initial value. "
    "The thesis's EKF results (Tables 4.8-4.36) were therefore obtained with the true attitude "
    "fed in as the measurement: they measure the filter's response to a perfect attitude "
    "sensor, not what the array can deliver. Every number computed that way is labelled "
    "TRUTH-FED in this report. What the sensors can honestly deliver is shown by the closed-"
    "loop variants and the MEKF modes: without a model of the vehicle's acceleration (air data "
    "or GNSS velocity) gravity cannot be separated from manoeuvre accelerations."
)


@dataclass
class StudyRun:
    """Everything a report needs: configuration, metric rows, tables, figure data, timings."""

    name: str
    title: str
    config: dict[str, Any]
    rows: list[dict[str, Any]]
    tables: list[TableData]
    cases: list[CaseResult]
    timings: dict[str, float]
    environment: dict[str, str]
    notes: list[str] = field(default_factory=list)
    statement: str = IDENTITY_STATEMENT
    quick: bool = False
    #: the numbers of the report's section "the array as a rate sensor"
    #: (:func:`dualarc.studies.array_section.section_numbers`), or None
    array_rates: dict[str, Any] | None = None

    @property
    def plant(self) -> str:
        """The truth plant of the run: ``builtin`` (the thesis aircraft) or ``jsbsim``."""
        return str((self.config or {}).get("plant", "builtin")) if isinstance(
            self.config, dict) else "builtin"


def _environment() -> dict[str, str]:
    import scipy

    from .._jit import HAVE_NUMBA

    env = {
        "dualarc": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": "yes" if HAVE_NUMBA else "no (pure-Python kernels)",
        "machine": f"{platform.machine()} {platform.system()}",
    }
    return env


#: TOML types of the non-numeric :class:`StudyConfig` fields (the numeric ones are checked by
#: :func:`~dualarc.validation.check_config`): ``field: (element type, what, example)``; a
#: tuple field is a TOML array of that element type, the others a single value.
_TOML_LISTS = {"scenarios": (str, "an array of strings", '["phase1", "phase2"]'),
               "turbulence": (bool, "an array of booleans (true/false)", "[false, true]"),
               "peers": (str, "an array of strings", '["madgwick"]')}
_TOML_STRINGS = {"sensors": '"thesis"', "plant": '"builtin"', "seed_stream": '"confirmation"'}


def _check_toml_types(data: dict[str, Any], source: str) -> None:
    """Type errors for the list and string fields of a study config, naming ``source``, the
    key, the expected type and the value (``scenarios = "phase1"`` is not split into
    characters, ``turbulence = [1, 2]`` is not read as booleans)."""
    for key, (kind, what, example) in _TOML_LISTS.items():
        if key not in data:
            continue
        value = data[key]
        bad = None
        if not isinstance(value, (list, tuple)):
            bad = describe(value)
        else:
            wrong = [v for v in value if not isinstance(v, kind)]
            if wrong:
                bad = f"{value!r} (element {wrong[0]!r} is {type(wrong[0]).__name__})"
        if bad is not None:
            raise ValueError(f"{source}: field '{key}' must be {what}, e.g. {key} = {example}; "
                             f"got {bad}")
    for key, example in _TOML_STRINGS.items():
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"{source}: field '{key}' must be a string, e.g. {key} = "
                             f"{example}; got {describe(data[key])}")


def load_config(path: str | Path | None, base: StudyConfig | None = None) -> StudyConfig:
    """Override :class:`StudyConfig` fields from a TOML file (``[study]`` table or top level).

    Unknown keys raise ``ValueError`` naming the key and the accepted ones.
    """
    cfg = base or StudyConfig()
    if path is None:
        return cfg
    path = Path(path)
    data = dict(load_toml(path, table="study"))  # names the file: missing, not UTF-8, not TOML
    names = {f.name for f in fields(StudyConfig)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(
            f"config file {path}: unknown key(s) {unknown}; accepted: {sorted(names)}"
        )
    _check_toml_types(data, f"config file {path}")
    for key in ("scenarios", "turbulence", "peers"):
        if key in data:
            data[key] = tuple(data[key])
    if "hypotheses" in data:  # a [study.hypotheses] table: ThesisHypotheses fields
        from .hypotheses import ThesisHypotheses

        try:
            data["hypotheses"] = ThesisHypotheses.from_dict(dict(data["hypotheses"]))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"config file {path}: [study.hypotheses]: {exc}") from None
    return replace(cfg, **data)


PLANT_TITLES = {"builtin": "", "jsbsim": " on JSBSim's f16 (not the thesis's aircraft)"}


def _finish(name, title, cfg, cases, t0, extra_tables=(), notes=(), quick=False):
    rows = [r for c in cases for r in c.rows]
    tables = build_tables(rows) + list(extra_tables)
    timings = {"total_s": time.perf_counter() - t0}
    for c in cases:
        key = f"{c.config.study}/{c.config.scenario}/{'turb' if c.config.turbulence else 'calm'}"
        timings[key] = timings.get(key, 0.0) + c.wall_s
    all_notes = list(notes)
    for n in (n for c in cases for n in c.notes):
        if n not in all_notes:
            all_notes.append(n)
    plant = getattr(cfg, "plant", "builtin")
    if PLANT_TITLES.get(plant):
        title = title.replace(", regenerated", "") + PLANT_TITLES[plant]
    config = cfg.to_dict() if hasattr(cfg, "to_dict") else (
        asdict(cfg) if hasattr(cfg, "__dataclass_fields__") else cfg)
    return StudyRun(name, title, config,
                    rows, tables, cases, timings, _environment(), all_notes, quick=quick)


def run_nominal(cfg: StudyConfig | None = None, *, quick: bool = False,
                progress: Callable[[str], None] | None = None, executor=None) -> StudyRun:
    """Phases I-III with and without turbulence, thesis sensors and bias, every estimator;
    plus the alternative-sensor case of Tables 4.26-4.29 (thesis pipeline only)."""
    cfg = cfg or StudyConfig()
    if quick:
        cfg = replace(cfg, runs=min(cfg.runs, 2))
    t0 = time.perf_counter()
    cases = cfg.cases("nominal")
    alt = cfg.cases("alt_noise_part1", sensors="table-4.26",
                    estimators=("ekf", "mekf_gnss", "mekf_reference"), peers=())
    results = run_cases(cases + alt, progress=progress, executor=executor)
    nominal_rows = [r for c in results for r in c.rows]
    extra = [comparison_table(nominal_rows)]
    notes = [f"{cfg.runs} Monte Carlo run(s) per case; values are means over runs, "
             + ("spreads their standard deviation." if cfg.runs > 1 else
                "with one run there is no spread.")]
    if quick:
        notes.append(f"QUICK run (smoke test): {cfg.runs} run(s) per case; not for "
                     "conclusions.")
    if not cfg.hypotheses.is_default:
        from .hypotheses import describe

        notes.append("Thesis hypotheses switched on (this is not the corrected study): "
                     f"{describe(cfg.hypotheses)}.")
    run = _finish("study", "Feasibility study (thesis Chapter 4), regenerated", cfg, results,
                  t0, extra, notes, quick)
    if getattr(cfg, "plant", "builtin") == "builtin":
        from .array_section import section_numbers

        t1 = time.perf_counter()
        # the built-in plant's Phase III: the array used as a rate sensor against the gyro
        run.array_rates = section_numbers(runs=cfg.runs, seed=cfg.seed,
                                          fdi_runs=6 if quick else 10)
        run.timings["array_rate_section_s"] = time.perf_counter() - t1
        run.timings["total_s"] = time.perf_counter() - t0
    return run


def run_sensitivity(cfg: StudyConfig | None = None, *, quick: bool = False,
                    biases_deg_s=(0.2, 1.0, 3.0, 5.0, 10.0), slopes_deg_s_hr=(0.0, 0.5, 1.0),
                    progress: Callable[[str], None] | None = None, executor=None) -> StudyRun:
    """Tables 4.10-4.13, 4.16-4.19, 4.22-4.25: bias magnitude by bias slope (thesis pipeline,
    plus the GNSS-aided MEKF for comparison)."""
    cfg = cfg or StudyConfig()
    if quick:
        cfg = replace(cfg, runs=1, scenarios=cfg.scenarios[:1])
        biases_deg_s, slopes_deg_s_hr = biases_deg_s[:2], slopes_deg_s_hr[:2]
    t0 = time.perf_counter()
    cases = []
    for b in biases_deg_s:
        for s in slopes_deg_s_hr:
            cases += cfg.cases("sensitivity", gyro_bias=b * DEG, bias_slope=s * DEG / HOUR,
                               estimators=("ekf", "mekf_gnss"), peers=())
    results = run_cases(cases, progress=progress, executor=executor)
    rows = [r for c in results for r in c.rows]
    table = TableData("sensitivity", "Sensitivity to gyro bias magnitude and slope", [
        {**{k: r[k] for k in ("phase", "estimator", "quantity", "statistic", "unit", "label",
                              "runs", "truth_fed")},
         "table": "4.10-4.25", "turbulence": "yes" if r["turbulence"] else "no",
         "thesis": _sensitivity_published(r), "ours": r["value"], "spread": r["spread_std"],
         "run_min": r["run_min"], "run_max": r["run_max"],
         "bias_deg_s": r["gyro_bias_deg_s"], "slope_deg_s_hr": r["bias_slope_deg_s_hr"]}
        for r in rows if r["statistic"] in ("max_abs", "mean_abs")])
    table.notes.append("Published values: Tables 4.10-4.13, 4.16-4.19, 4.22-4.25 as "
                       "transcribed into the shipped reference file (study "
                       "'sensitivity:bias=B:slope=S'); the thesis's EKF only.")
    return _finish("sensitivity", "Sensitivity to gyro bias magnitude and slope", cfg, results,
                   t0, [table], _quick_notes(quick, cfg), quick)


def _sensitivity_published(row: dict[str, Any]) -> float:
    """The thesis's value of a sensitivity row (its bias and slope cell), or NaN."""
    from .reference import published_value

    if row["estimator"] != "ekf":
        return float("nan")
    pv = published_value(study=f"sensitivity:bias={row['gyro_bias_deg_s']:g}:slope="
                               f"{row['bias_slope_deg_s_hr']:g}", phase=row["phase"],
                         turbulence=bool(row["turbulence"]), estimator="ekf",
                         quantity=row["quantity"], statistic=row["statistic"])
    return float("nan") if pv is None else pv.value


def run_sensor_studies(cfg: StudyConfig | None = None, *, quick: bool = False,
                       progress: Callable[[str], None] | None = None, executor=None
                       ) -> StudyRun:
    """Tables 4.26-4.29 (alternative noise) and 4.30-4.36 (ADXRS450/ADXL326 studies A, B, C)."""
    cfg = cfg or StudyConfig()
    if quick:
        cfg = replace(cfg, runs=1, scenarios=cfg.scenarios[:1])
    t0 = time.perf_counter()
    cases = []
    for study, sensors in (("alt_noise_part1", "table-4.26"), ("study_a", "adxrs450-adxl326-a"),
                           ("study_b", "adxrs450-adxl326-b"), ("study_c", "adxrs450-adxl326-c")):
        cases += cfg.cases(study, sensors=sensors, estimators=("ekf", "mekf_gnss",
                                                               "mekf_reference"), peers=())
    results = run_cases(cases, progress=progress, executor=executor)
    rows = [r for c in results for r in c.rows]
    extra = [comparison_table(rows, study=s) for s in ("study_a", "study_b", "study_c")]
    for t, s in zip(extra, ("A", "B", "C"), strict=True):
        t.table, t.title = f"4.34-4.36 study {s}", f"ADXRS450 / ADXL326 sensors, study {s}"
    return _finish("sensors", "Sensor studies (Tables 4.26-4.36)", cfg, results, t0, extra,
                   _quick_notes(quick, cfg), quick)


def run_extended(cfg: StudyConfig | None = None, *, quick: bool = False,
                 progress: Callable[[str], None] | None = None, executor=None) -> StudyRun:
    """The 50 s extension of Phase III (Figures 4.69, F.17): does the bias converge?"""
    cfg = cfg or StudyConfig()
    cfg = replace(cfg, duration=20.0 if quick else 50.0, scenarios=("phase3",),
                  runs=1 if quick else cfg.runs)
    t0 = time.perf_counter()
    cases = [replace(c, estimators=("ekf", "mekf_gnss", "mekf_reference"), keep_data=True,
                     peers=()) for c in cfg.cases("extended")]
    results = run_cases(cases, progress=progress, executor=executor)
    rows = [r for c in results for r in c.rows]
    extra = [comparison_table(rows, study="extended")]
    extra[0].table, extra[0].title = "4.69", f"Phase III extended to {cfg.duration:g} s"
    return _finish("extended", f"Phase III extended to {cfg.duration:g} s", cfg, results, t0,
                   extra, _quick_notes(quick, cfg), quick)


def _quick_notes(quick: bool, cfg: StudyConfig) -> list[str]:
    if not quick:
        return []
    return [f"QUICK run (smoke test): {cfg.runs} run(s) per case and a reduced grid; not for "
            "conclusions."]
