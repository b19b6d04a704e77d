"""``dualarc sweep NAME``: run (or resume) a built-in Monte Carlo sweep.

Registered in :mod:`dualarc.cli` with :func:`add_sweep_parser` and dispatched to
:func:`cmd_sweep`.  Inches and degrees appear only here (printing); the sweep itself is SI.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .. import __version__
from ..progress import Progress

__all__ = ["add_sweep_parser", "cmd_sweep"]

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

#: The built-in sweeps (``dualarc.scale.sweep.BUILTIN_SWEEPS``, listed here so that building
#: the parser loads nothing heavy; a test checks the two agree).
SWEEP_NAMES_HELP = {
    "arc_count": "accelerometers per arc 3, 5, ..., 25 (Phase III, severe turbulence)",
    "arc_radius": "arc radius 1, 2, 3, 4, 6, 8, 12 in (Phase III, severe turbulence)",
    "sensor_grade": "every sensor preset (Phase III, severe turbulence)",
    "turbulence_level": "calm, light, moderate, severe turbulence (Phase III)",
    "estimator_mode": "thesis pipeline and MEKF modes on Phases I-III, calm and severe",
    "array_rate_sensor": "the array as a rate sensor: radius 3 in to 4 m by sensor grade "
                         "(Phase III, calm)",
}


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` sub-command to ``subparsers`` (from ``add_subparsers``)."""
    names = tuple(SWEEP_NAMES_HELP)
    p = subparsers.add_parser(
        "sweep", help="Monte Carlo sweeps (arc count, radius, sensors, turbulence, estimators)",
        description="Run a built-in sweep: every cell x --runs seeded Monte Carlo runs, one "
                    "tidy table (one row per run and metric: results.csv / results.parquet) "
                    "and a summary with 95% confidence intervals (summary.csv).  Re-running "
                    "the same command resumes an interrupted sweep.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="sweeps:\n" + "".join(f"  {n:17s}{SWEEP_NAMES_HELP[n]}\n" for n in names)
        + "\nexamples:\n"
          "  dualarc sweep arc_count --runs 50\n"
          "  dualarc sweep arc_radius --quick --out /tmp/radius\n"
          "  dualarc sweep sensor_grade --scheduler tcp://10.0.0.5:8786 --format parquet\n")
    p.add_argument("name", choices=names, metavar="NAME",
                   help="built-in sweep: " + ", ".join(names))
    p.add_argument("--runs", type=int, default=None,
                   help="Monte Carlo runs per cell (default: 20; --quick: 2)")
    p.add_argument("--seed", type=int, default=0, help="sweep seed (default: 0)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: ./dualarc-sweeps/NAME); an existing sweep "
                        "there is resumed; a non-empty folder that is not a sweep is refused "
                        "unless --force")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty --out folder that holds no sweep (only the "
                        "sweep's own files are written; nothing else is deleted)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on the Dask cluster at this scheduler address (extra 'dask'); "
                        "default: local processes")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: one per core; 1: in this process)")
    p.add_argument("--quick", action="store_true",
                   help="a short version for smoke tests (few cells, 2 runs)")
    p.add_argument("--format", default="csv", choices=("csv", "parquet"),
                   help="table format: csv (default) or parquet (also writes the CSV; "
                        "needs pyarrow)")
    p.add_argument("--block", type=int, default=None,
                   help="runs per stored block (default: min(runs, 20))")
    p.add_argument("--histories", action="store_true",
                   help="also save every run's time histories (large)")
    p.add_argument("--plant", default="builtin", choices=("builtin", "jsbsim"),
                   help="truth plant: the thesis aircraft (default) or JSBSim's f16 "
                        "(extra 'jsbsim')")
    p.add_argument("--no-progress", action="store_true", help="no progress output")
    return p


def _usage(msg: str) -> int:
    print(f"dualarc: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def _print_summary(name: str, result) -> None:
    from .summary import TRUTH_FED_NOTE, is_truth_fed, marked_estimator
    from .sweep import summarise_arc_count, summarise_arc_radius

    if name == "arc_count":
        print(summarise_arc_count(result).format())
        return
    if name == "arc_radius":
        print(summarise_arc_radius(result).format())
        return
    rows = [r for r in result.summary if r["statistic"] == "rmse"
            and r["quantity"] in ("pitch_error", "roll_error")]
    keyed: dict[tuple, dict] = {}
    for r in rows:
        k = (r["scenario"], r["turbulence_level"], r["sensors"], marked_estimator(r))
        keyed.setdefault(k, {})[r["quantity"]] = r
    w = max([18, *(len(k[3]) for k in keyed)])
    head = (f"{'scenario':8s} {'turbulence':10s} {'sensors':20s} {'estimator':{w}s} "
            f"{'pitch rmse (deg)':>20s} {'roll rmse (deg)':>20s} {'n':>4s}")
    print(head)
    print("-" * len(head))
    for (sc, tl, se, est), q in keyed.items():
        def fmt(r) -> str:
            if r is None or not math.isfinite(r["mean"]):
                return f"{'nan':>20s}"
            half = r["ci95_high"] - r["mean"]
            return f"{r['mean']:.4g} +/- {half:.2g}".rjust(20)
        n = min(int(r["n"]) for r in q.values())
        print(f"{sc:8s} {tl:10s} {se:20s} {est:{w}s} {fmt(q.get('pitch_error'))} "
              f"{fmt(q.get('roll_error'))} {n:4d}")
    if any(is_truth_fed(r) for r in rows):
        print(TRUTH_FED_NOTE)


def _sweep_usage(args: argparse.Namespace) -> str | None:
    """What is wrong with the ``sweep`` arguments (a usage error), or None."""
    from .executors import check_scheduler_address

    if args.runs is not None and args.runs < 1:
        return f"--runs must be at least 1; got {args.runs}"
    if args.seed < 0:
        return f"--seed must be non-negative; got {args.seed}"
    if args.workers is not None and args.workers < 1:
        return f"--workers must be at least 1; got {args.workers}"
    if args.block is not None and args.block < 1:
        return f"--block must be at least 1; got {args.block}"
    if args.scheduler is not None:
        try:
            check_scheduler_address(args.scheduler)
        except ValueError as exc:
            return f"--scheduler: {exc}"
        if args.workers is not None:
            return "--workers applies to local processes; the Dask cluster sets its own"
    return None


def _sweep_spec(args: argparse.Namespace):
    """The built-in sweep ``args.name`` with the command line's seed, runs and plant."""
    from .sweep import BUILTIN_SWEEPS

    kw = {"seed": args.seed, "quick": args.quick}
    if args.runs is not None:
        kw["runs"] = args.runs
    if getattr(args, "plant", "builtin") != "builtin":
        from ..studies.feasibility import CaseConfig

        kw["base"] = CaseConfig(plant=args.plant)
    return BUILTIN_SWEEPS[args.name](**kw)


def _sweep_executor(args: argparse.Namespace):
    """The executor the command line asks for, or the exit code when it cannot start."""
    from .executors import make_executor

    try:
        return make_executor(args.workers, args.scheduler)
    except ImportError as exc:
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except OSError as exc:
        print(f"dualarc: error: cannot reach the Dask scheduler {args.scheduler}: {exc}",
              file=sys.stderr)
        return EXIT_ERROR


def _sweep_run(args: argparse.Namespace, spec, out: Path, executor, progress: Progress,
               force: bool):
    """:func:`run_sweep` on the command line's options: its result, or the exit code of an
    interruption (the finished blocks kept) or an error."""
    from .sweep import run_sweep

    try:
        with executor:
            return run_sweep(spec, out, executor=executor, progress=progress,
                             block=args.block, histories=args.histories, format=args.format,
                             force=force)
    except KeyboardInterrupt:
        progress.done()
        print(f"dualarc: interrupted; finished blocks are kept in {out}: run the same command "
              "again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ImportError as exc:
        progress.done()
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except (ValueError, TypeError, RuntimeError, OSError) as exc:
        progress.done()
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_ERROR


def _print_sweep(args: argparse.Namespace, spec, executor, result) -> None:
    """The finished sweep's report: what ran, its summary, its tables and its notes."""
    cells = spec.n_cells
    print(f"dualarc {__version__}: sweep {spec.name}: {cells} cell(s) x {spec.runs} run(s) on "
          f"{executor.describe()}: {result.blocks_computed} block(s) computed, "
          f"{result.blocks_skipped} resumed, {result.wall_s:.1f} s")
    if args.quick:
        print("  QUICK run (smoke test): few cells and runs; not for conclusions.")
    _print_summary(args.name, result)
    print(f"  results: {result.results_csv}")
    if result.results_parquet is not None:
        print(f"  results: {result.results_parquet}")
    print(f"  summary: {result.summary_csv}")
    for note in result.notes[:10]:
        print(f"  note: {note}")
    if len(result.notes) > 10:
        print(f"  ... and {len(result.notes) - 10} more note(s)")


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the ``sweep`` sub-command; returns the exit code (0 ok, 1 error, 2 usage,
    130 interrupted: rerun the same command to resume)."""
    from .store import check_target

    problem = _sweep_usage(args)
    if problem is not None:
        return _usage(problem)
    try:
        spec = _sweep_spec(args)
    except ValueError as exc:
        return _usage(str(exc))
    out = args.out if args.out is not None else Path("dualarc-sweeps") / args.name
    force = bool(getattr(args, "force", False))
    try:
        check_target(out, force=force)  # before any executor starts or anything runs
    except ValueError as exc:
        print(f"dualarc: error: --out: {exc}", file=sys.stderr)
        return EXIT_ERROR
    progress = Progress(not args.no_progress)
    executor = _sweep_executor(args)
    if isinstance(executor, int):
        return executor
    result = _sweep_run(args, spec, out, executor, progress, force)
    if isinstance(result, int):
        return result
    progress.done()
    _print_sweep(args, spec, executor, result)
    return EXIT_OK
