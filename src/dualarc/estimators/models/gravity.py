"""Gravity from the accelerometer, low-passed in the quasi-inertial frame, with or without the
air-data acceleration subtracted."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...validation import positive
from .. import filter_kernel as K
from .base import BLOCK, KernelInputs, MeasurementModel
from .signals import butterworth2, ffill, lowpass, lowpass_state, norm3


@dataclass(frozen=True)
class Gravity(MeasurementModel):
    """Gravity from the accelerometer, low-passed in the quasi-inertial frame.

    ``tau`` (s): time constant of the second-order low-pass (VQF's default 3 s); motion whose
    acceleration averages out over ``tau`` in that frame (handheld motion, vibration, gusts)
    does not tilt the estimate.  ``residual_std`` (m/s^2): the acceleration left after the
    low-pass; the low-passed value is correlated over ``tau``, so the variance per sample is its
    white-equivalent ``residual_std^2 * 2 tau / dt`` (the same information per ``tau`` whatever
    the sample rate).  ``adaptive``: weight of ``(|s| - g)^2`` added to that variance, ``s`` the
    low-passed specific force: sustained acceleration (a pull-up, a turn, a launch) makes
    ``|s|`` depart from ``g`` and the observation is then discounted.  ``bias_lag``: the
    quasi-inertial frame is integrated with the bias estimate, so a bias error turns it and the
    low-passed gravity lags by ``M dbeta`` (``M``: the low-pass's memory of that frame's
    attitude, about its group delay times the identity while the sensor turns slowly); the
    observation's Jacobian holds that term, and a bias correction shifts the low-pass as if
    the new bias had been used (VQF low-pass-filters the rotation matrix for the same reason).
    Without it (False) a sensor turning steadily learns a wrong bias (in a 23 deg/s turn:
    0.5 deg/s off, ``tests/test_filter_rotation.py``).
    """

    tau: float = 3.0
    residual_std: float = 0.001
    adaptive: float = 1.0
    tolerance: float = 0.03
    motion_leakage: float = 0.0
    use_array: bool = True
    bias_lag: bool = True

    label = "gravity from the accelerometer (low-passed in the quasi-inertial frame)"
    claims = ("gravity observation",)

    def __post_init__(self) -> None:
        positive("tau", self.tau, unit="s")
        positive("residual_std", self.residual_std, unit="m/s^2")
        positive("adaptive", self.adaptive, allow_zero=True)
        positive("tolerance", self.tolerance, allow_zero=True)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        cfg = inputs.cfg
        b0, b1, b2, a1, a2 = butterworth2(self.tau, inputs.dt)
        cfg[K.C_LP_B0], cfg[K.C_LP_B1], cfg[K.C_LP_B2] = b0, b1, b2
        cfg[K.C_LP_A1], cfg[K.C_LP_A2] = a1, a2
        white = 2.0 * self.tau / inputs.dt
        cfg[K.C_GRAV_R] = self.residual_std**2 * white
        cfg[K.C_GRAV_ADAPT] = self.adaptive * white
        cfg[K.C_GRAV_TOL] = self.tolerance * inputs.gravity
        cfg[K.C_GRAV_LAG] = 1.0 if self.bias_lag else 0.0
        weight = np.ones((inputs.b, inputs.n_samples))
        if self.motion_leakage > 0.0:
            lp = inputs.carry.setdefault("motion", lowpass_state(inputs.b))
            # motion-aware weighting: the part of the vehicle's acceleration that survives the
            # low-pass grows with the acceleration itself; its rms is at least the rms of
            # | |f| - g | (rotation-invariant, so a pure rotation does not count as motion)
            dev = (norm3(inputs.f) - inputs.gravity)[..., None]
            m2 = np.maximum(lowpass(np.nan_to_num(dev) ** 2, self.tau, inputs.dt,
                                    state=lp)[..., 0], 0.0)
            weight = self.residual_std**2 / (self.residual_std**2 + self.motion_leakage**2 * m2)
        inputs.use_grav = weight if inputs.use_grav is None else inputs.use_grav * weight
        inputs.labels.append(self.label)


def air_velocity_body(log: Any, inputs: KernelInputs | None = None) -> np.ndarray:
    """Air-relative velocity in body axes (B, N, 3) of the log, or of ``inputs``' slice."""
    def get(name: str) -> np.ndarray:
        x = np.asarray(getattr(log, name))
        return np.asarray(x if inputs is None else inputs.part(x), dtype=float)

    vt, al, be = get("airspeed"), get("alpha"), get("beta")
    return vt[..., None] * np.stack(
        [np.cos(al) * np.cos(be), np.sin(be), np.sin(al) * np.cos(be)], axis=-1)


def air_fill(log: Any, inputs: KernelInputs) -> np.ndarray | None:
    """The value :func:`ffill` gives a leading NaN of the air-data velocity, for a slice
    of a log (the mean over the whole run, in blocks); ``None`` for the whole log."""
    if inputs.log_shape is None:
        return None
    n = inputs.n_log
    total = np.zeros((inputs.b, 3))
    count = np.zeros((inputs.b, 3))
    for s0 in range(0, n, BLOCK):
        part = KernelInputs(b=inputs.b, n_samples=min(BLOCK, n - s0), dt=inputs.dt,
                            gravity=inputs.gravity, gyro=inputs.gyro, f=inputs.f,
                            cfg=inputs.cfg, start=s0, runs=inputs.runs,
                            log_shape=inputs.log_shape)
        v = air_velocity_body(log, part)
        ok = np.isfinite(v)
        total += np.where(ok, v, 0.0).sum(axis=1)
        count += ok.sum(axis=1)
    with np.errstate(invalid="ignore"):
        return np.nan_to_num(total / count)


@dataclass(frozen=True)
class AirData(Gravity):
    """Gravity from the accelerometer after subtracting the air-data acceleration.

    ``V_b`` from true airspeed, angle of attack and sideslip (wind ignored: the air-relative
    velocity stands for the inertial one).  The inertial acceleration in the quasi-inertial
    frame is ``R(q_I) (dV_b/dt + w x V_b) = d/dt (R(q_I) V_b)``, so the compiled loop low-passes
    ``V_I = R(q_I) V_b`` with the same filter as the specific force (``tau``) and subtracts the
    derivative of that low-passed ``V_I``: nothing noisy is differentiated and no raw rate
    enters ``w x V``; a gyro-bias error (which turns ``q_I``) leaves ``dbeta x V``, which the
    Jacobian carries, so the bias is learnt from it.  Gusts make the air-relative velocity
    differ from the inertial one; the part left after the low-pass grows with the turbulence,
    so the observation variance grows with the measured turbulence: the rms ``sigma_t`` of the
    high-passed air-data velocity (over ``turbulence_tau``) adds ``(|w| sigma_t)^2 +
    (sigma_t / tau)^2`` to ``residual_std^2``.
    """

    turbulence_tau: float = 2.0
    residual_std: float = 0.02

    label = "gravity from the accelerometer minus the air-data acceleration"
    claims = ("gravity observation", "air-relative velocity")

    def available(self, log: Any) -> bool:
        return all(getattr(log, k, None) is not None for k in ("airspeed", "alpha", "beta"))

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        if not self.available(log):
            raise ValueError("AirData needs log.airspeed, log.alpha and log.beta; the log "
                             "lacks " + ", ".join(k for k in ("airspeed", "alpha", "beta")
                                                  if getattr(log, k, None) is None))
        super().prepare(log, inputs)
        dt = inputs.dt
        c = inputs.carry
        if "air_fill" not in c:
            c["air_fill"] = air_fill(log, inputs)
            c["air_last"] = np.full((inputs.b, 3), np.nan)
            for name, width in (("air_lp", 3), ("air_var", 1), ("air_w", 3)):
                c[name] = lowpass_state(inputs.b, width)
        vb = ffill(air_velocity_body(log, inputs), c["air_last"], c["air_fill"])
        inputs.air_v = vb
        inputs.cfg[K.C_AIR] = 1.0
        # turbulence level: rms of the high-passed air-relative velocity
        hp = vb - lowpass(vb, self.turbulence_tau, dt, state=c["air_lp"])
        var = lowpass(np.sum(hp**2, axis=-1, keepdims=True), self.turbulence_tau, dt,
                      state=c["air_var"])[..., 0]
        sig_t2 = np.maximum(var, 0.0)
        wlp = lowpass(np.asarray(inputs.gyro, dtype=float), self.turbulence_tau, dt,
                      state=c["air_w"])
        w2 = np.sum(wlp**2, axis=-1)
        extra = sig_t2 * (w2 + 1.0 / self.tau**2)
        weight = self.residual_std**2 / (self.residual_std**2 + extra)
        inputs.use_grav = weight if inputs.use_grav is None else inputs.use_grav * weight
        inputs.labels[-1] = self.label
