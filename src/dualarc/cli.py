"""Command line: ``dualarc`` (also ``python -m dualarc``).

With no sub-command it runs the main job on its built-in default: the feasibility study
(``dualarc study``: thesis Chapter 4 regenerated beside the published values, with the honest
estimators), written to ``dualarc-report/``.

Exit codes: 0 success, 1 a failed run (including an input file that is missing or cannot be
read), 2 a usage error (a bad option or value, an unusable ``--out``), 130 interrupted (Ctrl-C;
no traceback, no partial output file).  Every command takes ``-q`` (no progress), ``-v`` (more
detail; tracebacks of failures) and ``--json`` (a machine-readable summary on stdout instead of
the text).  Output folders follow :mod:`dualarc.outputs`.

Degrees, feet, knots and g appear only here, at the edge; everything inside is SI.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import re
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .outputs import OutputError, Staging, check_out
from .progress import Progress
from .units import G0, to_deg, to_ft, to_kt

DEFAULT_RUNS = 20
EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

COMMANDS = ("simulate", "measure", "trim", "study", "estimate", "design", "sweep")
#: Scenario and sensor-preset names (those of :mod:`dualarc.plant.scenarios` and
#: :mod:`dualarc.sensors.errors`, listed here so that building the parser loads nothing heavy;
#: ``tests/test_cli.py`` checks they agree).
SCENARIOS = ("phase1", "phase2", "phase3", "turn60", "turn30")
SENSOR_PRESETS = ("thesis", "table-4.26", "adxrs450-adxl326-a", "adxrs450-adxl326-b",
                  "adxrs450-adxl326-c", "table-4.7")
GLOBAL_FLAGS = ("-q", "--quiet", "-v", "--verbose", "--json")
#: The ISA model of the plant covers 0 to 20,000 m.
MAX_ALTITUDE_FT = 65_616.0


class UsageError(Exception):
    """A bad option or value: exit code 2."""


class ConfigError(UsageError):
    """A bad value in a --config file (its message names the file's key, not a flag)."""


# --------------------------------------------------------------------------- parser


def _common() -> argparse.ArgumentParser:
    c = argparse.ArgumentParser(add_help=False)
    g = c.add_argument_group("output")
    g.add_argument("-q", "--quiet", action="store_true",
                   help="no progress output (errors and the result only)")
    g.add_argument("-v", "--verbose", action="store_true",
                   help="more detail, and the traceback of a failure")
    g.add_argument("--json", action="store_true",
                   help="print a machine-readable JSON summary on stdout instead of the text")
    return c


def _out_args(p: argparse.ArgumentParser, default: str, what: str) -> None:
    p.add_argument("--out", type=Path, default=Path(default),
                   help=f"{what} (default: ./{default}); a folder dualarc did not make must "
                        "be empty, or given with --force")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty --out folder that dualarc did not make "
                        "(other files there are left alone)")


def _parser() -> argparse.ArgumentParser:
    common = _common()
    p = argparse.ArgumentParser(
        prog="dualarc",
        description=(
            "Attitude and rate-gyro-bias estimation with a dual-arc accelerometer array.\n"
            "Run with no arguments for the default job: the feasibility study and its report."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  dualarc                               default job: the feasibility study\n"
            "  dualarc study --quick --out /tmp/r    a short smoke-test study\n"
            "  dualarc study sensitivity --runs 5    bias magnitude x slope study\n"
            "  dualarc simulate --scenario phase1 --turbulence none   Phase I, calm air\n"
            "  dualarc simulate --scenario turn60 --seed 7 --out runs/\n"
            "  dualarc measure runs/turn60-severe-seed7.npz --out runs/   its sensor log\n"
            "  dualarc estimate runs/turn60-severe-seed7-thesis-seed0-log.npz\n"
            "  dualarc trim --density thesis         trim with the thesis's air density\n"
            "  dualarc estimate flight.csv           attitude from a recorded log\n"
            "  dualarc design --radius-in 6          array observability and bounds\n"
            "  dualarc sweep arc_count --runs 5      Monte Carlo sweep of sensors per arc\n"
            "  dualarc estimate $DUALARC_SHARED_DATA/broad/02_undisturbed_slow_rotation_B.hdf5\n"
            "\n"
            "exit codes: 0 ok, 1 the run failed, 2 usage error, 130 interrupted\n"
        ),
    )
    p.add_argument("--version", action="version", version=f"dualarc {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("simulate", parents=[common],
                       help="fly a thesis manoeuvre and write its truth record (.npz)",
                       description="Fly a manoeuvre of the thesis aircraft and write its truth "
                                   "record (<name>.npz, read by `dualarc measure`) and a "
                                   "summary (<name>-summary.json); <name> is "
                                   "SCENARIO-TURBULENCE-seedSEED, with the run count and "
                                   "duration when not the default.")
    s.add_argument("--scenario", default="phase3", choices=SCENARIOS,
                   help="manoeuvre: phase1, phase2, phase3 (the thesis's 10 s manoeuvres), "
                        "turn60, turn30 (100 s level turns at 60 or 30 deg of bank) "
                        "(default: phase3)")
    s.add_argument("--turbulence", default="severe",
                   choices=("none", "light", "moderate", "severe"),
                   help="MIL-F-8785C turbulence level, von Karman, L = 2500 ft "
                        "(default: severe, as the thesis; 'none' for calm air)")
    s.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    s.add_argument("--runs", type=int, default=1, help="Monte Carlo runs (default: 1)")
    s.add_argument("--duration", type=float, default=None,
                   help="seconds, a multiple of the 0.01 s step (default: the scenario's: "
                        "10 s, turns 100 s)")
    _out_args(s, "dualarc-out", "output folder")

    m = sub.add_parser("measure", parents=[common],
                       help="simulate the sensors along a trajectory: a sensor log (.npz) for "
                            "`dualarc estimate`",
                       description="Simulate the sensors (rate gyro, centre triad, the arc "
                                   "accelerometers, air data, GNSS velocity) along a "
                                   "trajectory written by `dualarc simulate`, and write the "
                                   "sensor log <traj>-<spec>-seed<S>-log.npz that "
                                   "`dualarc estimate` reads.")
    m.add_argument("trajectory", type=Path, metavar="TRAJ",
                   help="trajectory file written by `dualarc simulate` (.npz)")
    m.add_argument("--spec", default="thesis", choices=SENSOR_PRESETS,
                   help="sensor error preset (default: thesis, Tables 4.7 and 4.26-4.32)")
    m.add_argument("--seed", type=int, default=0, help="random seed of the sensor noise "
                                                     "(default: 0)")
    _out_args(m, "dualarc-out", "output folder")

    t = sub.add_parser("trim", parents=[common], help="trim the thesis aircraft and print "
                                                      "the result")
    t.add_argument("--airspeed-kt", type=float, default=300.0, help="true airspeed (kt; "
                                                                    "default: 300)")
    t.add_argument("--altitude-ft", type=float, default=20000.0,
                   help=f"altitude (ft, 0 to {MAX_ALTITUDE_FT:,.0f}; default: 20,000)")
    t.add_argument("--density", default="isa", choices=("isa", "thesis"),
                   help="air density model (default: isa)")

    st = sub.add_parser(
        "study", parents=[common],
        help="the thesis's feasibility study (Chapter 4) with an HTML report",
        description="Regenerate the thesis's Chapter 4 side by side with the published values "
                    "and the honest estimators, and write a report folder (index.html, "
                    "report.md, tables/*.csv, figures/*.png, config.json).  Cases run in "
                    "parallel, one process per core.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="studies:\n"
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
                         "the configurations found")
    st.add_argument("--runs", type=int, default=None,
                    help=f"Monte Carlo runs per case (default: {DEFAULT_RUNS})")
    st.add_argument("--seed", type=int, default=None, help="random seed (default: 0)")
    _out_args(st, "dualarc-report", "report folder")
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

    e = sub.add_parser(
        "estimate", parents=[common],
        help="estimate attitude and gyro bias from a sensor log (CSV, NPZ, BROAD HDF5, PX4 "
             "ULog)",
        description="Estimate attitude and gyro bias from a sensor log (.csv, .npz, BROAD "
                    ".hdf5/.h5, PX4 .ulg) with the composable error-state filter "
                    "(dualarc.estimators.filter): by default it fuses every aiding source "
                    "the log holds (GNSS velocity, else air data, else the accelerometer "
                    "alone, with rest and turn detection; the magnetometer's heading when "
                    "there is one).  Writes <stem>-estimate.npz, "
                    "<stem>-metrics.json (with the filter's health record) and "
                    "<stem>-estimate.png (<stem>-2-... when another log of the same stem "
                    "already wrote there).  A log of more than 2,000,000 samples runs in "
                    "chunks, in bounded memory, into <stem>-estimate/ (.npy files that open "
                    "memory-mapped), its metrics on at most 1,000,000 samples per run, no "
                    "plot.")
    e.add_argument("log", type=Path, help="sensor log file")
    e.add_argument("--mode", default="auto", choices=("auto", "gravity", "gnss", "thesis"),
                   help="aiding: auto (every source the log holds; default), gravity from "
                        "the accelerometers, GNSS velocity, or the thesis pipeline fed the "
                        "true attitude (TRUTH-FED, simulated logs only)")
    e.add_argument("--acceleration", default="none", choices=("none", "air-data",
                                                                 "reference"),
                   help="vehicle-acceleration model in gravity mode: none, air-data "
                        "(airspeed, alpha, beta), or reference (the simulation's true "
                        "acceleration, TRUTH-FED) (default: none)")
    e.add_argument("--no-magnetometer", action="store_true",
                   help="do not use the log's magnetometer (by default a log with one gets "
                        "a heading from it, with magnetic disturbance rejection)")
    e.add_argument("--vehicle", default=None, choices=("generic", "aircraft"),
                   help="vehicle dynamics for the flight-regime logic (default: the log's "
                        "metadata 'vehicle', else generic)")
    e.add_argument("--gravity", type=float, default=None, metavar="M_S2",
                   help="local gravity magnitude (m/s^2, 9.0 to 10.5); default: the log's "
                        "metadata 'gravity_m_s2', else 9.80665")
    e.add_argument("--gyro-sample", default=None, choices=("instantaneous", "interval-mean"),
                   help="what a gyro sample is: the rate at its time stamp, or the mean rate "
                        "over the interval ending there (integrating IMUs, PX4); default: "
                        "the log's metadata 'gyro_sample', else interval-mean")
    e.add_argument("--allow-missing", action="store_true",
                   help="CSV logs: accept empty or nan cells in the gyro, accelerometer, "
                        "array and air-data columns (missing samples)")
    e.add_argument("--ignore-unknown-columns", action="store_true",
                   help="CSV logs: ignore columns the sensor-log format does not define "
                        "(docs/sensor-log.md) instead of refusing the file")
    _out_args(e, "dualarc-out", "output folder")
    e.add_argument("--no-plot", action="store_true", help="do not write the PNG plot")
    e.add_argument("--gyro-noise", type=float, default=None, metavar="DEG_S",
                   help="gyro white noise per sample (deg/s); default: the log's metadata "
                        "(BROAD: measured at rest), else 0.29 deg/s")
    e.add_argument("--accel-noise", type=float, default=None, metavar="M_S2",
                   help="accelerometer white noise per sample (m/s^2); default: the log's "
                        "metadata, else 0.04 m/s^2")
    from .design.cli import add_design_parser
    from .scale.cli import add_sweep_parser

    add_design_parser(sub, parents=[common])
    sw = add_sweep_parser(sub)
    # dualarc.scale.cli has no -q / -v / --json of its own: the dispatch below provides them
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    sw.add_argument("-v", "--verbose", action="store_true",
                    help="the traceback of a failure")
    sw.add_argument("--json", action="store_true",
                    help="print a machine-readable JSON summary (summary.csv) on stdout")
    return p


# --------------------------------------------------------------------------- helpers

#: Library argument names and the CLI flags they come from, for error messages.
_FLAGS = {"seed": "--seed", "runs": "--runs", "duration": "--duration", "airspeed":
          "--airspeed-kt", "altitude": "--altitude-ft", "gyro_noise": "--gyro-noise",
          "accel_noise": "--accel-noise", "gravity": "--gravity", "n_per_arc": "--n-per-arc",
          "radius": "--radius-in", "noise": "--noise-g", "rate_hz": "--rate-hz",
          "workers": "--workers"}


def _flagify(message: str) -> str:
    """Name CLI flags, not library arguments, in a library's error message; offer only fixes
    the CLI has."""
    def repl(m: re.Match) -> str:
        flag = _FLAGS.get(m.group(1))
        return flag if flag else m.group(0)

    msg = re.sub(r"argument '(\w+)'", repl, str(message))
    msg = msg.replace("(or pass unknown_columns='ignore')",
                      "(or rerun with --ignore-unknown-columns)")
    msg = msg.replace("missing samples are accepted only with metadata['allow_missing'] = True",
                      "missing samples are accepted with --allow-missing (CSV logs), or "
                      "\"allow_missing\": true in the log's sidecar <log>.metadata.json")
    msg = msg.replace("pass geometry= or put the geometry in",
                      "put the array geometry in")
    return msg


def _check_int(flag: str, value: int | None, low: int) -> None:
    if value is not None and value < low:
        what = "non-negative" if low == 0 else f"at least {low}"
        raise UsageError(f"{flag} must be {what}; got {value}")


def _check_float(flag: str, value: float | None, *, positive: bool = True, low=None,
                 high=None, unit: str = "") -> None:
    if value is None:
        return
    u = f" {unit}" if unit else ""
    if not math.isfinite(value):
        raise UsageError(f"{flag} must be a finite number; got {value}")
    if positive and not value > 0.0:
        raise UsageError(f"{flag} must be positive; got {value:g}{u}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise UsageError(f"{flag} must be between {low:g} and {high:g}{u}; got {value:g}{u}")


def _emit_json(data: dict[str, Any]) -> None:
    from .outputs import json_ready as _jsonable

    print(json.dumps(_jsonable(data), indent=2, allow_nan=False))


def _say(args, *lines: str) -> None:
    """Human output on stdout (suppressed by --json)."""
    if not getattr(args, "json", False):
        for line in lines:
            print(line)


def _progress(args) -> Progress:
    quiet = getattr(args, "quiet", False) or getattr(args, "no_progress", False)
    return Progress(not quiet)


@contextlib.contextmanager
def _executor(workers: int | None):
    """Local worker processes for a study (one per core, or ``workers``; 1: this process).
    On Ctrl-C the workers are stopped at once."""
    from .scale.executors import make_executor

    ex = make_executor(workers)
    try:
        yield ex
    except BaseException:
        pool = getattr(ex, "_pool", None)
        for proc in list(getattr(pool, "_processes", {}).values()) if pool else []:
            with contextlib.suppress(Exception):
                proc.terminate()
        raise
    finally:
        ex.close()


# --------------------------------------------------------------------------- estimate


def _unwrapped_roll(e_deg: np.ndarray) -> np.ndarray:
    """Roll (deg) made continuous (no +-180 deg jumps), NaN kept, shifted by a multiple of
    360 deg so that its median lies within +-180 deg."""
    out = np.array(e_deg, dtype=float)
    ok = np.isfinite(out)
    if ok.sum() > 1:
        out[ok] = np.degrees(np.unwrap(np.radians(out[ok])))
        out[ok] -= 360.0 * np.round(np.nanmedian(out[ok]) / 360.0)
    return out


def _estimate_plot(path: Path, est, log, title: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .attitude import quat_to_euler

    t = est.time
    e = to_deg(est.euler[0])
    # roll unwrapped: an upside-down sensor frame (BROAD: the IMU's z points up, roll near
    # 180 deg) draws a continuous line, not +-180 deg jumps
    e[:, 0] = _unwrapped_roll(e[:, 0])
    fig = Figure(figsize=(9, 8))
    FigureCanvasAgg(fig)
    ax = fig.subplots(3, 1, sharex=True)
    ref = log.reference_quaternion
    if ref is not None:
        r = ref[0]
        ok = np.all(np.isfinite(r), axis=-1)
        er = np.full((t.size, 3), np.nan)
        er[ok] = to_deg(quat_to_euler(r[ok]))
        er[:, 0] = _unwrapped_roll(er[:, 0])
        both = np.isfinite(er[:, 0]) & np.isfinite(e[:, 0])
        if both.any():  # the same branch as the estimate
            er[:, 0] -= 360.0 * np.round(np.nanmedian(er[both, 0] - e[both, 0]) / 360.0)
        label = str(log.metadata.get("reference") or "reference").split(" (")[0][:30]
        ax[0].plot(t, er[:, 0], "k", lw=0.8, label=label)
        ax[1].plot(t, er[:, 1], "k", lw=0.8, label=label)
    ax[0].plot(t, e[:, 0], "C0", lw=0.8, label="estimate")
    ax[1].plot(t, e[:, 1], "C0", lw=0.8, label="estimate")
    ax[0].set_ylabel("roll (deg, unwrapped)")
    ax[1].set_ylabel("pitch (deg)")
    b = to_deg(est.bias[0])
    for i, name in enumerate("xyz"):
        ax[2].plot(t, b[:, i], f"C{i}", lw=0.8, label=f"b_{name}")
    ax[2].set_ylabel("gyro bias (deg/s)")
    ax[2].set_xlabel("time (s)")
    for a in ax:  # legends beside the axes, never over the data
        a.grid(True, lw=0.4, alpha=0.5)
        a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    import textwrap

    lines = textwrap.wrap(title, 110)
    fig.suptitle("\n".join(lines), fontsize=9)
    fig.subplots_adjust(left=0.09, right=0.78, top=0.95 - 0.015 * (len(lines) - 1),
                        bottom=0.07, hspace=0.12)
    fig.savefig(path, dpi=110)


def _read_log(args):
    from .readers import read_log

    kw: dict[str, Any] = {}
    ext = args.log.suffix.lower()
    if args.allow_missing or args.ignore_unknown_columns:
        if ext != ".csv":
            flags = " and ".join(f for f, on in (("--allow-missing", args.allow_missing),
                                                 ("--ignore-unknown-columns",
                                                  args.ignore_unknown_columns)) if on)
            verb = "apply" if " and " in flags else "applies"
            raise UsageError(f"{flags} {verb} to CSV logs only; {args.log} is a {ext} file")
        if args.allow_missing:
            kw["allow_missing"] = True
        if args.ignore_unknown_columns:
            kw["unknown_columns"] = "ignore"
    try:
        return read_log(args.log, **kw)
    except ValueError as exc:
        if ext == ".npz" and "not a dualarc sensor log" in str(exc) and _is_trajectory(args.log):
            raise ValueError(
                f"{args.log} is a trajectory (the truth, from `dualarc simulate`), not a "
                f"sensor log: simulate its sensors first with `dualarc measure {args.log}`, "
                "then estimate from the log it writes") from None
        raise


def _is_trajectory(path: Path) -> bool:
    try:
        with np.load(path, allow_pickle=False) as data:
            return "quaternion" in data.files and "specific_force" in data.files
    except (OSError, ValueError):
        return False


def _is_sensor_log(path: Path) -> bool:
    try:
        with np.load(path, allow_pickle=False) as data:
            return "format" in data.files and str(data["format"]).startswith("dualarc.Sensor")
    except (OSError, ValueError):
        return False


#: Above this many samples (all runs together) `dualarc estimate` runs the filter chunk by
#: chunk into .npy files (bounded memory: estimate_to_disk) instead of one .npz.
LONG_LOG_SAMPLES = 2_000_000
#: The reference metrics of a long log are computed on at most this many samples per run.
LONG_LOG_METRIC_SAMPLES = 1_000_000


def _estimate_long(args: argparse.Namespace, log: Any, models, config, progress) -> int:
    """`dualarc estimate` on a long log: :func:`~dualarc.estimators.filter.estimate_to_disk`
    into ``<stem>-estimate/`` (quaternion, euler, bias, std, nis, flags as .npy), the metrics
    against the reference on every k-th sample (said in the metrics), no plot."""
    from types import SimpleNamespace

    from .estimators.filter import estimate_to_disk
    from .readers import attitude_metrics

    files = ("quaternion", "euler", "bias", "std", "nis", "flags")
    t0 = time.perf_counter()
    with Staging(args.out, command="estimate") as stage:
        stem = stage.claim(args.log.stem, str(args.log),
                           ("-estimate/quaternion.npy", "-metrics.json"))
        for name in files:
            stage.path(f"{stem}-estimate/{name}.npy", str(args.log))
        folder = stage.folder / f"{stem}-estimate"
        with progress.phase(f"estimating in chunks ({log.n_runs} run(s) x {log.n_samples} "
                            "samples)", estimate_s=2e-6 * log.n_runs * log.n_samples + 0.5,
                            tick=True):
            meta = estimate_to_disk(log, folder, *models, config=config)
        wall = time.perf_counter() - t0
        k = max(1, math.ceil(log.n_samples / LONG_LOG_METRIC_SAMPLES))
        q = np.load(folder / "quaternion.npy", mmap_mode="r")
        status = np.full(log.n_runs, -1)
        status[meta["failed_runs"]] = 0
        est = SimpleNamespace(quaternion=np.array(q[:, ::k]), label=meta["label"],
                              status=status)
        ref = log.reference_quaternion
        truth = {"movement": log.truth["movement"][:, ::k]} if "movement" in (log.truth or {}) \
            else {}
        view = SimpleNamespace(reference_quaternion=None if ref is None else ref[:, ::k],
                               truth=truth, metadata=log.metadata, n_runs=log.n_runs,
                               n_samples=log.n_samples, time=log.time,
                               sample_rate=log.sample_rate)
        metrics = attitude_metrics(est, view)
        final_bias = np.array(np.load(folder / "bias.npy", mmap_mode="r")[0, -1])
        health = meta["health"]
        final = {"estimate_folder": args.out / f"{stem}-estimate",
                 "metrics_file": args.out / f"{stem}-metrics.json"}
        metrics.update({"log": str(args.log), "mode": args.mode,
                        "acceleration": args.acceleration, "models": meta["models"],
                        "gravity_m_s2": meta["gravity_m_s2"], "gyro_sample": meta["gyro_sample"],
                        "health": health, "wall_time_s": wall, "chunked": True,
                        "metrics_on": f"every {k} sample(s)" if k > 1 else "every sample",
                        "estimate_files": [f"{name}.npy" for name in files],
                        **{key: str(v) for key, v in final.items()}})
        stage.path(f"{stem}-metrics.json", str(args.log)).write_text(
            json.dumps(metrics, indent=2))
        stage.commit()
    return _emit_estimate(args, log, metrics, f"{meta['label']} (chunked)", final_bias, final,
                          ["plot skipped: long log (the arrays open with numpy.load(path, "
                           "mmap_mode='r'))"])


def _emit_estimate(args: argparse.Namespace, log: Any, metrics: dict[str, Any], label: str,
                   final_bias: np.ndarray, final: dict[str, Path], notes: list[str]) -> int:
    """The result of `dualarc estimate`: JSON or the summary lines, and a warning on stderr
    when the health record is not ``ok``."""
    health = metrics["health"]
    if args.json:
        _emit_json({"command": "estimate", "version": __version__, **metrics})
    else:
        on = f" ({metrics['metrics_on']})" if metrics.get("metrics_on", "every sample") \
            != "every sample" else ""
        print(f"dualarc {__version__}: {label}")
        print(f"  {'log':24s} {args.log} ({log.n_samples} samples, "
              f"{metrics['duration_s']:.4g} s, {metrics['sample_rate_hz']:.4g} Hz)")
        print(f"  {'reference':24s} {metrics['reference']}")
        for key in ("inclination_rmse_deg", "inclination_max_deg", "roll_rmse_deg",
                    "pitch_rmse_deg", "heading_rmse_deg"):
            if metrics.get(key) is not None:
                print(f"  {key:24s} {metrics[key]:.4g}{on}")
        print(f"  {'final_bias_deg_s':24s} " + ", ".join(f"{v:.4g}" for v in to_deg(final_bias)))
        if metrics.get("failed_runs"):
            print(f"  {'failed_runs':24s} {metrics['failed_runs']}")
        for i, run in enumerate(health["runs"]):
            tag = "health" if len(health["runs"]) == 1 else f"health (run {i})"
            why = f" ({'; '.join(run['reasons'])})" if run["reasons"] else ""
            print(f"  {tag:24s} {run['verdict']}{why}")
        for key, path in final.items():
            print(f"  {key:24s} {path}")
        for note in notes:
            print(f"  {note}")
    if health["verdict"] != "ok":
        print(f"dualarc: warning: the estimate is {health['verdict']}: see 'health' in "
              f"{final['metrics_file']}", file=sys.stderr)
    return EXIT_OK


def _cmd_estimate(args: argparse.Namespace) -> int:
    from .estimators.filter import FilterConfig, estimate, models_for
    from .readers import attitude_metrics
    from .units import DEG

    for flag, value in (("--gyro-noise", args.gyro_noise), ("--accel-noise", args.accel_noise)):
        _check_float(flag, value)
    _check_float("--gravity", args.gravity, low=9.0, high=10.5, unit="m/s^2")
    from .readers import SUPPORTED_FORMATS

    if not args.log.exists():
        raise FileNotFoundError(f"sensor log file not found: {args.log}")
    if args.log.suffix.lower() not in SUPPORTED_FORMATS:
        listing = "; ".join(f"{k} ({v})" for k, v in SUPPORTED_FORMATS.items())
        raise ValueError(f"unknown sensor log format '{args.log.suffix or args.log.name}' "
                         f"({args.log}); supported: {listing}")
    if args.out.exists() and not args.out.is_dir():
        check_out(args.out, force=args.force)  # an existing file: fails at once
    log = _read_log(args)  # an unreadable log fails (exit 1) before the folder is judged
    check_out(args.out, force=args.force)
    progress = _progress(args)
    config = FilterConfig(
        gyro_noise=None if args.gyro_noise is None else args.gyro_noise * DEG,
        accel_noise=args.accel_noise, gravity=args.gravity, gyro_sample=args.gyro_sample)
    try:
        models = models_for(log, args.mode, args.acceleration, args.vehicle,
                            magnetometer=not args.no_magnetometer)
    except ValueError as exc:
        raise UsageError(_flagify(exc)) from None
    if log.n_runs * log.n_samples > LONG_LOG_SAMPLES:
        return _estimate_long(args, log, models, config, progress)
    t0 = time.perf_counter()
    with progress.phase(f"estimating ({log.n_runs} run(s) x {log.n_samples} samples)",
                        estimate_s=2e-6 * log.n_runs * log.n_samples + 0.5, tick=True):
        est = estimate(log, *models, config=config)
    wall = time.perf_counter() - t0
    metrics = attitude_metrics(est, log)
    health = est.metadata["health"]
    metrics.update({"log": str(args.log), "mode": args.mode, "acceleration": args.acceleration,
                    "models": est.metadata["models"], "config": est.metadata["config"],
                    "gravity_m_s2": est.metadata["gravity_m_s2"],
                    "gyro_sample": est.metadata["gyro_sample"], "health": health,
                    "wall_time_s": wall})
    plot = not args.no_plot
    plot_note = ""
    if plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            plot, plot_note = False, "plot skipped: matplotlib is not installed " \
                                     "(pip install dualarc[plot])"
    suffixes = ("-estimate.npz", "-metrics.json", "-estimate.png")
    with Staging(args.out, command="estimate") as stage:
        stem = stage.claim(args.log.stem, str(args.log), suffixes)
        npz = stage.path(f"{stem}-estimate.npz", str(args.log))
        with npz.open("wb") as fh:
            np.savez_compressed(fh, time=est.time, quaternion=est.quaternion, euler=est.euler,
                                bias=est.bias, std=est.std, nis=est.nis, flags=est.flags,
                                status=est.status, label=np.array(est.label))
        final = {"estimate_file": args.out / f"{stem}-estimate.npz",
                 "metrics_file": args.out / f"{stem}-metrics.json"}
        if plot:
            final["plot_file"] = args.out / f"{stem}-estimate.png"
            _estimate_plot(stage.path(f"{stem}-estimate.png", str(args.log)), est, log,
                           f"{args.log.name}: {est.label}")
        metrics.update({k: str(v) for k, v in final.items()})
        stage.path(f"{stem}-metrics.json", str(args.log)).write_text(
            json.dumps(metrics, indent=2))
        stage.commit()
    return _emit_estimate(args, log, metrics, est.label, est.bias[0, -1], final,
                          [plot_note] if plot_note else [])


# --------------------------------------------------------------------------- simulate


def _simulate_name(args, default_duration: float) -> str:
    name = f"{args.scenario}-{args.turbulence}-seed{args.seed}"
    if args.runs > 1:
        name += f"-{args.runs}runs"
    if args.duration is not None and args.duration != default_duration:
        name += f"-{args.duration:g}s"
    return name


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .plant.scenarios import get_scenario, run_scenario

    _check_int("--runs", args.runs, 1)
    _check_int("--seed", args.seed, 0)
    sc = get_scenario(args.scenario)
    _check_float("--duration", args.duration, unit="s")
    if args.duration is not None:
        steps = args.duration / sc.dt
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise UsageError(f"--duration must be a multiple of the {sc.dt:g} s time step; got "
                             f"{args.duration:g} s")
    check_out(args.out, force=args.force)
    name = _simulate_name(args, sc.duration)
    Staging(args.out, command="simulate").check_free([f"{name}.npz", f"{name}-summary.json"])
    if args.duration is not None and args.duration != sc.duration:
        sc = sc.with_options(duration=args.duration)
    turb = None if args.turbulence == "none" else args.turbulence
    rng = np.random.default_rng(args.seed)
    progress = _progress(args)
    t0 = time.perf_counter()
    with progress.phase(f"flying {sc.name}, {sc.duration:g} s x {args.runs} run(s)",
                        estimate_s=0.5 + 0.004 * sc.duration * args.runs, tick=True):
        traj = run_scenario(sc, turbulence=turb, rng=rng, batch=args.runs)
    wall = time.perf_counter() - t0
    traj.metadata.update({"seed": args.seed, "runs": args.runs, "version": __version__,
                          "turbulence_level": args.turbulence})

    e = to_deg(traj.euler)
    w = to_deg(traj.omega)
    nz = traj.load_factor
    summary = {
        "scenario": sc.name,
        "description": sc.description,
        "turbulence": args.turbulence,
        "seed": args.seed,
        "runs": traj.n_runs,
        "duration_s": sc.duration,
        "samples": traj.n_samples,
        "trim": traj.metadata.get("trim"),
        "peak_roll_rate_deg_s": float(np.nanmax(np.abs(w[..., 0]))),
        "peak_pitch_rate_deg_s": float(np.nanmax(np.abs(w[..., 1]))),
        "peak_yaw_rate_deg_s": float(np.nanmax(np.abs(w[..., 2]))),
        "max_load_factor_g": float(np.nanmax(nz)),
        "min_load_factor_g": float(np.nanmin(nz)),
        "roll_range_deg": [float(np.nanmin(e[..., 0])), float(np.nanmax(e[..., 0]))],
        "pitch_range_deg": [float(np.nanmin(e[..., 1])), float(np.nanmax(e[..., 1]))],
        "airspeed_range_kt": [float(np.nanmin(to_kt(traj.airspeed))),
                              float(np.nanmax(to_kt(traj.airspeed)))],
        "altitude_change_ft": float(np.nanmax(np.abs(to_ft(
            traj.position_ned[..., 2] - traj.position_ned[..., :1, 2])))),
        "peak_gust_ft_s": [float(v) for v in np.nanmax(np.abs(to_ft(traj.gust_velocity)),
                                                     axis=(0, 1))],
        "max_specific_force_g": float(np.nanmax(np.linalg.norm(traj.specific_force, axis=-1))
                                      / G0),
        "diverged_runs": traj.metadata.get("diverged_runs"),
        "wall_time_s": wall,
        "trajectory_file": str(args.out / f"{name}.npz"),
        "next": f"dualarc measure {args.out / f'{name}.npz'}",
    }
    with Staging(args.out, command="simulate") as stage:
        traj.save(stage.path(f"{name}.npz"))
        stage.path(f"{name}-summary.json").write_text(json.dumps(summary, indent=2))
        stage.commit()
    if args.json:
        _emit_json({"command": "simulate", "version": __version__, **summary})
        return EXIT_OK
    print(f"dualarc {__version__}: {sc.description}")
    for key, value in summary.items():
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.4g}" for v in value)
        elif isinstance(value, dict):
            value = json.dumps({k: round(v, 4) for k, v in value.items()})
        print(f"  {key:24s} {value}")
    return EXIT_OK


# --------------------------------------------------------------------------- measure


def _cmd_measure(args: argparse.Namespace) -> int:
    from .sensors.log import measure
    from .trajectory import Trajectory

    _check_int("--seed", args.seed, 0)
    check_out(args.out, force=args.force)
    if not args.trajectory.exists():
        raise FileNotFoundError(f"trajectory file not found: {args.trajectory}")
    try:
        traj = Trajectory.load(args.trajectory)
    except ValueError as exc:
        if _is_sensor_log(args.trajectory):
            raise ValueError(f"{args.trajectory} is already a sensor log: estimate from it "
                             f"with `dualarc estimate {args.trajectory}`") from None
        raise ValueError(f"{exc} (TRAJ is a file written by `dualarc simulate`)") from None
    progress = _progress(args)
    with progress.phase(f"measuring ({traj.n_runs} run(s) x {traj.n_samples} samples)",
                        estimate_s=0.2 + 2e-5 * traj.n_runs * traj.n_samples, tick=True):
        log = measure(traj, args.spec, np.random.default_rng(args.seed))
    log.metadata.update({"trajectory_file": str(args.trajectory), "sensor_seed": args.seed,
                         "vehicle": log.metadata.get("vehicle", "aircraft")})
    with Staging(args.out, command="measure") as stage:
        stem = stage.claim(f"{args.trajectory.stem}-{args.spec}-seed{args.seed}",
                           str(args.trajectory), ("-log.npz",))
        tmp = stage.path(f"{stem}-log.npz", str(args.trajectory))
        log.save(tmp)
        stage.commit()
    path = args.out / f"{stem}-log.npz"
    summary = {"trajectory": str(args.trajectory), "spec": args.spec, "seed": args.seed,
               "runs": log.n_runs, "samples": log.n_samples,
               "sample_rate_hz": log.sample_rate,
               "array_sensors": None if log.array is None else int(log.array.shape[-1]),
               "gnss_velocity": log.gnss_velocity is not None,
               "air_data": log.airspeed is not None, "log_file": str(path),
               "next": f"dualarc estimate {path}"}
    if args.json:
        _emit_json({"command": "measure", "version": __version__, **summary})
        return EXIT_OK
    print(f"dualarc {__version__}: sensor log of {args.trajectory} ({args.spec} sensors)")
    for key, value in summary.items():
        print(f"  {key:24s} {value:.4g}" if isinstance(value, float)
              else f"  {key:24s} {value}")
    return EXIT_OK


# --------------------------------------------------------------------------- study


def _study_lines(run, index: Path, cfg, quick: bool, wall: float, workers: int) -> list[str]:
    from .studies.summary import headline

    h = headline(run)
    cases = len(run.cases)
    runs = max((int(c.config.runs) for c in run.cases), default=cfg.runs)
    lines = [f"dualarc {__version__}: {run.title}: {cases} cases x {runs} runs in "
             f"{wall:.0f} s on {workers} process(es)"
             + ("; QUICK smoke test, not for conclusions" if quick else "")]
    lines.append(f"  finding:     {h['finding']}")
    if h.get("thesis"):
        lines.append(f"  truth-fed:   {h['thesis']['text']}")
    if h.get("best_honest"):
        lines.append(f"  best honest: {h['best_honest']['text']}")
    lines.append(f"  report:      {index}")
    return lines


def _cmd_study(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .report.render import write_report
    from .studies import study as S
    from .studies.summary import headline

    _check_int("--runs", args.runs, 1)
    _check_int("--seed", args.seed, 0)
    _check_int("--workers", args.workers, 1)
    check_out(args.out, force=args.force)
    Staging(args.out, command="study").check_free(["index.html", "report.md", "config.json"])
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
        from .plant.jsbsim_plant import jsbsim_available

        if not jsbsim_available():
            raise ImportError("--plant jsbsim needs the optional package jsbsim: pip install "
                              "jsbsim (or dualarc[jsbsim])")
    try:  # a bad value of a --config file fails now, naming the file and its key
        cfg.cases("nominal")
    except (ValueError, TypeError) as exc:
        where = f"--config {args.config}: " if args.config else ""
        raise ConfigError(f"{where}{exc}".replace("argument '", "key '")) from None
    if not args.no_peers and not cfg.peers:
        from .estimators.peers import available_peers

        cfg = replace(cfg, peers=tuple(available_peers()))
    progress = _progress(args)
    if args.which == "as-published-search" or args.as_published:
        return _cmd_as_published(args, cfg, progress)
    which = ("nominal", "sensitivity", "sensors", "extended") if args.which == "all" else (
        args.which,)
    runners = {"nominal": S.run_nominal, "sensitivity": S.run_sensitivity,
               "sensors": S.run_sensor_studies, "extended": S.run_extended}
    t0 = time.perf_counter()
    summaries = []
    lines: list[str] = []
    with _executor(args.workers) as executor, Staging(args.out, command="study") as stage:
        for name in which:
            run = runners[name](cfg, quick=args.quick, progress=progress, executor=executor)
            progress.done()
            rel = Path(".") if len(which) == 1 else Path(name)
            write_report(run, stage.folder / rel, executor=executor, progress=progress)
            progress.done()
            index = args.out / rel / "index.html"
            wall = time.perf_counter() - t0
            summaries.append({"study": name, "title": run.title, "report": str(index),
                              "cases": len(run.cases), "runs": cfg.runs,
                              "quick": bool(args.quick), "wall_s": wall,
                              **headline(run)})
            if args.verbose:  # -v: where the time went
                for key, sec in run.timings.items():
                    print(f"  {name} {key}: {sec:.1f} s (summed over processes)"
                          if key != "total_s" else f"  {name} cases: {sec:.1f} s wall",
                          file=sys.stderr)
            if name == "nominal":
                lines += _study_lines(run, index, cfg, args.quick, wall, executor.workers)
            else:
                lines += [f"dualarc {__version__}: {run.title}: {len(run.cases)} cases in "
                          f"{wall:.0f} s", f"  report: {index}"]
        stage.commit(prune=True)
    if args.json:
        _emit_json({"command": "study", "version": __version__, "workers": executor.workers,
                    "total_wall_s": time.perf_counter() - t0,
                    "studies": summaries})
    else:
        for line in lines:
            print(line)
    return EXIT_OK


def _cmd_as_published(args: argparse.Namespace, cfg, progress) -> int:
    """``study as-published-search`` (the search) and ``study --as-published`` (the stored
    configurations run): Markdown, CSV and JSON in ``--out``."""
    from .studies import as_published as A
    from .studies.published_search import why_text

    if args.as_published and args.which not in ("nominal", "as-published-search"):
        raise ConfigError("--as-published runs the published tables; give no study name "
                          f"(got {args.which!r})")
    if args.save and args.which != "as-published-search":
        raise ConfigError("--save belongs to 'study as-published-search'")
    tables = None
    if args.tables:
        from .studies.published_search import searchable_tables

        tables = [t.strip() for t in args.tables.split(",") if t.strip()]
        bad = sorted(set(tables) - set(searchable_tables()))
        if bad:
            raise ConfigError(f"--tables: unknown table(s) {bad}; known: "
                              f"{', '.join(searchable_tables())}")
    t0 = time.perf_counter()
    with Staging(args.out, command="study") as stage:
        if args.which == "as-published-search":
            base = dataclasses.replace(cfg, runs=1 if args.quick else (
                args.runs if args.runs is not None else A.SEARCH_RUNS))
            results = A.run_search(base, tables, quick=args.quick, progress=progress)
            progress.done()
            report = A.write_search(results, stage.folder)
            saved = A.save_found(results, base) if args.save else None
            summary = [{"table": r.table, "configuration": r.best.configuration,
                        "distance": r.best.distance, "max_ratio": r.best.max_ratio,
                        "within_1_5": r.best.within, "tried": len(r.ranking),
                        "why": "" if r.best.within else why_text(r.coverage)}
                       for r in results]
        else:
            run = A.run_as_published(cfg, tables=tables, quick=args.quick, progress=progress)
            progress.done()
            report = A.write_as_published(run, stage.folder)
            saved = None
            summary = run.summary()
        stage.commit(prune=True)
    wall = time.perf_counter() - t0
    path = args.out / report.name
    if args.json:
        _emit_json({"command": "study", "version": __version__, "which": (
            args.which if args.which == "as-published-search" else "as-published"),
            "total_wall_s": wall, "report": str(path), "saved": str(saved) if saved else None,
            "tables": summary})
        return EXIT_OK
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
    return EXIT_OK


# --------------------------------------------------------------------------- trim


def _cmd_trim(args: argparse.Namespace) -> int:
    from .plant.simulate import FlightCondition, trim
    from .units import FT, KT

    _check_float("--airspeed-kt", args.airspeed_kt, unit="kt")
    _check_float("--altitude-ft", args.altitude_ft, positive=False, low=0.0,
                 high=MAX_ALTITUDE_FT, unit="ft")
    cond = FlightCondition(airspeed=args.airspeed_kt * KT, altitude=args.altitude_ft * FT,
                           density=args.density)
    try:
        result = trim(condition=cond)
    except (ValueError, RuntimeError) as exc:
        msg = str(exc)
        if "kt" not in msg:
            msg += f" (at {args.airspeed_kt:g} kt, {args.altitude_ft:g} ft)"
        raise RuntimeError(f"no trim: {msg}") from None
    summary = result.summary()
    if args.json:
        _emit_json({"command": "trim", "version": __version__,
                    "airspeed_kt": args.airspeed_kt, "altitude_ft": args.altitude_ft,
                    "density": args.density, **summary})
        return EXIT_OK
    for key, value in summary.items():
        print(f"  {key:32s} {value:.6g}")
    return EXIT_OK


# --------------------------------------------------------------------------- sweep


def _cmd_sweep(args: argparse.Namespace) -> int:
    import csv

    from .scale.cli import cmd_sweep

    if args.quiet:
        args.no_progress = True
    if not args.json:
        return cmd_sweep(args)
    with contextlib.redirect_stdout(sys.stderr):  # the sweep's text goes to stderr
        code = cmd_sweep(args)
    out = args.out if args.out is not None else Path("dualarc-sweeps") / args.name
    data: dict[str, Any] = {"command": "sweep", "version": __version__, "name": args.name,
                            "exit_code": code, "out": str(out)}
    summary = out / "summary.csv"
    if code == EXIT_OK and summary.exists():
        with summary.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            for k, v in r.items():
                with contextlib.suppress(TypeError, ValueError):
                    r[k] = float(v) if v not in ("", None) else None
                    if r[k] is not None and not math.isfinite(r[k]):
                        r[k] = None
        data.update({"summary_csv": str(summary), "results_csv": str(out / "results.csv"),
                     "summary": rows})
    _emit_json(data)
    return code


# --------------------------------------------------------------------------- main


def _normalise(argv: list[str]) -> list[str]:
    """``dualarc [options]`` is ``dualarc study [options]`` (the default job), and the output
    flags (-q, -v, --json) may come before the command."""
    lead = []
    while argv and argv[0] in GLOBAL_FLAGS:
        lead.append(argv.pop(0))
    if argv and argv[0] in COMMANDS:
        return [argv[0], *lead, *argv[1:]]
    if argv and argv[0] in ("-h", "--help", "--version") and not lead:
        return argv
    return ["study", *lead, *argv]  # the default job


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dualarc`` command; returns the process exit code."""
    argv = _normalise(list(sys.argv[1:] if argv is None else argv))
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors exit 2, --help / --version 0
        return int(exc.code or 0)
    handlers = {"simulate": _cmd_simulate, "measure": _cmd_measure, "trim": _cmd_trim,
                "study": _cmd_study, "estimate": _cmd_estimate, "sweep": _cmd_sweep}
    if args.command == "design":
        from .design.cli import cmd_design

        handlers["design"] = cmd_design
    handler = handlers.get(args.command)
    if handler is None:
        parser.print_help()
        return EXIT_USAGE
    verbose = getattr(args, "verbose", False)
    try:
        return handler(args)
    except KeyboardInterrupt:
        print("\ndualarc: interrupted (no output file was left half-written)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ConfigError as exc:
        print(f"dualarc {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (UsageError, OutputError) as exc:
        print(f"dualarc {args.command}: error: {_flagify(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except ImportError as exc:
        print(f"dualarc {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except (ValueError, TypeError, RuntimeError, OSError, ArithmeticError) as exc:
        if verbose:
            traceback.print_exc()
        print(f"dualarc {args.command}: error: {_flagify(exc)}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
