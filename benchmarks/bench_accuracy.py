"""Accuracy of every estimator and peer, side by side, on real and simulated data.

Run on demand::

    python benchmarks/bench_accuracy.py                 # everything available
    python benchmarks/bench_accuracy.py --no-aircraft   # BROAD / PX4 only
    python benchmarks/bench_accuracy.py --runs 4 --out accuracy.md

Real data: every BROAD trial under ``../shared/data/broad`` (or ``$DUALARC_SHARED_DATA/broad``):
inclination RMSE over the benchmark's movement samples (deg).  Aircraft: the 100 s banked turn
``turn60`` (20 s level, 60 deg bank held 60 s) on the built-in plant and on JSBSim's f16 (when
installed), calm and severe turbulence, thesis sensors (gyro bias 0.2 deg/s per axis, unknown
to every filter), each filter started from the true attitude: maximum roll and pitch error after
20 s (deg), mean over runs.  Rows whose input includes the simulation truth say ``TRUTH-FED``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from dualarc.estimators.filter import estimate, models_for
from dualarc.estimators.models import (
    AirData,
    AirDataVelocity,
    CoordinatedTurn,
    GnssVelocity,
    Gravity,
    ReferenceAcceleration,
    ZeroRate,
)

ROOT = Path(__file__).resolve().parents[1]


def _data_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    return Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()


def _peers():
    from dualarc.estimators import peers

    return peers, [p for p in ("vqf", "fusion", "madgwick", "mahony", "gyro-only")
                   if p in peers.available_peers()]


def broad_table(out: list[str]) -> None:
    from dualarc.readers import broad_rmse, read_broad

    files = sorted((_data_dir() / "broad").glob("*.hdf5"))
    if not files:
        out.append("No BROAD trials found (set DUALARC_SHARED_DATA).\n")
        return
    peers, names = _peers()
    # VQF here is the causal filter (VQF.updateBatch); vqf.offlineVQF is in bench_smoother.py
    head = ["trial", "dualarc default",
            *("causal vqf (updateBatch)" if p == "vqf" else p for p in names)]
    out.append("### BROAD: inclination RMSE over the movement samples (deg)\n")
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    ratios = []
    for f in files:
        log = read_broad(f)
        t0 = time.perf_counter()
        ours = float(np.degrees(broad_rmse(estimate(log), log)))
        wall = time.perf_counter() - t0
        row = [f.stem, f"{ours:.3f} ({log.n_samples / wall / 1e3:.0f}k samples/s)"]
        for p in names:
            try:
                r = float(np.degrees(broad_rmse(peers.run_peer(p, log), log)))
                row.append(f"{r:.3f}")
                if p == "vqf":
                    ratios.append(ours / r)
            except Exception as exc:  # a peer failing is a result, not a crash
                row.append(f"failed ({type(exc).__name__})")
        out.append("| " + " | ".join(row) + " |")
    if ratios:
        out.append(f"\ndualarc / causal VQF: mean {np.mean(ratios):.3f}, max {np.max(ratios):.3f} "
                   f"over {len(ratios)} trial(s)\n")


def broad_heading_table(out: list[str], files: list[Path] | None = None) -> None:
    """Heading RMSE (constant offset removed) on the BROAD trials (``files``, default: every
    trial of the shared data's ``broad`` folder): the causal filter 6-axis and
    with the magnetometer (its default), the smoother with it (``smooth``, what
    ``dualarc.estimate`` returns for a recorded log), VQF's 6D and 9D (causal ``updateBatch``
    with ``imu_mag``) and ``offlineVQF``'s 9D; with more than two trials, their mean."""
    from dualarc.estimators.filter import default_models
    from dualarc.estimators.smoother import smooth
    from dualarc.frames import quaternion_from_frames, vectors_from_body
    from dualarc.readers import broad_rmse, heading_rmse, read_broad

    if files is None:
        files = sorted((_data_dir() / "broad").glob("*.hdf5"))
    if not files:
        return
    try:
        import vqf
    except ImportError:
        vqf = None
    out.append("### BROAD: heading RMSE, constant offset removed (deg); inclination RMSE of "
               "the 9-axis runs in brackets\n")
    out.append("| trial | dualarc causal 6-axis | dualarc causal with magnetometer (default) | "
               "dualarc smoothed with magnetometer (default) | causal VQF 6D | causal VQF 9D | "
               "`offlineVQF` 9D |")
    out.append("|---|---|---|---|---|---|---|")
    table = []
    for f in files:
        log = read_broad(f)
        if log.magnetometer is None:
            continue
        six = estimate(log, *default_models(log, magnetometer=False))
        nine, smoothed = estimate(log), smooth(log)
        values = [heading_rmse(six, log)[0], heading_rmse(nine, log)[0],
                  heading_rmse(smoothed, log)[0]]
        if vqf is not None:
            # VQF on the IMU's own z-up axes (FLU); its ENU quaternion into body FRD -> NED
            g, a, m = (np.ascontiguousarray(vectors_from_body(x[0], "FLU"))
                       for x in (log.gyro, log.accel, log.magnetometer))
            res = vqf.VQF(log.dt).updateBatch(g, a, m)
            qs = [res["quat6D"], res["quat9D"], vqf.offlineVQF(g, a, m, log.dt)["quat9D"]]
            values += [heading_rmse(quaternion_from_frames(q, "FLU", "ENU")[None], log)[0]
                       for q in qs]
        table.append(np.degrees(values))
        row = [f"{v:.3f}" for v in table[-1]]
        row[1] += f" ({np.degrees(broad_rmse(nine, log)):.3f})"
        row += ["(vqf not installed)"] * (6 - len(row))
        out.append(f"| {f.stem} | " + " | ".join(row) + " |")
    if len(table) > 2 and len({len(r) for r in table}) == 1:
        out.append(f"| mean of {len(table)} | "
                   + " | ".join(f"{v:.3f}" for v in np.mean(table, axis=0)) + " |")
    out.append("")


def _aircraft_log(plant: str, turbulent: bool, runs: int, seed: int):
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(seed)
    if plant == "builtin":
        from dualarc.plant.scenarios import run_scenario

        traj = run_scenario("turn60", turbulence=turbulent, rng=rng, batch=runs)
    else:
        from dualarc.plant.jsbsim_plant import fly_jsbsim

        traj = fly_jsbsim("turn60", turbulence="severe" if turbulent else None, rng=rng,
                          batch=runs)
    return measure(traj, "thesis", rng)


def _errors(est, log, window) -> tuple[float, float]:
    e = np.degrees((est.euler - log.truth["euler"] + np.pi) % (2 * np.pi) - np.pi)
    e = np.abs(e[:, window])
    return float(np.mean(e[..., 0].max(axis=1))), float(np.mean(e[..., 1].max(axis=1)))


def aircraft_table(out: list[str], runs: int, seed: int) -> None:
    from dualarc.plant.jsbsim_plant import jsbsim_available

    peers, names = _peers()
    plants = ["builtin"] + (["jsbsim"] if jsbsim_available() else [])
    rows = [
        ("dualarc, no aiding (aircraft regimes)", lambda lg: models_for(lg, "gravity", "none",
                                                                        "aircraft")),
        ("dualarc, no aiding (generic IMU)", lambda lg: (Gravity(), ZeroRate(),
                                                         CoordinatedTurn())),
        ("dualarc, air data (default without GNSS)", lambda lg: (AirData(), ZeroRate(),
                                                                 CoordinatedTurn())),
        ("dualarc, air-data INS with wind states", lambda lg: (AirDataVelocity(), ZeroRate())),
        ("dualarc, GNSS velocity (default)", lambda lg: (GnssVelocity(), ZeroRate())),
        ("TRUTH-FED dualarc, true acceleration", lambda lg: (ReferenceAcceleration(),)),
    ]
    cases = [(p, t) for p in plants for t in (False, True)]
    out.append("### Aircraft, 60 deg banked turn held 60 s: max roll / pitch error after 20 s "
               f"(deg, mean of {runs} runs)\n")
    head = ["estimator"] + [f"{p} {'severe' if t else 'calm'}" for p, t in cases]
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    logs = {c: _aircraft_log(c[0], c[1], runs, seed) for c in cases}
    table = {}
    for name, make in rows:
        for c, log in logs.items():
            est = estimate(log, *make(log), initial=log.truth["quaternion"][:, 0])
            table[(name, c)] = _errors(est, log, log.time >= 20.0)
    for p in names:
        for c, log in logs.items():
            try:
                est = peers.run_peer(p, log, initial=log.truth["quaternion"][:, 0])
                table[(p, c)] = _errors(est, log, log.time >= 20.0)
            except Exception:
                table[(p, c)] = (np.nan, np.nan)
    for name in [r[0] for r in rows] + names:
        cells = [f"{table[(name, c)][0]:.2f} / {table[(name, c)][1]:.2f}" for c in cases]
        out.append("| " + " | ".join([name, *cells]) + " |")
    out.append("")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-broad", action="store_true")
    ap.add_argument("--no-aircraft", action="store_true")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", type=Path, default=None, help="also write the tables here")
    args = ap.parse_args(argv)
    out = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
           f"{platform.python_version()}; command: python benchmarks/bench_accuracy.py "
           + " ".join(sys.argv[1:]) + "\n"]
    if not args.no_broad:
        broad_table(out)
        broad_heading_table(out)
    if not args.no_aircraft:
        aircraft_table(out, args.runs, args.seed)
    text = "\n".join(out)
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
