"""``dualarc measure``: simulate the sensors (rate gyro, centre triad, the arc accelerometers,
air data, GNSS velocity) along a trajectory written by ``dualarc simulate``, and write the
sensor log ``<traj>-<spec>-seed<S>-log.npz`` that ``dualarc estimate`` reads.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .. import __version__
from ..outputs import Staging, check_out
from .common import EXIT_OK, add_out_args, check_int, emit_json, make_progress

__all__ = ["SENSOR_PRESETS", "add_parser", "run"]

#: Sensor-preset names (those of :mod:`dualarc.sensors.errors`, listed here so that building
#: the parser loads nothing heavy; ``tests/test_cli.py`` checks they agree).
SENSOR_PRESETS = ("thesis", "table-4.26", "adxrs450-adxl326-a", "adxrs450-adxl326-b",
                  "adxrs450-adxl326-c", "table-4.7")


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``measure`` sub-command (with the ``common`` options) to ``subparsers``."""
    m = subparsers.add_parser("measure", parents=[common],
                              help="simulate the sensors along a trajectory: a sensor log "
                                   "(.npz) for `dualarc estimate`",
                              description="Simulate the sensors (rate gyro, centre triad, the "
                                          "arc accelerometers, air data, GNSS velocity) along "
                                          "a trajectory written by `dualarc simulate`, and "
                                          "write the sensor log <traj>-<spec>-seed<S>-log.npz "
                                          "that `dualarc estimate` reads.")
    m.add_argument("trajectory", type=Path, metavar="TRAJ",
                   help="trajectory file written by `dualarc simulate` (.npz)")
    m.add_argument("--spec", default="thesis", choices=SENSOR_PRESETS,
                   help="sensor error preset (default: thesis, Tables 4.7 and 4.26-4.32)")
    m.add_argument("--seed", type=int, default=0, help="random seed of the sensor noise "
                                                     "(default: 0)")
    add_out_args(m, "dualarc-out", "output folder")
    return m


def _is_sensor_log(path: Path) -> bool:
    try:
        with np.load(path, allow_pickle=False) as data:
            return "format" in data.files and str(data["format"]).startswith("dualarc.Sensor")
    except (OSError, ValueError):
        return False


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc measure``; returns the exit code."""
    from ..sensors.simulate import measure
    from ..trajectory import Trajectory

    check_int("--seed", args.seed, 0)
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
    progress = make_progress(args)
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
        emit_json({"command": "measure", "version": __version__, **summary})
        return EXIT_OK
    print(f"dualarc {__version__}: sensor log of {args.trajectory} ({args.spec} sensors)")
    for key, value in summary.items():
        print(f"  {key:24s} {value:.4g}" if isinstance(value, float)
              else f"  {key:24s} {value}")
    return EXIT_OK
