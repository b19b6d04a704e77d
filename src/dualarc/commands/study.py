"""``dualarc study`` (also ``dualarc`` with no command, the default job): regenerate the thesis's
Chapter 4 side by side with the published values and the honest estimators, and write a report
folder (index.html, report.md, tables/*.csv, figures/*.png, config.json); the cases run in
parallel, one process per core.

``study as-published-search`` looks for the ``ThesisHypotheses`` configuration closest to each
published table (``--save`` stores them), and ``study --as-published`` runs each published table
under its stored configuration (docs/study.md, "Chapter 4 as the thesis ran it").
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from .. import __version__
from ..outputs import Staging, check_out
from ..progress import Progress
from .common import (
    EXIT_OK,
    ConfigError,
    add_out_args,
    check_int,
    emit_json,
    local_executor,
    make_progress,
)

__all__ = ["DEFAULT_RUNS", "add_parser", "run"]

#: Monte Carlo runs per case unless --runs or --config says otherwise.
DEFAULT_RUNS = 20

_EPILOG = ("studies:\n"
           "  nominal      Phases I-III with and without turbulence (default)\n"
           "  sensitivity  gyro bias 0.2-10 deg/s by slope 0-1 deg/s/hr "
           "(Tables 4.10-4.25)\n"
           "  sensors      alternative noise and ADXRS450/ADXL326 studies A-C "
           "(Tables 4.26-4.36)\n"
           "  extended     Phase III extended to 50 s (Figure 4.69)\n"
           "  all          every study above\n"
           "  as-published-search  which ThesisHypotheses configuration comes closest "
           "to each\n"
           "               published table (--save: store them for --as-published)\n"
           "--as-published runs each published table under its stored closest "
           "configuration\n(docs/study.md, 'Chapter 4 as the thesis ran it').\n")


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``study`` sub-command (with the ``common`` options) to ``subparsers``."""
    st = subparsers.add_parser(
        "study", parents=[common],
        help="the thesis's feasibility study (Chapter 4) with an HTML report",
        description="Regenerate the thesis's Chapter 4 side by side with the published values "
                    "and the honest estimators, and write a report folder (index.html, "
                    "report.md, tables/*.csv, figures/*.png, config.json).  Cases run in "
                    "parallel, one process per core.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=_EPILOG)
    st.add_argument("which", nargs="?", default="nominal",
                    choices=("nominal", "sensitivity", "sensors", "extended", "all",
                             "as-published-search"),
                    help="which study (default: nominal)")
    st.add_argument("--as-published", action="store_true",
                    help="run each published table under the configuration found closest "
                         "to it (dualarc/data/as_published.json), not the corrected study")
    st.add_argument("--tables", default=None, metavar="4.8,4.43",
                    help="--as-published / as-published-search: only these published tables "
                         "(comma-separated ids of thesis_results.csv; default: all)")
    st.add_argument("--save", action="store_true",
                    help="as-published-search: rewrite the shipped as_published.json with "
                         "the configurations found; --as-published: store the run as their "
                         "out-of-sample confirmation (its 'confirmation' block)")
    st.add_argument("--runs", type=int, default=None,
                    help=f"Monte Carlo runs per case (default: {DEFAULT_RUNS})")
    st.add_argument("--seed", type=int, default=None, help="random seed (default: 0)")
    add_out_args(st, "dualarc-report", "report folder")
    st.add_argument("--quick", action="store_true",
                    help="a short version for smoke tests (few runs, small grids)")
    st.add_argument("--config", type=Path, default=None, metavar="FILE.toml",
                    help="TOML file overriding any StudyConfig field ([study] table)")
    st.add_argument("--no-peers", action="store_true",
                    help="skip the peer filters (by default every installed one runs on the "
                         "nominal study's logs: gyro-only, Madgwick, Mahony, ahrs EKF, Fusion, "
                         "VQF; extra 'peers')")
    st.add_argument("--plant", default=None, choices=("builtin", "jsbsim"),
                    help="truth plant: the thesis aircraft (default) or JSBSim's f16 "
                         "(extra 'jsbsim')")
    st.add_argument("--workers", type=int, default=None,
                    help="processes (default: one per core; 1: everything in this process)")
    st.add_argument("--no-progress", action="store_true", help="no progress output (as -q)")
    return st


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc study`` (the corrected studies, or the as-published path); returns the
    exit code."""
    check_int("--runs", args.runs, 1)
    check_int("--seed", args.seed, 0)
    check_int("--workers", args.workers, 1)
    check_out(args.out, force=args.force)
    Staging(args.out, command="study").check_free(["index.html", "report.md", "config.json"])
    cfg = _study_config(args)
    progress = make_progress(args)
    if args.which == "as-published-search" or args.as_published:
        return _run_as_published(args, cfg, progress)
    return _run_studies(args, cfg, progress)


# --------------------------------------------------------------------------- the studies


def _study_config(args: argparse.Namespace) -> Any:
    """The ``StudyConfig`` of the run: the defaults, the --config file, then the flags; a bad
    value fails here (a usage error naming the file's key) before anything is computed."""
    from ..studies import study as S

    replace = dataclasses.replace
    try:  # the file named, and the key: a usage error before anything is computed
        cfg = S.load_config(args.config, S.StudyConfig(runs=DEFAULT_RUNS))
    except ValueError as exc:
        raise ConfigError(str(exc).replace("field '", "key '")) from None
    if args.runs is not None:
        cfg = replace(cfg, runs=args.runs)
    if args.seed is not None:
        cfg = replace(cfg, seed=args.seed)
    if args.plant is not None:
        cfg = replace(cfg, plant=args.plant)
    if cfg.plant == "jsbsim":
        from ..plant.jsbsim_plant import jsbsim_available

        if not jsbsim_available():
            raise ImportError("--plant jsbsim needs the optional package jsbsim: pip install "
                              "jsbsim (or dualarc[jsbsim])")
    try:  # a bad value of a --config file fails now, naming the file and its key
        cfg.cases("nominal")
    except (ValueError, TypeError) as exc:
        where = f"--config {args.config}: " if args.config else ""
        raise ConfigError(f"{where}{exc}".replace("argument '", "key '")) from None
    if not args.no_peers and not cfg.peers:
        from ..estimators.peers import available_peers

        cfg = replace(cfg, peers=tuple(available_peers()))
    return cfg


def _runs_used(study_run: Any, cfg: Any) -> int:
    """The Monte Carlo runs per case a study actually used (``--quick`` may use fewer than
    ``cfg.runs``; the largest, where cases differ)."""
    return max((int(c.config.runs) for c in study_run.cases), default=int(cfg.runs))


def _study_lines(study_run: Any, index: Path, cfg: Any, quick: bool, wall: float,
                 workers: int) -> list[str]:
    from ..studies.summary import headline

    h = headline(study_run)
    cases = len(study_run.cases)
    runs = _runs_used(study_run, cfg)
    lines = [f"dualarc {__version__}: {study_run.title}: {cases} cases x {runs} runs in "
             f"{wall:.0f} s on {workers} process(es)"
             + ("; QUICK smoke test, not for conclusions" if quick else "")]
    lines.append(f"  finding:     {h['finding']}")
    if h.get("thesis"):
        lines.append(f"  truth-fed:   {h['thesis']['text']}")
    if h.get("best_honest"):
        lines.append(f"  best honest: {h['best_honest']['text']}")
    lines.append(f"  report:      {index}")
    return lines


def _print_timings(name: str, study_run: Any) -> None:
    """-v: where the time of one study went (on stderr)."""
    for key, sec in study_run.timings.items():
        print(f"  {name} {key}: {sec:.1f} s (summed over processes)"
              if key != "total_s" else f"  {name} cases: {sec:.1f} s wall",
              file=sys.stderr)


def _run_studies(args: argparse.Namespace, cfg: Any, progress: Progress) -> int:
    """The corrected studies named by ``args.which``, each with its report."""
    from ..report.render import write_report
    from ..studies import study as S
    from ..studies.summary import headline

    which = ("nominal", "sensitivity", "sensors", "extended") if args.which == "all" else (
        args.which,)
    runners = {"nominal": S.run_nominal, "sensitivity": S.run_sensitivity,
               "sensors": S.run_sensor_studies, "extended": S.run_extended}
    t0 = time.perf_counter()
    summaries = []
    lines: list[str] = []
    with local_executor(args.workers) as executor, Staging(args.out, command="study") as stage:
        for name in which:
            study_run = runners[name](cfg, quick=args.quick, progress=progress, executor=executor)
            progress.done()
            rel = Path(".") if len(which) == 1 else Path(name)
            write_report(study_run, stage.folder / rel, executor=executor, progress=progress)
            progress.done()
            index = args.out / rel / "index.html"
            wall = time.perf_counter() - t0
            summaries.append({"study": name, "title": study_run.title, "report": str(index),
                              "cases": len(study_run.cases),
                              "runs": _runs_used(study_run, cfg),
                              "quick": bool(args.quick), "wall_s": wall,
                              **headline(study_run)})
            if args.verbose:  # -v: where the time went
                _print_timings(name, study_run)
            if name == "nominal":
                lines += _study_lines(study_run, index, cfg, args.quick, wall, executor.workers)
            else:
                lines += [f"dualarc {__version__}: {study_run.title}: "
                          f"{len(study_run.cases)} cases in {wall:.0f} s", f"  report: {index}"]
        stage.commit(prune=True)
    if args.json:
        emit_json({"command": "study", "version": __version__, "workers": executor.workers,
                   "total_wall_s": time.perf_counter() - t0,
                   "studies": summaries})
    else:
        for line in lines:
            print(line)
    return EXIT_OK


# --------------------------------------------------------------------------- as published


def _as_published_tables(args: argparse.Namespace) -> list[str] | None:
    """Check the as-published options; the published tables of --tables (None: all)."""
    if args.as_published and args.which not in ("nominal", "as-published-search"):
        raise ConfigError("--as-published runs the published tables; give no study name "
                          f"(got {args.which!r})")
    if args.save and not (args.which == "as-published-search" or args.as_published):
        raise ConfigError("--save belongs to 'study as-published-search' and "
                          "'study --as-published'")
    if args.save and args.quick:
        raise ConfigError("--save stores the shipped configurations or their confirmation: "
                          "not from a --quick smoke test")
    if not args.tables:
        return None
    from ..studies.published_search import searchable_tables

    tables = [t.strip() for t in args.tables.split(",") if t.strip()]
    bad = sorted(set(tables) - set(searchable_tables()))
    if bad:
        raise ConfigError(f"--tables: unknown table(s) {bad}; known: "
                          f"{', '.join(searchable_tables())}")
    return tables


def _search(args: argparse.Namespace, cfg: Any, tables: list[str] | None, progress: Progress,
            folder: Path) -> tuple[Path, Path | None, list[dict[str, Any]]]:
    """``study as-published-search``: the report, the saved file (--save) and one summary row
    per published table."""
    from ..studies import as_published as A
    from ..studies.published_search import why_text

    base = dataclasses.replace(cfg, runs=1 if args.quick else (
        args.runs if args.runs is not None else A.SEARCH_RUNS))
    results = A.run_search(base, tables, quick=args.quick, progress=progress)
    progress.done()
    report = A.write_search(results, folder)
    saved = A.save_found(results, base) if args.save else None
    summary = [{"table": r.table, "configuration": r.best.configuration,
                "distance": r.best.distance, "max_ratio": r.best.max_ratio,
                "within_1_5": r.best.within, "tried": len(r.ranking),
                "why": "" if r.best.within else why_text(r.coverage)}
               for r in results]
    return report, saved, summary


def _print_as_published(args: argparse.Namespace, summary: list[dict[str, Any]], wall: float,
                        saved: Path | None, path: Path) -> None:
    what = ("search: closest configuration per published table"
            if args.which == "as-published-search" else "Chapter 4 as published")
    print(f"dualarc {__version__}: {what}, {len(summary)} tables in {wall:.0f} s"
          + ("; QUICK smoke test, not for conclusions" if args.quick else ""))
    for t in summary:
        print(f"  {t['table']:>6}: max factor {t['max_ratio']:.3g}, distance "
              f"{t['distance']:.3g}{'' if t['within_1_5'] else '  (misses 1.5)'}: "
              f"{t['configuration']}")
        if t.get("why"):
            print(f"          why: {t['why']}")
    if saved is not None:
        print(f"  saved:  {saved}")
    print(f"  report: {path}")


def _run_as_published(args: argparse.Namespace, cfg: Any, progress: Progress) -> int:
    """``study as-published-search`` (the search) and ``study --as-published`` (the stored
    configurations run): Markdown, CSV and JSON in ``--out``."""
    from ..studies import as_published as A

    tables = _as_published_tables(args)
    t0 = time.perf_counter()
    with Staging(args.out, command="study") as stage:
        if args.which == "as-published-search":
            report, saved, summary = _search(args, cfg, tables, progress, stage.folder)
        else:
            published = A.run_as_published(cfg, tables=tables, quick=args.quick,
                                           progress=progress)
            progress.done()
            report = A.write_as_published(published, stage.folder)
            saved = A.save_confirmation(published) if args.save else None
            summary = published.summary()
        stage.commit(prune=True)
    wall = time.perf_counter() - t0
    path = args.out / report.name
    if args.json:
        emit_json({"command": "study", "version": __version__, "which": (
            args.which if args.which == "as-published-search" else "as-published"),
            "total_wall_s": wall, "report": str(path), "saved": str(saved) if saved else None,
            "tables": summary})
        return EXIT_OK
    _print_as_published(args, summary, wall, saved, path)
    return EXIT_OK
