"""``dualarc simulate``: fly a manoeuvre of the thesis aircraft (a thesis phase or a level turn,
with or without turbulence) and write its truth record ``<name>.npz`` (read by
``dualarc measure``) and a summary ``<name>-summary.json``; ``<name>`` is
``SCENARIO-TURBULENCE-seedSEED``, with the run count and duration when not the default.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from .. import __version__
from ..kernels import JOBS, compile_progress
from ..outputs import Staging, check_out
from ..units import G0, to_deg, to_ft, to_kt
from .common import (
    EXIT_OK,
    UsageError,
    add_out_args,
    check_float,
    check_int,
    emit_json,
    make_progress,
)

__all__ = ["SCENARIOS", "add_parser", "run"]

#: Scenario names (those of :mod:`dualarc.plant.scenarios`, listed here so that building the
#: parser loads nothing heavy; ``tests/test_cli.py`` checks they agree).
SCENARIOS = ("phase1", "phase2", "phase3", "turn60", "turn30")


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``simulate`` sub-command (with the ``common`` options) to ``subparsers``."""
    s = subparsers.add_parser("simulate", parents=[common],
                              help="fly a thesis manoeuvre and write its truth record (.npz)",
                              description="Fly a manoeuvre of the thesis aircraft and write its "
                                          "truth record (<name>.npz, read by `dualarc "
                                          "measure`) and a summary (<name>-summary.json); "
                                          "<name> is SCENARIO-TURBULENCE-seedSEED, with the "
                                          "run count and duration when not the default.")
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
                   help="seconds, a multiple of the 0.01 s step, within the limit of config files "
                        "(default: the scenario's: 10 s, turns 100 s)")
    add_out_args(s, "dualarc-out", "output folder")
    return s


def _simulate_name(args: argparse.Namespace, default_duration: float) -> str:
    name = f"{args.scenario}-{args.turbulence}-seed{args.seed}"
    if args.runs > 1:
        name += f"-{args.runs}runs"
    if args.duration is not None and args.duration != default_duration:
        name += f"-{args.duration:g}s"
    return name


def _check_duration(args: argparse.Namespace, sc: Any) -> None:
    """--duration: positive, at most the limit of the config files
    (:data:`dualarc.validation.CONFIG_RANGES`), and a whole number of time steps."""
    from ..validation import CONFIG_RANGES

    low, high, unit, _ = CONFIG_RANGES["duration"]
    check_float("--duration", args.duration, unit=unit)
    if args.duration is not None and not low < args.duration <= high:
        raise UsageError(f"--duration must be more than {low:g} and at most {high:g} {unit} "
                         f"(the limit of config files); got {args.duration:g} {unit}")
    if args.duration is not None:
        steps = args.duration / sc.dt
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise UsageError(f"--duration must be a multiple of the {sc.dt:g} s time step; got "
                             f"{args.duration:g} s")


def _summary(args: argparse.Namespace, sc: Any, traj: Any, name: str,
             wall: float) -> dict[str, Any]:
    """The summary of a flown trajectory (``<name>-summary.json`` and the printed lines)."""
    e = to_deg(traj.euler)
    w = to_deg(traj.omega)
    nz = traj.load_factor
    return {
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


def _print_summary(description: str, summary: dict[str, Any]) -> None:
    print(f"dualarc {__version__}: {description}")
    for key, value in summary.items():
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.4g}" for v in value)
        elif isinstance(value, dict):
            value = json.dumps({k: round(v, 4) for k, v in value.items()})
        print(f"  {key:24s} {value}")


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc simulate``; returns the exit code."""
    from ..plant.scenarios import get_scenario, run_scenario

    check_int("--runs", args.runs, 1)
    check_int("--seed", args.seed, 0)
    sc = get_scenario(args.scenario)
    _check_duration(args, sc)
    check_out(args.out, force=args.force)
    name = _simulate_name(args, sc.duration)
    Staging(args.out, command="simulate").check_free([f"{name}.npz", f"{name}-summary.json"])
    if args.duration is not None and args.duration != sc.duration:
        sc = sc.with_options(duration=args.duration)
    turb = None if args.turbulence == "none" else args.turbulence
    rng = np.random.default_rng(args.seed)
    progress = make_progress(args)
    t0 = time.perf_counter()
    with compile_progress(progress, JOBS["simulate"]), progress.phase(
            f"flying {sc.name}, {sc.duration:g} s x {args.runs} run(s)",
            estimate_s=0.5 + 0.004 * sc.duration * args.runs, tick=True):
        traj = run_scenario(sc, turbulence=turb, rng=rng, batch=args.runs)
    wall = time.perf_counter() - t0
    traj.metadata.update({"seed": args.seed, "runs": args.runs, "version": __version__,
                          "turbulence_level": args.turbulence})
    summary = _summary(args, sc, traj, name, wall)
    with Staging(args.out, command="simulate") as stage:
        traj.save(stage.path(f"{name}.npz"))
        stage.path(f"{name}-summary.json").write_text(json.dumps(summary, indent=2))
        stage.commit()
    if args.json:
        emit_json({"command": "simulate", "version": __version__, **summary})
        return EXIT_OK
    _print_summary(sc.description, summary)
    return EXIT_OK
