"""Consistency of the filter's covariance: the normalised estimation error squared (NEES) of
tilt, heading and gyro bias, its chi-square band, and a Monte Carlo driver that draws the
initial errors from the filter's own prior.

The attitude error is taken in the frame of the error state (``dalpha`` in body axes,
``q_true = q_hat (x) exp(dalpha)``, :meth:`AttitudeEstimate.attitude_error`) and rotated with
the estimate into the navigation frame, ``e_n = R(q_hat) dalpha`` with covariance
``R P_aa R^T``: its north and east components are the tilt (2 degrees of freedom, the
heading excluded), its down component the heading (1).  The bias error ``beta - beta_hat``
against ``P_bb`` has 3.  For a consistent filter each is chi-square with that many degrees of
freedom at every sample, and the average over ``R`` independent runs is ``chi2(dof R) / R``:
:func:`band` is its two-sided 99 % interval.  The time average of the run-averaged NEES has
the same mean and a smaller spread, so the band is conservative for it (never widened here).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..attitude import (
    euler_to_quat,
    quat_conjugate,
    quat_multiply,
    quat_propagate,
    quat_rotate,
    quat_to_dcm,
    quat_to_rotvec,
    rotvec_to_quat,
)
from .attitude_estimate import AttitudeEstimate
from .chi2 import chi2
from .filter import FilterConfig, estimate, models_for
from .models.base import MeasurementModel
from .models.gravity import Gravity
from .models.zero_rate import F_REST

__all__ = [
    "NeesResult",
    "band",
    "draw_initial",
    "handheld_log",
    "level_scenario",
    "monte_carlo",
    "nees",
    "with_sensor_noise",
]

#: Degrees of freedom of each NEES.
DOF = {"tilt": 2, "heading": 1, "bias": 3}


def band(dof: int, runs: int, probability: float = 0.99) -> tuple[float, float]:
    """Two-sided ``probability`` interval of the NEES averaged over ``runs`` independent runs
    of a consistent filter, ``chi2(dof runs) / runs``."""
    m = dof * runs
    a = 0.5 * (1.0 - probability)
    return float(chi2.ppf(a, m) / runs), float(chi2.ppf(1.0 - a, m) / runs)


@dataclass(frozen=True)
class NeesResult:
    """Per-run, per-sample NEES (R, N) of ``tilt``, ``heading`` and ``bias`` (NaN where not
    evaluated), the samples ``used`` (N,) for the time averages, and :meth:`summary`."""

    tilt: np.ndarray
    heading: np.ndarray
    bias: np.ndarray
    used: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return int(self.tilt.shape[0])

    def run_average(self, what: str) -> np.ndarray:
        """The NEES of ``what`` averaged over the runs, per sample (N,)."""
        return np.nanmean(getattr(self, what), axis=0)

    def time_average(self, what: str) -> float:
        """The run-averaged NEES of ``what`` averaged over the ``used`` samples."""
        return float(np.nanmean(self.run_average(what)[self.used]))

    def per_run(self, what: str) -> np.ndarray:
        """Time-averaged NEES of each run (R,)."""
        return np.nanmean(getattr(self, what)[:, self.used], axis=1)

    def inside(self, what: str, probability: float = 0.99) -> bool:
        lo, hi = band(DOF[what], self.runs, probability)
        return lo <= self.time_average(what) <= hi

    def summary(self, probability: float = 0.99) -> dict[str, dict[str, Any]]:
        """``{what: {"nees": time average, "band": (lo, hi), "inside": bool}}``."""
        return {w: {"nees": self.time_average(w), "band": band(DOF[w], self.runs, probability),
                    "inside": self.inside(w, probability)} for w in DOF}


def nees(est: AttitudeEstimate, truth_quaternion: np.ndarray, truth_bias: np.ndarray, *,
         skip: float = 0.0, stride: int = 1) -> NeesResult:
    """NEES of tilt (2 dof), heading (1) and bias (3) of ``est`` against the truth.

    ``est`` must carry the full covariance (``estimate(..., covariance="full")``);
    ``truth_quaternion`` (B, N, 4) body to NED, ``truth_bias`` (B, N, 3) rad/s at the
    estimate's samples.  ``skip`` (s): samples before it are left out of the time averages;
    ``stride``: every ``stride``-th sample is evaluated (the NEES is correlated over seconds,
    a stride of a few samples loses nothing)."""
    if est.covariance is None:
        raise ValueError("nees needs the full covariance: estimate(..., covariance='full')")
    sel = slice(None, None, max(1, int(stride)))
    q_hat = est.quaternion[:, sel]
    q_true = np.asarray(truth_quaternion, dtype=float)[:, sel]
    b_err = np.asarray(truth_bias, dtype=float)[:, sel] - est.bias[:, sel]
    cov = est.covariance[:, sel]
    e_b = quat_to_rotvec(quat_multiply(quat_conjugate(q_hat), q_true))
    R = quat_to_dcm(q_hat)  # body -> NED
    e_n = np.einsum("bnij,bnj->bni", R, e_b)
    P_n = np.einsum("bnij,bnjk,bnlk->bnil", R, cov[..., 0:3, 0:3], R)
    with np.errstate(invalid="ignore", divide="ignore"):
        tilt = np.einsum("bni,bni->bn", e_n[..., :2],
                         np.linalg.solve(P_n[..., :2, :2], e_n[..., :2, None])[..., 0])
        heading = e_n[..., 2] ** 2 / P_n[..., 2, 2]
        bias = np.einsum("bni,bni->bn", b_err,
                         np.linalg.solve(cov[..., 3:6, 3:6], b_err[..., None])[..., 0])
    t = est.time[sel]
    used = t >= t[0] + skip
    return NeesResult(tilt=tilt, heading=heading, bias=bias, used=used,
                      info={"time": t, "label": est.label})


def draw_initial(truth_q0: np.ndarray, truth_b0: np.ndarray, config: FilterConfig,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``(initial, initial_bias)`` (B, 4), (B, 3) drawn from the filter's prior: the attitude
    error about north, east, down with ``config.attitude_sigma`` (rotated into body axes, as
    the filter's ``P0``), ``initial = q_true (x) exp(dalpha)``; the bias ``beta_true +
    N(0, bias_sigma^2)``."""
    q0 = np.asarray(truth_q0, dtype=float)
    b = q0.shape[0]
    e_n = rng.standard_normal((b, 3)) * np.asarray(config.attitude_sigma, dtype=float)
    e_b = np.einsum("bji,bj->bi", quat_to_dcm(q0), e_n)
    initial = quat_multiply(q0, rotvec_to_quat(e_b))
    sig = np.broadcast_to(np.asarray(config.bias_sigma, dtype=float), (3,))
    initial_bias = np.asarray(truth_b0, dtype=float) + rng.standard_normal((b, 3)) * sig
    return initial, initial_bias


def level_scenario(duration: float = 60.0):
    """Straight and level flight of the built-in aircraft (every loop holding the trim)."""
    from ..plant.scenarios import get_scenario
    from ..plant.simulate import Inputs

    return get_scenario("phase3").with_options(
        name="level", description="straight and level flight, every loop holding the trim",
        inputs=Inputs(loops=("pitch", "roll", "yaw", "speed", "altitude")), duration=duration)


def handheld_log(runs: int, rng: np.random.Generator, *, seconds: float = 60.0,
                 rate_hz: float = 100.0, gyro_noise: float = 0.003, accel_noise: float = 0.02,
                 bias_std: float = 0.5 * math.pi / 180.0):
    """A handheld-style rotating IMU (no translation): a slow tumble whose tilt reaches
    +-30 deg and whose heading sweeps round, with rests and turning points; gyro white noise
    and a constant bias drawn per run (``bias_std``), accelerometer white noise (no bias:
    ``metadata['accel_bias_std']`` 0).  Returns
    ``(log, q_true (B, N, 4), bias (B, N, 3))``."""
    from ..sensors.log import SensorLog

    n = int(seconds * rate_hz) + 1
    dt = 1.0 / rate_hz
    t = np.arange(n) * dt
    q = np.empty((runs, n, 4))
    w = np.empty((runs, n, 3))
    bias = np.empty((runs, n, 3))
    gyro_noise_draw = np.empty((runs, n, 3))
    accel_noise_draw = np.empty((runs, n, 3))
    # moving from 5 s on, amplitude ramped in (a rest at the start)
    env = np.clip((t - 5.0) / 2.0, 0.0, 1.0)[:, None]
    for r in range(runs):  # each run's draws in their order
        ph = rng.uniform(0.0, 2.0 * math.pi, 3)
        w[r] = env * np.stack([0.4 * np.sin(0.3 * t + ph[0]), 0.3 * np.cos(0.23 * t + ph[1]),
                               0.25 * np.sin(0.11 * t + ph[2]) + 0.1], axis=-1)
        q[r, 0] = euler_to_quat(0.0, 0.0, rng.uniform(-math.pi, math.pi))
        bias[r] = rng.standard_normal(3) * bias_std
        gyro_noise_draw[r] = rng.standard_normal((n, 3))
        accel_noise_draw[r] = rng.standard_normal((n, 3))
    for k in range(1, n):  # every run at once: the same arithmetic per run as one by one
        q[:, k] = quat_propagate(q[:, k - 1], 0.5 * (w[:, k - 1] + w[:, k]), dt)
    gyro = w + bias + gyro_noise_draw * gyro_noise
    accel = (quat_rotate(quat_conjugate(q), np.array([0.0, 0.0, -9.81]))
             + accel_noise_draw * accel_noise)
    log = SensorLog(time=t, gyro=gyro, accel=accel,
                    metadata={"gyro_noise_std": gyro_noise, "accel_noise_std": accel_noise,
                              "accel_bias_std": 0.0,  # none drawn
                              "gravity_m_s2": 9.81, "vehicle": "generic",
                              "gyro_sample": "instantaneous"})
    return log, q, bias


ModelSet = Callable[[Any], Sequence[MeasurementModel]]


def with_sensor_noise(models: Sequence[MeasurementModel], on: bool = True
                      ) -> tuple[MeasurementModel, ...]:
    """``models`` with every :class:`~dualarc.estimators.models.Gravity` (and ``AirData``)
    given ``sensor_noise=on``: its variance from the sensor's noise (the default,
    :func:`~dualarc.estimators.models.gravity.gravity_variance`) or the fixed
    ``residual_std`` one (``on=False``)."""
    return tuple(replace(m, sensor_noise=on) if isinstance(m, Gravity) else m
                 for m in models)

#: The model sets of the measurement: no aiding, air data, GNSS, and the true acceleration
#: (``reference``, TRUTH-FED: the bound of perfect acceleration knowledge).
MODEL_SETS: dict[str, ModelSet] = {
    "reference": lambda log: models_for(log, "gravity", "reference"),
    "none": lambda log: models_for(log, "gravity", "none", magnetometer=False),
    "air-data": lambda log: models_for(log, "gravity", "air-data", magnetometer=False),
    "gnss": lambda log: models_for(log, "gnss", magnetometer=False),
    "none-fixed": lambda log: with_sensor_noise(
        models_for(log, "gravity", "none", magnetometer=False), on=False),
}


def monte_carlo(scenario: Any = "phase3", *, runs: int = 25, rng: np.random.Generator,
                models: str | ModelSet = "none", sensors: str = "thesis",
                turbulence: Any = None, config: FilterConfig | None = None,
                skip: float = 0.0, stride: int = 5,
                log: tuple[Any, np.ndarray, np.ndarray] | None = None,
                smoothed: bool = False) -> NeesResult:
    """NEES over ``runs`` Monte Carlo runs of ``scenario`` (a name or
    :class:`~dualarc.plant.scenarios.Scenario`) flown by the built-in plant with
    ``turbulence``, sensed with the ``sensors`` preset, estimated with the ``models`` set
    (a key of :data:`MODEL_SETS`, or a function of the log), the initial attitude and bias
    drawn from ``config``'s prior (:func:`draw_initial`).  ``rng`` is split for the plant,
    the sensors and the initial errors.  ``log``: ``(log, q_true, bias_true)`` to use instead
    of flying the scenario (e.g. :func:`handheld_log`).  ``smoothed``: the NEES of the
    smoother's estimate and covariance (:func:`~.smoother.smooth`) instead of the forward
    filter's."""
    from ..plant.scenarios import run_scenario
    from ..sensors.simulate import measure

    config = FilterConfig() if config is None else config
    r_plant, r_sens, r_init = rng.spawn(3)
    if log is None:
        traj = run_scenario(scenario, turbulence=turbulence, rng=r_plant, batch=runs)
        slog = measure(traj, sensors, r_sens)
        q_true = np.asarray(slog.truth["quaternion"], dtype=float)
        b_true = np.asarray(slog.truth["gyro_bias"], dtype=float)
    else:
        slog, q_true, b_true = log
    b_true = np.broadcast_to(b_true, (*q_true.shape[:-1], 3))
    model_set = MODEL_SETS[models](slog) if isinstance(models, str) else models(slog)
    initial, initial_bias = draw_initial(q_true[:, 0], b_true[:, 0], config, r_init)
    if smoothed:
        from .smoother import smooth

        est = smooth(slog, *model_set, config=config, initial=initial,
                     initial_bias=initial_bias)
    else:
        est = estimate(slog, *model_set, config=config, initial=initial,
                       initial_bias=initial_bias, covariance="full")
    res = nees(est, q_true, b_true, skip=skip, stride=stride)
    res.info.update(models=[type(m).__name__ for m in model_set], runs=runs,
                    rest_fraction=float(np.mean((est.flags & F_REST) > 0)))
    return res
