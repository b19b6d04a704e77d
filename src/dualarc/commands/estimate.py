"""``dualarc estimate``: estimate attitude and gyro bias from a sensor log (.csv, .npz, BROAD
.hdf5/.h5, PX4 .ulg, ArduPilot .bin, a ROS 2 bag's folder or .db3/.mcap) with the composable
error-state filter (:mod:`dualarc.estimators.filter`),
fusing by default every aiding source the log holds.  It writes ``<stem>-estimate.npz``,
``<stem>-metrics.json`` (with the filter's health record) and the plot ``<stem>-estimate.png``.

A recorded log is offline data: by default (a log of up to :data:`SMOOTH_MAX_SAMPLES`
samples for a 6-state filter, :func:`~dualarc.estimators.smoother.smooth_limit`) the estimate
is smoothed, the filter run forward and backward and fused per sample
(:mod:`dualarc.estimators.smoother`; the health record is the forward pass's); ``--causal``
gives the forward filter alone.

A log of more than :data:`LONG_LOG_SAMPLES` samples runs in chunks, in bounded memory, into
``<stem>-estimate/`` (.npy files that open memory-mapped), its metrics on at most
:data:`LONG_LOG_METRIC_SAMPLES` samples per run, no plot; a long BROAD trial or PX4 log is
read from its file block by block as the filter and the metrics need it
(``readers.read_log_in_blocks``), not held in memory.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..estimators.filter import LONG_LOG_SAMPLES as FILTER_LONG_LOG_SAMPLES
from ..estimators.smoother import SMOOTH_MAX_SAMPLES, causal_note, smooth_limit
from ..kernels import JOBS, compile_progress
from ..outputs import Staging, check_out
from ..progress import Progress
from ..units import to_deg
from .common import (
    EXIT_OK,
    UsageError,
    add_out_args,
    check_float,
    emit_json,
    flagify,
    make_progress,
)

__all__ = ["LONG_LOG_METRIC_SAMPLES", "LONG_LOG_SAMPLES", "add_parser", "estimate_plot",
           "plot_envelope", "run", "unwrapped_roll"]

#: The largest per-sample white noise --gyro-noise (rad/s; the flag is in deg/s) and
#: --accel-noise (m/s^2) accept: a plausibility bound, far above the defaults (0.29 deg/s,
#: 0.04 m/s^2); a value beyond it is taken for a unit mistake.
GYRO_NOISE_MAX = 1.0
ACCEL_NOISE_MAX = 10.0
#: The largest accelerometer bias std --accel-bias accepts (m/s^2, about 0.2 g): a
#: plausibility bound; a value beyond it is taken for a unit mistake (mg for m/s^2).
ACCEL_BIAS_MAX = 2.0

#: Above this many samples (all runs together) `dualarc estimate` runs the filter chunk by
#: chunk into .npy files (bounded memory: estimate_to_disk) instead of one .npz, and reads a
#: BROAD or PX4 log block by block: the API's limit,
#: :data:`dualarc.estimators.filter.LONG_LOG_SAMPLES` (2,000,000), where ``filter.estimate``
#: and ``dualarc.estimate`` return a memory-mapped result.
LONG_LOG_SAMPLES = FILTER_LONG_LOG_SAMPLES
#: The reference metrics of a long log are computed on at most this many samples per run.
LONG_LOG_METRIC_SAMPLES = 1_000_000
#: Samples per chunk of a long log's estimate (None: estimate_to_disk's default, CHUNK).
LONG_LOG_CHUNK: int | None = None
#: Samples per read of a long log read block by block (None: the readers' default, BLOCK).
LONG_LOG_BLOCK: int | None = None


def _add_model_arguments(e: argparse.ArgumentParser) -> None:
    """The ``estimate`` options that choose the filter: aiding, acceleration model,
    magnetometer, smoothed or causal, vehicle."""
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
    timing = e.add_mutually_exclusive_group()
    timing.add_argument("--smooth", action="store_true",
                        help="the smoothed estimate (the default for a log of up to "
                             f"{SMOOTH_MAX_SAMPLES:,} samples, fewer with the INS's 9 or 12 "
                             "states): the filter run forward and "
                             "backward over the recorded log and fused per sample (attitude "
                             "and gyro bias; dualarc.estimators.smoother); given, a longer "
                             "log is refused instead of estimated causally")
    timing.add_argument("--causal", action="store_true",
                        help="the forward (causal) filter alone, each sample from the samples "
                             "up to it, as it would run on board")
    e.add_argument("--vehicle", default=None, choices=("generic", "aircraft"),
                   help="vehicle dynamics for the flight-regime logic (default: the log's "
                        "metadata 'vehicle', else generic)")


def _add_log_arguments(e: argparse.ArgumentParser) -> None:
    """The ``estimate`` options that say what the log holds: gravity, gyro sample, missing
    samples, unknown columns, sensor axes."""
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
    e.add_argument("--frame", default=None, metavar="AXES",
                   help="the log's sensor axes: FRD (x forward, y right, z down), FLU (x "
                        "forward, y left, z up: z-up data as for vqf/ahrs/imufusion) or RFU "
                        "(x right, y forward, z up); default: the log's metadata 'frame' (a "
                        "CSV's <log>.metadata.json), else FRD")


def _add_output_arguments(e: argparse.ArgumentParser) -> None:
    """The ``estimate`` options of what it writes (frame, quaternion order, folder, plot) and
    of the sensors' noise."""
    e.add_argument("--output-frame", default="NED", type=str.upper, choices=("NED", "ENU"),
                   help="navigation frame of the written quaternions: they rotate the "
                        "sensor axes (--frame) into it (default: NED)")
    e.add_argument("--quaternion-order", default="wxyz", type=str.lower,
                   choices=("wxyz", "xyzw"),
                   help="component order of the written quaternions: scalar first or last "
                        "(default: wxyz)")
    add_out_args(e, "dualarc-out", "output folder")
    e.add_argument("--no-plot", action="store_true", help="do not write the PNG plot")
    e.add_argument("--gyro-noise", type=float, default=None, metavar="DEG_S",
                   help="gyro white noise per sample (deg/s); default: the log's metadata "
                        "(BROAD: measured at rest), else 0.29 deg/s")
    e.add_argument("--accel-noise", type=float, default=None, metavar="M_S2",
                   help="accelerometer white noise per sample (m/s^2); default: the log's "
                        "metadata, else 0.04 m/s^2")
    e.add_argument("--accel-bias", type=float, default=None, metavar="M_S2",
                   help="the accelerometer's bias std per axis (m/s^2, from its datasheet or "
                        "calibration): no lone-IMU observation separates it from a tilt, so "
                        "the reported tilt sigma carries it (bias / g); default: the log's "
                        "metadata (accel_bias_std), else 0.1 m/s^2; 0: none")


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``estimate`` sub-command (with the ``common`` options) to ``subparsers``."""
    e = subparsers.add_parser(
        "estimate", parents=[common],
        help="estimate attitude and gyro bias from a sensor log (CSV, NPZ, BROAD HDF5, PX4 "
             "ULog, ArduPilot DataFlash, ROS 2 bag)",
        description="Estimate attitude and gyro bias from a sensor log (.csv, .npz, BROAD "
                    ".hdf5/.h5, PX4 .ulg, ArduPilot .bin, a ROS 2 bag's folder or its "
                    ".db3/.mcap) with the composable error-state filter "
                    "(dualarc.estimators.filter): by default it fuses every aiding source "
                    "the log holds (GNSS velocity, else air data, else the accelerometer "
                    "alone, with rest and turn detection; the magnetometer's heading when "
                    "there is one).  Writes <stem>-estimate.npz, "
                    "<stem>-metrics.json (with the filter's health record) and "
                    "<stem>-estimate.png (<stem>-2-... when another log of the same stem "
                    "already wrote there).  A log of more than 2,000,000 samples runs in "
                    "chunks, in bounded memory, into <stem>-estimate/ (.npy files that open "
                    "memory-mapped), its metrics on at most 1,000,000 samples per run, no "
                    "plot; a long BROAD .hdf5 or PX4 .ulg log is read from its file block by "
                    "block.")
    e.add_argument("log", type=Path, help="sensor log file (or a ROS 2 bag's folder)")
    _add_model_arguments(e)
    _add_log_arguments(e)
    _add_output_arguments(e)
    return e


# --------------------------------------------------------------------------- the plot


def unwrapped_roll(e_deg: np.ndarray) -> np.ndarray:
    """Roll (deg) made continuous (no +-180 deg jumps), NaN kept, shifted by a multiple of
    360 deg so that its median lies within +-180 deg."""
    out = np.array(e_deg, dtype=float)
    ok = np.isfinite(out)
    if ok.sum() > 1:
        out[ok] = np.degrees(np.unwrap(np.radians(out[ok])))
        out[ok] -= 360.0 * np.round(np.nanmedian(out[ok]) / 360.0)
    return out


def _euler_deg_rows(r: np.ndarray) -> np.ndarray:
    """Euler angles (deg) of the finite quaternion rows of ``r`` (..., 4), NaN elsewhere."""
    from ..attitude import quat_to_euler

    ok = np.all(np.isfinite(r), axis=-1)
    er = np.full((*r.shape[:-1], 3), np.nan)
    er[ok] = to_deg(quat_to_euler(r[ok]))
    return er


def _reference_euler_deg(log: Any, e: np.ndarray, n: int) -> np.ndarray:
    """The log's reference attitude (first run, ``n`` samples) as Euler angles in degrees, its
    roll unwrapped onto the same 360 deg branch as the estimate's roll ``e[:, 0]``."""
    from ..estimators.metrics import by_sample_blocks

    er = by_sample_blocks(_euler_deg_rows, log.reference_quaternion[:1])[0]  # (n, 3)
    er[:, 0] = unwrapped_roll(er[:, 0])
    both = np.isfinite(er[:, 0]) & np.isfinite(e[:, 0])
    if both.any():  # the same branch as the estimate
        er[:, 0] -= 360.0 * np.round(np.nanmedian(er[both, 0] - e[both, 0]) / 360.0)
    return er


#: Samples of a plotted line above which the plot draws its envelope instead (every sample of
#: 2 million on 7 lines held matplotlib's copies and paths: 420 MiB); buckets of the envelope.
PLOT_POINTS = 20_000
PLOT_BUCKETS = 4_000


def plot_envelope(t: np.ndarray, y: np.ndarray, buckets: int = PLOT_BUCKETS
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` as drawn: unchanged up to :data:`PLOT_POINTS` samples, else per bucket of
    samples its smallest and largest finite value in time order (NaN for a bucket without
    one: a gap), so that the line covers the same band in every pixel column of the figure
    (some 700 across) with at most ``2 * buckets`` points."""
    n = t.size
    if n <= PLOT_POINTS:
        return t, y
    edges = np.linspace(0, n, buckets + 1).round().astype(int)
    idx: list[int] = []
    gaps: list[int] = []
    for a, b in itertools.pairwise(edges):
        if b <= a:
            continue
        seg = y[a:b]
        if not np.any(np.isfinite(seg)):
            gaps.append(len(idx))
            idx.append(a)
            continue
        lo, hi = a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))
        idx.extend((lo, hi) if lo <= hi else (hi, lo))
    keep = np.array(idx)
    yy = np.array(y[keep], dtype=float)
    yy[gaps] = np.nan
    return t[keep], yy


def estimate_plot(path: Path, est: Any, log: Any, title: str) -> None:
    """Write the PNG of an estimate (first run): roll and pitch beside the log's reference when
    it has one, and the gyro bias."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = est.time
    e = to_deg(est.euler[0])
    # roll unwrapped: a sensor upside down (roll near 180 deg) draws a continuous line, not
    # +-180 deg jumps
    e[:, 0] = unwrapped_roll(e[:, 0])
    fig = Figure(figsize=(9, 8))
    FigureCanvasAgg(fig)
    ax = fig.subplots(3, 1, sharex=True)
    if log.reference_quaternion is not None:
        er = _reference_euler_deg(log, e, t.size)
        label = str(log.metadata.get("reference") or "reference").split(" (")[0][:30]
        ax[0].plot(*plot_envelope(t, er[:, 0]), "k", lw=0.8, label=label)
        ax[1].plot(*plot_envelope(t, er[:, 1]), "k", lw=0.8, label=label)
    ax[0].plot(*plot_envelope(t, e[:, 0]), "C0", lw=0.8, label="estimate")
    ax[1].plot(*plot_envelope(t, e[:, 1]), "C0", lw=0.8, label="estimate")
    ax[0].set_ylabel("roll (deg, unwrapped)")
    ax[1].set_ylabel("pitch (deg)")
    b = to_deg(est.bias[0])
    for i, name in enumerate("xyz"):
        ax[2].plot(*plot_envelope(t, b[:, i]), f"C{i}", lw=0.8, label=f"b_{name}")
    ax[2].set_ylabel("gyro bias (deg/s)")
    ax[2].set_xlabel("time (s)")
    for a in ax:  # legends beside the axes, never over the data
        a.grid(True, lw=0.4, alpha=0.5)
        a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    lines = textwrap.wrap(title, 110)
    fig.suptitle("\n".join(lines), fontsize=9)
    fig.subplots_adjust(left=0.09, right=0.78, top=0.95 - 0.015 * (len(lines) - 1),
                        bottom=0.07, hspace=0.12)
    fig.savefig(path, dpi=110)


# --------------------------------------------------------------------------- reading the log


def _check_inputs(args: argparse.Namespace) -> None:
    """The option values, the log file's existence and format, and an --out that is a file:
    all before the log is read."""
    from ..readers import log_format

    gyro_max_deg_s = to_deg(GYRO_NOISE_MAX)
    if args.gyro_noise is not None and not (math.isfinite(args.gyro_noise)
                                            and 0.0 < args.gyro_noise <= gyro_max_deg_s):
        raise UsageError(f"--gyro-noise must be a per-sample white noise of more than 0 and at "
                         f"most {gyro_max_deg_s:.4g} deg/s ({GYRO_NOISE_MAX:g} rad/s; without "
                         f"one from the log: 0.29 deg/s); got {args.gyro_noise:g} deg/s")
    if args.accel_noise is not None and not (math.isfinite(args.accel_noise)
                                             and 0.0 < args.accel_noise <= ACCEL_NOISE_MAX):
        raise UsageError(f"--accel-noise must be a per-sample white noise of more than 0 and "
                         f"at most {ACCEL_NOISE_MAX:g} m/s^2 (without one from the log: "
                         f"0.04 m/s^2); got {args.accel_noise:g} m/s^2")
    check_float("--gravity", args.gravity, low=9.0, high=10.5, unit="m/s^2")
    check_float("--accel-bias", args.accel_bias, positive=False, low=0.0,
                high=ACCEL_BIAS_MAX, unit="m/s^2")
    if not args.log.exists():
        raise FileNotFoundError(f"sensor log file not found: {args.log}")
    log_format(args.log)  # a format read_log knows, or the error listing them
    if args.out.exists() and not args.out.is_dir():
        check_out(args.out, force=args.force)  # an existing file: fails at once


def _read_log(args: argparse.Namespace) -> Any:
    """The log: a long BROAD trial or PX4 log (more than :data:`LONG_LOG_SAMPLES` samples)
    read block by block (``readers.read_log_in_blocks``; ``args.read_note`` says why when one
    is read whole instead), any other read whole (``readers.read_log``)."""
    from ..readers import BLOCK_FORMATS, read_log, read_log_in_blocks

    kw: dict[str, Any] = {}
    ext = args.log.suffix.lower()
    args.read_note = ""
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
    if ext in BLOCK_FORMATS and args.log.is_file():
        block = {} if LONG_LOG_BLOCK is None else {"block": LONG_LOG_BLOCK}
        log, why = read_log_in_blocks(args.log, more_than=LONG_LOG_SAMPLES, **block)
        if log is not None:
            return log
        args.read_note = why
    try:
        return read_log(args.log, **kw)
    except ValueError as exc:
        if ext == ".npz" and "not a dualarc sensor log" in str(exc) and _is_trajectory(args.log):
            raise ValueError(
                f"{args.log} is a trajectory (the truth, from `dualarc simulate`), not a "
                f"sensor log: simulate its sensors first with `dualarc measure {args.log}`, "
                "then estimate from the log it writes") from None
        raise


def _in_body_frame(args: argparse.Namespace, log: Any) -> Any:
    """The log in body FRD axes: ``--frame``, else the log's ``metadata['frame']`` (a CSV's
    sidecar), else FRD; sets ``args.frame_used`` (the frame's label) for the outputs."""
    from ..api import log_in_body
    from ..frames import frame_label, sensor_to_body

    if args.frame is not None:
        try:
            sensor_to_body(args.frame, "--frame")
        except ValueError as exc:
            raise UsageError(str(exc).replace("argument '--frame'", "--frame").replace(
                "'output_frame'", "--output-frame").replace(
                "R_sensor_to_body;", "R_sensor_to_body (a matrix: as 'frame' in the log's "
                "<log>.metadata.json);")) from None
        frame: Any = args.frame
    else:
        frame = log.metadata.get("frame", "FRD")
        try:
            sensor_to_body(frame, "metadata['frame']")
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{args.log}: the log's {exc}".replace(
                "argument 'metadata['frame']'", "metadata 'frame' (e.g. in its "
                "<log>.metadata.json)")) from None
    args.frame_used = frame_label(frame)
    args.frame_value = frame
    try:
        return log_in_body(log, frame)
    except ValueError as exc:
        raise UsageError(flagify(exc)) from None


def _output_quaternion(args: argparse.Namespace, q: np.ndarray) -> np.ndarray:
    """The filter's body FRD -> NED quaternions as written: ``--frame`` sensor axes into
    ``--output-frame``, in ``--quaternion-order`` (unchanged with the defaults)."""
    from ..frames import quaternion_to_frames

    return quaternion_to_frames(q, args.frame_value, args.output_frame, args.quaternion_order)


def _frame_record(args: argparse.Namespace) -> dict[str, Any]:
    from ..api import quaternion_sentence

    return {"frame": args.frame_used, "output_frame": args.output_frame,
            "quaternion_order": args.quaternion_order,
            "quaternion": quaternion_sentence(args.frame_used, args.output_frame,
                                              args.quaternion_order)}


def _is_trajectory(path: Path) -> bool:
    try:
        with np.load(path, allow_pickle=False) as data:
            return "quaternion" in data.files and "specific_force" in data.files
    except (OSError, ValueError):
        return False


# --------------------------------------------------------------------------- the command


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc estimate`` (in chunks on a long log); returns the exit code."""
    from ..estimators.filter import FilterConfig, models_for
    from ..units import DEG

    _check_inputs(args)
    log = _read_log(args)  # an unreadable log fails (exit 1) before the folder is judged
    log = _in_body_frame(args, log)
    check_out(args.out, force=args.force)
    progress = make_progress(args)
    config = FilterConfig(
        gyro_noise=None if args.gyro_noise is None else args.gyro_noise * DEG,
        accel_noise=args.accel_noise, gravity=args.gravity, gyro_sample=args.gyro_sample,
        accel_bias_sigma=args.accel_bias)
    try:
        models = models_for(log, args.mode, args.acceleration, args.vehicle,
                            magnetometer=not args.no_magnetometer)
    except ValueError as exc:
        raise UsageError(flagify(exc)) from None
    total = log.n_runs * log.n_samples
    limit = smooth_limit(models, SMOOTH_MAX_SAMPLES)
    if getattr(args, "smooth", False) and total > limit:
        raise UsageError(f"--smooth: the log has {total} samples, more than the {limit} that "
                         "are smoothed in memory with these models; leave out --smooth (or "
                         "pass --causal) for the causal estimate")
    if total > LONG_LOG_SAMPLES:
        return _estimate_long(args, log, models, config, progress)
    return _estimate_once(args, log, models, config, progress)


def _smoothing(args: argparse.Namespace, log: Any, models: Any) -> tuple[bool, str]:
    """Whether `dualarc estimate` smooths this log, and the note when it does not by size."""
    if getattr(args, "causal", False):
        return False, ""
    total = log.n_runs * log.n_samples
    limit = smooth_limit(models, SMOOTH_MAX_SAMPLES)
    if total > limit:
        return False, causal_note(total, limit)
    return True, ""


def _plot_wanted(args: argparse.Namespace) -> tuple[bool, str]:
    """Whether to write the plot, and the note when matplotlib is missing."""
    if args.no_plot:
        return False, ""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False, "plot skipped: matplotlib is not installed (pip install dualarc[plot])"
    return True, ""


def _estimate_once(args: argparse.Namespace, log: Any, models: Any, config: Any,
                   progress: Progress) -> int:
    """`dualarc estimate` on a log that fits in memory: one .npz, the metrics, the plot."""
    from ..estimators.filter import estimate
    from ..readers import attitude_metrics

    t0 = time.perf_counter()
    smoothed, size_note = _smoothing(args, log, models)
    what = "smoothing" if smoothed else "estimating"
    with compile_progress(progress, JOBS["smooth" if smoothed else "estimate"]), progress.phase(
            f"{what} ({log.n_runs} run(s) x {log.n_samples} samples)",
            estimate_s=(8e-6 if smoothed else 2e-6) * log.n_runs * log.n_samples + 0.5,
            tick=True):
        if smoothed:
            from ..estimators.smoother import smooth

            est = smooth(log, *models, config=config)
        else:
            est = estimate(log, *models, config=config)
    wall = time.perf_counter() - t0
    metrics = attitude_metrics(est, log)
    health = est.metadata["health"]
    metrics.update({"log": str(args.log), "mode": args.mode, "acceleration": args.acceleration,
                    "models": est.metadata["models"], "config": est.metadata["config"],
                    "gravity_m_s2": est.metadata["gravity_m_s2"],
                    "gyro_sample": est.metadata["gyro_sample"], "health": health,
                    "considered": est.metadata["considered"],
                    "wall_time_s": wall, **_frame_record(args)})
    if size_note:
        metrics["notes"] = [*metrics.get("notes", []), size_note]
    plot, plot_note = _plot_wanted(args)
    suffixes = ("-estimate.npz", "-metrics.json", "-estimate.png")
    with Staging(args.out, command="estimate") as stage:
        stem = stage.claim(args.log.stem, str(args.log), suffixes)
        npz = stage.path(f"{stem}-estimate.npz", str(args.log))
        with npz.open("wb") as fh:
            np.savez_compressed(fh, time=est.time,
                                quaternion=_output_quaternion(args, est.quaternion),
                                euler=est.euler,
                                bias=est.bias, std=est.std, nis=est.nis, flags=est.flags,
                                status=est.status, label=np.array(est.label))
        final = {"estimate_file": args.out / f"{stem}-estimate.npz",
                 "metrics_file": args.out / f"{stem}-metrics.json"}
        if plot:
            final["plot_file"] = args.out / f"{stem}-estimate.png"
            estimate_plot(stage.path(f"{stem}-estimate.png", str(args.log)), est, log,
                          f"{args.log.name}: {est.label}")
        metrics.update({k: str(v) for k, v in final.items()})
        stage.path(f"{stem}-metrics.json", str(args.log)).write_text(
            json.dumps(metrics, indent=2))
        stage.commit()
    return _emit_estimate(args, log, metrics, est.label, est.bias[0, -1], final,
                          [n for n in (plot_note, size_note) if n])


# --------------------------------------------------------------------------- long logs


def _long_metrics(log: Any, folder: Path, meta: dict[str, Any], k: int,
                  sample_rate: float) -> dict[str, Any]:
    """The reference metrics of a chunked estimate (in ``folder``) on every k-th sample
    (``sample_rate``: ``log.sample_rate``, taken before the filter ran: its median interval
    needs a float per sample)."""
    from types import SimpleNamespace

    from ..estimators.filter import load_every_kth
    from ..readers import attitude_metrics

    status = np.full(log.n_runs, -1)
    status[meta["failed_runs"]] = 0
    est = SimpleNamespace(quaternion=load_every_kth(folder / "quaternion.npy", k),
                          label=meta["label"], status=status)
    ref = log.reference_quaternion
    truth = {"movement": log.truth["movement"][:, ::k]} if "movement" in (log.truth or {}) \
        else {}
    view = SimpleNamespace(reference_quaternion=None if ref is None else ref[:, ::k],
                           truth=truth, metadata=log.metadata, n_runs=log.n_runs,
                           n_samples=log.n_samples, time=log.time,
                           sample_rate=sample_rate)
    return attitude_metrics(est, view)


def _convert_on_disk(args: argparse.Namespace, path: Path, block: int = 1_000_000) -> None:
    """The chunked estimate's quaternion.npy turned in place, block by block, into the
    written frames and order (nothing to do with the defaults)."""
    if args.frame_used == "FRD" and args.output_frame == "NED" and \
            args.quaternion_order == "wxyz":
        return
    m = np.load(path, mmap_mode="r")  # the header only: the samples by plain reads and
    b, n, offset = m.shape[0], m.shape[1], int(m.offset)  # writes (a page written through a
    del m  # memory map stays resident)
    with open(path, "r+b") as fh:
        for r in range(b):
            for s0 in range(0, n, block):
                s1 = min(n, s0 + block)
                at = offset + (r * n + s0) * 4 * 8
                fh.seek(at)
                q = np.fromfile(fh, dtype=np.float64, count=(s1 - s0) * 4).reshape(1, -1, 4)
                fh.seek(at)
                fh.write(np.ascontiguousarray(_output_quaternion(args, q[0]),
                                              dtype=np.float64).tobytes())


def _estimate_long(args: argparse.Namespace, log: Any, models: Any, config: Any,
                   progress: Progress) -> int:
    """`dualarc estimate` on a long log: :func:`~dualarc.estimators.filter.estimate_to_disk`
    into ``<stem>-estimate/`` (quaternion, euler, bias, std, nis, flags as .npy), the metrics
    against the reference on every k-th sample (said in the metrics), no plot.  ``log`` may
    be read block by block (a :class:`~dualarc.sensors.log.BlockSensorLog`: the filter and
    the metrics read its slices)."""
    from ..estimators.filter import estimate_to_disk
    from ..sensors.log import BlockSensorLog

    files = ("quaternion", "euler", "bias", "std", "nis", "flags")
    t0 = time.perf_counter()
    with Staging(args.out, command="estimate") as stage:
        stem = stage.claim(args.log.stem, str(args.log),
                           ("-estimate/quaternion.npy", "-metrics.json"))
        for name in files:
            stage.path(f"{stem}-estimate/{name}.npy", str(args.log))
        folder = stage.folder / f"{stem}-estimate"
        sample_rate = log.sample_rate  # now, while the filter's buffers do not exist yet
        with compile_progress(progress, JOBS["estimate"]), progress.phase(
                f"estimating in chunks ({log.n_runs} run(s) x {log.n_samples} samples)",
                estimate_s=2e-6 * log.n_runs * log.n_samples + 0.5, tick=True):
            chunk = {} if LONG_LOG_CHUNK is None else {"chunk": LONG_LOG_CHUNK}
            meta = estimate_to_disk(log, folder, *models, config=config, **chunk)
        wall = time.perf_counter() - t0
        k = max(1, math.ceil(log.n_samples / LONG_LOG_METRIC_SAMPLES))
        metrics = _long_metrics(log, folder, meta, k, sample_rate)
        _convert_on_disk(args, folder / "quaternion.npy")
        final_bias = np.array(np.load(folder / "bias.npy", mmap_mode="r")[0, -1])
        health = meta["health"]
        final = {"estimate_folder": args.out / f"{stem}-estimate",
                 "metrics_file": args.out / f"{stem}-metrics.json"}
        metrics.update({"log": str(args.log), "mode": args.mode,
                        "acceleration": args.acceleration, "models": meta["models"],
                        "gravity_m_s2": meta["gravity_m_s2"], "gyro_sample": meta["gyro_sample"],
                        "health": health, "considered": meta["considered"],
                        "wall_time_s": wall, "chunked": True,
                        "log_read_in_blocks": isinstance(log, BlockSensorLog),
                        "metrics_on": f"every {k} sample(s)" if k > 1 else "every sample",
                        "estimate_files": [f"{name}.npy" for name in files],
                        **_frame_record(args),
                        **{key: str(v) for key, v in final.items()}})
        notes = [n for n in (getattr(args, "read_note", ""),) if n]
        if notes:
            metrics["notes"] = notes
        stage.path(f"{stem}-metrics.json", str(args.log)).write_text(
            json.dumps(metrics, indent=2))
        stage.commit()
    return _emit_estimate(args, log, metrics, f"{meta['label']} (chunked)", final_bias, final,
                          [*notes, "plot skipped: long log (the arrays open with "
                           "numpy.load(path, mmap_mode='r'))"])


# --------------------------------------------------------------------------- the result


def _emit_estimate(args: argparse.Namespace, log: Any, metrics: dict[str, Any], label: str,
                   final_bias: np.ndarray, final: dict[str, Path], notes: list[str]) -> int:
    """The result of `dualarc estimate`: JSON or the summary lines, and a warning on stderr
    when the health record is not ``ok``."""
    health = metrics["health"]
    if args.json:
        emit_json({"command": "estimate", "version": __version__, **metrics})
    else:
        _print_estimate(args, log, metrics, label, final_bias, final, notes)
    for warning in health.get("warnings", []):
        print(f"dualarc: WARNING: {warning}", file=sys.stderr)
    if health["verdict"] != "ok":
        print(f"dualarc: warning: the estimate is {health['verdict']}: see 'health' in "
              f"{final['metrics_file']}", file=sys.stderr)
    return EXIT_OK


def _bias_source(args: argparse.Namespace, log: Any) -> str:
    """Where the considered accelerometer bias came from, for the summary line."""
    meta = dict(getattr(log, "metadata", None) or {})
    if args.accel_bias is not None:
        return "--accel-bias"
    if isinstance(meta.get("spec_parameters"), dict) or meta.get("accel_bias_std") is not None:
        return "the log's sensor"
    return "an unspecified sensor's; --accel-bias for yours"


def _print_estimate(args: argparse.Namespace, log: Any, metrics: dict[str, Any], label: str,
                    final_bias: np.ndarray, final: dict[str, Path], notes: list[str]) -> None:
    health = metrics["health"]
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
    delay = metrics.get("reference_delay_samples")
    if isinstance(delay, float) and delay != 0.0:
        side = "ahead of" if delay < 0.0 else "behind"
        print(f"  {'reference_delay_samples':24s} {delay:.3g} (the reference "
              f"{abs(delay) * 1e3 / metrics['sample_rate_hz']:.2g} ms {side} the gyro, found "
              "from their rates)")
        if metrics.get("inclination_rmse_aligned_deg") is not None:
            print(f"  {'inclination_rmse_aligned_deg':24s} "
                  f"{metrics['inclination_rmse_aligned_deg']:.4g}{on} (against the reference "
                  "read at the gyro's times)")
    print(f"  {'final_bias_deg_s':24s} " + ", ".join(f"{v:.4g}" for v in to_deg(final_bias)))
    considered = metrics.get("considered")
    if considered:
        print(f"  {'accel_bias_considered':24s} {considered['accel_bias_sigma_m_s2']:.4g} m/s^2 "
              f"({_bias_source(args, log)}): tilt sigma at least "
              f"{to_deg(considered['tilt_sigma_rad']):.3g} deg")
    if metrics.get("failed_runs"):
        print(f"  {'failed_runs':24s} {metrics['failed_runs']}")
    for i, run_health in enumerate(health["runs"]):
        tag = "health" if len(health["runs"]) == 1 else f"health (run {i})"
        why = f" ({'; '.join(run_health['reasons'])})" if run_health["reasons"] else ""
        print(f"  {tag:24s} {run_health['verdict']}{why}")
    for key, path in final.items():
        print(f"  {key:24s} {path}")
    for note in notes:
        print(f"  {note}")
