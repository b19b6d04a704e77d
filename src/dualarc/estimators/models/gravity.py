"""Gravity from the accelerometer, low-passed in the quasi-inertial frame, with or without the
air-data acceleration subtracted."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...validation import positive, probability
from .. import filter_core as K
from ..filter_core import (
    C_G,
    C_GATE,
    C_LP_A1,
    C_LP_A2,
    C_LP_B0,
    C_LP_B1,
    C_LP_B2,
    C_P0_BIAS,
    C_SV2,
    C_TILT_ONLY,
    C_WIND,
    COLUMNS,
    CONFIG,
    CONTEXT,
    CTX_DT,
    CTX_DT_UPD,
    CTX_DUE,
    CTX_F_OK,
    CTX_REST,
    CTX_SCALE,
    F_REALIGN,
    FLAGS,
    SCRATCH,
    SLOTS,
    STATE,
    WS_S,
    X_B,
    X_BA,
    X_HOLD,
    X_LP,
    X_LPY,
    X_Q,
    X_QI,
    X_WM,
    X_WV,
    dcm,
    direction_only,
    gravity_H,
    gravity_h,
    lowpass3,
    observation_scratch,
    persistence3,
    persistence_weight,
    realign,
    rejected,
    relevel,
    update3,
)
from .base import BLOCK, KernelInputs, MeasurementModel, persistence_threshold
from .signals import (
    butterworth2,
    ffill,
    highpass_power,
    lowpass,
    lowpass_state,
    norm3,
    running_mean,
    running_mean_state,
)

#: A gross re-levelling (more than 60 deg between the observed and the predicted gravity)
#: takes an observation within this fraction of ``g`` of gravity's magnitude only.
GROSS_NORM_TOL = 0.2

# ---- what gravity (and the air-data acceleration) owns of the filter ----
(C_GRAV_R,  # base variance of the low-passed gravity observation per sample (m^2/s^4)
 C_GRAV_ADAPT,  # variance added per (|s| - g)^2 (dimensionless factor)
 C_GRAV_TOL,  # deviation | |s| - g | tolerated before the adaptive term (m/s^2)
 C_GRAV_LAG,  # 1: the observation's Jacobian holds the low-pass lag per bias error
 C_AIR,  # acceleration compensation: 0 none, 1 air data (Vdot + (w - b) x V)
 C_GRAV_PW,  # window of the innovations' persistence test (s; 0: off)
 C_GRAV_PTH,  # its threshold (chi-square(2) at the test's probability)
 C_GRAV_HOLD_TH,  # attitude std (rad) a gyro hold must add to restart the low-pass after it
 C_GRAV_TAU,  # the low-pass's time constant (s)
 ) = CONFIG.block("gravity", "r adapt tol lag air pw pth hold_th tau")
(X_NLAG,  # lag of the gravity low-pass: N = C - LP[C], C = integral of R(q_I) dt (9, row
 #: major), and its filter states (18): lag_step
 X_NLS,
 X_VLP,  # low-pass state of the air-relative velocity in the quasi-inertial frame (6)
 X_VLPY,  # its low-pass output (3)
 X_VLPP,  # the previous output (3)
 X_CLP,  # low-pass state of the bias-change correction of the air-data term (6)
 X_CLPY,  # its output (3)
 X_SR,  # step response of the low-pass since the air data started (2 states)
 X_SRY,  # its output
 X_GRAV_REJ,  # consecutive rejections of the gravity observation
 X_GRAV_PERS,  # the innovations' persistence test (12): their exponential mean (3) and its
 #: covariance (9), NaN until the first innovation (filter_core.persistence3)
 X_GRAV_HELD,  # attitude std (rad) the current gyro hold has added so far (0: none)
 X_GRAV_PLOG,  # the log of the horizontal gyro-bias variance, exponentially averaged over
 #: the persistence window (NaN until the first update): is the bias still being learnt?
 X_GRAV_AGE,  # time since the low-pass started again after a gyro hold (s; settled at the
 #: start: the initial levelling or the given attitude)
 X_GRAV_D0,  # the squared acceleration ((m/s^2)^2) of the sample it started on (NaN: not
 #: yet seen)
 ) = STATE.block("gravity", "nlag:9 nls:18 vlp:6 vlpy:3 vlpp:3 clp:6 clpy:3 sr:2 sry rej "
                            "pers:12 held plog age d0", defaults={"age": 1e300})
#: The air-data compensation's bias Jacobian in the quasi-inertial frame: the low-pass of
#: ``R(q_I) [V_b x]`` since the air data started (9, row major; its filter states: 18), the
#: low-passed memory of a compensation whose direction turns with the aircraft
#: (:func:`air_jacobian_step`)
(X_AJ, X_AJS) = STATE.block("air data", "aj:9 ajs:18")
F_GRAV_USED = FLAGS.bit("gravity", 1, "gravity (low-passed accelerometer) used")
F_GRAV_GATED = FLAGS.bit("gravity", 2, "gravity observation rejected by the NIS gate")
F_GRAV_PERSISTENT = FLAGS.bit(
    "gravity", 67108864,
    "gravity innovations persistent in one direction beyond their covariance: attitude and "
    "horizontal gyro bias re-inflated (the bias relearnt)")
I_GRAV, NIS_GRAV = SLOTS.declare("gravity", 0, 3, 0)
SLOTS.health_event("persistent_gravity_innovation", F_GRAV_PERSISTENT,
                   "gravity innovations persistent beyond their covariance (a gyro-bias jump "
                   "or drift, an accelerometer-bias step, or a tilt error beyond its sigma): "
                   "bias relearnt")
# the low-passed observation is correlated by design: its NIS is not chi-square
SLOTS.health_source("gravity", F_GRAV_USED, F_GRAV_GATED, NIS_GRAV, white=False)
#: Input columns: the gravity observation's weight per sample (0 skips it, 1 nominal; its
#: variance is divided by the weight: the turn model may set it to 0), and the air-relative
#: velocity in body axes whose acceleration AirData subtracts.
COL_WEIGHT = COLUMNS.column("gravity", "weight", 1, fill=0.0)
COL_AIR_V = COLUMNS.column("air data", "velocity", 3)
#: In the sample's context: 1 where the update computed the lag matrix (:func:`lag_scratch`)
#: this sample, for the low-pass's shift after the updates.
(CTX_HAVE_M,) = CONTEXT.block("gravity", "have_m")
#: The workspace rows of the update and of the low-pass shift after the updates
#: (:func:`shift_lowpass_for_bias_change`), which reads the update's ``R(q_I)`` and lag matrix
#: of the same sample.
(WS_GRAV_RI,  # R(q_I) (3, 3)
 WS_GRAV_A,  # the bias-corrected specific force (3,)
 WS_GRAV_AI,  # it in the quasi-inertial frame (3,)
 WS_GRAV_VI,  # the air-relative velocity in that frame (3,)
 WS_GRAV_S,  # the observed low-passed specific force s (3,)
 WS_GRAV_ZERO,  # the correction low-pass's zero input (3,)
 WS_GRAV_LAG,  # the lag matrix M (3, 3): lag_scratch
 WS_GRAV_C,  # the persistence test's covariance (3, 3)
 WS_GRAV_CI,  # and its inverse (3, 3)
 WS_GRAV_U,  # the shift: M dbeta (3,)
 WS_GRAV_GI,  # g_I = R(q_I) h (3,)
 WS_GRAV_R1,  # the low-pass states of C_k - C times dbeta (3,)
 WS_GRAV_R2,  # (3,)
 ) = SCRATCH.rows("gravity", "RI:3 a ai vi s zero lag:3 C:3 Ci:3 u gi r1 r2")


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
    Without it (False) a sensor turning steadily learns a wrong bias (in a 23 deg/s turn: 0.5
    deg/s off, ``tests/test_filter_rotation.py``). ``sensor_noise`` (default True): the variance
    is :func:`gravity_variance`, which adds to the un-modelled acceleration the white-
    equivalents of the accelerometer's white noise and of the gyro's angle random walk over the
    low-pass window (both from the sensor, none tuned); without them (False: ``residual_std``
    alone, the default before issue 20) the tilt NEES of calm level flight is 7.02 against the
    99 % band 1.12-3.18 of 25 runs, with them 1.96 (``dualarc.estimators.consistency``). The
    price: a gravity gain about a hundredfold lower for a low-noise gyro (the BROAD trials'
    inclination RMSE 0.4288 -> 0.4326 deg on 02, 0.4222 -> 0.4317 on 15; the tumble of
    ``tests/test_filter_rotation.py`` 0.08 -> 0.150 deg rms).

    ``persistence_window`` (s) and ``persistence_false_alarm``: the bias adaptation.  A
    consistent filter's innovations are independent with the covariances ``S`` it computes;
    their exponential mean over ``persistence_window`` then has a covariance the filter knows
    (:func:`~dualarc.estimators.filter_core.persistence3`) and the normalised mean is
    chi-square(2) (the observation is a direction: two degrees of freedom).  A gyro-bias step
    or ramp that the bias random walk cannot follow keeps the tilt innovations on one side
    (in body axes, where a bias error acts) without ever failing the NIS gate (a 2 deg/s
    step at rest: 5.6 deg of tilt, every innovation inside the gate).  Where the statistic
    exceeds its chi-square(2) quantile for ``persistence_false_alarm`` (a consistent filter
    passes it with that probability at a given update), the attitude and the horizontal gyro
    bias are as uncertain as at turn-on again (the bias gets that much process noise at once,
    decorrelated, as at a re-alignment; its vertical part, which gravity cannot see, is left
    alone), the test starts again, and the sample is flagged (``F_GRAV_PERSISTENT``; the
    health record counts and names it).  The attitude must be re-inflated with the bias: with
    its variance still small the filter puts the whole innovation into the bias through the
    low-pass lag of ``bias_lag``, which a fresh step does not have yet, and the bias runs the
    wrong way (measured: a 5 deg/s step at rest went to -5 deg/s and 75 deg of tilt; with
    process noise added while the test fires, ``bias_sigma^2 / persistence_window`` per
    second, it swung between -2.4 and +4.2 deg/s, 18 deg of tilt after a 2 deg/s step).  The
    default window is twice ``tau``: over it the white-equivalent variance describes the
    low-passed observation, and at any window its correlated noise holds no more power than
    its white equivalent, so the test errs on the side of silence.  It does not run at rest
    (a zero-rate update observes the bias directly; on BROAD trial 02 the statistic reached
    27.6, its threshold, in a stretch taken for rest where the hand-held sensor is not quite
    still; outside rest it stays under 0.5 there and 6.0 on trial 15), nor while the bias
    is still being learnt from its prior (:func:`bias_being_learnt`), and starts again after
    a gyro hold.
    ``persistence_window = 0``: off.
    """

    tau: float = 3.0
    residual_std: float = 0.001
    adaptive: float = 1.0
    tolerance: float = 0.03
    motion_leakage: float = 0.0
    use_array: bool = True
    bias_lag: bool = True
    sensor_noise: bool = True
    persistence_window: float = 6.0
    persistence_false_alarm: float = 1e-6

    label = "gravity from the accelerometer (low-passed in the quasi-inertial frame)"
    claims = ("gravity observation",)
    reads_accelerometer = True

    def __post_init__(self) -> None:
        positive("tau", self.tau, unit="s")
        positive("residual_std", self.residual_std, unit="m/s^2")
        positive("adaptive", self.adaptive, allow_zero=True)
        positive("tolerance", self.tolerance, allow_zero=True)
        positive("persistence_window", self.persistence_window, allow_zero=True, unit="s")
        probability("persistence_false_alarm", self.persistence_false_alarm)

    def initial_state(self, x0: np.ndarray) -> None:
        # the persistence test starts on the first innovation
        x0[:, X_GRAV_PERS : X_GRAV_PERS + 12] = np.nan
        x0[:, X_GRAV_PLOG] = np.nan

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        cfg = inputs.cfg
        cfg[C_GRAV_PW] = self.persistence_window
        cfg[C_GRAV_TAU] = self.tau
        cfg[C_GRAV_PTH] = persistence_threshold(self.persistence_false_alarm, 2)
        # a fresh low-pass starts on one sample, as wrong as the accelerometer's noise
        cfg[C_GRAV_HOLD_TH] = max(self.residual_std, inputs.f_std) / inputs.gravity
        b0, b1, b2, a1, a2 = butterworth2(self.tau, inputs.dt)
        cfg[K.C_LP_B0], cfg[K.C_LP_B1], cfg[K.C_LP_B2] = b0, b1, b2
        cfg[K.C_LP_A1], cfg[K.C_LP_A2] = a1, a2
        white = 2.0 * self.tau / inputs.dt
        cfg[C_GRAV_R] = (gravity_variance(self.residual_std, self.tau, inputs)
                         if self.sensor_noise else self.residual_std**2 * white)
        cfg[C_GRAV_ADAPT] = self.adaptive * white
        cfg[C_GRAV_TOL] = self.tolerance * inputs.gravity
        cfg[C_GRAV_LAG] = 1.0 if self.bias_lag else 0.0
        weight = np.ones((inputs.b, inputs.n_samples))
        if self.motion_leakage > 0.0:
            lp = inputs.carry.setdefault("motion", running_mean_state(inputs.b))
            # motion-aware weighting: the part of the vehicle's acceleration that survives the
            # low-pass grows with the acceleration itself; its rms is at least the rms of
            # | |f| - g | (rotation-invariant, so a pure rotation does not count as motion)
            dev = (norm3(inputs.f) - inputs.gravity)[..., None]
            m2 = running_mean(np.nan_to_num(dev) ** 2, self.tau, inputs.dt, state=lp)[..., 0]
            weight = self.residual_std**2 / (self.residual_std**2 + self.motion_leakage**2 * m2)
        prev = inputs.get(COL_WEIGHT)
        inputs.put(COL_WEIGHT, weight if prev is None else prev * weight)
        inputs.labels.append(self.label)


def group_delay(tau: float, dt: float) -> float:
    """Group delay at zero frequency (s) of :func:`.signals.butterworth2` (``tau`` for the
    continuous filter): ``sum k b_k / sum b_k - sum k a_k / sum a_k`` samples."""
    b0, b1, b2, a1, a2 = butterworth2(tau, dt)
    return dt * ((b1 + 2.0 * b2) / (b0 + b1 + b2) - (a1 + 2.0 * a2) / (1.0 + a1 + a2))


def gravity_variance(residual_std: float, tau: float, inputs: KernelInputs) -> float:
    """Variance per sample ((m/s^2)^2) of the low-passed gravity observation, the sum of the
    white-equivalents of its three errors (each the zero-frequency spectral density over
    ``dt``, which is what a white observation of the same information per second has):

    * the un-modelled acceleration left after the low-pass, ``residual_std`` correlated over
      ``tau``: ``residual_std^2 2 tau / dt``;
    * the accelerometer's white noise (``inputs.f_std`` per sample): the low-pass has unit
      gain at zero frequency, so its white-equivalent is the raw per-sample variance;
    * the gyro's angle random walk inside the low-pass window: the quasi-inertial frame is
      integrated with the measured rate, so the low-passed gravity is the gravity of the
      attitude about ``T_g`` (the group delay) ago, turned by the noise integrated since:
      that error, ``phi(t) - LP[phi](t)`` of a random walk of density ``sigma_v^2``, has the
      zero-frequency density ``sigma_v^2 T_g^2`` (rad^2 s), ``g^2 sigma_v^2 T_g^2 / dt`` per
      sample.  It is correlated with the attitude's own process noise; counted as white it
      makes the filter's time constant about ``T_g`` (the information the window holds)."""
    dt = inputs.dt
    tg = group_delay(tau, dt)
    arw = inputs.gravity**2 * inputs.cfg[K.C_SV2] * tg * tg / dt
    return residual_std**2 * 2.0 * tau / dt + inputs.f_std**2 + arw


def air_velocity_body(log: Any, inputs: KernelInputs | None = None) -> np.ndarray:
    """Air-relative velocity in body axes (B, N, 3) of the log, or of ``inputs``' slice."""
    def get(name: str) -> np.ndarray:
        x = np.asarray(getattr(log, name))
        return np.asarray(x if inputs is None else inputs.part(x), dtype=float)

    vt, al, be = get("airspeed"), get("alpha"), get("beta")
    # a time-reversed log (the smoother's backward pass) flies backwards: v -> -v, so that
    # the inertial acceleration dv/dt + w x v (w negated too) is the forward one
    sign = -1.0 if dict(getattr(log, "metadata", None) or {}).get("time_reversed") else 1.0
    return (sign * vt)[..., None] * np.stack(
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


def filled_air_velocity(log: Any, inputs: KernelInputs) -> tuple[np.ndarray, np.ndarray]:
    """The slice's air-relative velocity in body axes (B, N, 3), raw (NaN where absent) and
    forward filled (:func:`~.signals.ffill`; a leading gap takes :func:`air_fill`), the fill's
    state carried in ``inputs.carry`` from slice to slice."""
    c = inputs.carry
    if "air_last" not in c:
        c["air_fill"] = air_fill(log, inputs)
        c["air_last"] = np.full((inputs.b, 3), np.nan)
    raw = air_velocity_body(log, inputs)
    return raw, ffill(raw, c["air_last"], c["air_fill"])


@dataclass(frozen=True)
class AirData(Gravity):
    """Gravity from the accelerometer after subtracting the air-data acceleration.

    ``V_b`` from true airspeed, angle of attack and sideslip (wind ignored: the air-relative
    velocity stands for the inertial one).  The inertial acceleration in the quasi-inertial
    frame is ``R(q_I) (dV_b/dt + w x V_b) = d/dt (R(q_I) V_b)``, so the compiled loop low-passes
    ``V_I = R(q_I) V_b`` with the same filter as the specific force (``tau``) and subtracts the
    derivative of that low-passed ``V_I``: nothing noisy is differentiated and no raw rate
    enters ``w x V``; a gyro-bias error (which turns ``q_I``) leaves ``dbeta x V`` in each
    sample, whose low-passed sum the Jacobian carries (``L``, the low-passed ``R(q_I) [V_b
    x]``: :func:`air_jacobian_step`; in a turn it lags the current ``[V_b x]``), so the bias
    is learnt from it.  Gusts make the air-relative velocity
    differ from the inertial one; the part left after the low-pass grows with the turbulence,
    so the observation variance grows with the measured turbulence: the rms ``sigma_t`` of the
    high-passed air-data velocity (over ``turbulence_tau``, a running mean:
    :meth:`turbulence_weight`) adds ``(|w| sigma_t)^2 + (sigma_t / tau)^2`` to
    ``residual_std^2``.  The gyro's white noise turns the quasi-inertial frame and so the
    velocity in it: its share, ``sigma_v^2 / dt (|V|^2 I - V V^T)`` per sample, is added too
    (:func:`gyro_through_airspeed`; from the sensor, at 154 m/s with the thesis gyro four
    times ``residual_std``'s).
    """

    turbulence_tau: float = 2.0
    residual_std: float = 0.02

    label = "gravity from the accelerometer minus the air-data acceleration"
    claims = ("gravity observation", "air-relative velocity")

    def __post_init__(self) -> None:
        super().__post_init__()
        positive("turbulence_tau", self.turbulence_tau, unit="s")

    def initial_state(self, x0: np.ndarray) -> None:
        super().initial_state(x0)
        # the air-relative velocity's low-pass starts on its first sample; no correction yet
        x0[:, X_VLP : X_VLP + 6] = np.nan
        x0[:, X_CLP : X_CLP + 9] = 0.0

    def available(self, log: Any) -> bool:
        return all(getattr(log, k, None) is not None for k in ("airspeed", "alpha", "beta"))

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        if not self.available(log):
            raise ValueError("AirData needs log.airspeed, log.alpha and log.beta; the log "
                             "lacks " + ", ".join(k for k in ("airspeed", "alpha", "beta")
                                                  if getattr(log, k, None) is None))
        super().prepare(log, inputs)
        c = inputs.carry
        if "air_w" not in c:
            c["air_w"] = lowpass_state(inputs.b, 3)
        _, vb = filled_air_velocity(log, inputs)
        inputs.put(COL_AIR_V, vb)
        inputs.cfg[C_AIR] = 1.0
        inputs.put(COL_WEIGHT, self.turbulence_weight(vb, inputs))
        inputs.labels[-1] = self.label

    def turbulence_weight(self, vb: np.ndarray, inputs: KernelInputs) -> np.ndarray:
        """The gravity weight (B, N) for the turbulence the air data show: ``sigma_t^2``, the
        mean square of the high-passed air-relative velocity ``vb`` (B, N, 3)
        (:func:`.signals.highpass_power`), adds ``sigma_t^2 (|w|^2 + 1 / tau^2)`` to
        ``residual_std^2``.  Its mean is a running mean, never below zero: the second-order
        low-pass it was before swung below zero for seconds after a roll-in (whose change of
        angle of attack is a large high-passed velocity), the variance clipped there to 0 made
        the observation some hundred times too confident and the bias NEES of a 60-deg turn in
        light turbulence 26-54 (``tests/test_consistency.py``).  The air data's own white
        noise is counted in ``sigma_t`` (conservative: the derivative of its low-pass, which
        is what reaches the compensation, holds little power at low frequency; without it
        calm level flight was over-confident, the bias NEES inside its band on 7 of 10
        seeds)."""
        dt = inputs.dt
        c = inputs.carry
        sig_t2, _ = highpass_power(vb, self.turbulence_tau, dt, c.setdefault("gusts", {}))
        wlp = lowpass(np.asarray(inputs.gyro, dtype=float), self.turbulence_tau, dt,
                      state=c["air_w"])
        w2 = np.sum(wlp**2, axis=-1)
        extra = sig_t2 * (w2 + 1.0 / self.tau**2)
        weight = self.residual_std**2 / (self.residual_std**2 + extra)
        prev = inputs.get(COL_WEIGHT)
        return weight if prev is None else prev * weight


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit
def lag_step(x, cfg, RI, dt_k):
    """Advance ``N = C - LP[C]`` with ``C`` the running integral of ``R(q_I)`` (the
    quasi-inertial frame's attitude) and LP the gravity low-pass: a constant gyro-bias error
    ``dbeta`` turns that frame by ``R(q_I) dbeta`` per second, and the low-passed gravity then
    lags the current one by ``N dbeta`` (rad, in that frame), which :func:`_gravity_lag_H`
    puts into the observation's Jacobian.  The states are taken relative to ``C``'s steady
    state, so only the increments ``R(q_I) dt`` enter (no growing sum); they start at zero (no
    lag before the first sample)."""
    if not (dt_k > 0.0):
        return
    b0, b2, a1, a2 = cfg[C_LP_B0], cfg[C_LP_B2], cfg[C_LP_A1], cfg[C_LP_A2]
    for i in range(3):
        for j in range(3):
            e = 3 * i + j
            dc = RI[i, j] * dt_k
            nv = (1.0 - b0) * dc - x[X_NLS + 2 * e]
            x[X_NLS + 2 * e] = a1 * nv + x[X_NLS + 2 * e + 1] - (b2 - a2) * dc
            x[X_NLS + 2 * e + 1] = a2 * nv
            x[X_NLAG + e] = nv


@K.njit
def lag_matrix(x, RI, M):
    """``M = R(q_I)^T N`` (s): in body axes, the lag of the low-passed gravity per unit bias
    error (``T_g I``, the low-pass's group delay, while the sensor turns slowly)."""
    for i in range(3):
        for j in range(3):
            M[i, j] = (RI[0, i] * x[X_NLAG + j] + RI[1, i] * x[X_NLAG + 3 + j]
                       + RI[2, i] * x[X_NLAG + 6 + j])


@K.njit
def air_jacobian_step(x, cfg, RI, air_v, first):
    """Advance ``L = LP[R(q_I) [V_b x]]``, the low-passed sensitivity of the air-data
    compensation to a constant gyro-bias error: the compensation differentiates ``R(q_I)
    V_b`` with ``q_I`` integrated with the bias estimate, so an error ``dbeta`` leaves
    ``R(q_I) (dbeta x V_b)`` in each sample before the low-pass, ``-L dbeta`` after it.  In
    straight flight ``L = rho R(q_I) [V_b x]`` (``rho`` the low-pass's step response since the
    air data started); in a turn the compensation's direction turns with the aircraft and
    the low-passed sum lags it (by 19 deg in a 60-deg-bank turn at 300 kt with ``tau = 3``
    s), which the current ``[V_b x]`` alone would miss: the bias learnt in a turn would be
    wrong.  The low-pass starts from zero on the first air-data sample (``first``), as the
    compensation does."""
    b0, b1, b2, a1, a2 = cfg[C_LP_B0], cfg[C_LP_B1], cfg[C_LP_B2], cfg[C_LP_A1], cfg[C_LP_A2]
    v0, v1, v2 = air_v[0], air_v[1], air_v[2]
    for i in range(3):
        r0, r1, r2 = RI[i, 0], RI[i, 1], RI[i, 2]
        # row i of R [V x], [V x] = [[0, -v2, v1], [v2, 0, -v0], [-v1, v0, 0]]
        row = (r1 * v2 - r2 * v1, r2 * v0 - r0 * v2, r0 * v1 - r1 * v0)
        for j in range(3):
            e = 3 * i + j
            s1 = X_AJS + 2 * e
            if first:
                x[s1] = 0.0
                x[s1 + 1] = 0.0
            u = row[j]
            y = b0 * u + x[s1]
            x[s1] = b1 * u - a1 * y + x[s1 + 1]
            x[s1 + 1] = b2 * u - a2 * y
            # no derivative on the first sample: no compensation, no sensitivity (as rho)
            x[X_AJ + e] = 0.0 if first else y


@K.njit
def release_horizontal_bias(x, P, n, cfg):
    """At a re-alignment on gravity: gravity rejected for seconds on end (or a gross error),
    a gyro-bias step or ramp that the bias random walk cannot follow is the likely cause; the
    bias about the two horizontal axes (those gravity observes) is as uncertain as at turn-on
    again, decorrelated from the other states (the part along the vertical, which gravity
    cannot see, keeps its variance)."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    v0 = 2.0 * (qx * qz - qy * w)
    v1 = 2.0 * (qy * qz + qx * w)
    v2 = w * w - qx * qx - qy * qy + qz * qz
    for i in range(n):
        for j in range(3, 6):
            if i < 3 or i >= 6:
                P[i, j] = 0.0
                P[j, i] = 0.0
    vz = (v0, v1, v2)
    for i in range(3):
        for j in range(3):
            P[3 + i, 3 + j] += cfg[C_P0_BIAS] * ((1.0 if i == j else 0.0) - vz[i] * vz[j])


@K.njit
def hold_watch(x, cfg):
    """The gravity observation while the gyro is held (``x[X_HOLD] > 0``: missing, frozen, a
    spike; :func:`~dualarc.estimators.filter_kernel.hold_rate`).  The quasi-inertial frame is
    integrated with the held rate, so the low-passed specific force in it turns with the
    estimate's own error and agrees with it: used, it would shrink the attitude variance that
    the hold is growing.  It is skipped while the gyro is held (True: skip), and where the
    hold added more attitude std than a fresh start would cost (``cfg[C_GRAV_HOLD_TH]``: one
    sample's error, the accelerometer's noise over ``g``) the low-pass starts again on the
    first sample after it (with its lag states and the persistence test), so that the next
    observations are of the current gravity and the grown variance takes them."""
    if x[X_HOLD] > 0.0:
        v = max(x[X_WV], max(x[X_WV + 1], x[X_WV + 2]))
        sd = x[X_HOLD] * math.sqrt(v) if v > 0.0 else 0.0
        if sd > x[X_GRAV_HELD]:
            x[X_GRAV_HELD] = sd
        return True
    if x[X_GRAV_HELD] > 0.0:
        if x[X_GRAV_HELD] > cfg[C_GRAV_HOLD_TH]:
            for i in range(6):
                x[X_LP + i] = math.nan
                x[X_VLP + i] = math.nan  # the air-data low-pass too (from its next sample)
            for i in range(18):
                x[X_NLS + i] = 0.0
            for i in range(9):
                x[X_NLAG + i] = 0.0
            x[X_GRAV_PERS] = math.nan
            x[X_GRAV_AGE] = 0.0
            x[X_GRAV_D0] = math.nan
        x[X_GRAV_HELD] = 0.0
    return False


@K.njit
def restart_variance(x, P, cfg, dt_k, a):
    """The variance ((m/s^2)^2 per axis) that a low-pass started again after a gyro hold
    still owes its first sample, and whether it has settled.  The low-pass starts as if that
    sample had been read for ever: its output keeps the share ``e^(-t/tau) (cos(t/tau) +
    sin(t/tau))`` of it (the initial-condition response of the second-order Butterworth of
    time constant ``tau``: 51 % after ``tau``, 7 % after ``2 tau``), with its white noise
    (at the filter's start too: a still sensor's first sample, 0.03 m/s^2 of noise, held
    0.10 deg of tilt error 3 s on, 2.5 times the sigma the filter gave without it), and that
    sample may hold any acceleration: a single sample after a hold (a tap on a hand-held
    sensor) can point anywhere, with gravity's size.  Its acceleration is measured on it, as
    its distance from the specific force the estimate predicts (``a`` (3,) the body specific
    force) beyond what the attitude's uncertainty explains (``P``; 3 sigma); the share of it
    squared, as the white-equivalent of an error the whole window shares, is added.
    While the share is above 5 % (and that sample held an acceleration) the observation never
    re-levels the estimate, nor feeds the persistence test (its innovations lean towards that
    sample).
    Measured on BROAD trial 24 (tapping): one such sample re-levelled the estimate 73 deg
    off."""
    age = x[X_GRAV_AGE]
    if age >= 1e299:
        return 0.0, True
    if not math.isfinite(x[X_GRAV_D0]):
        # the first sample: its distance from the predicted specific force A(q) [0, 0, -g]
        w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
        g = cfg[C_G]
        p0 = -g * 2.0 * (qx * qz - qy * w)
        p1 = -g * 2.0 * (qy * qz + qx * w)
        p2 = -g * (w * w - qx * qx - qy * qy + qz * qz)
        d2 = (a[0] - p0) ** 2 + (a[1] - p1) ** 2 + (a[2] - p2) ** 2
        # the part of it the attitude's own uncertainty explains (3 sigma: after a hold the
        # estimate is that far off, and that is what the restarted low-pass is to correct)
        x[X_GRAV_D0] = max(0.0, d2 - 9.0 * g * g * (P[0, 0] + P[1, 1] + P[2, 2]))
    if dt_k > 0.0:
        x[X_GRAV_AGE] += dt_k
    tau = cfg[C_GRAV_TAU]
    u = x[X_GRAV_AGE] / tau
    if u > 7.0:
        x[X_GRAV_AGE] = 1e300  # settled: the share is below 1e-3 from 7 tau on
        return 0.0, True
    share = math.exp(-u) * (math.cos(u) + math.sin(u))
    # one error shared by the low-pass's whole window: its white-equivalent, as for the
    # un-modelled acceleration (Gravity's residual_std), is 2 tau / dt times its variance
    # and that sample's own white noise (the accelerometer's, per axis), which the low-pass
    # holds with the same share where the samples after it enter with their small weights
    d0 = x[X_GRAV_D0]
    noise = cfg[K.C_SA2] / cfg[K.C_DT]
    return (share * share * (d0 + noise) * 2.0 * tau / cfg[K.C_DT],
            abs(share) < 0.05 or d0 == 0.0)


@K.njit
def bias_being_learnt(x, P, wa):
    """True while the filter is still learning the horizontal gyro bias from its prior (at
    the start, or after a re-inflation): the bias variance about the two horizontal axes
    has fallen by more than half against its exponential average over the persistence window
    (weight ``wa`` per update; the average of its logarithm, kept in ``x[X_GRAV_PLOG]``).
    Converging, the filter's innovations lean towards its initial errors (the low-pass lag
    of a bias it is learning is modelled as that of a constant bias error): in a tumble the
    statistic passes its threshold 7 to 11 s after the start, where the bias std is still
    falling from 0.5 to 0.05 deg/s.  A bias the filter is still learning cannot be told from
    one that changes; the test waits for its variance to settle."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    v0 = 2.0 * (qx * qz - qy * w)
    v1 = 2.0 * (qy * qz + qx * w)
    v2 = w * w - qx * qx - qy * qy + qz * qz
    vz = (v0, v1, v2)
    ph = P[3, 3] + P[4, 4] + P[5, 5]
    for i in range(3):
        for j in range(3):
            ph -= vz[i] * P[3 + i, 3 + j] * vz[j]
    if not (ph > 0.0):
        return False
    lp = math.log(ph)
    if not math.isfinite(x[X_GRAV_PLOG]):
        x[X_GRAV_PLOG] = lp
    learning = x[X_GRAV_PLOG] - lp > math.log(2.0)
    x[X_GRAV_PLOG] += wa * (lp - x[X_GRAV_PLOG])
    return learning


@K.njit
def unprimed_air_variance(x, air_v):
    """The variance of the air-data compensation's start-up error: its low-pass begins at the
    first air-data sample as if the acceleration had been zero before, so until it has
    settled (its step response ``rho = x[X_SRY]`` -> 1) it lacks the share ``1 - rho`` of the
    acceleration the low-passed specific force holds, of which ``(w - beta) x V_b`` (the
    recent mean rate, bias corrected) is the size; that share squared, per axis ((m/s^2)^2).
    Zero once settled, and in straight flight; what it prevents: a filter started in a pull
    or a turn (the smoother's backward pass starts at the log's end) taking the first seconds'
    uncompensated load factor for gravity."""
    miss = 1.0 - x[X_SRY]
    if not (miss > 0.0):
        return 0.0
    w0 = x[X_WM] - x[X_B]
    w1 = x[X_WM + 1] - x[X_B + 1]
    w2 = x[X_WM + 2] - x[X_B + 2]
    if not (math.isfinite(w0) and math.isfinite(w1) and math.isfinite(w2)):
        return 0.0
    c0 = w1 * air_v[2] - w2 * air_v[1]
    c1 = w2 * air_v[0] - w0 * air_v[2]
    c2 = w0 * air_v[1] - w1 * air_v[0]
    return miss * miss * (c0 * c0 + c1 * c1 + c2 * c2)


@K.njit
def gyro_through_airspeed(cfg, air_v, scale, dt_k, Rm):
    """Add to ``Rm`` (body axes) the gyro's white noise as the air-data compensation sees it:
    the quasi-inertial frame is integrated with the measured rate, so each sample's noise
    ``n`` turns ``V_I = R(q_I) V_b`` by ``n dt x V`` and the derivative of its low-pass holds
    the low-passed ``n x V``, white with the covariance ``sigma_v^2 / dt (|V|^2 I - V V^T)``
    per sample (``sigma_v^2`` the angle random walk, ``cfg[C_SV2]``; unit gain at zero
    frequency), times ``scale`` for an update every few samples."""
    if not dt_k > 0.0:
        return
    rv = cfg[C_SV2] / dt_k * scale
    vv = air_v[0] * air_v[0] + air_v[1] * air_v[1] + air_v[2] * air_v[2]
    for i in range(3):
        for j in range(3):
            Rm[i, j] += rv * ((vv if i == j else 0.0) - air_v[i] * air_v[j])


@K.njit_inline
def lag_scratch(ws):
    """The lag matrix ``M`` (3, 3) of the low-pass (:func:`lag_matrix`), a view of the
    workspace: computed once per sample, by the update or by the shift after it."""
    return ws[WS_GRAV_LAG][:, 0:3]


@K.njit_inline
def update_gravity(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """Gravity from the low-passed specific force (where the sample ``f_meas`` is finite): the
    low-passes step at every sample, the observation (its weight ``o[COL_WEIGHT]``) updates
    when due.  With air data (``cfg[C_AIR]``) the derivative of the low-passed ``R(q_I) V_b``
    (``V_b``: the air-relative velocity ``o[COL_AIR_V]``) is subtracted.  The persistence test
    of the innovations (:func:`~.filter_core.persistence3`) runs outside rest (a zero-rate
    update this sample, ``ctx[CTX_REST]``: the update runs after it): at rest the bias is
    observed directly, and the test starts again after it.  Sets ``ctx[CTX_HAVE_M]`` where it
    computed the lag matrix ``M`` this sample.  Returns flag bits."""
    if not ctx[CTX_F_OK] > 0.5:
        return 0
    dt_k, dt_upd, scale = ctx[CTX_DT], ctx[CTX_DT_UPD], ctx[CTX_SCALE]
    due, at_rest = ctx[CTX_DUE] > 0.5, ctx[CTX_REST] > 0.5
    air_v = o[COL_AIR_V : COL_AIR_V + 3]
    use_grav = o[COL_WEIGHT]
    H, h, nu, Rm = observation_scratch(ws)
    M = lag_scratch(ws)
    flags = 0
    gate = cfg[C_GATE]
    g = cfg[C_G]
    held = hold_watch(x, cfg)
    a = ws[WS_GRAV_A][0:3]
    for i in range(3):
        a[i] = f_meas[i] - (0.0 if cfg[C_WIND] > 0.5 else x[X_BA + i])
    RI = ws[WS_GRAV_RI][:, 0:3]
    dcm(x[X_QI : X_QI + 4], RI)
    ai = ws[WS_GRAV_AI][0:3]
    for i in range(3):
        ai[i] = RI[i, 0] * a[0] + RI[i, 1] * a[1] + RI[i, 2] * a[2]
    lowpass3(x, cfg, ai, X_LP, X_LPY)
    young, settled = restart_variance(x, P, cfg, dt_k, a)
    lag_step(x, cfg, RI, dt_k)
    air = cfg[C_AIR] > 0.5 and math.isfinite(air_v[0]) and math.isfinite(air_v[1]) \
        and math.isfinite(air_v[2])
    if air:
        # air-data acceleration in the quasi-inertial frame: R (dV_b/dt + w x V_b) is the
        # derivative of V_I = R(q_I) V_b, so the low-passed acceleration is the derivative
        # of the low-passed V_I (no differentiated air-data noise, no w x V with raw rates)
        vi = ws[WS_GRAV_VI][0:3]
        for i in range(3):
            vi[i] = RI[i, 0] * air_v[0] + RI[i, 1] * air_v[1] + RI[i, 2] * air_v[2]
        first = not math.isfinite(x[X_VLP])
        for i in range(3):
            x[X_VLPP + i] = x[X_VLPY + i]
        lowpass3(x, cfg, vi, X_VLP, X_VLPY)
        # the low-pass's step response since the air data started: the share of a
        # constant bias error's d_beta x V that the low-passed derivative holds by now
        b0, b1, b2 = cfg[C_LP_B0], cfg[C_LP_B1], cfg[C_LP_B2]
        a1, a2 = cfg[C_LP_A1], cfg[C_LP_A2]
        if first:
            x[X_SR] = 0.0
            x[X_SR + 1] = 0.0
        ysr = b0 + x[X_SR]
        x[X_SR] = b1 - a1 * ysr + x[X_SR + 1]
        x[X_SR + 1] = b2 - a2 * ysr
        x[X_SRY] = ysr if not first else 0.0
        air_jacobian_step(x, cfg, RI, air_v, first)
        if first or not (dt_k > 0.0):
            for i in range(3):
                x[X_VLPP + i] = x[X_VLPY + i]
                x[X_CLP + 2 * i] = 0.0
                x[X_CLP + 2 * i + 1] = 0.0
                x[X_CLPY + i] = 0.0
        else:
            # the correction for bias changes decays as the low-pass forgets the samples
            # that were compensated with the old bias (input 0 from now on)
            zero = ws[WS_GRAV_ZERO][0:3]
            zero[0], zero[1], zero[2] = 0.0, 0.0, 0.0
            lowpass3(x, cfg, zero, X_CLP, X_CLPY)
    if due and use_grav > 0.0 and not held:
        s = ws[WS_GRAV_S][0:3]
        for i in range(3):
            s[i] = x[X_LPY + i]
            if air and dt_k > 0.0:
                s[i] -= (x[X_VLPY + i] - x[X_VLPP + i]) / dt_k
                s[i] += x[X_CLPY + i]
        sn = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
        if sn > 0.1 * g:
            gravity_H(x, n, g, H, h)
            if air:
                # the compensation used beta_hat: a bias error dbeta leaves -L dbeta in the
                # low-passed s (air_jacobian_step), y = -R(q_I)^T s: H = -R(q_I)^T L
                for i in range(3):
                    for j in range(3):
                        H[i, 3 + j] = -(RI[0, i] * x[X_AJ + j] + RI[1, i] * x[X_AJ + 3 + j]
                                        + RI[2, i] * x[X_AJ + 6 + j])
            if cfg[C_GRAV_LAG] > 0.5:
                # the low-pass lags by M dbeta: y = g_b + [h x] (dalpha + M dbeta)
                lag_matrix(x, RI, M)
                ctx[CTX_HAVE_M] = 1.0
                for i in range(3):
                    for j in range(3):
                        H[i, 3 + j] += (H[i, 0] * M[0, j] + H[i, 1] * M[1, j]
                                        + H[i, 2] * M[2, j])
            # gravity in body axes: -R(q_I)^T s, scaled to |g|
            for i in range(3):
                yb = -(RI[0, i] * s[0] + RI[1, i] * s[1] + RI[2, i] * s[2]) * g / sn
                nu[i] = yb - h[i]
            # a gross attitude error (more than 60 deg between the observed and the
            # predicted gravity, e.g. a start upside down) is beyond the linearisation:
            # re-level at once (turn the estimate onto the observed gravity), but only onto
            # an observation of about gravity's size: far from it the accelerometer reads an
            # acceleration (a gust, a pull), whose direction a 60-deg disagreement is no
            # evidence against the estimate (then it is an ordinary, gated, observation)
            c = 1.0 + (nu[0] * h[0] + nu[1] * h[1] + nu[2] * h[2]) / (g * g)
            gross = c < 0.5 and abs(sn - g) < GROSS_NORM_TOL * g
            dev = abs(sn - g) - cfg[C_GRAV_TOL]
            if dev < 0.0:
                dev = 0.0
            r = (cfg[C_GRAV_R] + cfg[C_GRAV_ADAPT] * dev * dev) * scale / use_grav
            if air:
                r += unprimed_air_variance(x, air_v)
            r += young
            gross = gross and settled
            for i in range(3):
                for j in range(3):
                    Rm[i, j] = r if i == j else 0.0
            if air:
                gyro_through_airspeed(cfg, air_v, scale, dt_k, Rm)
            if gross:
                relevel(x, h, nu, g)
                realign(x, P, n, cfg)
                release_horizontal_bias(x, P, n, cfg)
                x[X_GRAV_REJ] = 0.0
                flags |= F_REALIGN | F_GRAV_GATED
                x[X_GRAV_PERS] = math.nan  # the test starts again
            else:
                direction_only(nu, h, g)
                realigned = False
                if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_GRAV, NIS_GRAV, True, 0,
                           6 if (air or cfg[C_GRAV_LAG] > 0.5) else 3,
                           cfg[C_TILT_ONLY] > 0.5):
                    flags |= F_GRAV_USED
                    x[X_GRAV_REJ] = 0.0
                else:
                    flags |= F_GRAV_GATED
                    if rejected(x, cfg, X_GRAV_REJ) and settled:
                        relevel(x, h, nu, g)
                        realign(x, P, n, cfg)
                        release_horizontal_bias(x, P, n, cfg)
                        flags |= F_REALIGN
                        realigned = True
                if cfg[C_GRAV_PW] > 0.0 and dt_upd > 0.0:
                    wa = persistence_weight(dt_upd, cfg[C_GRAV_PW])
                    learning = bias_being_learnt(x, P, wa)
                    if realigned or at_rest or not settled:
                        x[X_GRAV_PERS] = math.nan
                    elif math.isfinite(nis[NIS_GRAV]):
                        # the innovation and its covariance S as update3 left them
                        d = persistence3(x, X_GRAV_PERS, nu, ws[WS_S][:, 0:3], wa,
                                         nis[NIS_GRAV], gate,
                                         ws[WS_GRAV_C][:, 0:3],
                                         ws[WS_GRAV_CI][:, 0:3])
                        if d > cfg[C_GRAV_PTH] and not learning:
                            flags |= F_GRAV_PERSISTENT
                            K.reset_block(P, n, 0, 3, cfg[K.C_P0_ATT])
                            release_horizontal_bias(x, P, n, cfg)
                            x[X_GRAV_PERS] = math.nan
    return flags


@K.njit_inline
def shift_lowpass_for_bias_change(x, cfg, b_before, ws, ctx):
    """After the updates: the low-passed specific force was rotated with the old bias
    ``b_before``; shift it as if the new one had been used.

    Had the bias been ``dbeta`` different over the window, the quasi-inertial frame of a past
    sample ``j`` would be turned by ``(C_k - C_j) dbeta`` against the current one (``C`` the
    running integral of ``R(q_I) dt``, :func:`lag_step`), and that sample's rotated specific
    force, about ``g_I = R(q_I) h``, by ``g_I x (C_k - C_j) dbeta``.  The low-pass is linear,
    so its state shifts by the state it holds of that sequence: its output by
    ``g_I x N dbeta`` (``N = C_k - LP[C]_k``, the lag), and its two internal states by
    ``g_I x`` the low-pass states of ``C_k - C``, which :func:`lag_step` keeps (``X_NLS``,
    relative to ``C_k``'s steady state, with the sign turned).  The shifted state then
    forgets the correction as it forgets those samples.  (A shift of the internal states as
    by a constant input, the form before, forgets it at the wrong rate: learning a 0.5 deg/s
    bias error in level flight with a low-noise sensor left the tilt up to 0.7 deg off where
    the filter said 0.07.)"""
    # ---- gravity: the low-passed specific force was rotated with the old bias ----
    if ctx[CTX_F_OK] > 0.5 and cfg[C_GRAV_LAG] > 0.5 and math.isfinite(x[X_LPY]):
        db0 = x[X_B] - b_before[0]
        db1 = x[X_B + 1] - b_before[1]
        db2 = x[X_B + 2] - b_before[2]
        if db0 != 0.0 or db1 != 0.0 or db2 != 0.0:
            # had the new bias been used, the observation would hold M dbeta less: the
            # output shifts by R_I (h x M dbeta) = g_I x N dbeta
            RI = ws[WS_GRAV_RI][:, 0:3]  # as the update left it
            M = lag_scratch(ws)
            if not ctx[CTX_HAVE_M] > 0.5:
                lag_matrix(x, RI, M)
            u = ws[WS_GRAV_U][0:3]
            for i in range(3):
                u[i] = M[i, 0] * db0 + M[i, 1] * db1 + M[i, 2] * db2
            # body-frame change of the observed gravity: -[h x] u with h = A(q) g, i.e.
            # y_b = -R_I^T s changes by -(h x u), so s changes by R_I (h x u)
            h = observation_scratch(ws)[1]
            gravity_h(x, cfg[C_G], h)
            c0 = h[1] * u[2] - h[2] * u[1]
            c1 = h[2] * u[0] - h[0] * u[2]
            c2 = h[0] * u[1] - h[1] * u[0]
            # g_I = R_I h and the low-pass states of C_k - C times dbeta (I-frame)
            gi = ws[WS_GRAV_GI][0:3]
            r1 = ws[WS_GRAV_R1][0:3]
            r2 = ws[WS_GRAV_R2][0:3]
            for i in range(3):
                gi[i] = RI[i, 0] * h[0] + RI[i, 1] * h[1] + RI[i, 2] * h[2]
                e = X_NLS + 6 * i
                r1[i] = -(x[e] * db0 + x[e + 2] * db1 + x[e + 4] * db2)
                r2[i] = -(x[e + 1] * db0 + x[e + 3] * db1 + x[e + 5] * db2)
            for i in range(3):
                i1 = (i + 1) % 3
                i2 = (i + 2) % 3
                x[X_LP + 2 * i] += gi[i1] * r1[i2] - gi[i2] * r1[i1]
                x[X_LP + 2 * i + 1] += gi[i1] * r2[i2] - gi[i2] * r2[i1]
                x[X_LPY + i] += RI[i, 0] * c0 + RI[i, 1] * c1 + RI[i, 2] * c2


@K.njit_inline
def shift_air_lowpass_for_bias_change(x, cfg, o, b_before, ctx):
    """After the updates: the low-passed air-data acceleration holds samples compensated with the
    old bias ``b_before``; correct it."""
    # ---- air data: the low-passed acceleration holds samples compensated with the old bias ----
    if (ctx[CTX_F_OK] > 0.5 and cfg[C_AIR] > 0.5 and math.isfinite(o[COL_AIR_V])
            and math.isfinite(x[X_CLPY])):
        # had the new bias been used, each past derivative of V_I would differ by
        # -R_I [V_b x] d_beta, whose low-passed sum is -L d_beta (L: the low-passed
        # R_I [V_b x], air_jacobian_step): the correction low-pass is linear, so its output
        # shifts by that and its two internal states by the low-pass states of R_I [V_b x]
        # (X_AJS) times -d_beta, to forget it as the low-pass forgets those samples (a shift
        # as by a constant input, the form before, is exact only while R_I [V_b x] stays
        # constant over the window)
        db0 = x[X_B] - b_before[0]
        db1 = x[X_B + 1] - b_before[1]
        db2 = x[X_B + 2] - b_before[2]
        if db0 != 0.0 or db1 != 0.0 or db2 != 0.0:
            for i in range(3):
                e = X_AJS + 6 * i
                x[X_CLP + 2 * i] -= x[e] * db0 + x[e + 2] * db1 + x[e + 4] * db2
                x[X_CLP + 2 * i + 1] -= x[e + 1] * db0 + x[e + 3] * db1 + x[e + 5] * db2
                x[X_CLPY + i] -= (x[X_AJ + 3 * i] * db0 + x[X_AJ + 3 * i + 1] * db1
                                  + x[X_AJ + 3 * i + 2] * db2)
