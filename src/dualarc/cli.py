"""Command line: ``dualarc``.

With no sub-command it runs the main job on its built-in default: the feasibility study
(``dualarc study``: thesis Chapter 4 regenerated beside the published values, with the honest
estimators), written to ``dualarc-report/``.

Degrees, feet, knots and g appear only here, at the edge; everything inside is SI.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import __version__
from .progress import Progress
from .units import G0, to_deg, to_ft, to_kt

DEFAULT_RUNS = 20
EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2


def _parser() -> argparse.ArgumentParser:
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
            "  dualarc simulate --scenario phase1    Phase I, calm air\n"
            "  dualarc simulate --turbulence severe --seed 7 --out runs/\n"
            "  dualarc trim --density thesis         trim with the thesis's air density\n"
            "  dualarc estimate flight.csv           MEKF attitude from a recorded log\n"
            "  dualarc design --radius-in 6          array observability and bounds\n"
            "  dualarc sweep arc_count --runs 5      Monte Carlo sweep of sensors per arc\n"
            "  dualarc estimate ../shared/data/broad/02_undisturbed_slow_rotation_B.hdf5\n"
        ),
    )
    p.add_argument("--version", action="version", version=f"dualarc {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("simulate", help="fly a thesis manoeuvre and write its truth record")
    s.add_argument("--scenario", default="phase3", choices=("phase1", "phase2", "phase3"),
                   help="manoeuvre (default: phase3)")
    s.add_argument("--turbulence", default="severe",
                   choices=("none", "light", "moderate", "severe"),
                   help="MIL-F-8785C turbulence level, von Karman, L = 2500 ft "
                        "(default: severe, as the thesis)")
    s.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    s.add_argument("--runs", type=int, default=1, help="Monte Carlo runs (default: 1)")
    s.add_argument("--duration", type=float, default=10.0, help="seconds (default: 10)")
    s.add_argument("--out", type=Path, default=Path("dualarc-out"),
                   help="output folder (default: ./dualarc-out)")

    t = sub.add_parser("trim", help="trim the thesis aircraft and print the result")
    t.add_argument("--airspeed-kt", type=float, default=300.0, help="true airspeed (kt)")
    t.add_argument("--altitude-ft", type=float, default=20000.0, help="altitude (ft)")
    t.add_argument("--density", default="isa", choices=("isa", "thesis"),
                   help="air density model (default: isa)")

    st = sub.add_parser(
        "study", help="the thesis's feasibility study (Chapter 4) with an HTML report",
        description="Regenerate the thesis's Chapter 4 side by side with the published values "
                    "and the honest estimators, and write a report folder (index.html, "
                    "report.md, tables/*.csv, figures/*.png, config.json).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="studies:\n"
               "  nominal      Phases I-III with and without turbulence (default)\n"
               "  sensitivity  gyro bias 0.2-10 deg/s by slope 0-1 deg/s/hr "
               "(Tables 4.10-4.25)\n"
               "  sensors      alternative noise and ADXRS450/ADXL326 studies A-C "
               "(Tables 4.26-4.36)\n"
               "  extended     Phase III extended to 50 s (Figure 4.69)\n"
               "  all          every study above\n")
    st.add_argument("which", nargs="?", default="nominal",
                    choices=("nominal", "sensitivity", "sensors", "extended", "all"),
                    help="which study (default: nominal)")
    st.add_argument("--runs", type=int, default=None,
                    help=f"Monte Carlo runs per case (default: {DEFAULT_RUNS})")
    st.add_argument("--seed", type=int, default=None, help="random seed (default: 0)")
    st.add_argument("--out", type=Path, default=Path("dualarc-report"),
                    help="report folder (default: ./dualarc-report)")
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
    st.add_argument("--no-progress", action="store_true", help="no progress output")

    e = sub.add_parser(
        "estimate", help="estimate attitude and gyro bias from a sensor log (CSV, NPZ, BROAD "
                         "HDF5, PX4 ULog)",
        description="Estimate attitude and gyro bias from a sensor log (.csv, .npz, BROAD "
                    ".hdf5/.h5, PX4 .ulg) with the composable error-state filter "
                    "(dualarc.estimators.filter): by default it fuses every aiding source "
                    "the log holds (GNSS velocity, else air data, else the accelerometer "
                    "alone, with rest and turn detection).  Writes <stem>-estimate.npz, "
                    "<stem>-metrics.json (with the filter's health record) and "
                    "<stem>-estimate.png.")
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
    e.add_argument("--vehicle", default=None, choices=("generic", "aircraft"),
                   help="vehicle dynamics for the flight-regime logic (default: the log's "
                        "metadata 'vehicle', else generic)")
    e.add_argument("--gravity", type=float, default=None, metavar="M_S2",
                   help="local gravity magnitude (m/s^2); default: the log's metadata "
                        "'gravity_m_s2', else 9.80665")
    e.add_argument("--gyro-sample", default=None, choices=("instantaneous", "interval-mean"),
                   help="what a gyro sample is: the rate at its time stamp, or the mean rate "
                        "over the interval ending there (integrating IMUs, PX4); default: "
                        "the log's metadata 'gyro_sample', else interval-mean")
    e.add_argument("--out", type=Path, default=Path("dualarc-out"),
                   help="output folder (default: ./dualarc-out)")
    e.add_argument("--no-plot", action="store_true", help="do not write the PNG plot")
    e.add_argument("--gyro-noise", type=float, default=None, metavar="DEG_S",
                   help="gyro white noise per sample (deg/s); default: the log's metadata "
                        "(BROAD: measured at rest), else 0.29 deg/s")
    e.add_argument("--accel-noise", type=float, default=None, metavar="M_S2",
                   help="accelerometer white noise per sample (m/s^2); default: the log's "
                        "metadata, else 0.04 m/s^2")
    from .design.cli import add_design_parser
    from .scale.cli import add_sweep_parser

    add_design_parser(sub)
    add_sweep_parser(sub)
    return p


def _estimate_plot(path: Path, est, log, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .attitude import quat_to_euler

    t = est.time
    e = to_deg(est.euler[0])
    # roll shown within +/-180 deg of the nearest multiple of 180 deg to its median, so that an
    # upside-down sensor frame (BROAD: the IMU's z points up, roll ~ 180 deg) does not wrap
    centre = 180.0 * np.round(np.nanmedian(e[:, 0]) / 180.0)

    def roll(x):
        return (x - centre + 180.0) % 360.0 - 180.0 + centre

    e[:, 0] = roll(e[:, 0])
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ref = log.reference_quaternion
    if ref is not None:
        r = ref[0]
        ok = np.all(np.isfinite(r), axis=-1)
        er = np.full((t.size, 3), np.nan)
        er[ok] = to_deg(quat_to_euler(r[ok]))
        er[:, 0] = roll(er[:, 0])
        label = str(log.metadata.get("reference") or "reference")
        ax[0].plot(t, er[:, 0], "k", lw=0.8, label=label)
        ax[1].plot(t, er[:, 1], "k", lw=0.8, label=label)
    ax[0].plot(t, e[:, 0], "C0", lw=0.8, label="MEKF")
    ax[1].plot(t, e[:, 1], "C0", lw=0.8, label="MEKF")
    ax[0].set_ylabel("roll (deg)")
    ax[1].set_ylabel("pitch (deg)")
    ax[0].legend(loc="best", fontsize=8)
    b = to_deg(est.bias[0])
    for i, name in enumerate("xyz"):
        ax[2].plot(t, b[:, i], f"C{i}", lw=0.8, label=f"b_{name}")
    ax[2].set_ylabel("gyro bias (deg/s)")
    ax[2].set_xlabel("time (s)")
    ax[2].legend(loc="best", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _cmd_estimate(args: argparse.Namespace) -> int:
    from .estimators.filter import FilterConfig, estimate, models_for
    from .readers import attitude_metrics, read_log
    from .units import DEG

    for flag, value in (("--gyro-noise", args.gyro_noise), ("--accel-noise", args.accel_noise),
                        ("--gravity", args.gravity)):
        if value is not None and not value > 0.0:
            print(f"dualarc: error: {flag} must be positive; got {value}", file=sys.stderr)
            return EXIT_USAGE
    if args.gravity is not None and not 9.0 <= args.gravity <= 10.5:
        print(f"dualarc: error: --gravity is the local gravity magnitude in m/s^2 (9.0 to "
              f"10.5); got {args.gravity}", file=sys.stderr)
        return EXIT_USAGE
    try:
        log = read_log(args.log)
    except ImportError as exc:
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    config = FilterConfig(
        gyro_noise=None if args.gyro_noise is None else args.gyro_noise * DEG,
        accel_noise=args.accel_noise, gravity=args.gravity, gyro_sample=args.gyro_sample)
    try:
        models = models_for(log, args.mode, args.acceleration, args.vehicle)
    except ValueError as exc:
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    t0 = time.perf_counter()
    est = estimate(log, *models, config=config)
    wall = time.perf_counter() - t0
    metrics = attitude_metrics(est, log)
    health = est.metadata["health"]
    metrics.update({"log": str(args.log), "mode": args.mode, "acceleration": args.acceleration,
                    "models": est.metadata["models"], "config": est.metadata["config"],
                    "gravity_m_s2": est.metadata["gravity_m_s2"],
                    "gyro_sample": est.metadata["gyro_sample"], "health": health,
                    "wall_time_s": wall})

    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.log.stem
    npz = args.out / f"{stem}-estimate.npz"
    np.savez_compressed(npz, time=est.time, quaternion=est.quaternion, euler=est.euler,
                        bias=est.bias, std=est.std, nis=est.nis, flags=est.flags,
                        status=est.status, label=np.array(est.label))
    mpath = args.out / f"{stem}-metrics.json"
    mpath.write_text(json.dumps(metrics, indent=2))

    print(f"dualarc {__version__}: {est.label}")
    print(f"  {'log':24s} {args.log} ({log.n_samples} samples, "
          f"{metrics['duration_s']:.4g} s, {metrics['sample_rate_hz']:.4g} Hz)")
    print(f"  {'reference':24s} {metrics['reference']}")
    for key in ("inclination_rmse_deg", "inclination_max_deg", "roll_rmse_deg",
                "pitch_rmse_deg"):
        if metrics.get(key) is not None:
            print(f"  {key:24s} {metrics[key]:.4g}")
    print(f"  {'final_bias_deg_s':24s} "
          + ", ".join(f"{v:.4g}" for v in to_deg(est.bias[0, -1])))
    if metrics.get("failed_runs"):
        print(f"  {'failed_runs':24s} {metrics['failed_runs']}")
    for i, run in enumerate(health["runs"]):
        tag = "health" if len(health["runs"]) == 1 else f"health (run {i})"
        why = f" ({'; '.join(run['reasons'])})" if run["reasons"] else ""
        print(f"  {tag:24s} {run['verdict']}{why}")
    print(f"  {'estimate_file':24s} {npz}")
    print(f"  {'metrics_file':24s} {mpath}")
    if health["verdict"] != "ok":
        print(f"dualarc: warning: the estimate is {health['verdict']}: see 'health' in "
              f"{mpath}", file=sys.stderr)
    if not args.no_plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("  plot skipped: matplotlib is not installed (pip install dualarc[plot])")
        else:
            png = args.out / f"{stem}-estimate.png"
            _estimate_plot(png, est, log, f"{stem}: {est.label}")
            print(f"  {'plot_file':24s} {png}")
    return EXIT_OK


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .plant.scenarios import get_scenario, run_scenario

    if args.runs < 1:
        print(f"dualarc: error: --runs must be at least 1; got {args.runs}", file=sys.stderr)
        return EXIT_USAGE
    sc = get_scenario(args.scenario)
    if args.duration != sc.duration:
        sc = sc.with_options(duration=args.duration)
    turb = None if args.turbulence == "none" else args.turbulence
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    traj = run_scenario(sc, turbulence=turb, rng=rng, batch=args.runs)
    wall = time.perf_counter() - t0
    traj.metadata.update({"seed": args.seed, "runs": args.runs, "version": __version__})
    args.out.mkdir(parents=True, exist_ok=True)
    path = traj.save(args.out / f"{sc.name}.npz")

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
        "trajectory_file": str(path),
    }
    print(f"dualarc {__version__}: {sc.description}")
    for key, value in summary.items():
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.4g}" for v in value)
        elif isinstance(value, dict):
            value = json.dumps({k: round(v, 4) for k, v in value.items()})
        print(f"  {key:24s} {value}")
    (args.out / f"{sc.name}-summary.json").write_text(json.dumps(summary, indent=2))
    return EXIT_OK


def _cmd_study(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .report.render import write_report
    from .studies import study as S

    cfg = S.load_config(args.config, S.StudyConfig(runs=DEFAULT_RUNS))
    if args.runs is not None:
        if args.runs < 1:
            print(f"dualarc: error: --runs must be at least 1; got {args.runs}",
                  file=sys.stderr)
            return EXIT_USAGE
        cfg = replace(cfg, runs=args.runs)
    if args.seed is not None:
        cfg = replace(cfg, seed=args.seed)
    if args.plant is not None:
        cfg = replace(cfg, plant=args.plant)
    if not args.no_peers and not cfg.peers:
        from .estimators.peers import available_peers

        cfg = replace(cfg, peers=tuple(available_peers()))
    progress = Progress(not args.no_progress)
    which = ("nominal", "sensitivity", "sensors", "extended") if args.which == "all" else (
        args.which,)
    runners = {"nominal": S.run_nominal, "sensitivity": S.run_sensitivity,
               "sensors": S.run_sensor_studies, "extended": S.run_extended}
    t0 = time.perf_counter()
    for name in which:
        run = runners[name](cfg, quick=args.quick, progress=progress)
        progress.done()
        out = args.out if len(which) == 1 else args.out / name
        index = write_report(run, out)
        print(f"dualarc {__version__}: {run.title}: {sum(len(t.rows) for t in run.tables)} "
              f"table rows, {len(run.cases)} cases x {cfg.runs if not args.quick else 'quick'} "
              f"runs in {run.timings['total_s']:.1f} s")
        print(f"  report: {index}")
    print(f"  total wall time {time.perf_counter() - t0:.1f} s")
    return EXIT_OK


def _cmd_trim(args: argparse.Namespace) -> int:
    from .plant.simulate import FlightCondition, trim
    from .units import FT, KT

    cond = FlightCondition(airspeed=args.airspeed_kt * KT, altitude=args.altitude_ft * FT,
                           density=args.density)
    result = trim(condition=cond)
    for key, value in result.summary().items():
        print(f"  {key:32s} {value:.6g}")
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dualarc`` command; returns the process exit code."""
    parser = _parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version")):
        argv = ["study", *argv]  # the default job
    args = parser.parse_args(argv)
    try:
        if args.command == "simulate":
            return _cmd_simulate(args)
        if args.command == "trim":
            return _cmd_trim(args)
        if args.command == "study":
            return _cmd_study(args)
        if args.command == "design":
            from .design.cli import cmd_design

            return cmd_design(args)
        if args.command == "sweep":
            from .scale.cli import cmd_sweep

            return cmd_sweep(args)
        if args.command == "estimate":
            return _cmd_estimate(args)
    except (ValueError, TypeError, RuntimeError, OSError) as exc:
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    parser.print_help()
    return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
