"""Speed of the ArduPilot DataFlash and ROS 2 bag readers, on logs written by the tests'
writers (``tests/test_readers_ardupilot.py``, ``tests/test_readers_ros.py``).

    python benchmarks/bench_readers.py              # 60 s at 400 Hz, 3 IMUs; 100 s bag
    python benchmarks/bench_readers.py --seconds 600 --repeats 1

The DataFlash log: ``--seconds`` at 400 Hz with three IMU instances, GPS, ATT and ARSP at
10 Hz, MAG at 50 Hz.  The bag (sqlite3): the simulated 60 deg turn for ``--bag-seconds`` at
100 Hz (Imu, TwistStamped at 10 Hz, MagneticField at 25 Hz).  Best of ``--repeats``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from dualarc.readers_ardupilot import read_ardupilot
from dualarc.readers_ros import read_rosbag


def write_dataflash(path: Path, seconds: float) -> int:
    """A 400 Hz log with three IMU instances; returns the number of messages."""
    from test_readers_ardupilot import T0_US, DataFlash

    n = int(seconds * 400)
    rng = np.random.default_rng(0)
    g = 0.01 * rng.standard_normal((n, 3))
    a = np.array([0.0, 0.0, -9.8]) + 0.1 * rng.standard_normal((n, 3))
    df = DataFlash()
    df.msg("MSG", T0_US - 10, "ArduPlane V4.5.7 (2b6f3a1c)")
    count = 1
    for k in range(n):
        t = T0_US + k * 2500
        for i in range(3):
            df.msg("IMU", t, i, *g[k], *a[k], 0, 0, 25.0, 1, 1, 400, 400)
        count += 3
        if k % 40 == 0:
            df.msg("GPS", t, 0, 3, 0, 2300, 12, 80, 524000000, 134000000, 600000, 20.0, 45.0,
                   0.1, 0.0, 1)
            df.msg("ATT", t, 0, 100, 0, -200, 0, 4500, 0, 0, 1)
            df.msg("ARSP", t, 0, 21.0, 0.0, 1500, 0.0, 0.0, 1, 1, 0.0, 0.0, 1)
            count += 3
        if k % 8 == 0:
            df.msg("MAG", t, 0, 200, 30, 430, 0, 0, 0, 0, 0, 0, 1, 0)
            count += 1
    df.write(path)
    return count


def write_bag(path: Path, seconds: float) -> str:
    import test_readers_ros as T

    sim = T._sim(seconds)
    T._write(path, sim)
    fixes = int(np.isfinite(sim.gnss_velocity[0, :, 0]).sum())
    return (f"{sim.n_samples:,} Imu, {fixes:,} TwistStamped and "
            f"{(sim.n_samples + 3) // 4:,} MagneticField messages")


def best(fn, path: Path, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(path)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--bag-seconds", type=float, default=100.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, pymavlink {version('pymavlink')}, rosbags "
          f"{version('rosbags')}; best of {args.repeats}")
    with tempfile.TemporaryDirectory() as tmp:
        bin_path = Path(tmp) / "log.bin"
        count = write_dataflash(bin_path, args.seconds)
        sec = best(read_ardupilot, bin_path, args.repeats)
        print(f"DataFlash, {args.seconds:g} s at 400 Hz, 3 IMU instances ({count:,} messages): "
              f"{sec:.2f} s ({count / sec:,.0f} messages/s)")
        bag = Path(tmp) / "bag"
        what = write_bag(bag, args.bag_seconds)
        sec = best(read_rosbag, bag, args.repeats)
        print(f"ROS 2 bag (sqlite3), {what}: {sec:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
