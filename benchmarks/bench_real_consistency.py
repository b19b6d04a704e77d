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
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from dualarc.estimators.filter import FilterConfig, estimate
from dualarc.readers import inclination_error, read_broad

ROOT = Path(__file__).resolve().parents[1]


def _broad_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    data = Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()
    return data / "broad"


def row(path: Path, skip_s: float = 10.0) -> dict[str, float]:
    """One trial's figures: shares (%) beyond 3 sigma (considered, own), the largest ratio,
    the median sigma and the RMSE (deg)."""
    log = read_broad(path)
    est = estimate(log, covariance="full")
    own = estimate(log, covariance="full", config=FilterConfig(accel_bias_sigma=0.0))
    err = inclination_error(est.quaternion[0], log.reference_quaternion[0])
    k = np.isfinite(err) & (est.time >= est.time[0] + skip_s)
    s, s_own = est.tilt_sigma()[k], own.tilt_sigma()[k]
    e = err[k]
    return {"beyond_pct": 100.0 * float(np.mean(e > 3.0 * s)),
            "own_beyond_pct": 100.0 * float(np.mean(e > 3.0 * s_own)),
            "max_ratio": float(np.max(e / s)), "sigma_deg": float(np.degrees(np.median(s))),
            "rmse_deg": float(np.degrees(np.sqrt(np.mean(e * e))))}


def table(files: list[Path]) -> list[str]:
    out = ["| trial | beyond 3 sigma, considered (%) | beyond 3 sigma, own (%) | "
           "largest error / sigma | median sigma (deg) | RMSE (deg) |",
           "|---|---|---|---|---|---|"]
    rows = []
    for f in files:
        r = row(f)
        rows.append(r)
        out.append(f"| {f.stem} | {r['beyond_pct']:.2f} | {r['own_beyond_pct']:.1f} | "
                   f"{r['max_ratio']:.2f} | {r['sigma_deg']:.3f} | {r['rmse_deg']:.3f} |")
    if rows:
        m = {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}
        out.append(f"| mean of {len(rows)} | {m['beyond_pct']:.2f} | {m['own_beyond_pct']:.1f} | "
                   f"{m['max_ratio']:.2f} | {m['sigma_deg']:.3f} | {m['rmse_deg']:.3f} |")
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
