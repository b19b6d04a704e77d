"""Peak memory and speed of ``estimate_to_disk`` on a 10-million-sample log (issue 12: "long
logs in bounded memory").

Run on demand (not a unit test; about 2 minutes per case)::

    python benchmarks/bench_long_log.py                     # 10 M samples, gyro + accel
    python benchmarks/bench_long_log.py --magnetometer      # the same with a magnetometer
    python benchmarks/bench_long_log.py --samples 2000000 --mmap

The log is synthetic (a seeded ``numpy.random.Generator``): a single IMU at 100 Hz that rests
for 10 s of every minute and rolls while its heading swings in between (the rest detector
and the other models work as on a real log), optionally with a magnetometer.  It is written
to uncompressed ``.npy`` files in a temporary folder; a fresh process then loads it (into memory, or
memory-mapped with ``--mmap``), builds the ``SensorLog`` (its checks included) and runs
``estimate_to_disk`` with the default models, and reports its peak resident memory
(``resource.getrusage(...).ru_maxrss``: the process's whole life, the log included), the log's
own size and the samples per second.  For the speed comparison another fresh process runs
the one-shot ``estimate`` on the first ``--compare`` samples (default 1 M) and
``estimate_to_disk`` on the same samples.  Each timing is the filter's call alone (the log
already loaded, the kernels compiled by a warm-up run on 20,000 samples), the fastest of
``--repeats`` calls.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RATE = 100.0
SEED = 20261216
BLOCK = 1 << 20


def motion(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The synthetic log's attitude at times ``t`` (s): roll, its rate, heading, its rate
    (rad, rad/s; pitch level).  Every minute: 10 s at rest, then 50 s of rolling (3 cycles,
    0.3 rad) while the heading swings (2 cycles, rate 0.2 rad/s); each starts and ends
    level."""
    tau = np.maximum((t % 60.0) - 10.0, 0.0)
    w1, w2 = 2 * np.pi * 3 / 50, 2 * np.pi * 2 / 50
    roll = 0.3 * np.sin(w1 * tau)
    roll_dot = np.where(tau > 0.0, 0.3 * w1 * np.cos(w1 * tau), 0.0)
    yaw_dot = 0.2 * np.sin(w2 * tau)
    yaw = 0.2 / w2 * (1.0 - np.cos(w2 * tau))
    return roll, roll_dot, yaw, yaw_dot


def write_log(folder: Path, n: int, magnetometer: bool) -> None:
    """The synthetic log as ``time.npy``, ``gyro.npy``, ``accel.npy`` (and ``mag.npy``), each
    (N,) or (N, 3) float64, written block by block."""
    rng = np.random.default_rng(SEED)
    names = ["time", "gyro", "accel"] + (["mag"] if magnetometer else [])
    out = {k: np.lib.format.open_memmap(folder / f"{k}.npy", mode="w+", dtype=np.float64,
                                        shape=(n,) if k == "time" else (n, 3)) for k in names}
    from dualarc.attitude import euler_to_quat, quat_rotate

    bias = np.array([0.004, -0.003, 0.002])
    g = 9.80665
    for s0 in range(0, n, BLOCK):
        s1 = min(n, s0 + BLOCK)
        t = np.arange(s0, s1) / RATE
        out["time"][s0:s1] = t
        roll, roll_dot, yaw, yaw_dot = motion(t)
        w = np.stack([roll_dot, yaw_dot * np.sin(roll), yaw_dot * np.cos(roll)], axis=-1)
        out["gyro"][s0:s1] = w + bias + 0.003 * rng.standard_normal((s1 - s0, 3))
        f = np.stack([np.zeros_like(t), -g * np.sin(roll), -g * np.cos(roll)], axis=-1)
        out["accel"][s0:s1] = f + 0.03 * rng.standard_normal((s1 - s0, 3))
        if magnetometer:
            q = euler_to_quat(roll, np.zeros_like(t), yaw)
            q_inv = q * np.array([1.0, -1.0, -1.0, -1.0])
            out["mag"][s0:s1] = quat_rotate(q_inv, np.array([20.0, 1.0, 45.0])) \
                + 0.3 * rng.standard_normal((s1 - s0, 3))
    for a in out.values():
        a.flush()
    del out


def _status_mb(field: str) -> float:
    """``/proc/self/status`` field in MiB (``VmRSS``: now; ``VmHWM``: the peak since exec)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def _rss_now_mb() -> float:
    return _status_mb("VmRSS")


def child(folder: Path, mode: str, n: int | None, mmap: bool, chunk: int | None,
          repeats: int) -> dict:
    """One measurement in this (fresh) process; returns its numbers."""
    from dualarc.estimators.filter import CHUNK, estimate, estimate_to_disk
    from dualarc.sensors.log import SensorLog

    chunk = CHUNK if chunk is None else chunk

    def load(name):
        if n is not None:  # the first n samples only, in memory
            return np.array(np.load(folder / f"{name}.npy", mmap_mode="r")[:n])
        return np.load(folder / f"{name}.npy", mmap_mode="r" if mmap else None)

    # warm-up: compile (or load from the cache) every kernel on a short log
    w = {k: np.array(np.load(folder / f"{k}.npy", mmap_mode="r")[:20_000])
         for k in ("gyro", "accel")}
    has_mag = (folder / "mag.npy").exists()
    warm = SensorLog.from_arrays(w["gyro"], w["accel"], rate_hz=RATE, magnetometer=(
        np.array(np.load(folder / "mag.npy", mmap_mode="r")[:20_000]) if has_mag else None))
    estimate(warm)
    with tempfile.TemporaryDirectory() as tmp:
        estimate_to_disk(warm, Path(tmp) / "w", chunk=chunk)
    del warm, w
    rss_before = _rss_now_mb()
    t0 = time.perf_counter()
    log = SensorLog(time=load("time"), gyro=load("gyro")[None], accel=load("accel")[None],
                    magnetometer=load("mag")[None] if has_mag else None,
                    metadata={"gyro_noise_std": 0.003, "accel_noise_std": 0.03})
    t_log = time.perf_counter() - t0
    samples = log.time.size
    log_mb = sum(a.nbytes for a in (log.time, log.gyro, log.accel, log.magnetometer)
                 if a is not None) / 2**20
    rss_log = _rss_now_mb()
    walls = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            if mode == "disk":
                meta = estimate_to_disk(log, Path(tmp) / "est", chunk=chunk)
                verdict = meta["health"]["verdict"]
            else:
                est = estimate(log)
                verdict = est.metadata["health"]["verdict"]
                del est
            walls.append(time.perf_counter() - t0)
    wall = min(walls)
    # ru_maxrss (KiB on Linux) is kept across exec, so it is at least the parent's peak; the
    # parent stays small (it only starts processes), and VmHWM is this program's own peak
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    hwm = _status_mb("VmHWM")
    return {"mode": mode, "samples": samples, "mmap": mmap, "magnetometer": has_mag,
            "chunk": chunk, "log_mb": round(log_mb, 1),
            "rss_before_log_mb": round(rss_before, 1), "rss_with_log_mb": round(rss_log, 1),
            "peak_rss_mb": round(peak, 1), "vm_hwm_mb": round(hwm, 1),
            "sensorlog_s": round(t_log, 2),
            "wall_s": round(wall, 2), "repeats": repeats, "samples_per_s": round(samples / wall),
            "verdict": verdict}


def run_child(folder: Path, mode: str, n: int | None, mmap: bool, chunk: int | None,
              repeats: int) -> dict:
    cmd = [sys.executable, __file__, "--child", str(folder), "--mode", mode,
           "--repeats", str(repeats)] + (["--chunk", str(chunk)] if chunk else []) \
        + (["--limit", str(n)] if n else []) + (["--mmap"] if mmap else [])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--compare", type=int, default=1_000_000,
                    help="samples for the estimate / estimate_to_disk speed comparison")
    ap.add_argument("--chunk", type=int, default=None,
                    help="samples per chunk (default dualarc.estimators.filter.CHUNK)")
    ap.add_argument("--magnetometer", action="store_true")
    ap.add_argument("--mmap", action="store_true", help="memory-map the log's .npy files")
    ap.add_argument("--repeats", type=int, default=3,
                    help="timed calls per case; the fastest is reported (a shared machine)")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--mode", default="disk", help=argparse.SUPPRESS)
    ap.add_argument("--limit", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--write", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.write is not None:
        write_log(a.write, a.samples, a.magnetometer)
        return
    if a.child is not None:
        print(json.dumps(child(a.child, a.mode, a.limit, a.mmap, a.chunk, a.repeats)))
        return
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        # in another process too: this one stays small (its peak would show in the
        # children's ru_maxrss)
        subprocess.run([sys.executable, __file__, "--write", str(folder), "--samples",
                        str(a.samples)] + (["--magnetometer"] if a.magnetometer else []),
                       check=True)
        print(f"synthetic log: {a.samples:,} samples at {RATE:g} Hz"
              f"{' with a magnetometer' if a.magnetometer else ''} "
              f"(written in {time.perf_counter() - t0:.1f} s)")
        rows = [run_child(folder, "disk", None, a.mmap, a.chunk, a.repeats)]
        if a.compare:
            n = min(a.compare, a.samples)
            rows += [run_child(folder, "estimate", n, False, a.chunk, a.repeats),
                     run_child(folder, "disk", n, False, a.chunk, a.repeats)]
    for r in rows:
        print(json.dumps(r))
    big = rows[0]
    print(f"\nestimate_to_disk, {big['samples']:,} samples: peak RSS {big['peak_rss_mb']:.0f} MiB "
          f"(VmHWM {big['vm_hwm_mb']:.0f} MiB) "
          f"(the log itself {big['log_mb']:.0f} MiB; {big['rss_before_log_mb']:.0f} MiB before "
          f"loading it), {big['samples_per_s']:,} samples/s")
    if a.compare:
        print(f"{rows[1]['samples']:,} samples: estimate {rows[1]['samples_per_s']:,} samples/s "
              f"(peak {rows[1]['peak_rss_mb']:.0f} MiB), estimate_to_disk "
              f"{rows[2]['samples_per_s']:,} samples/s (peak {rows[2]['peak_rss_mb']:.0f} MiB)")


if __name__ == "__main__":
    main()
