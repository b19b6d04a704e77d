"""``dualarc study --as-published``: each published table under the configuration found
closest to it, every row with thesis value, ours, ratio and that configuration.

The configurations come from the shipped file ``dualarc/data/as_published.json``, written by
``dualarc study as-published-search --save`` (:mod:`.published_search`); this command does
not search.  The default study (``dualarc study``) is not affected: it stays the corrected
one.

Where a table's configuration does not bring every row within a factor 1.5 of the thesis,
the run shows why with numbers computed in the run: it tries the table's whole grid again
(on fewer runs) and reports, per row, the smallest and largest value any configuration gave
(``tried_min``, ``tried_max``); a thesis value outside that range is produced by no tested
configuration.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

from .feasibility import CONFIRMATION_STREAM, StudyConfig
from .hypotheses import ThesisHypotheses, describe
from .published_search import (
    SearchResult,
    TableMatch,
    evaluate,
    search_table,
    searchable_tables,
    why_text,
)

__all__ = ["DATA_FILE", "SEARCH_RUNS", "AsPublishedRun", "load_found", "run_as_published",
           "run_search", "save_confirmation", "save_found", "write_as_published",
           "write_search"]

DATA_FILE = "data/as_published.json"
#: Monte Carlo runs per case of ``dualarc study as-published-search`` (the shipped file's)
SEARCH_RUNS = 10
ROW_COLUMNS = ("table", "study", "phase", "turbulence", "estimator", "quantity", "statistic",
               "unit", "thesis", "ours", "spread", "ratio", "runs", "configuration",
               "truth_fed", "note")
ENVELOPE_COLUMNS = ("table", "study", "phase", "turbulence", "estimator", "quantity",
                    "statistic", "unit", "thesis", "tried_min", "tried_max", "configurations",
                    "thesis_inside", "within_1_5", "closest", "closest_factor",
                    "closest_configuration")
ENVELOPE_MD = ("study", "phase", "turbulence", "quantity", "statistic", "unit", "thesis",
               "tried_min", "tried_max", "thesis_inside", "within_1_5", "closest",
               "closest_factor", "closest_configuration")
DISTANCE_TEXT = ("distance = mean over the table's rows of |ln(ours/thesis)| (exp(distance) is "
                 "the geometric-mean factor); max factor = the largest of ours/thesis and "
                 "thesis/ours over the rows; target: max factor <= 1.5")


@contextmanager
def _keep_flights(n: int = 16):
    """Keep the last ``n`` flown and sensed cases (the search runs the same few cases under
    many configurations; the study keeps two)."""
    from . import feasibility

    old = feasibility._SENSED_MAX
    feasibility._SENSED_MAX = max(old, n)
    try:
        yield
    finally:
        feasibility._SENSED_MAX = old
        while len(feasibility._SENSED) > old:
            feasibility._SENSED.pop(next(iter(feasibility._SENSED)))


def run_search(base: StudyConfig, tables: list[str] | None = None, *, quick: bool = False,
               progress: Callable[[str], None] | None = None) -> list[SearchResult]:
    """Search every table (default: all the package can run), sharing the runs between
    tables of the same estimator."""
    cache: dict = {}
    with _keep_flights():
        return [search_table(t, base, quick=quick, cache=cache, progress=progress)
                for t in (tables or searchable_tables())]


def save_found(results: list[SearchResult], base: StudyConfig,
               path: str | Path | None = None) -> Path:
    """Write the best configuration of each table (and the search's numbers) as JSON;
    default path: the shipped ``dualarc/data/as_published.json``.  The tables of an existing
    file that ``results`` does not cover are kept if it was searched with the same runs and
    seed (a search of some tables updates theirs), and dropped otherwise."""
    target = _data_path(path)
    search = {"runs": base.runs, "seed": base.seed}
    tables: dict[str, Any] = {}
    confirmation = None
    if target.exists():
        old = json.loads(target.read_text())
        if old.get("search") == search:
            tables = dict(old["tables"])
            confirmation = old.get("confirmation")
    for r in results:
        tables[r.table] = {
            "hypotheses": r.best.hypotheses.changes(),
            "configuration": r.best.configuration,
            "distance": r.best.distance, "max_ratio": r.best.max_ratio,
            "rows_compared": r.best.used, "within_1_5": r.best.within,
            "configurations_tried": len(r.ranking),
            "default_distance": r.default.distance, "default_max_ratio": r.default.max_ratio,
            "why": why_text(r.coverage),
            "unreachable_rows": r.coverage["unreachable"],
            "joint_rows_within_1_5": r.coverage["joint"],
        }
    order = searchable_tables()
    doc = {
        "description": "Per published table of thesis_results.csv, the ThesisHypotheses "
                       "configuration closest to it (dualarc.studies.published_search). "
                       "Written by 'dualarc study as-published-search --save'; read by "
                       "'dualarc study --as-published'.",
        "distance": DISTANCE_TEXT,
        "search": search,
        "tables": dict(sorted(tables.items(), key=lambda kv: order.index(kv[0])
                              if kv[0] in order else len(order))),
    }
    if confirmation is not None:  # its tables' configurations may have changed: dropped
        kept = {t: c for t, c in confirmation.get("tables", {}).items()
                if t in tables and tables[t]["configuration"] == c.get("configuration")}
        doc["confirmation"] = {**confirmation, "tables": kept}
    target.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")
    return target


def _data_path(path: str | Path | None) -> Path:
    return Path(path) if path is not None else Path(
        str(resources.files("dualarc").joinpath(DATA_FILE)))


def load_found(path: str | Path | None = None) -> dict[str, dict[str, Any]]:
    """The stored configurations: ``{table: {"hypotheses": ThesisHypotheses, ...}}``, each
    with the search's ``runs`` and ``seed`` (``search``) and, where the file holds one, its
    out-of-sample confirmation (``confirmation``: ``runs``, ``seed``, ``seed_stream``,
    ``max_ratio``, ``within_1_5``, ...; see :func:`save_confirmation`)."""
    text = (Path(path).read_text() if path is not None
            else resources.files("dualarc").joinpath(DATA_FILE).read_text())
    doc = json.loads(text)
    conf = doc.get("confirmation") or {}
    stream = {k: conf.get(k) for k in ("runs", "seed", "seed_stream")}
    out = {}
    for table, entry in doc["tables"].items():
        out[table] = {**entry, "hypotheses": ThesisHypotheses.from_dict(entry["hypotheses"]),
                      "search": dict(doc.get("search") or {})}
        if table in conf.get("tables", {}):
            out[table]["confirmation"] = {**stream, **conf["tables"][table]}
    return out


def save_confirmation(run: AsPublishedRun, path: str | Path | None = None) -> Path:
    """Store the out-of-sample confirmation (``dualarc study --as-published --save``: each
    table under its stored configuration, on a seed stream the search never drew) in the
    ``confirmation`` block of the shipped ``as_published.json`` (or ``path``): per table its
    largest factor, distance, rows compared and whether every row is within 1.5.  The tables
    of an existing block that ``run`` does not cover are kept if it has the same runs, seed
    and stream, and dropped otherwise.  A quick run or one on the search's own stream is
    refused: it would not confirm anything."""
    if run.quick:
        raise ValueError("a --quick as-published run is a smoke test: not stored as the "
                         "confirmation")
    if not run.base.seed_stream:
        raise ValueError("the confirmation must draw from a seed stream of its own "
                         f"(seed_stream {CONFIRMATION_STREAM!r}); got the study's own stream")
    target = _data_path(path)
    doc = json.loads(target.read_text())
    key = {"runs": run.base.runs, "seed": run.base.seed, "seed_stream": run.base.seed_stream}
    old = doc.get("confirmation") or {}
    tables = dict(old.get("tables", {})) if all(old.get(k) == v for k, v in key.items()) else {}
    for m in run.matches:
        tables[m.table] = {"configuration": m.configuration, "max_ratio": m.max_ratio,
                           "distance": m.distance, "rows_compared": m.used,
                           "within_1_5": m.within}
    order = list(doc["tables"])
    doc["confirmation"] = {
        "description": "Each table under its stored configuration on runs the search never "
                       "drew: the cases' seed_root() with the named seed_stream (a spawn key "
                       "of 2**31 or more). Written by 'dualarc study --as-published --save'.",
        **key,
        "tables": dict(sorted(tables.items(), key=lambda kv: order.index(kv[0])
                              if kv[0] in order else len(order))),
    }
    target.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")
    return target


class AsPublishedRun:
    """The as-published tables: per table the match under its stored configuration, and
    (where it misses the target) the envelope over the table's grid."""

    def __init__(self, base: StudyConfig, matches: list[TableMatch],
                 searches: dict[str, SearchResult], wall_s: float, quick: bool):
        self.base, self.matches, self.searches = base, matches, searches
        self.wall_s, self.quick = wall_s, quick

    @property
    def envelopes(self) -> dict[str, list[dict[str, Any]]]:
        """Per table that misses the factor 1.5: the row envelope over its grid."""
        return {t: r.envelope for t, r in self.searches.items()}

    @property
    def rows(self) -> list[dict[str, Any]]:
        return [r for m in self.matches for r in m.rows]

    def summary(self) -> list[dict[str, Any]]:
        return [{"table": m.table, "configuration": m.configuration, "distance": m.distance,
                 "max_ratio": m.max_ratio, "rows": m.used, "within_1_5": m.within,
                 "why": "" if m.table not in self.searches
                 else why_text(self.searches[m.table].coverage)}
                for m in self.matches]


def run_as_published(base: StudyConfig, *, tables: list[str] | None = None,
                     quick: bool = False, found: dict[str, dict[str, Any]] | None = None,
                     progress: Callable[[str], None] | None = None) -> AsPublishedRun:
    """Run each table under its stored configuration (``base`` gives runs and seed); for the
    tables that miss the factor 1.5, try the table's grid on ``min(runs, 5)`` runs and keep
    the row envelope.  The cases draw from ``base.seed_stream``, by default
    :data:`~.feasibility.CONFIRMATION_STREAM`: runs the search (the study's own stream)
    never drew, so a table within 1.5 here is confirmed out of sample."""
    t0 = time.perf_counter()
    if not base.seed_stream:
        base = replace(base, seed_stream=CONFIRMATION_STREAM)
    if quick:
        base = replace(base, runs=min(base.runs, 2))
    found = load_found() if found is None else found
    with _keep_flights():
        return _run_as_published(base, tables, quick, found, progress, t0)


def _run_as_published(base, tables, quick, found, progress, t0) -> AsPublishedRun:
    cache: dict = {}
    matches = []
    for table in tables or list(found):
        if table not in found:
            raise ValueError(f"no stored configuration for table {table!r}; stored: "
                             f"{sorted(found)}")
        if progress is not None:
            progress(f"table {table}: {describe(found[table]['hypotheses'])}")
        matches.append(evaluate(table, found[table]["hypotheses"], base, cache))
    searches = {}
    small = replace(base, runs=min(base.runs, 5))
    small_cache: dict = {}
    for m in matches:
        if not m.within:
            searches[m.table] = search_table(m.table, small, quick=quick, cache=small_cache,
                                             progress=progress)
    return AsPublishedRun(base, matches, searches, time.perf_counter() - t0, quick)


ULP = 2.0**-52


def roundoff_rows(match: TableMatch) -> list[dict[str, Any]]:
    """The rows of a table at round-off (thesis value below 1e-10), in units of 2^-52."""
    return [{"phase": r["phase"], "turbulence": r["turbulence"], "quantity": r["quantity"],
             "statistic": r["statistic"], "thesis_ulps": r["thesis"] / ULP,
             "ours_ulps": r["ours"] / ULP}
            for r in match.rows if 0 < r["thesis"] < 1e-10]


def shape_rows(match: TableMatch) -> list[dict[str, Any]]:
    """Per study, phase, turbulence and quantity of a table: max / mean of the thesis and of
    ours."""
    cells: dict[tuple, dict[str, dict[str, float]]] = {}
    for r in match.rows:
        key = (r["study"], r["phase"], r["turbulence"], r["quantity"])
        cells.setdefault(key, {})[r["statistic"]] = {"thesis": r["thesis"], "ours": r["ours"]}
    out = []
    for (study, phase, turb, quantity), c in cells.items():
        if "max_abs" in c and "mean_abs" in c and c["mean_abs"]["thesis"] > 0:
            out.append({"study": study, "phase": phase, "turbulence": turb,
                        "quantity": quantity,
                        "thesis_max_mean": c["max_abs"]["thesis"] / c["mean_abs"]["thesis"],
                        "ours_max_mean": c["max_abs"]["ours"] / c["mean_abs"]["ours"]
                        if c["mean_abs"]["ours"] > 0 else math.nan})
    return out


def _fmt(x: float) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        if not math.isfinite(x):
            return "n/a"
        return f"{x:.4g}"
    return str(x)


def _md_table(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> list[str]:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c, "")) for c in columns) + " |")
    return lines


def _write_csv(rows: list[dict[str, Any]], columns: tuple[str, ...], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in columns})


def _turbulence_lines(ratios: list[dict[str, Any]]) -> list[str]:
    """The rows whose turbulent / calm ratio no tried configuration gives (and how many)."""
    if not ratios:
        return []
    out = [r for r in ratios if not r["reached"]]
    lines = ["", f"Turbulent / calm: for {len(out)} of {len(ratios)} rows no tried "
                 "configuration comes within a factor 1.5 of the thesis's ratio of the "
                 "turbulent to the calm value (a pattern no configuration produces, whatever "
                 "the level)" + (":" if out else "."), ""]
    if out:
        lines += _md_table(out, ("study", "phase", "quantity", "statistic", "thesis_ratio",
                                 "tried_min", "tried_max"))
    return lines


def write_as_published(run: AsPublishedRun, folder: str | Path) -> Path:
    """``as_published.md`` (summary, every row, the envelopes), ``as_published.csv``,
    ``as_published_envelope.csv`` and ``as_published.json`` in ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lines = _as_published_head(run)
    if run.envelopes:
        lines += ["", "## Why a table misses the factor 1.5: every tried configuration", "",
                  "Per row, the smallest and largest value over every configuration of the "
                  "table's grid (computed in this run); where the thesis's value is outside "
                  "that range, no tested configuration produces it. within_1_5: how many "
                  "configurations bring the row within the factor 1.5; closest: the value "
                  "nearest the thesis's, its factor and its configuration. A table whose "
                  "every row some configuration reaches, but no one configuration all, asks "
                  "for incompatible configurations.", ""]
        for table, res in run.searches.items():
            lines += _envelope_lines(run, table, res)
    path = folder / "as_published.md"
    path.write_text("\n".join(lines) + "\n")
    _write_csv(run.rows, ROW_COLUMNS, folder / "as_published.csv")
    env_rows = [e for env in run.envelopes.values() for e in env]
    _write_csv(env_rows, ENVELOPE_COLUMNS, folder / "as_published_envelope.csv")
    (folder / "as_published.json").write_text(json.dumps(
        {"runs": run.base.runs, "seed": run.base.seed, "seed_stream": run.base.seed_stream,
         "quick": run.quick,
         "summary": run.summary(), "rows": run.rows, "envelopes": run.envelopes,
         "turbulence_ratios": {t: r.turbulence for t, r in run.searches.items()}},
        indent=1, default=str) + "\n")
    return path


def _as_published_head(run: AsPublishedRun) -> list[str]:
    """The title, the run's description, the summary and every row."""
    lines = ["# Chapter 4 as published: each table under its closest configuration", ""]
    if run.quick:
        lines += ["**QUICK run (smoke test): not for conclusions.**", ""]
    stream = (f"seed stream '{run.base.seed_stream}' (runs the search never drew)"
              if run.base.seed_stream else "the study's own seed stream (the search's)")
    lines += [f"{run.base.runs} Monte Carlo run(s) per case, seed {run.base.seed}, {stream}; "
              f"{run.wall_s:.0f} s. Configurations from dualarc/data/as_published.json "
              "(dualarc study as-published-search --save). Every value computed with the "
              "truth fed in is TRUTH-FED, as the thesis computed it. " + DISTANCE_TEXT + ".",
              "", "## Summary", ""]
    lines += ["why: for a table that misses the factor 1.5, what every configuration of its "
              "grid tried in this run (at most 5 runs per case) shows: the rows no "
              "configuration brings within 1.5, and the most rows one configuration brings "
              "within 1.5 at once.", ""]
    lines += _md_table(run.summary(), ("table", "configuration", "distance", "max_ratio",
                                       "rows", "within_1_5", "why"))
    lines += ["", "## Every row", ""]
    lines += ["ours: the mean over the runs; spread: their standard deviation (one run of "
              "another gust or noise draw differs from the mean by about that).", ""]
    lines += _md_table(run.rows, ("table", "study", "phase", "turbulence", "quantity",
                                  "statistic", "unit", "thesis", "ours", "spread", "ratio",
                                  "configuration"))
    return lines


def _envelope_lines(run: AsPublishedRun, table: str, res: SearchResult) -> list[str]:
    """One table's envelope over its grid, its turbulence ratios, and its round-off or its
    error shape."""
    env = res.envelope
    out = [e for e in env if not e["thesis_inside"]]
    lines = [f"### Table {table}: {why_text(res.coverage)}", "",
             f"{len(out)} of {len(env)} rows lie outside the range of every tried "
             f"configuration ({res.coverage['configurations']} tried).", ""]
    lines += _md_table(env, ENVELOPE_MD)
    lines += _turbulence_lines(res.turbulence)
    match = next(m for m in run.matches if m.table == table)
    tiny = roundoff_rows(match)
    if tiny:
        lines += ["", "Round-off: the values in units of the double-precision spacing "
                      "at 1 (2^-52 = 2.2e-16, here of an angle in degrees). Both the "
                      "thesis's and ours are a few to a few hundred units: the "
                      "arithmetic's last bits, whose ratio says nothing about the "
                      "method.", ""]
        lines += _md_table(tiny, ("phase", "turbulence", "quantity", "statistic",
                                  "thesis_ulps", "ours_ulps"))
    shape = shape_rows(match)
    if shape and not tiny:
        lines += ["", "The shape of the error: maximum / mean over the record, thesis "
                      "and ours (for white Gaussian noise over 1001 samples about 4; "
                      "for a uniform error 2; for a one-step lag of a smooth "
                      "manoeuvre about 4-5).", ""]
        lines += _md_table(shape, ("study", "phase", "turbulence", "quantity",
                                   "thesis_max_mean", "ours_max_mean"))
    lines.append("")
    return lines


def write_search(results: list[SearchResult], folder: str | Path, *, top: int = 5) -> Path:
    """``search.md`` (per table: the best ``top`` configurations, the default's distance, the
    envelope) and ``search.csv`` (every configuration's distance) in ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lines = ["# Which configuration comes closest to each published table", "",
             DISTANCE_TEXT + ".", ""]
    flat = []
    for r in results:
        lines += [f"## Table {r.table} ({len(r.ranking)} configurations)", ""]
        ranked = [{"rank": i + 1, "configuration": m.configuration, "distance": m.distance,
                   "max_ratio": m.max_ratio, "within_1_5": m.within}
                  for i, m in enumerate(r.ranking)]
        flat += [{"table": r.table, **x} for x in ranked]
        lines += _md_table(ranked[:top], ("rank", "configuration", "distance", "max_ratio",
                                          "within_1_5"))
        d = r.default
        lines += ["", f"Corrected default: distance {_fmt(d.distance)}, max factor "
                      f"{_fmt(d.max_ratio)}. Over every configuration: "
                      f"{why_text(r.coverage)}.", ""]
        lines += _md_table(r.best.rows, ("study", "phase", "turbulence", "quantity",
                                         "statistic", "thesis", "ours", "ratio"))
        lines += _turbulence_lines(r.turbulence)
        lines += ["", "Envelope over every configuration (within_1_5: how many configurations "
                      "bring the row within the factor 1.5; closest: the value nearest the "
                      "thesis's, and its configuration):", ""]
        lines += _md_table(r.envelope, ENVELOPE_MD)
        lines.append("")
    path = folder / "search.md"
    path.write_text("\n".join(lines) + "\n")
    _write_csv(flat, ("table", "rank", "configuration", "distance", "max_ratio",
                      "within_1_5"), folder / "search.csv")
    return path
