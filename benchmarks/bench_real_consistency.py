"""The reported tilt covariance against BROAD's optical reference, on every BROAD trial under
``../shared/data/broad`` (or ``$DUALARC_SHARED_DATA/broad``): how often the inclination error
exceeds 3 reported tilt sigmas (the larger std of the north-east attitude covariance), with
the accelerometer bias considered (the default, ``dualarc.estimators.considered``) and with
the filter's own covariance alone (``accel_bias_sigma=0``), the largest error-to-sigma
ratio, the median sigma and the RMSE (deg), from 10 s on, causal default models.

Run on demand::

    python benchmarks/bench_real_consistency.py
    DUALARC_SHARED_DATA=/path/with/all/broad/trials python benchmarks/bench_real_consistency.py

A consistent 2-dof Gaussian error lies beyond 3 sigmas of its larger axis with probability at
most exp(-4.5), 1.1 %.

The last three columns score the same estimate against the reference read at the gyro's
times: the reference's delay against the gyro (``dualarc.sensors.timing.reference_delay``,
samples, found from the two's rates alone; negative: the reference is early), and the share
beyond 3 sigmas and the RMSE against the reference so aligned
(``dualarc.sensors.timing.aligned_reference``).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from dualarc.estimators.filter import FilterConfig, estimate
from dualarc.readers import inclination_error, read_broad
from dualarc.sensors.timing import aligned_reference, reference_delay

ROOT = Path(__file__).resolve().parents[1]


def _broad_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    data = Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()
    return data / "broad"


def row(path: Path, skip_s: float = 10.0) -> dict[str, float]:
    """One trial's figures: shares (%) beyond 3 sigma (considered, own), the largest ratio,
    the median sigma and the RMSE (deg); the reference's delay (samples), and the share
    beyond 3 sigma and the RMSE against the reference aligned to the gyro."""
    log = read_broad(path)
    est = estimate(log, covariance="full")
    own = estimate(log, covariance="full", config=FilterConfig(accel_bias_sigma=0.0))
    ref = log.reference_quaternion[0]
    delay = reference_delay(log.gyro[0], ref, log.dt)[0]
    err = inclination_error(est.quaternion[0], ref)
    err_aligned = inclination_error(est.quaternion[0], aligned_reference(ref, delay))
    start = est.time >= est.time[0] + skip_s
    k = np.isfinite(err) & start
    s, s_own = est.tilt_sigma()[k], own.tilt_sigma()[k]
    e = err[k]
    ka = np.isfinite(err_aligned) & start
    ea, sa = err_aligned[ka], est.tilt_sigma()[ka]
    return {"beyond_pct": 100.0 * float(np.mean(e > 3.0 * s)),
            "own_beyond_pct": 100.0 * float(np.mean(e > 3.0 * s_own)),
            "max_ratio": float(np.max(e / s)), "sigma_deg": float(np.degrees(np.median(s))),
            "rmse_deg": float(np.degrees(np.sqrt(np.mean(e * e)))),
            "delay": delay, "aligned_beyond_pct": 100.0 * float(np.mean(ea > 3.0 * sa)),
            "aligned_rmse_deg": float(np.degrees(np.sqrt(np.mean(ea * ea))))}


def _cells(r: dict[str, float]) -> str:
    return (f"{r['beyond_pct']:.2f} | {r['own_beyond_pct']:.1f} | {r['max_ratio']:.2f} | "
            f"{r['sigma_deg']:.3f} | {r['rmse_deg']:.3f} | {r['delay']:.2f} | "
            f"{r['aligned_beyond_pct']:.2f} | {r['aligned_rmse_deg']:.3f} |")


def table(files: list[Path]) -> list[str]:
    out = ["| trial | beyond 3 sigma, considered (%) | beyond 3 sigma, own (%) | "
           "largest error / sigma | median sigma (deg) | RMSE (deg) | reference delay "
           "(samples) | beyond 3 sigma, aligned (%) | RMSE, aligned (deg) |",
           "|---|---|---|---|---|---|---|---|---|"]
    rows = []
    for f in files:
        rows.append(row(f))
        out.append(f"| {f.stem} | " + _cells(rows[-1]))
    if rows:
        m = {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}
        out.append(f"| mean of {len(rows)} | " + _cells(m))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_args(argv)
    files = sorted(_broad_dir().glob("*.hdf5"))
    if not files:
        print(f"No BROAD trials under {_broad_dir()} (set DUALARC_SHARED_DATA).")
        return 1
    print("\n".join(table(files)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
