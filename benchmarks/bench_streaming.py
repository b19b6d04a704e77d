"""Cost per sample of the streaming filter (``da.Filter``), beside ``vqf.VQF(dt).update`` per
sample in the same process.

Run on demand::

    python benchmarks/bench_streaming.py                    # 3000 samples, 3 repeats
    python benchmarks/bench_streaming.py --samples 10000 --repeats 5

A synthetic rotating IMU at 100 Hz (gyro, accelerometer, magnetometer).  Timed: ``update``
one sample at a time (6-axis and 9-axis), ``update_batch`` in chunks of 100 and 1000 samples
(per sample), and VQF's ``update`` per sample (6D and 9D).  The best of ``--repeats`` runs
is reported (the machine is shared; the minimum is the least disturbed).  One ``update`` is
a chunk of one sample through the models' ``prepare`` (Python) and the compiled loop, so
its cost is the chunk's fixed cost; ``update_batch`` amortises it.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable

import numpy as np

import dualarc as da

RATE = 100.0


def _imu(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    t = np.arange(n) / RATE
    g = np.stack([0.6 * np.sin(0.5 * t), 0.4 * np.sin(0.31 * t), 0.3 * np.cos(0.2 * t)], -1)
    g += 0.003 * rng.standard_normal((n, 3))
    a = np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((n, 3))
    m = np.array([20.0, 1.0, 45.0]) + 0.3 * rng.standard_normal((n, 3))
    return g, a, m


def _best(fn: Callable[[], None], repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=3000)
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    n = args.samples
    g, a, m = _imu(n)
    da.Filter(rate_hz=RATE).update_batch(g[:300], a[:300], m[:300])  # compile / warm up

    def per_sample(mag: bool) -> Callable[[], None]:
        def go() -> None:
            f = da.Filter(rate_hz=RATE)
            for k in range(n):
                f.update(g[k], a[k], m[k] if mag else None)
        return go

    def batched(chunk: int) -> Callable[[], None]:
        def go() -> None:
            f = da.Filter(rate_hz=RATE)
            for s in range(0, n, chunk):
                f.update_batch(g[s : s + chunk], a[s : s + chunk], m[s : s + chunk])
        return go

    rows = [("da.Filter.update, 6-axis", per_sample(False)),
            ("da.Filter.update, 9-axis", per_sample(True)),
            ("da.Filter.update_batch(100), 9-axis", batched(100)),
            ("da.Filter.update_batch(1000), 9-axis", batched(1000))]
    try:
        import vqf

        def vqf_run(mag: bool) -> Callable[[], None]:
            gc, ac, mc = (np.ascontiguousarray(x) for x in (g, a, m))

            def go() -> None:
                v = vqf.VQF(1.0 / RATE)
                for k in range(n):
                    if mag:
                        v.update(gc[k], ac[k], mc[k])
                    else:
                        v.update(gc[k], ac[k])
            return go

        rows += [("vqf.VQF(dt).update, 6D", vqf_run(False)),
                 ("vqf.VQF(dt).update, 9D", vqf_run(True))]
    except ImportError:
        print("vqf is not installed: its rows are skipped (pip install vqf)")
    print(f"{n} samples at {RATE:g} Hz, best of {args.repeats}; {platform.processor() or ''}"
          f" Python {platform.python_version()}")
    for name, fn in rows:
        s = _best(fn, args.repeats)
        print(f"  {name:40s} {1e6 * s / n:9.2f} us/sample")


if __name__ == "__main__":
    main()
