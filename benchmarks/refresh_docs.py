"""Re-measure the figures README.md and docs/*.md claim and print each beside its measurement.

Run on demand (not part of the test suite: it runs the studies and benchmarks behind the
numbers)::

    python benchmarks/refresh_docs.py                     # the cheap claims (minutes)
    python benchmarks/refresh_docs.py --slow              # also the default job's timings
    python benchmarks/refresh_docs.py --long --only 'study_ap_*'  # the as-published run
    python benchmarks/refresh_docs.py --only broad_02_6axis_inclination,filter_speed_loop
    python benchmarks/refresh_docs.py --list              # the registry, nothing run
    python benchmarks/refresh_docs.py --coverage          # which figures no claim covers

Every claim of :data:`CLAIMS` (here, in ``doc_claims.py``, ``doc_claims_tests.py`` and
``doc_claims_as_published.py``) is a file, a regular expression that finds the number in the
file's text (its first group, or the ``nth`` number after the match on that line), and a
measurement (:data:`MEASURES`: a function
returning a dict of values, run once and shared by the claims that quote it) with the key of
its value. A claim is ``ok`` when the measured value agrees with the claimed one at the
precision it is printed with (``5.77`` agrees with 5.765-5.775), or within ``tolerance``
(relative) for timings; ``STALE`` otherwise; ``MISSING`` when the expression no longer finds
the number (the text changed: update the registry); ``skipped`` when the data it needs are
absent (``DUALARC_SHARED_DATA``), it is ``slow`` without ``--slow`` or ``long`` without
``--long``. The long claims are the figures of ``dualarc study --as-published`` (docs/study.md's
as-published experiments: its 20-run rows and its 5-run envelopes over every configuration
tried), measured by running that command's functions in full (12-15 minutes on the 2-core
machine, one process; ``doc_claims_as_published.py``); ``--slow`` does not imply ``--long``, so
that the slow pass stays one of timings and heavier benchmarks. Printed per claim:
``file:line``, the name, claimed, measured and the status; a range's end (``0.55-1.67 s`` over
several runs, ``bound``) agrees when one measurement is not beyond it by more than
``tolerance``. The exit status is 1 when any claim is STALE or MISSING, else 0. Then every
figure that no command regenerates, or that one regenerates but no claim compares yet, is
printed with its reason (grouped by entry).

``--coverage`` measures nothing: it finds every **figure** of README.md and docs/*.md
(``doc_figures.py``: a decimal, a number with a unit or a number in a table's data row, in
the prose, not in code, not a reference, a version, a date or a list marker) and puts each
under the claim that re-measures it, or under the first entry of :data:`LISTED`
(``doc_listed.py``) that covers it, with its kind (``doc_registry.KINDS``: the thesis's
published value, a configuration value, an example, a definition or arithmetic, a reference,
asserted by a named test, not compared, not regenerated) and its reason.  A figure neither
claimed nor listed is UNCOVERED, and so is an entry that covers no figure (its text changed):
both make the exit status 1, and ``tests/test_refresh_docs.py`` fails on them.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import doc_claims  # noqa: E402  (the benchmarks folder is not a package)
import doc_claims_as_published  # noqa: E402
import doc_claims_tests  # noqa: E402
import doc_listed  # noqa: E402
from doc_registry import (  # noqa: E402
    Claim,
    audit,
    coverage_report,
    locate_at,
    missing_data,
    not_regenerated,
    row_claims,
)


@dataclass
class Result:
    claim: Claim
    line: int | None
    claimed: str | None
    measured: float | None
    status: str  # ok, STALE, MISSING, skipped
    note: str = ""


def locate(claim: Claim, root: Path) -> tuple[int, str] | None:
    """``(line number, claimed number as printed)`` of a claim in its file, or ``None``."""
    where = locate_at(claim, root)
    return None if where is None else (where[0], where[2])


def agrees_bound(claimed: str, measured: float, tolerance: float | None, bound: str) -> bool:
    """Whether one measurement is inside a range's ``bound`` end (``"low"`` or ``"high"``),
    allowing ``tolerance`` (relative)."""
    c = float(claimed.replace(",", ""))
    tol = tolerance or 0.0
    if not math.isfinite(measured):
        return False
    return measured >= c * (1 - tol) if bound == "low" else measured <= c * (1 + tol)


def agrees(claimed: str, measured: float, tolerance: float | None) -> bool:
    """Whether ``measured`` agrees with the number ``claimed`` as printed: within half a
    unit of its last printed digit, or within ``tolerance`` (relative) when given."""
    try:
        c = Decimal(claimed.replace(",", ""))
    except InvalidOperation:
        return False
    if not math.isfinite(measured):
        return False
    if tolerance is not None:
        return abs(measured - float(c)) <= tolerance * abs(float(c))
    half = Decimal(5).scaleb(c.as_tuple().exponent - 1)  # half a unit of the last digit
    return abs(Decimal(repr(float(measured))) - c) <= half * (1 + Decimal("1e-9"))


def check(claims: Iterable[Claim], root: Path, measures: dict[str, Callable[[], dict]],
          *, slow: bool = False, long: bool = False, data: Path | None = None,
          progress: Callable[[str], None] | None = None) -> list[Result]:
    """Locate and measure every claim (each measurement run once); see the module doc."""
    cache: dict[str, dict[str, Any] | Exception] = {}
    out = []
    for claim in claims:
        where = locate(claim, root)
        line, claimed = where if where is not None else (None, None)
        if claim.slow and not slow:
            out.append(Result(claim, line, claimed, None, "skipped", "slow: --slow"))
            continue
        if claim.long and not long:
            out.append(Result(claim, line, claimed, None, "skipped", "long: --long"))
            continue
        absent = missing_data(claim, data)
        if absent:
            what = absent[0] if len(absent) == 1 else f"{absent[0]} and {len(absent) - 1} more"
            out.append(Result(claim, line, claimed, None, "skipped",
                              f"no {what} (DUALARC_SHARED_DATA)"))
            continue
        if where is None:
            out.append(Result(claim, None, None, None, "MISSING",
                              f"pattern {claim.pattern!r} finds no number in {claim.file}"))
            continue
        if claim.measure not in cache:
            if progress is not None:
                progress(f"measuring {claim.measure} ...")
            try:
                cache[claim.measure] = measures[claim.measure]()
            except Exception as exc:  # reported per claim, the others still measured
                cache[claim.measure] = exc
        got = cache[claim.measure]
        if isinstance(got, Exception):
            out.append(Result(claim, line, claimed, None, "STALE",
                              f"measurement failed: {type(got).__name__}: {got}"))
            continue
        if claim.key not in got:
            out.append(Result(claim, line, claimed, None, "STALE",
                              f"the measurement has no value {claim.key!r}"))
            continue
        value = float(got[claim.key])
        if claim.bound is not None:
            ok = agrees_bound(claimed, value, claim.tolerance, claim.bound)
        else:
            ok = agrees(claimed, value, claim.tolerance)
        status = "ok" if ok else "STALE"
        note = f"tolerance {claim.tolerance:.0%}" if claim.tolerance is not None else ""
        if claim.bound is not None:
            note = f"{claim.bound} end of a range" + (f", {note}" if note else "")
        out.append(Result(claim, line, claimed, value, status, note))
    return out


def select(claims: list[Claim], only: str) -> list[Claim]:
    """The claims ``--only`` names: a name, a table row's name (all its ``name[i]``), or a
    prefix ending in ``*``; comma-separated."""
    wanted = [w.strip() for w in only.split(",") if w.strip()]

    def hit(c: Claim, w: str) -> bool:
        if w.endswith("*"):
            return c.name.startswith(w[:-1])
        return c.name == w or c.name.split("[", 1)[0] == w

    return [c for c in claims if any(hit(c, w) for w in wanted)]


def report(results: list[Result]) -> str:
    """One line per claim: where, what, claimed, measured, status."""
    lines = [f"{'claim':58s} {'name':38s} {'claimed':>10s} {'measured':>12s}  status"]
    for r in results:
        where = f"{r.claim.file}:{r.line}" if r.line is not None else r.claim.file
        measured = "" if r.measured is None else f"{r.measured:.6g}"
        lines.append(f"{where:58s} {r.claim.name:38s} {r.claimed or '':>10s} "
                     f"{measured:>12s}  {r.status}{'  (' + r.note + ')' if r.note else ''}")
    return "\n".join(lines)


# --------------------------------------------------------------------------- measurements
# Each returns a dict of values in the unit the documents print them in.


def _data_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    return Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()


def _as_published(table: str, runs: int, stream: str) -> dict[str, float]:
    from dataclasses import replace

    from dualarc.studies import published_search as PS
    from dualarc.studies.as_published import load_found
    from dualarc.studies.feasibility import StudyConfig

    found = load_found()[table]
    base = replace(StudyConfig(runs=runs, seed=0), seed_stream=stream)
    m = PS.evaluate(table, found["hypotheses"], base)
    return {"max_ratio": m.max_ratio, "rows": m.used,
            "switches": len(found["hypotheses"].changes()),
            "configurations": len(PS.grid(PS.grid_name(table)))}


def _search(table: str) -> Callable[[], dict]:
    from dualarc.studies.as_published import SEARCH_RUNS

    return lambda: _as_published(table, SEARCH_RUNS, "")


def _confirmation(table: str) -> Callable[[], dict]:
    from dualarc.studies.feasibility import CONFIRMATION_STREAM

    return lambda: _as_published(table, 20, CONFIRMATION_STREAM)


def _stored_as_published() -> dict[str, float]:
    """The stored search's and confirmation's worst factor per table (``as_published.json``,
    written by ``dualarc study as-published-search --save`` and ``dualarc study
    --as-published --save``, which re-measure them: 25 and 24 minutes on the 2-core
    machine)."""
    import json
    from importlib import resources

    doc = json.loads((resources.files("dualarc") / "data/as_published.json").read_text())
    out = {f"search/{t}": e["max_ratio"] for t, e in doc["tables"].items()}
    for t, e in doc["tables"].items():  # the search's corrected default and its coverage
        out[f"default/{t}"] = e["default_max_ratio"]
        out[f"rows/{t}"] = e["rows_compared"]
        if not e["within_1_5"]:
            out[f"unreachable/{t}"] = e["unreachable_rows"]
            out[f"joint/{t}"] = e["joint_rows_within_1_5"]
    out.update({f"confirmation/{t}": e["max_ratio"]
                for t, e in doc["confirmation"]["tables"].items()})
    # the README's ranges: the tables not within 1.5 (4.13, a misprinted cell, apart), and the
    # corrected default over all of them
    rest = [t for t, e in doc["tables"].items() if not e["within_1_5"] and t != "4.13"]
    for stream in ("search", "confirmation"):
        values = [out[f"{stream}/{t}"] for t in rest]
        out[f"{stream}/rest_min"], out[f"{stream}/rest_max"] = min(values), max(values)
    values = [out[f"default/{t}"] for t in doc["tables"]]
    out["default/min"], out["default/max"] = min(values), max(values)
    out["rest_tables"] = len(rest) + 1
    out["tables"] = len(doc["tables"])
    return out


def _cf_441_alternatives() -> dict[str, float]:
    """Table 4.41 under its stored configuration on the search's own stream at 20 runs, and
    under the reference one sample late with the thesis density alone."""
    from dataclasses import replace

    from dualarc.studies import published_search as PS
    from dualarc.studies.as_published import load_found
    from dualarc.studies.feasibility import CONFIRMATION_STREAM, StudyConfig
    from dualarc.studies.hypotheses import DEFAULT

    alt = replace(DEFAULT, reference_delay=1, density="thesis")
    stored = load_found()["4.41"]["hypotheses"]

    def ratio(h, runs, stream=""):
        return PS.evaluate("4.41", h, StudyConfig(runs=runs, seed=0,
                                                  seed_stream=stream)).max_ratio

    return {"stored_20_own": ratio(stored, 20), "alt_10": ratio(alt, 10),
            "alt_20_own": ratio(alt, 20), "alt_20_fresh": ratio(alt, 20, CONFIRMATION_STREAM)}


def _phase3_honest() -> dict[str, float]:
    """Phase III calm and severe turbulence, 20 runs, seed 0 (the default job's cases: its
    rows for these estimators and peers are exactly these)."""
    from dualarc.estimators.peers import available_peers
    from dualarc.studies.feasibility import HONEST_ESTIMATORS, CaseConfig, run_case

    out = {}
    for turb in (False, True):
        case = CaseConfig(scenario="phase3", turbulence=turb, runs=20,
                          estimators=HONEST_ESTIMATORS, peers=tuple(available_peers()))
        for r in run_case(case).rows:
            if r["quantity"] in ("pitch_error", "roll_error"):
                key = (f"{r['estimator']}/{'turb' if turb else 'calm'}/"
                       f"{r['quantity'].split('_')[0]}_{r['statistic']}")
                out[key] = r["value"]
    return out


def _rate_gyro_ratios() -> dict[str, float]:
    """ours / thesis over the rows of Tables 4.1/4.2 (the default study, 20 runs)."""
    from dualarc.studies.feasibility import StudyConfig, run_case
    from dualarc.studies.reference import published

    rows = [r for c in StudyConfig(runs=20).cases(estimators=("array_rate_based",))
            for r in run_case(c).rows]
    index = {(r["phase"], bool(r["turbulence"]), r["quantity"], r["statistic"]): r["value"]
             for r in rows}
    ratios = [index[(pv.phase, pv.turbulence, pv.quantity, pv.statistic)] / pv.value
              for pv in published() if pv.table in ("4.1", "4.2") and pv.value > 0]
    return {"min": min(ratios), "max": max(ratios), "rows": len(ratios)}


def _broad(key: str, six_axis: bool) -> Callable[[], dict]:
    def measure() -> dict[str, float]:
        from dualarc.estimators import filter as F
        from dualarc.readers import attitude_metrics, read_broad

        name = {"02": "02_undisturbed_slow_rotation_B", "15":
                "15_undisturbed_fast_translation_A"}[key]
        log = read_broad(_data_dir() / "broad" / f"{name}.hdf5")
        models = (F.models_for(log, "gravity", "none", magnetometer=False) if six_axis
                  else F.default_models(log))
        return attitude_metrics(F.estimate(log, *models), log)
    return measure


def _px4() -> dict[str, float]:
    from dualarc.estimators import filter as F
    from dualarc.readers import attitude_metrics, read_px4

    log = read_px4(_data_dir() / "px4" / "sample.ulg")
    est = F.estimate(log, *F.models_for(log, "gravity", "none", magnetometer=False))
    return attitude_metrics(est, log)


def _filter_speed() -> dict[str, float]:
    """``benchmarks/bench_filter_speed.py``'s figures (million samples/s, best of 5)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_filter_speed as B

    return {k: v / 1e6 for k, v in B.throughputs(200_000, 5).items()}


def _compile_cold() -> dict[str, float]:
    """A cold compile of ``dualarc estimate``'s kernels (a fresh NUMBA_CACHE_DIR): the
    seconds each took, from the times :mod:`dualarc.kernels` stores."""
    import json
    import subprocess
    import tempfile

    from dualarc import kernels

    with tempfile.TemporaryDirectory() as tmp:
        code = ("import numpy as np, dualarc as da\n"
                "from dualarc.kernels import JOBS, compile_progress\n"
                "t = np.arange(2000) / 100.0\n"
                "g = 0.1 * np.sin(t)[:, None] * np.ones(3)\n"
                "a = np.tile([0.0, 0.0, -9.80665], (2000, 1))\n"
                "with compile_progress(None, JOBS['estimate']):\n"
                "    da.estimate(g, a, rate_hz=100)\n")
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
        subprocess.run([sys.executable, "-c", code], check=True, env=env)
        times: dict[str, float] = {}
        for f in Path(tmp).rglob(kernels.STORE_NAME):
            times.update(json.loads(f.read_text()))
    return {"filter_kernel": times["dualarc.estimators.filter_kernel:run"],
            "all": sum(times.values())}


def _default_job() -> dict[str, float]:
    """``benchmarks/bench_default_job.py --warm 1`` (a clean clone: cold, then warm)."""
    import json
    import subprocess

    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_default_job.py"),
                          "--warm", "1", "--json"], check=True, capture_output=True,
                         text=True).stdout
    doc = json.loads(out)
    cold, warm = doc["runs"][0], doc["runs"][1]
    return {"cold_wall_s": cold["wall_s"], "warm_wall_s": warm["wall_s"],
            "cold_cpu_s": cold["cpu_s"], "warm_cpu_s": warm["cpu_s"]}


MEASURES: dict[str, Callable[[], dict]] = {
    "search_4.8": _search("4.8"), "search_4.14": _search("4.14"),
    "search_4.41": _search("4.41"),
    "confirmation_4.8": _confirmation("4.8"), "confirmation_4.14": _confirmation("4.14"),
    "confirmation_4.41": _confirmation("4.41"),
    "phase3_honest": _phase3_honest, "rate_gyro_ratios": _rate_gyro_ratios,
    "stored_as_published": _stored_as_published, "cf_4.41_alternatives": _cf_441_alternatives,
    "broad_02_6axis": _broad("02", True), "broad_15_6axis": _broad("15", True),
    "broad_02_default": _broad("02", False), "broad_15_default": _broad("15", False),
    "px4_6axis": _px4, "filter_speed": _filter_speed, "compile_cold": _compile_cold,
    "default_job": _default_job,
}


# --------------------------------------------------------------------------- the claims


_row = row_claims


def _honest_row(est: str, label: str, means: bool = False) -> list[Claim]:
    keys = [f"{est}/calm/pitch_max_abs", f"{est}/calm/roll_max_abs",
            f"{est}/turb/pitch_max_abs", f"{est}/turb/roll_max_abs"]
    if means:
        keys += [f"{est}/turb/pitch_mean_abs", f"{est}/turb/roll_mean_abs"]
    return _row(f"study_honest_{est}", "docs/study.md", label, "phase3_honest", keys)


def _as_published_claims() -> list[Claim]:
    """The README's per-table figures of the as-published search and its confirmation: each
    found after "Table T:" and before the next table's name."""
    out = []
    for t in ("4.8", "4.14", "4.41"):
        after = rf"(?s)Table {re.escape(t)}:(?:(?!Table ).)*?"
        conf, search = f"confirmation_{t}", f"search_{t}"

        def words(text: str) -> str:  # the words of a tail, wrapped anywhere in the text
            return text.replace(" ", r"\s+")

        out += [
            Claim(f"readme_{t}_rows", "README.md", after + words(r"(\d+) rows compared"),
                  conf, "rows"),
            Claim(f"readme_{t}_switches", "README.md", after + words(r"(\d+) switches"),
                  conf, "switches"),
            Claim(f"readme_{t}_configurations", "README.md",
                  after + words(r"from (\d+) configurations"), conf, "configurations"),
            Claim(f"readme_{t}_search", "README.md", after + words(r"([\d.]+) in the search"),
                  search, "max_ratio"),
            Claim(f"readme_{t}_confirmation", "README.md",
                  after + words(r"([\d.]+) on a fresh seed"), conf, "max_ratio"),
        ]
    return out


def _study_as_published_column(tables: Iterable[str]) -> list[Claim]:
    """docs/study.md's table of the as-published search: per table its search column (the
    third) and its fresh-seed column (the fourth), against the stored figures."""
    out = []
    for t in tables:
        row = rf"(?s)\| fresh seed \(20 runs\) \|.*?\n\| {re.escape(t)} [^|]*\|[^|]*\|"
        out += [Claim(f"study_search_{t}", "docs/study.md", row + r"\s*\**([\d.]+)",
                      "stored_as_published", f"search/{t}"),
                Claim(f"study_fresh_seed_{t}", "docs/study.md",
                      row + r"[^|]*\|\s*\**([\d.]+)", "stored_as_published",
                      f"confirmation/{t}")]
    return out


_SEARCHED = ("4.1", "4.2", "4.3", "4.4", "4.8", "4.9", "4.16", "4.14", "4.15", "4.20", "4.21",
             "4.28", "4.29", "4.37", "4.38", "4.39", "4.40", "4.41", "4.42", "4.43", "4.10",
             "4.11", "4.12", "4.13", "4.17", "4.18", "4.19", "4.22", "4.23", "4.24", "4.25",
             "4.34", "4.35", "4.36")

CLAIMS: list[Claim] = [
    *_as_published_claims(),
    *_study_as_published_column(_SEARCHED),
    Claim("study_4.8_search", "docs/study.md", r"\(largest ([\d.]+) in the 10-run search",
          "search_4.8", "max_ratio"),
    Claim("study_4.8_fresh", "docs/study.md",
          r"in the 10-run search\s+and ([\d.]+)\s+on\s+20\s+runs", "confirmation_4.8",
          "max_ratio"),
    Claim("study_4.41_fresh", "docs/study.md", r"but not out of sample: ([\d.]+) on 20 runs",
          "confirmation_4.41", "max_ratio"),
    Claim("study_4.41_own_stream", "docs/study.md",
          r"fresh seed stream \(([\d.]+) on the search's own stream", "cf_4.41_alternatives",
          "stored_20_own"),
    Claim("study_4.41_alt_10", "docs/study.md", r"and nothing else, gave\s+([\d.]+) at 10 runs",
          "cf_4.41_alternatives", "alt_10"),
    Claim("study_4.41_alt_20", "docs/study.md", r"at 10 runs, ([\d.]+) at 20 on the search",
          "cf_4.41_alternatives", "alt_20_own"),
    Claim("study_4.41_alt_fresh", "docs/study.md",
          r"at 20 on the search's stream and ([\d.]+) on the fresh one", "cf_4.41_alternatives",
          "alt_20_fresh"),
    *[Claim(f"readme_other_{k}", "README.md", rx, "stored_as_published", k) for k, rx in (
        ("rest_tables", r"The other (\d+) searched tables"),
        ("search/rest_min", r"stay\s+a factor of ([\d.]*\d) to"),
        ("search/rest_max", r"stay\s+a factor of [\d.]+ to ([\d.]*\d) off"),
        ("confirmation/rest_min", r"search and ([\d.]*\d) to [\d.]+ on the fresh"),
        ("confirmation/rest_max", r"search and [\d.]+ to ([\d.]*\d) on the fresh"),
        ("confirmation/4.13", r"seed, ([\d.]*\d) for Table 4\.13"),
        ("default/min", r"the corrected\s+study: ([\d.]*\d) to"),
        ("default/max", r"the corrected\s+study: [\d.]+ to ([\d.]*\d) over all"),
        ("tables", r"to [\d.]+ over all (\d+), in the search"))],
    Claim("readme_rate_gyro_min", "README.md", r"rate-gyro array \(Tables 4\.1/4\.2\) ([\d.]+)",
          "rate_gyro_ratios", "min"),
    Claim("readme_rate_gyro_max", "README.md",
          r"rate-gyro array \(Tables 4\.1/4\.2\) [\d.]+-([\d.]+)", "rate_gyro_ratios", "max"),
    Claim("readme_rate_gyro_rows", "README.md",
          r"rate-gyro array \(Tables 4\.1/4\.2\) [\d.]+-[\d.]+ over their (\d+) rows",
          "rate_gyro_ratios", "rows"),
    *_honest_row("mekf_none", "the one filter, gravity with a = 0"),
    *_honest_row("mekf_air_data", "the one filter, air-data acceleration"),
    *_honest_row("mekf_gnss", "the one filter, GNSS velocity aiding", means=True),
    *_honest_row("mekf_reference", "the one filter given the true acceleration"),
    *_honest_row("filter_auto", "the one filter, default models", means=True),
    *[c for peer, label in (("gyro-only", "gyro integration only"),
                            ("madgwick", "Madgwick (ahrs)"), ("mahony", "Mahony (ahrs)"),
                            ("ahrs-ekf", "EKF (ahrs)"), ("fusion", "Fusion (imufusion"),
                            ("vqf", "VQF"))
      for c in _row(f"study_peer_{peer}", "docs/study.md", label, "phase3_honest",
                    [f"peer_{peer}/calm/pitch_max_abs", f"peer_{peer}/calm/roll_max_abs",
                     f"peer_{peer}/turb/pitch_max_abs", f"peer_{peer}/turb/roll_max_abs"])],
    *_row("broad_02_6axis_inclination", "docs/estimators.md", "BROAD 02 slow rotation B",
          "broad_02_6axis", ["inclination_rmse_deg"], needs="broad"),
    *_row("broad_15_6axis_inclination", "docs/estimators.md", "BROAD 15 fast translation A",
          "broad_15_6axis", ["inclination_rmse_deg"], needs="broad"),
    *_row("px4_6axis_rmse", "docs/estimators.md", "PX4 sample.ulg", "px4_6axis",
          ["inclination_rmse_deg"], needs="px4"),
    Claim("broad_02_default_inclination", "docs/estimators.md",
          r"BROAD's inclination RMSE is ([\d.]+) /", "broad_02_default",
          "inclination_rmse_deg", needs="broad"),
    Claim("broad_15_default_inclination", "docs/estimators.md",
          r"BROAD's inclination RMSE is [\d.]+ / ([\d.]+)", "broad_15_default",
          "inclination_rmse_deg", needs="broad"),
    *[c for key, label in (("estimate", "`estimate(log)` on a ready log"),
                           ("estimate_arrays", "`estimate_arrays(gyro, accel)`"),
                           ("loop", "the compiled loop alone"),
                           ("vqf_offline", "`vqf.offlineVQF`"),
                           ("vqf_batch", "`vqf.VQF.updateBatch`"))
      for c in _row(f"filter_speed_{key}", "docs/estimators.md", label, "filter_speed",
                    [key], tolerance=0.4)],
    Claim("compile_filter_kernel", "docs/estimators.md",
          r"The first call compiles the kernel \(([\d.]+) s", "compile_cold", "filter_kernel",
          tolerance=0.5, slow=True),
    Claim("readme_default_cold_cpu", "README.md",
          r"while other jobs ran gave ([\d.]+) s of CPU cold", "default_job",
          "cold_cpu_s", tolerance=0.25, slow=True),
    Claim("readme_default_warm_cpu", "README.md",
          r"while other jobs ran gave [\d.]+ s of CPU cold\s+and ([\d.]+) s warm",
          "default_job", "warm_cpu_s", tolerance=0.25, slow=True),
    Claim("readme_default_cold_wall", "README.md",
          r"--warm 1 --wait-quiet 30` \| ([\d.]+) s \| under 120 s", "default_job",
          "cold_wall_s", tolerance=0.3, slow=True),
    Claim("readme_default_warm_wall", "README.md",
          r"the same benchmark's second run \| ([\d.]+) s \| under 45 s", "default_job",
          "warm_wall_s", tolerance=0.3, slow=True),
]


CLAIMS += doc_claims.CLAIMS + doc_claims_tests.CLAIMS + doc_claims_as_published.CLAIMS
for _extra in (doc_claims.MEASURES, doc_claims_tests.MEASURES, doc_claims_as_published.MEASURES):
    assert not set(_extra) & set(MEASURES), sorted(set(_extra) & set(MEASURES))
    MEASURES.update(_extra)
#: The figures no claim re-measures, each with its reason (benchmarks/doc_listed.py).
LISTED = doc_listed.LISTED


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--only", default=None, metavar="NAME,...",
                   help="only these claims (names, or a prefix ending in '*')")
    p.add_argument("--slow", action="store_true",
                   help="also the slow claims (the default job from a clean clone, a cold "
                        "compile)")
    p.add_argument("--long", action="store_true",
                   help="also the long claims (the as-published run's experiments: "
                        "dualarc study --as-published in full, tens of minutes; not "
                        "implied by --slow)")
    p.add_argument("--list", action="store_true", help="list the claims, measure nothing")
    p.add_argument("--coverage", action="store_true",
                   help="audit, measure nothing: every figure of README.md and docs/*.md "
                        "that no claim covers and no entry of doc_listed.py lists, and every "
                        "figure not regenerated, with its reason (exit 1 when any is "
                        "uncovered)")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="with --coverage: also every listed figure, with its kind and reason")
    args = p.parse_args(argv)
    if args.coverage:
        result = audit(ROOT, CLAIMS, LISTED)
        print(coverage_report(result, verbose=args.verbose))
        return 1 if result.uncovered or result.unused_entries else 0
    claims = CLAIMS
    if args.only:
        claims = select(CLAIMS, args.only)
        if not claims:
            p.error(f"--only: no claim named {args.only!r} (see --list)")
    if args.list:
        for c in claims:
            where = locate(c, ROOT)
            line = f":{where[0]}" if where else " (MISSING)"
            print(f"{c.name:40s} {c.file}{line}  {c.measure}[{c.key}]"
                  f"{'  slow' if c.slow else ''}{'  long' if c.long else ''}")
        return 0
    sys.path.insert(0, str(ROOT / "src"))
    results = check(claims, ROOT, MEASURES, slow=args.slow, long=args.long, data=_data_dir(),
                    progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(report(results))
    bad = [r for r in results if r.status in ("STALE", "MISSING")]
    if not args.only:
        nr = not_regenerated(audit(ROOT, CLAIMS, LISTED))
        print(f"\nfigures that no command regenerates ({len(nr)} groups; "
              "--coverage audits every figure):")
        print("\n".join(nr))
    print(f"\n{len(results)} claim(s): {sum(r.status == 'ok' for r in results)} ok, "
          f"{sum(r.status == 'STALE' for r in results)} STALE, "
          f"{sum(r.status == 'MISSING' for r in results)} MISSING, "
          f"{sum(r.status == 'skipped' for r in results)} skipped")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
