"""What GNSS velocity adds to the aircraft's attitude, forward and smoothed, on both plants.

Run on demand::

    python benchmarks/bench_gnss_aiding.py                   # seed 21, both plants, 3 runs
    python benchmarks/bench_gnss_aiding.py --seed 5 --plants builtin

Each thesis manoeuvre (Phases I-III, 10 s) and the 100 s banked turn ``turn60`` (scored after
its 20 s level lead-in), calm and in severe turbulence, thesis sensors (gyro bias 0.2 deg/s per
axis, unknown to every filter), each filter started from the true attitude: the largest roll /
pitch error of each run (deg), mean over the runs, for gravity with the aircraft's
flight-regime logic (``grav``), air-data acceleration compensation (``air``) and GNSS
velocity (``gnss``), the forward filter (``F``, ``estimate``) and the smoother (``S``,
``smooth``, the default of ``dualarc estimate``).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys

import numpy as np

from dualarc.estimators.filter import estimate, models_for
from dualarc.estimators.smoother import smooth
from dualarc.sensors.simulate import measure

AIDING = (("grav", "gravity", "none"), ("air", "gravity", "air-data"), ("gnss", "gnss", "none"))


def _errors(est, log, window) -> tuple[float, float]:
    e = np.degrees((est.euler - log.truth["euler"] + np.pi) % (2 * np.pi) - np.pi)
    e = np.abs(e[:, window])
    return float(np.mean(e[..., 0].max(axis=1))), float(np.mean(e[..., 1].max(axis=1)))


def _fly(plant: str, scenario: str, turbulence, runs: int, rng: np.random.Generator):
    if plant == "builtin":
        from dualarc.plant.scenarios import run_scenario

        return run_scenario(scenario, turbulence=turbulence, rng=rng, batch=runs)
    from dualarc.plant.jsbsim_plant import fly_jsbsim

    return fly_jsbsim(scenario, turbulence=turbulence, rng=rng, batch=runs)


def row(plant: str, scenario: str, turbulence, runs: int, seed: int) -> str:
    rng = np.random.default_rng(seed)
    log = measure(_fly(plant, scenario, turbulence, runs, rng), "thesis", rng)
    window = log.time >= (20.0 if scenario == "turn60" else 0.0)
    q0 = log.truth["quaternion"][:, 0]
    cells = [f"{plant} {scenario} {turbulence or 'calm'}"]
    for _, mode, acc in AIDING:
        models = models_for(log, mode, acc, "aircraft", magnetometer=False)
        for fn in (estimate, smooth):
            r, p = _errors(fn(log, *models, initial=q0), log, window)
            cells.append(f"{r:.2f} / {p:.2f}")
    return "| " + " | ".join(cells) + " |"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--plants", default="builtin,jsbsim")
    args = ap.parse_args(argv)
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; command: python benchmarks/bench_gnss_aiding.py "
          + " ".join(sys.argv[1:]) + "\n")
    head = ["case"] + [f"{name} {w}" for name, _, _ in AIDING for w in ("F", "S")]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for plant in args.plants.split(","):
        for scenario in ("phase1", "phase2", "phase3", "turn60"):
            for turbulence in (None, "severe"):
                print(row(plant, scenario, turbulence, args.runs, args.seed), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
