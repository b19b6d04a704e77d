"""The two limits documented in docs/estimators.md, as experiments.

Run on demand::

    python benchmarks/bench_limits.py

1. Severe turbulence, 60 deg banked turn (built-in plant, seed 3, 4 runs): the roll error with
   the gyro bias unknown (as every estimator in the accuracy table runs) and given the true
   bias (TRUTH-FED initialisation), for gyro integration and for the air-data filter at three
   low-pass time constants.
2. GNSS quality (calm turn, seed 7, 2 runs): the INS roll and pitch error and the filter's own
   sigma for 0.1 / 0.01 m/s fixes at 10 / 100 Hz, beside the TRUTH-FED true-acceleration bound.
"""

from __future__ import annotations

import numpy as np

from dualarc.estimators.filter import estimate, with_config
from dualarc.estimators.models import AirData, GnssVelocity, ReferenceAcceleration, ZeroRate
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.simulate import measure


def _max_err(est, log, window):
    e = np.abs(np.degrees((est.euler - log.truth["euler"] + np.pi) % (2 * np.pi) - np.pi))
    e = e[:, window]
    return e[..., 0].max(axis=1), e[..., 1].max(axis=1)


#: The rows of :func:`turbulence_errors`: key, printed label.
TURBULENCE_ROWS = (
    ("gyro", "gyro integration, bias unknown"),
    ("gyro_known", "TRUTH-FED bias, gyro integration"),
    *((f"air_{tau:g}{k}", label.format(tau)) for tau in (3.0, 10.0, 30.0)
      for k, label in (("", "air data tau {:4.0f} s, bias unknown"),
                       ("_known", "TRUTH-FED bias, air data tau {:4.0f} s"))))

#: The GNSS fixes of :func:`gnss_errors`: velocity std (m/s), rate (Hz).
GNSS_CASES = ((0.1, 10.0), (0.1, 100.0), (0.01, 10.0), (0.01, 100.0))


def turbulence_errors() -> dict[str, np.ndarray]:
    """Severe turbulence, turn60 (seed 3, 4 runs): the largest roll error after 20 s per run
    (deg), per key of :data:`TURBULENCE_ROWS`."""
    rng = np.random.default_rng(3)
    log = measure(run_scenario("turn60", turbulence=True, rng=rng, batch=4), "thesis", rng)
    init = log.truth["quaternion"][:, 0]
    tb = log.truth["gyro_bias"][:, 0]
    w = log.time >= 20.0
    known = with_config(bias_sigma=1e-6)
    out = {"gyro": _max_err(estimate(log, ZeroRate(), initial=init), log, w)[0],
           "gyro_known": _max_err(estimate(log, ZeroRate(), initial=init, initial_bias=tb,
                                           config=known), log, w)[0]}
    for tau in (3.0, 10.0, 30.0):
        out[f"air_{tau:g}"] = _max_err(estimate(log, AirData(tau=tau), ZeroRate(),
                                                initial=init), log, w)[0]
        out[f"air_{tau:g}_known"] = _max_err(estimate(log, AirData(tau=tau), ZeroRate(),
                                                      initial=init, initial_bias=tb,
                                                      config=known), log, w)[0]
    return out


def gnss_errors() -> dict[str, dict[str, float]]:
    """Calm turn60 (seed 7, 2 runs): per GNSS case (``"<std>@<rate>"``, :data:`GNSS_CASES`)
    the mean over the runs of the largest roll and pitch error after 20 s and the filter's
    own roll sigma (its time and run mean, deg); ``"truth"``: the TRUTH-FED
    true-acceleration bound's errors."""
    out: dict[str, dict[str, float]] = {}
    log = None
    for std, rate in GNSS_CASES:
        rng = np.random.default_rng(7)
        traj = run_scenario("turn60", turbulence=None, rng=rng, batch=2)
        log = measure(traj, "thesis", rng, gnss_velocity_std=std, gnss_rate_hz=rate)
        w = log.time >= 20.0
        est = estimate(log, GnssVelocity(), ZeroRate(), initial=log.truth["quaternion"][:, 0])
        r, p = _max_err(est, log, w)
        out[f"{std:g}@{rate:g}"] = {
            "roll": float(r.mean()), "pitch": float(p.mean()),
            "roll_sigma": float(np.degrees(est.std[:, w, 0]).mean())}
    est = estimate(log, ReferenceAcceleration(), initial=log.truth["quaternion"][:, 0])
    r, p = _max_err(est, log, log.time >= 20.0)
    out["truth"] = {"roll": float(r.mean()), "pitch": float(p.mean())}
    return out


def turbulence() -> None:
    rows = turbulence_errors()
    print("Severe turbulence, turn60, max roll after 20 s per run (deg)")
    for key, label in TURBULENCE_ROWS:
        print(f"  {label:40s}{np.round(rows[key], 2)}")


def gnss() -> None:
    print("\nGNSS quality, calm turn60, mean over 2 runs of the max error after 20 s (deg)")
    rows = gnss_errors()
    for std, rate in GNSS_CASES:
        c = rows[f"{std:g}@{rate:g}"]
        print(f"  {std:5.2f} m/s at {rate:5.0f} Hz: roll {c['roll']:.3f} (sigma "
              f"{c['roll_sigma']:.3f}), pitch {c['pitch']:.3f}")
    t = rows["truth"]
    print(f"  TRUTH-FED true acceleration: roll {t['roll']:.3f}, pitch {t['pitch']:.3f}")


if __name__ == "__main__":
    turbulence()
    gnss()
