"""The GNSS-aided filter and smoother beside their posterior Cramer-Rao bounds on the 10 s
manoeuvres: how far each is from what any estimator could reach with the same sensors and prior.

Run on demand::

    python benchmarks/bench_smoothing_bound.py               # seed 0, 24 runs per manoeuvre
    python benchmarks/bench_smoothing_bound.py --runs 48 --seed 3

The built-in plant's Phases I-III, calm air (every run flies the same trajectory, so one bound
holds for all), thesis centre accelerometers and gyro (bias 0.2 deg/s per axis), GNSS velocity
at 10 Hz with 0.1 m/s; the one filter with GNSS velocity (``models_for(log, "gnss")``), its
initial attitude and bias drawn from its own prior (``consistency.draw_initial``:
``FilterConfig``'s 2 / 2 / 10 deg about north, east and down and 0.5 deg/s), forward
(``estimate``) and smoothed (``smooth``).  The bounds (``design.pcrb.attitude_pcrb``, causal
and ``smoothed=True``) take the same prior: the attitude variances in body axes (the
manoeuvres start level, heading north, pitched 1 deg: body and NED axes agree to 1 deg), the
gyro-bias and velocity variances and the filter's accelerometer-bias prior for the sensors.

Printed per manoeuvre: the tilt error per horizontal axis (the attitude error rotated to NED,
its north and east components, RMS over the runs and the two axes), its time RMS and its
largest value over the 10 s, for the forward filter beside the causal bound and for the
smoother beside the smoothing bound, and the ratios.  The Monte Carlo RMS has a sampling error
of about ``1 / sqrt(2 runs)`` (some 14 % at 24 runs).
"""

from __future__ import annotations

import argparse
import dataclasses
import platform

import numpy as np

from dualarc.attitude import quat_conjugate, quat_multiply, quat_to_dcm, quat_to_rotvec
from dualarc.design.pcrb import PcrbSetup, attitude_pcrb
from dualarc.estimators.consistency import draw_initial
from dualarc.estimators.filter import FilterConfig, estimate, models_for, resolved
from dualarc.estimators.smoother import smooth
from dualarc.estimators.thesis_mekf import MekfParameters
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.errors import get_preset
from dualarc.sensors.simulate import measure

PHASES = ("phase1", "phase2", "phase3")


def tilt_rms(q_est: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """Per-axis RMS (N,) over the runs and the north and east axes of the attitude error
    ``log(q_est^-1 (x) q_true)`` rotated to NED (rad)."""
    e_b = quat_to_rotvec(quat_multiply(quat_conjugate(q_est), q_true))
    e_n = np.einsum("bnij,bnj->bni", quat_to_dcm(q_true), e_b)
    return np.sqrt(np.mean(e_n[..., :2] ** 2, axis=(0, 2)))


def bounds(traj, config: FilterConfig, log) -> tuple[np.ndarray, np.ndarray]:
    """The causal and the smoothing bound on the per-axis tilt (N,), rad, with the filter's
    prior."""
    spec = get_preset("thesis")
    params = dataclasses.replace(
        MekfParameters.from_spec(spec, traj.dt),
        p0_attitude=tuple(float(s) ** 2 for s in config.attitude_sigma),
        p0_bias=float(np.max(config.bias_sigma)) ** 2, p0_velocity=config.velocity_sigma**2)
    setup = PcrbSetup(array=None, spec=spec, mode="gnss", params=params,
                      accel_bias_sigma=resolved(config, log).accel_bias_sigma)
    causal = attitude_pcrb(traj, setup)
    smoothed = attitude_pcrb(traj, setup, smoothed=True)
    return causal.tilt / np.sqrt(2.0), smoothed.tilt / np.sqrt(2.0)


def row(phase: str, runs: int, seed: int) -> tuple[str, list[float]]:
    r_sens, r_init = np.random.default_rng([seed, PHASES.index(phase)]).spawn(2)
    traj = run_scenario(phase, batch=runs)
    log = measure(traj, "thesis", r_sens)
    config = FilterConfig()
    q_true = np.asarray(log.truth["quaternion"], dtype=float)
    initial, initial_bias = draw_initial(q_true[:, 0], log.truth["gyro_bias"][:, 0], config,
                                         r_init)
    models = models_for(log, "gnss", magnetometer=False)
    kw = dict(config=config, initial=initial, initial_bias=initial_bias)
    fwd = tilt_rms(estimate(log, *models, **kw).quaternion, q_true)
    sm = tilt_rms(smooth(log, *models, **kw).quaternion, q_true)
    b_causal, b_smooth = bounds(traj, config, log)
    vals = [fwd, b_causal, sm, b_smooth]
    trms = [float(np.degrees(np.sqrt(np.mean(v ** 2)))) for v in vals]
    peak = [float(np.degrees(v.max())) for v in vals]
    cells = [f"{a:.3f} / {b:.3f}" for a, b in zip(trms, peak, strict=True)]
    ratio = [trms[0] / trms[1], trms[2] / trms[3]]
    return (f"| {phase} | " + " | ".join(cells) + f" | {ratio[0]:.2f} | {ratio[1]:.2f} |",
            trms + peak + ratio)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    print(f"Machine: {platform.machine()}, Python {platform.python_version()}; seed "
          f"{args.seed}, {args.runs} runs per manoeuvre\n")
    print("Per-axis tilt error (deg), time RMS / largest over the 10 s\n")
    print("| manoeuvre | forward RMSE | causal bound | smoothed RMSE | smoothing bound | "
          "forward / bound | smoothed / bound |")
    print("|---|---|---|---|---|---|---|")
    for phase in PHASES:
        print(row(phase, args.runs, args.seed)[0], flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
