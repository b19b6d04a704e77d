"""The two limits documented in docs/estimators.md, as experiments.

Run on demand::

    python benchmarks/bench_limits.py

1. Severe turbulence, 60 deg banked turn (built-in plant, seed 3, 4 runs): the roll error with
   the gyro bias unknown (as every estimator in the accuracy table runs) and given the true
   bias (TRUTH-FED initialisation), for gyro integration and for the air-data filter at three
   low-pass time constants; and the low-passed air-data gravity itself, formed with the true
   attitude (its tilt error, 3 and 10 s low-passes).
2. GNSS quality (calm turn, seed 7, 2 runs): the INS roll and pitch error and the filter's own
   sigma for 0.1 / 0.01 m/s fixes at 10 / 100 Hz (roll, and the rotation about body z in the
   bank), beside the TRUTH-FED true-acceleration bound.
"""

from __future__ import annotations

import numpy as np

from dualarc.attitude import quat_to_dcm
from dualarc.estimators.filter import estimate, with_config
from dualarc.estimators.models import AirData, GnssVelocity, ReferenceAcceleration, ZeroRate
from dualarc.estimators.models.signals import lowpass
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


def air_gravity_errors(taus: tuple[float, ...] = (3.0, 10.0)) -> dict[str, float]:
    """The gravity the air-data model observes, formed with the true attitude on the logs of
    :func:`turbulence_errors` (severe turbulence, turn60, seed 3, 4 runs): in NED, the
    derivative of the low-passed air-relative velocity ``R V_b`` (``V_b`` from airspeed,
    angle of attack and sideslip) less the low-passed specific force ``R f_b`` (the filter's
    second-order low-pass, :func:`~dualarc.estimators.models.signals.lowpass`, time constant
    ``tau``); its angle from the vertical (deg), the median over the runs' samples after 20 s,
    keyed by ``tau``.  What the gusts leave in it is the air-data filter's limit with the
    attitude known."""
    rng = np.random.default_rng(3)
    log = measure(run_scenario("turn60", turbulence=True, rng=rng, batch=4), "thesis", rng)
    R = quat_to_dcm(log.truth["quaternion"])
    v, a, b = log.airspeed, log.alpha, log.beta
    vb = np.stack([v * np.cos(a) * np.cos(b), v * np.sin(b), v * np.sin(a) * np.cos(b)], -1)
    v_n = np.einsum("bnij,bnj->bni", R, vb)
    f_n = np.einsum("bnij,bnj->bni", R, log.accel)
    dt = float(log.time[1] - log.time[0])
    w = log.time >= 20.0
    out = {}
    for tau in taus:
        g = np.gradient(lowpass(v_n, tau, dt), dt, axis=1) - lowpass(f_n, tau, dt)
        tilt = np.degrees(np.arccos(np.clip(g[..., 2] / np.linalg.norm(g, axis=-1), -1, 1)))
        out[f"{tau:g}"] = float(np.median(tilt[:, w]))
    return out


def gnss_errors() -> dict[str, dict[str, float]]:
    """Calm turn60 (seed 7, 2 runs): per GNSS case (``"<std>@<rate>"``, :data:`GNSS_CASES`)
    the mean over the runs of the largest roll and pitch error after 20 s, the filter's own
    roll sigma (its time and run mean, deg) and its sigma of the rotation about body z over
    the bank (the samples banked 55 deg or more: time and run mean, deg); ``"truth"``: the
    TRUTH-FED true-acceleration bound's errors."""
    out: dict[str, dict[str, float]] = {}
    log = None
    for std, rate in GNSS_CASES:
        rng = np.random.default_rng(7)
        traj = run_scenario("turn60", turbulence=None, rng=rng, batch=2)
        log = measure(traj, "thesis", rng, gnss_velocity_std=std, gnss_rate_hz=rate)
        w = log.time >= 20.0
        est = estimate(log, GnssVelocity(), ZeroRate(), initial=log.truth["quaternion"][:, 0])
        r, p = _max_err(est, log, w)
        bank = np.abs(log.truth["euler"][..., 0]) >= np.radians(55.0)
        out[f"{std:g}@{rate:g}"] = {
            "roll": float(r.mean()), "pitch": float(p.mean()),
            "roll_sigma": float(np.degrees(est.std[:, w, 0]).mean()),
            "z_sigma_bank": float(np.degrees(est.std[..., 2][bank]).mean())}
    est = estimate(log, ReferenceAcceleration(), initial=log.truth["quaternion"][:, 0])
    r, p = _max_err(est, log, log.time >= 20.0)
    out["truth"] = {"roll": float(r.mean()), "pitch": float(p.mean())}
    return out


def turbulence() -> None:
    rows = turbulence_errors()
    print("Severe turbulence, turn60, max roll after 20 s per run (deg)")
    for key, label in TURBULENCE_ROWS:
        print(f"  {label:40s}{np.round(rows[key], 2)}")
    print("The low-passed air-data gravity with the true attitude, its tilt error after 20 s "
          "(median, deg)")
    for tau, v in air_gravity_errors().items():
        print(f"  tau {tau:>2s} s: {v:.2f}")


def gnss() -> None:
    print("\nGNSS quality, calm turn60, mean over 2 runs of the max error after 20 s (deg)")
    rows = gnss_errors()
    for std, rate in GNSS_CASES:
        c = rows[f"{std:g}@{rate:g}"]
        print(f"  {std:5.2f} m/s at {rate:5.0f} Hz: roll {c['roll']:.3f} (sigma "
              f"{c['roll_sigma']:.3f}), pitch {c['pitch']:.3f} (body-z sigma in the bank "
              f"{c['z_sigma_bank']:.3f})")
    t = rows["truth"]
    print(f"  TRUTH-FED true acceleration: roll {t['roll']:.3f}, pitch {t['pitch']:.3f}")


if __name__ == "__main__":
    turbulence()
    gnss()
