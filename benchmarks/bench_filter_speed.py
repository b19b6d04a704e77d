"""Throughput of ``dualarc.estimators.filter`` on one long single-IMU log, beside VQF in the
same process, and its memory for a long log.

Run on demand::

    python benchmarks/bench_filter_speed.py                  # 200,000 samples, 5 repeats
    python benchmarks/bench_filter_speed.py --samples 1000000 --repeats 3

The log is BROAD trial 02 (285.7 Hz, real MEMS data) tiled to the requested length when the
shared data are present, else a synthetic rotating IMU.  Three timings of ours: from plain
``(N, 3)`` arrays (``estimate_arrays``: the log's unit and plausibility checks included, as a
user calls it), from a ready ``SensorLog`` (``estimate``), and the compiled loop alone.  VQF:
``offlineVQF`` (forward-backward) and ``VQF.updateBatch`` (causal).  The best of ``--repeats``
runs is reported (the machine is shared; the minimum is the least disturbed).
"""

from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

import numpy as np

from _timing import best_of
from dualarc.estimators.filter import (
    estimate,
    estimate_arrays,
    loop_outputs,
    prepare,
    run_loop,
)
from dualarc.sensors.log import SensorLog

ROOT = Path(__file__).resolve().parents[1]


def _data(samples: int):
    env = os.environ.get("DUALARC_SHARED_DATA")
    data = Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()
    f = data / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
    if f.exists():
        from dualarc.readers import read_broad

        log = read_broad(f)
        reps = -(-samples // log.n_samples)
        g = np.tile(log.gyro[0], (reps, 1))[:samples]
        a = np.tile(log.accel[0], (reps, 1))[:samples]
        return np.ascontiguousarray(g), np.ascontiguousarray(a), log.sample_rate, f.name
    rng = np.random.default_rng(0)
    t = np.arange(samples) / 200.0
    g = 0.5 * np.sin(t[:, None] * np.array([0.7, 1.1, 0.3])) + 0.002 * rng.standard_normal(
        (samples, 3))
    a = np.array([0.0, 0.0, -9.80665]) + 0.05 * rng.standard_normal((samples, 3))
    return g, a, 200.0, "synthetic"



def timings(samples: int, repeats: int) -> tuple[list[tuple[str, str, float]], int, float,
                                                 str]:
    """``([(key, call, best seconds)], samples, rate, source)`` of every timed call."""
    g, a, rate, source = _data(samples)
    n = g.shape[0]
    log = SensorLog.from_arrays(g, a, rate_hz=rate)
    plan = prepare(log)  # the default models, as estimate(log) runs them
    outs = loop_outputs(plan)

    def kernel():
        run_loop(plan, outs)

    rows = [
        ("estimate_arrays", "dualarc estimate_arrays(gyro, accel) (checks included)",
         best_of(lambda: estimate_arrays(g, a, rate_hz=rate), repeats)),
        ("estimate", "dualarc estimate(log) (a ready SensorLog)",
         best_of(lambda: estimate(log), repeats)),
        ("loop", "dualarc compiled loop alone", best_of(kernel, repeats)),
    ]
    try:
        import vqf

        rows.append(("vqf_offline", "vqf.offlineVQF (forward-backward)",
                     best_of(lambda: vqf.offlineVQF(g, a, None, 1.0 / rate), repeats)))
        rows.append(("vqf_batch", "vqf.VQF.updateBatch (causal)",
                     best_of(lambda: vqf.VQF(1.0 / rate).updateBatch(g, a), repeats)))
    except ImportError:
        rows.append(("vqf", "vqf", float("nan")))
    return rows, n, rate, source


def throughputs(samples: int = 200_000, repeats: int = 5) -> dict[str, float]:
    """Samples per second of every timed call, by key (``estimate``, ``estimate_arrays``,
    ``loop``, ``vqf_offline``, ``vqf_batch``): the figures of docs/estimators.md."""
    rows, n, _, _ = timings(samples, repeats)
    return {key: n / sec for key, _, sec in rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    rows, n, rate, source = timings(args.samples, args.repeats)
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; log: {source}, {n} samples at {rate:.1f} Hz; best of "
          f"{args.repeats}\n")
    print("| call | time (s) | samples/s |")
    print("|---|---|---|")
    for _, name, sec in rows:
        print(f"| {name} | {sec:.3f} | {n / sec / 1e6:.2f} M |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
