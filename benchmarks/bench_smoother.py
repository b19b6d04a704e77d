"""The offline smoother (``dualarc.estimators.smoother.smooth``) against the forward filter and
VQF, causal and offline, on the shared BROAD trials, and its speed.

Run on demand::

    python benchmarks/bench_smoother.py                 # the BROAD table, 200,000 samples timed
    python benchmarks/bench_smoother.py --samples 400000 --repeats 3

The table is the inclination RMSE (deg) over the movement samples (``broad_rmse``) of
``estimate(log)`` (the forward filter, default models), ``smooth(log)`` (same models),
``vqf.VQF(dt).updateBatch`` (causal, 6D) and ``vqf.offlineVQF`` (forward-backward, 6D).  The
timing: BROAD trial 02 tiled to ``--samples``, best of ``--repeats`` (a shared machine: the
minimum is the least disturbed run), ``smooth`` on a ready ``SensorLog`` (both passes and the
fusion) against ``offlineVQF`` on the arrays, in the same process.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from _timing import best_of
from dualarc.estimators.filter import estimate
from dualarc.estimators.smoother import smooth
from dualarc.frames import quaternion_from_frames, vectors_from_body
from dualarc.readers import broad_rmse, read_broad
from dualarc.sensors.log import SensorLog

ROOT = Path(__file__).resolve().parents[1]


def _broad_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    data = Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()
    return data / "broad"


def table(files: list[Path]) -> list[str]:
    import vqf

    out = ["| trial | forward `estimate` | `smooth` | `vqf.VQF(dt).updateBatch` | "
           "`vqf.offlineVQF` | smooth / offlineVQF |", "|---|---|---|---|---|---|"]
    for f in files:
        log = read_broad(f)
        # VQF on the IMU's own z-up axes (FLU), its ENU quaternion back into body FRD -> NED
        g = np.ascontiguousarray(vectors_from_body(log.gyro[0], "FLU"))
        a = np.ascontiguousarray(vectors_from_body(log.accel[0], "FLU"))
        causal = vqf.VQF(log.dt).updateBatch(g, a)["quat6D"]
        offline = vqf.offlineVQF(g, a, None, log.dt)["quat6D"]
        r = [broad_rmse(estimate(log), log), broad_rmse(smooth(log), log),
             broad_rmse(quaternion_from_frames(causal, "FLU", "ENU")[None], log),
             broad_rmse(quaternion_from_frames(offline, "FLU", "ENU")[None], log)]
        deg = [f"{np.degrees(v):.3f}" for v in r]
        out.append(f"| {f.stem} | " + " | ".join(deg) + f" | {r[1] / r[3]:.3f} |")
    return out


def timing(samples: int, repeats: int) -> list[str]:
    import vqf

    log0 = read_broad(_broad_dir() / "02_undisturbed_slow_rotation_B.hdf5")
    reps = -(-samples // log0.n_samples)
    g = np.ascontiguousarray(np.tile(log0.gyro[0], (reps, 1))[:samples])
    a = np.ascontiguousarray(np.tile(log0.accel[0], (reps, 1))[:samples])
    log = SensorLog.from_arrays(g, a, rate_hz=log0.sample_rate)
    rows = [("dualarc `smooth(log)` (both passes + fusion)", best_of(lambda: smooth(log), repeats)),
            ("dualarc `estimate(log)` (forward only)", best_of(lambda: estimate(log), repeats)),
            ("`vqf.offlineVQF`", best_of(lambda: vqf.offlineVQF(g, a, None, log0.dt), repeats)),
            ("`vqf.VQF.updateBatch` (causal)",
             best_of(lambda: vqf.VQF(log0.dt).updateBatch(g, a), repeats))]
    t0 = time.process_time()
    smooth(log)
    cpu = time.process_time() - t0
    out = [f"BROAD 02 tiled to {samples} samples at {log0.sample_rate:.1f} Hz, 6-axis, best of "
           f"{repeats}", "", "| call | time (s) | samples/s |", "|---|---|---|"]
    out += [f"| {name} | {sec:.3f} | {samples / sec / 1e6:.2f} M |" for name, sec in rows]
    out.append(f"\n`smooth` CPU time (both threads) {cpu:.3f} s; wall / offlineVQF "
               f"{rows[0][1] / rows[2][1]:.2f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    files = sorted(_broad_dir().glob("*.hdf5"))
    if not files:
        print(f"no BROAD trials under {_broad_dir()}")
        return 1
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}\n")
    print("Inclination RMSE (deg) over the movement samples, default models\n")
    print("\n".join(table(files)))
    print()
    print("\n".join(timing(args.samples, args.repeats)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
