"""Command line: ``dualarc``.

With no sub-command it runs the main job on its built-in default.  Until the feasibility study
exists, that is a simulation of the thesis's Phase III manoeuvre (with turbulence, seed 0): it
prints a summary and writes the trajectory to ``dualarc-out/phase3.npz``.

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
from .units import G0, to_deg, to_ft, to_kt

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="dualarc",
        description=(
            "Attitude and rate-gyro-bias estimation with a dual-arc accelerometer array.\n"
            "Run with no arguments for the default job: the thesis's Phase III manoeuvre."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  dualarc                               default job (Phase III, turbulence)\n"
            "  dualarc simulate --scenario phase1    Phase I, calm air\n"
            "  dualarc simulate --turbulence severe --seed 7 --out runs/\n"
            "  dualarc trim --density thesis         trim with the thesis's air density\n"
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
    return p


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
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["simulate", *(argv or [])])
    try:
        if args.command == "simulate":
            return _cmd_simulate(args)
        if args.command == "trim":
            return _cmd_trim(args)
    except (ValueError, TypeError, RuntimeError, OSError) as exc:
        print(f"dualarc: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    parser.print_help()
    return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
