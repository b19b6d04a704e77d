"""Monte Carlo benchmark: runs of Phase III in severe turbulence (plant, array, the one filter).

Run on demand (not part of the test suite)::

    python benchmarks/bench_montecarlo.py               # 1000 runs, prints the figures
    python benchmarks/bench_montecarlo.py --runs 10000 --single 0 --no-sweep
    python benchmarks/bench_montecarlo.py --runs 200    # shorter
    python benchmarks/bench_montecarlo.py --json        # machine-readable

Each run flies the thesis aircraft through Phase III in severe MIL-F-8785C turbulence (10 s at
100 Hz, :func:`~dualarc.plant.scenarios.run_scenario`), simulates the thesis sensors with the
dual-arc array (:func:`~dualarc.sensors.simulate.measure`, 29 accelerometers and the gyro, air data,
GNSS) and runs two modes of the one filter (:func:`dualarc.estimators.filter.estimate` on the
chunk's batch, its default configuration, ``covariance="diag"``: ``models_for(log, "gravity",
"reference")``, gravity with the true acceleration, and ``models_for(log, "gnss")``, GNSS
velocity with the 12-state INS and the zero-rate update), then reduces each run to its metrics
(pitch and roll RMS and maximum errors), which are streamed to a CSV file chunk by chunk.  The
runs go through in batches (``--chunk`` runs at a time, default 100), which bounds the memory:
only one chunk's time histories exist at any moment.

Reported, each beside its target or its comparison, in the same run:

* serial wall time for all runs, runs per second, the split plant / sensors / filter, and the
  peak resident memory of the process (target, issue 19: 10,000 runs under 60 s on a 2-core
  machine, 6 ms a run; under 2 GB);
* the same chunks on a process pool (``--workers``, default: every core): wall time, speed-up
  over serial, peak memory of the largest worker, and whether the per-run metrics are
  identical to the serial ones (they must be: same chunks, same seeds);
* the cost of a run flown one at a time (batch of 1) against its share of a batch;
* the sweep engine (:func:`dualarc.scale.run_sweep`, every run its own seeded one-run case on
  the process pool, the study's estimators ``mekf_reference`` and ``mekf_gnss``: whatever
  filter :mod:`dualarc.studies.feasibility` runs for them, the earlier MEKF until the study
  moves to the one filter; ``--no-sweep`` skips it).

Measured figures: ``docs/scale.md`` ("Speed: batched runs and the Monte Carlo benchmark").
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import resource
import shutil
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

#: The issue's target: 10,000 runs in under 60 s on 2 cores.
TARGET_RUNS = 10_000
TARGET_WALL_S = 60.0
TARGET_RSS_GB = 2.0
METRIC_NAMES = ("ref_pitch_rmse_deg", "ref_roll_rmse_deg", "ref_max_deg",
                "gnss_pitch_rmse_deg", "gnss_roll_rmse_deg", "gnss_max_deg")


def _rss_gb(who: int = resource.RUSAGE_SELF) -> float:
    """Peak resident set size (GB); ``ru_maxrss`` is in KiB on Linux, bytes on macOS."""
    r = resource.getrusage(who).ru_maxrss
    return r / (1024**3 if sys.platform == "darwin" else 1024**2)


def _metrics(est, traj) -> np.ndarray:
    """Per-run pitch and roll RMS error and max absolute error (deg): shape (B, 3)."""
    from dualarc.estimators.metrics import wrap
    from dualarc.units import to_deg

    e = to_deg(wrap(est.euler - traj.euler))
    rmse = np.sqrt(np.nanmean(e[..., :2] ** 2, axis=1))  # (B, 2): roll, pitch
    mx = np.nanmax(np.abs(e[..., :2]), axis=(1, 2))
    return np.column_stack([rmse[:, 1], rmse[:, 0], mx])


def run_chunk(args: tuple[int, int, int]) -> tuple[np.ndarray, dict[str, float]]:
    """Fly, sense and estimate one chunk of runs; return its per-run metrics and timings.

    ``args = (seed, chunk index, runs)``; the chunk's generator is
    ``default_rng([seed, chunk index])`` split into plant and sensor streams.
    """
    from dualarc.estimators.filter import estimate, models_for
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.sensors.array import thesis_array
    from dualarc.sensors.errors import get_preset
    from dualarc.sensors.simulate import measure

    seed, index, runs = args
    r_plant, r_sensor = np.random.default_rng([seed, index]).spawn(2)
    sc = get_scenario("phase3")
    spec = get_preset("thesis")
    t0 = time.perf_counter()
    traj = run_scenario(sc, turbulence="severe", rng=r_plant, batch=runs)
    t1 = time.perf_counter()
    log = measure(traj, spec, r_sensor, array=thesis_array())
    t2 = time.perf_counter()
    ref = estimate(log, *models_for(log, "gravity", "reference"), covariance="diag")
    m_ref = _metrics(ref, traj)
    del ref
    gnss = estimate(log, *models_for(log, "gnss"), covariance="diag")
    m_gnss = _metrics(gnss, traj)
    t3 = time.perf_counter()
    held = sum(getattr(traj, f).nbytes for f in ("position_ned", "velocity_ned", "quaternion",
                                                "euler", "omega", "specific_force"))
    held += log.array.nbytes + log.gyro.nbytes + sum(v.nbytes for v in log.truth.values()
                                                      if isinstance(v, np.ndarray))
    del traj, log, gnss
    return np.column_stack([m_ref, m_gnss]), {"plant_s": t1 - t0, "sensors_s": t2 - t1,
                                              "filter_s": t3 - t2, "bytes_per_run": held / runs}


def _chunks(runs: int, chunk: int, seed: int) -> list[tuple[int, int, int]]:
    return [(seed, i, min(chunk, runs - a)) for i, a in enumerate(range(0, runs, chunk))]


def _stream(path: Path, first_run: int, m: np.ndarray, writer) -> None:
    for i, row in enumerate(m):
        writer.writerow([first_run + i, *(repr(float(v)) for v in row)])


def serial(runs: int, chunk: int, seed: int, out: Path) -> dict:
    t_split = {"plant_s": 0.0, "sensors_s": 0.0, "filter_s": 0.0}
    per_run_bytes = 0.0
    all_m = []
    t0 = time.perf_counter()
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", *METRIC_NAMES])
        done = 0
        for task in _chunks(runs, chunk, seed):
            m, t = run_chunk(task)
            _stream(out, done, m, w)
            fh.flush()
            done += len(m)
            all_m.append(m)
            for k in t_split:
                t_split[k] += t[k]
            per_run_bytes = max(per_run_bytes, t["bytes_per_run"])
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "runs_per_s": runs / wall, **t_split,
            "peak_rss_gb": _rss_gb(), "metrics": np.concatenate(all_m),
            "bytes_per_run": per_run_bytes}


def pooled(runs: int, chunk: int, seed: int, workers: int) -> dict:
    from dualarc.scale.executors import single_threaded_blas

    t0 = time.perf_counter()
    # one BLAS thread per worker: the processes are the parallelism
    with ProcessPoolExecutor(max_workers=workers, initializer=single_threaded_blas) as pool:
        results = list(pool.map(run_chunk, _chunks(runs, chunk, seed)))
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "runs_per_s": runs / wall,
            "metrics": np.concatenate([m for m, _ in results]),
            "worker_peak_rss_gb": _rss_gb(resource.RUSAGE_CHILDREN)}


def one_at_a_time(n: int, seed: int) -> float:
    t0 = time.perf_counter()
    for i in range(n):
        run_chunk((seed + 1, i, 1))
    return (time.perf_counter() - t0) / n


def sweep_engine(runs: int, workers: int, seed: int) -> dict:
    from dualarc.scale import LocalExecutor, Sweep, run_sweep
    from dualarc.studies.feasibility import CaseConfig

    spec = Sweep("bench", CaseConfig(scenario="phase3", turbulence=True,
                                     turbulence_level="severe",
                                     estimators=("mekf_reference", "mekf_gnss")),
                 runs=runs, seed=seed)
    store = Path(tempfile.mkdtemp(prefix="dualarc-bench-sweep-"))
    try:
        t0 = time.perf_counter()
        with LocalExecutor(workers) as ex:
            res = run_sweep(spec, store, executor=ex, block=25)
        wall = time.perf_counter() - t0
        rows = sum(1 for _ in res.rows())
    finally:
        shutil.rmtree(store, ignore_errors=True)
    return {"wall_s": wall, "runs_per_s": runs / wall, "rows": rows}


def run(runs: int = 1000, chunk: int = 100, workers: int | None = None, seed: int = 0,
        single: int = 20, sweep: bool = True, out: Path | None = None) -> dict:
    from dualarc._jit import HAVE_NUMBA

    workers = workers or os.cpu_count() or 1
    out = out or Path(tempfile.gettempdir()) / "dualarc-bench-montecarlo.csv"
    run_chunk((seed + 2, 0, 2))  # warm-up: numba kernels (cache), trim, imports
    s = serial(runs, chunk, seed, out)
    p = pooled(runs, chunk, seed, workers)
    identical = bool(np.array_equal(s["metrics"], p["metrics"], equal_nan=True))
    t_one = one_at_a_time(single, seed) if single else float("nan")
    sw = sweep_engine(runs, workers, seed) if sweep else None
    m = s["metrics"]
    return {
        "machine": f"{platform.processor() or platform.machine()}, {platform.system()}, "
                   f"{os.cpu_count()} cores, python {platform.python_version()}",
        "numba": HAVE_NUMBA, "runs": runs, "chunk": chunk, "workers": workers,
        "serial_wall_s": s["wall_s"], "serial_runs_per_s": s["runs_per_s"],
        "plant_s": s["plant_s"], "sensors_s": s["sensors_s"], "filter_s": s["filter_s"],
        "serial_peak_rss_gb": s["peak_rss_gb"],
        "pool_wall_s": p["wall_s"], "pool_runs_per_s": p["runs_per_s"],
        "pool_speedup": s["wall_s"] / p["wall_s"],
        "pool_worker_peak_rss_gb": p["worker_peak_rss_gb"],
        "pool_identical_to_serial": identical,
        "batched_s_per_run": s["wall_s"] / runs, "single_s_per_run": t_one,
        "bytes_per_run_held": s["bytes_per_run"],
        "sweep_engine_wall_s": None if sw is None else sw["wall_s"],
        "sweep_engine_runs_per_s": None if sw is None else sw["runs_per_s"],
        "sweep_engine_rows": None if sw is None else sw["rows"],
        "median_ref_pitch_rmse_deg": float(np.nanmedian(m[:, 0])),
        "median_gnss_pitch_rmse_deg": float(np.nanmedian(m[:, 3])),
        "metrics_file": str(out),
    }


def _print(r: dict) -> None:
    def verdict(ok: bool) -> str:
        return "meets target" if ok else "MISSES target"

    print(f"Monte Carlo benchmark: {r['runs']} runs of Phase III, severe turbulence "
          f"(plant + 29-sensor array + 2 modes of the one filter), chunks of {r['chunk']}")
    print(f"  machine: {r['machine']}; numba: {r['numba']}")
    best = min(r["serial_wall_s"], r["pool_wall_s"])
    print(f"  serial:        {r['serial_wall_s']:7.1f} s wall, {r['serial_runs_per_s']:6.1f} "
          f"runs/s  (plant {r['plant_s']:.1f} s, sensors {r['sensors_s']:.1f} s, filter "
          f"{r['filter_s']:.1f} s)")
    print(f"  process pool:  {r['pool_wall_s']:7.1f} s wall, {r['pool_runs_per_s']:6.1f} runs/s "
          f"on {r['workers']} workers: {r['pool_speedup']:.2f}x serial; per-run metrics "
          f"identical to serial: {'yes' if r['pool_identical_to_serial'] else 'NO'}")
    per_run = best / r["runs"]
    at_target = per_run * TARGET_RUNS
    how = "measured" if r["runs"] == TARGET_RUNS else f"projected from {r['runs']} runs"
    print(f"  best wall {best:.1f} s, {1e3 * per_run:.2f} ms a run: {TARGET_RUNS} runs "
          f"{at_target:.0f} s ({how}) against the target {TARGET_WALL_S:.0f} s on 2 cores: "
          f"{verdict(at_target < TARGET_WALL_S)}")
    print(f"  peak memory:   {r['serial_peak_rss_gb']:.2f} GB (serial process), "
          f"{r['pool_worker_peak_rss_gb']:.2f} GB (largest pool worker) against the target "
          f"{TARGET_RSS_GB:.0f} GB: {verdict(r['serial_peak_rss_gb'] < TARGET_RSS_GB)}")
    print(f"  one chunk holds {r['bytes_per_run_held'] / 1e6:.2f} MB of histories per run; "
          f"all {r['runs']} at once would hold "
          f"{r['bytes_per_run_held'] * r['runs'] / 1e9:.1f} GB (hence the chunks)")
    if np.isfinite(r["single_s_per_run"]):
        print(f"  one at a time: {1e3 * r['single_s_per_run']:.1f} ms per run against "
              f"{1e3 * r['batched_s_per_run']:.1f} ms per run batched: batching is "
              f"{r['single_s_per_run'] / r['batched_s_per_run']:.2f}x faster")
    if r["sweep_engine_wall_s"] is not None:
        print(f"  sweep engine:  {r['sweep_engine_wall_s']:7.1f} s wall, "
              f"{r['sweep_engine_runs_per_s']:6.1f} runs/s ({r['runs']} one-run seeded cases "
              f"on {r['workers']} processes, {r['sweep_engine_rows']} tidy rows; the study's "
              "mekf_reference / mekf_gnss estimators, not the one filter until the study "
              "moves)")
    print(f"  median pitch RMS error: {r['median_ref_pitch_rmse_deg']:.4f} deg (filter, true "
          f"acceleration), {r['median_gnss_pitch_rmse_deg']:.4f} deg (filter, GNSS)")
    print(f"  per-run metrics streamed to {r['metrics_file']}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="Monte Carlo runs (default 1000)")
    ap.add_argument("--chunk", type=int, default=100, help="runs per batch (default 100)")
    ap.add_argument("--workers", type=int, default=None, help="pool size (default: cores)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--single", type=int, default=20,
                    help="runs flown one at a time for the comparison (default 20; 0 skips)")
    ap.add_argument("--no-sweep", action="store_true", help="skip the sweep-engine figure")
    ap.add_argument("--out", type=Path, default=None, help="per-run metrics CSV")
    ap.add_argument("--json", action="store_true", help="print JSON instead of the table")
    a = ap.parse_args(argv)
    if a.runs < 1 or a.chunk < 1:
        ap.error("--runs and --chunk must be at least 1")
    r = run(a.runs, a.chunk, a.workers, a.seed, a.single, not a.no_sweep, a.out)
    if a.json:
        print(json.dumps(r, indent=2))
    else:
        _print(r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
