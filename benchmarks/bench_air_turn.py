"""The bias the air-data model learns in the 60-deg banked turn, forward, backward in time and
smoothed: the time-averaged NEES of the gyro bias (3 dof) per 20 s of the flight.

Run on demand::

    python benchmarks/bench_air_turn.py                 # seed 21, 10 runs
    python benchmarks/bench_air_turn.py --seed 5 --runs 12

The built-in plant's ``turn60`` (20 s level, the turn, the roll-out at 88 s, level to 100 s),
calm, thesis sensors (gyro bias 0.2 deg/s per axis, unknown to the filter), the filter with
air-data acceleration compensation (``models_for(log, "gravity", "air-data", "aircraft")``)
started from the true attitude.  ``backward``: the same filter on the time-reversed log
(:func:`dualarc.estimators.smoother.reversed_log`) started from the true final attitude, which
starts in the level flight after the roll-out and learns the bias on entering the turn;
``smoothed``: :func:`dualarc.estimators.smoother.smooth`.  The 99 % band of the run average is
printed beside them.
"""

from __future__ import annotations

import argparse
import platform
from types import SimpleNamespace

import numpy as np

from dualarc.estimators.consistency import band, nees
from dualarc.estimators.filter import estimate, models_for
from dualarc.estimators.smoother import reversed_log, smooth
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.simulate import measure

SEGMENTS = ((0, 20), (20, 40), (40, 60), (60, 80), (80, 100))


def segment_nees(seed: int = 21, runs: int = 10) -> dict[str, list[float]]:
    """The bias NEES (3 dof) averaged over the runs and each segment of :data:`SEGMENTS`, per
    pass (``forward``, ``backward`` in forward time, ``smoothed``)."""
    rng = np.random.default_rng(seed)
    log = measure(run_scenario("turn60", turbulence=None, rng=rng, batch=runs), "thesis", rng)
    q_true = log.truth["quaternion"]
    b_true = np.broadcast_to(log.truth["gyro_bias"], (*q_true.shape[:-1], 3))
    models = models_for(log, "gravity", "air-data", "aircraft", magnetometer=False)
    fwd = estimate(log, *models, initial=q_true[:, 0], covariance="full")
    rev = reversed_log(log, "instantaneous")
    bwd = estimate(rev, *models_for(rev, "gravity", "air-data", "aircraft", magnetometer=False),
                   initial=q_true[:, -1], covariance="full")
    sign = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])
    bwd_fwd_time = SimpleNamespace(
        quaternion=np.flip(bwd.quaternion, 1), bias=-np.flip(bwd.bias, 1),
        covariance=np.flip(bwd.covariance, 1) * np.outer(sign, sign), time=fwd.time,
        label="backward")
    smo = smooth(log, *models, initial=q_true[:, 0])
    t = log.time
    out = {}
    for name, est in (("forward", fwd), ("backward", bwd_fwd_time), ("smoothed", smo)):
        r = nees(est, q_true, b_true)
        out[name] = [float(np.nanmean(r.bias[:, (t >= s) & (t < e)])) for s, e in SEGMENTS]
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=21)
    p.add_argument("--runs", type=int, default=10)
    a = p.parse_args()
    rows = segment_nees(a.seed, a.runs)
    lo, hi = band(3, a.runs)
    print(f"Machine: {platform.machine()}, Python {platform.python_version()}; seed {a.seed}, "
          f"{a.runs} runs; bias NEES band (99 %, run average) {lo:.2f}-{hi:.2f}\n")
    print("| pass | " + " | ".join(f"{s}-{e} s" for s, e in SEGMENTS) + " |")
    print("|---|" + "---|" * len(SEGMENTS))
    for name, cells in rows.items():
        print(f"| {name} | " + " | ".join(f"{v:.2f}" for v in cells) + " |")


if __name__ == "__main__":
    main()
