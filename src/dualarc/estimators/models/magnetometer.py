"""Heading from the magnetometer, with VQF's magnetic disturbance rejection."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...sensors.timing import delayed_rows, magnetometer_delay
from ...units import DEG
from ...validation import positive
from .. import filter_core as K
from ..filter_core import (
    COLUMNS,
    CONFIG,
    CTX_DT,
    CTX_DT_UPD,
    CTX_DUE,
    CTX_SCALE,
    F_REALIGN,
    FLAGS,
    SCRATCH,
    SLOTS,
    STATE,
    X_B,
    X_NREAL,
    X_Q,
    apply_scalar_gain,
    dcm,
    persistence1,
    persistence_weight,
    quat_step,
    rejected,
)
from .base import (
    KernelInputs,
    MeasurementModel,
    any_field,
    any_finite,
    per_sample_vectors,
    persistence_threshold,
    scalar_gate,
)

# ---- what the magnetometer owns of the filter ----
(C_MAG_R,  # heading variance per sample of the magnetometer (rad^2), for dt = C_DT
 C_MAG_GATE,  # chi-square(1) gate of the heading innovation (0: off)
 C_MAG_NORM_TH,  # field-norm deviation, fraction of the reference, that means disturbed
 C_MAG_DIP_TH,  # dip-angle deviation (rad) that means disturbed
 C_MAG_CUR_TAU,  # low-pass time constant of the norm and dip (s)
 C_MAG_REF_TAU,  # time constant with which the reference follows the field (s)
 C_MAG_NEW_TIME,  # rotating time (s) after which a stable new field becomes the reference
 C_MAG_NEW_FIRST,  # the same for the first reference (s)
 C_MAG_NEW_MIN_GYR,  # rotation rate (rad/s) above which that time counts
 C_MAG_MIN_UNDIST,  # undisturbed time (s) before the field counts as undisturbed again
 C_MAG_MAX_REJ_T,  # longest rejection (s); after it the heading is used, discounted
 C_MAG_REJ_FACTOR,  # standard deviation factor of that discount
 C_MAG_DECL,  # heading of the horizontal field in the navigation frame (rad; declination)
 C_MAG_REJECT,  # 1: disturbance rejection on
 C_MAG_PW,  # window of the heading innovations' persistence test (s; 0: off)
 C_MAG_PTH,  # its threshold (chi-square(1) at the test's probability)
 C_MAG_PFOLLOW,  # 1: the second test, over the time the heading takes to follow the field
 ) = CONFIG.block("magnetometer", "r gate norm_th dip_th cur_tau ref_tau new_time new_first "
                                  "new_min_gyr min_undist max_rej_t rej_factor decl reject "
                                  "pw pth pfollow")
(X_MAG,  # disturbance detector (10): low-passed field norm and dip (2, NaN until the first
 #: sample), reference norm and dip (2; norm 0: none yet), candidate norm and dip (2; norm -1:
 #: none), candidate time, undisturbed time, rejection time (s), disturbed (1/0)
 X_MREJ,  # consecutive heading rejections by the NIS gate
 X_MPERS,  # the heading innovations' persistence test (2): their exponential mean and its
 #: variance, NaN until the first innovation (filter_core.persistence1)
 X_MINC,  # 1 while that test (or the next) finds the heading inconsistent with the gyro
 X_MFOLLOW,  # the same test over the time the heading takes to follow the field (2)
 ) = STATE.block("magnetometer", "mag:10 mrej mpers:2 minc mfollow:2")
F_MAG_USED = FLAGS.bit("magnetometer", 1048576, "magnetometer heading used")
F_MAG_GATED = FLAGS.bit("magnetometer", 2097152,
                        "magnetometer heading rejected by the NIS gate")
F_MAG_DISTURBED = FLAGS.bit(
    "magnetometer", 4194304,
    "magnetic disturbance detected (field norm or dip off its reference)")
F_MAG_INCONSISTENT = FLAGS.bit(
    "magnetometer", 134217728,
    "magnetometer heading inconsistent with the gyro (heading innovations persistent beyond "
    "their variance; the field turned, its norm and dip kept): heading update skipped")
I_MAG, NIS_MAG = SLOTS.declare("magnetometer", 18, 1, 6)  # the heading innovation (rad)
SLOTS.health_event("magnetic_heading_inconsistent", F_MAG_INCONSISTENT,
                   "magnetometer heading inconsistent with the gyro (a disturbance that keeps "
                   "the field's norm and dip)")
# the heading is low-passed like gravity: its NIS is not chi-square
SLOTS.health_source("magnetometer", F_MAG_USED, F_MAG_GATED, NIS_MAG, white=False)
SLOTS.health_fraction("magnetic_disturbance_fraction", F_MAG_DISTURBED,
                      when=F_MAG_DISTURBED | F_MAG_USED | F_MAG_GATED)
#: The key of ``KernelInputs.carry`` under which :class:`Magnetometer` keeps each run's delay
#: (a dict: log run -> samples) once found: the later slices of a long log read it, and the
#: smoother turns it round for its backward pass.
DELAY_CARRY = "magnetometer_delay_samples"
#: Input column: the magnetic field in body axes (any unit; NaN where absent).
COL_MAG = COLUMNS.column("magnetometer", "field", 3)
#: The workspace rows of the heading update.
(WS_MAG_R,  # body -> NED (3, 3)
 WS_MAG_H,  # the observation's row H on the attitude (3,)
 WS_MAG_U,  # U = H P (n,)
 WS_MAG_K,  # the gain (n,)
 ) = SCRATCH.rows("magnetometer", "R:3 H U K")


@dataclass(frozen=True)
class MagneticRejection:
    """Magnetic disturbance rejection (VQF's, Laidig & Seel 2023; the same defaults).

    The field's norm and dip angle (low-passed over ``current_tau`` s) are compared with a
    reference that follows them, over ``reference_tau`` s, while they stay within
    ``norm_tolerance`` (fraction of the reference norm) and ``dip_tolerance`` (rad): outside,
    the field is disturbed and the heading update is skipped, for at most
    ``max_rejection_time`` s; after that it is used with its standard deviation times
    ``rejection_factor``.  A different but stable field becomes the new reference after
    ``new_field_time`` s of rotation faster than ``new_field_min_rate`` (rad/s) (the first
    reference after ``first_field_time`` s): a field that stays consistent while the sensor
    turns is the Earth's (a magnet fixed to the sensor keeps its norm and dip at rest but not
    while turning).  The field is undisturbed again after ``min_undisturbed_time`` s within
    the tolerances.  Until the first reference exists the field counts as disturbed: a run
    that starts at rest holds the heading of the initial alignment (the magnetometer over the
    first 0.1 s) and the gyro, and uses the magnetometer, discounted, after
    ``max_rejection_time``, as VQF does.

    A disturbance that keeps the norm and the dip (a steel structure that bends the
    horizontal field: the field turns about the vertical) passes that test; it shows as
    heading innovations that stay on one side beyond the variance the filter gives them (the
    gyro says the sensor did not turn where the field did).  Their exponential mean over
    ``heading_window`` s, normalised by its own variance
    (:func:`~dualarc.estimators.filter_core.persistence1`), is chi-square(1) for a consistent
    filter; above its quantile for ``heading_false_alarm`` the heading is inconsistent:
    flagged (``F_MAG_INCONSISTENT``; the health record names it) and not used, for at most
    ``max_rejection_time`` s as a disturbance.  A field turned slowly, or by a few
    ``heading_std``, is followed by the heading before that 10 s mean stands out: the heading
    follows the magnetometer within about ``T = heading_std^2 2 tau / P_hh`` s (its noise
    density over the heading's variance ``P_hh``: the magnetometer's information per second
    against what the filter holds), so the innovations such a field leaves last about ``T``.
    ``follow_test`` (default on) runs the same test a second time over the window ``T``,
    evaluated at every update and never shorter than ``heading_window``; either test
    beyond the threshold is an inconsistency.  An offset of ``delta`` at once leaves an
    exponential mean of at most about ``delta / e`` over ``T`` against its standard deviation
    ``heading_std sqrt(tau / T)``: a turn by less than about ``e sqrt(threshold)`` times that
    (some 16 deg in the tumble of ``tests/fault_cases.py``, where ``T`` is about 30 s) is
    not seen at the test's false-alarm probability.  A field that turns no faster than a gyro
    bias could drift within its variance is not seen either: it cannot be told from the data.
    ``heading_window = 0``: both off."""

    norm_tolerance: float = 0.1
    dip_tolerance: float = 10.0 * DEG
    current_tau: float = 0.05
    reference_tau: float = 20.0
    new_field_time: float = 20.0
    first_field_time: float = 5.0
    new_field_min_rate: float = 20.0 * DEG
    min_undisturbed_time: float = 0.5
    max_rejection_time: float = 60.0
    rejection_factor: float = 2.0
    heading_window: float = 10.0
    heading_false_alarm: float = 1e-6
    follow_test: bool = True

    def __post_init__(self) -> None:
        for name in ("norm_tolerance", "dip_tolerance", "new_field_time", "first_field_time",
                     "rejection_factor"):
            positive(f"MagneticRejection.{name}", getattr(self, name))
        for name in ("current_tau", "reference_tau", "new_field_min_rate",
                     "min_undisturbed_time", "max_rejection_time", "heading_window"):
            positive(f"MagneticRejection.{name}", getattr(self, name), allow_zero=True)
        if not isinstance(self.follow_test, bool):
            raise TypeError("argument 'MagneticRejection.follow_test' must be True or False; "
                            f"got {self.follow_test!r}")
        if not 0.0 < self.heading_false_alarm < 1.0:
            raise ValueError("argument 'MagneticRejection.heading_false_alarm' must be a "
                             f"probability in (0, 1); got {self.heading_false_alarm!r}")


@dataclass(frozen=True)
class Magnetometer(MeasurementModel):
    """Heading from the magnetometer; tilt never (a magnetic disturbance cannot tilt the
    estimate, as in VQF's 9D mode).

    The field ``m`` (body axes, any unit: only its direction and its norm relative to a
    reference are used; hard- and soft-iron calibrated) is rotated into the navigation frame
    with the current attitude; the angle of its horizontal part against ``declination`` (rad,
    the heading of the horizontal field: 0 for magnetic north, the local declination for true
    north) is the heading innovation, observed as a rotation about the navigation vertical
    (:func:`update_heading`).  Through the covariance it also makes the gyro
    bias about the vertical observable.  ``values``: (B, N, 3) or (N, 3), NaN rows where
    absent; default ``log.magnetometer``.  ``heading_std`` (rad): the heading error of the
    magnetometer (residual calibration, local field distortion), correlated over ``tau`` s;
    as for :class:`Gravity` its variance per sample is the white equivalent
    ``heading_std^2 * 2 tau / dt``; the defaults (3 deg over 5 s) stand for the field
    distortion of a building or an airframe, a few degrees that change as the sensor moves.
    ``rejection``: :class:`MagneticRejection` (``None``:
    every sample is used).  ``delay``: how many seconds the magnetometer's samples lag the
    gyro's (its sample at ``t`` describes the attitude at ``t - delay``; each run's field is
    read that much later, interpolated, NaN past the log's end; a tuple: one per run);
    ``"auto"`` (default): found
    per run from the log's first minute by :func:`~dualarc.sensors.timing.magnetometer_delay`
    (0 where the fit cannot tell it from none: no delay, too little turning, a field that
    does not stay put); the streaming filter takes the field as it comes (``"auto"`` is 0
    there)."""

    values: Any = None
    heading_std: float = 3.0 * DEG
    tau: float = 5.0
    declination: float = 0.0
    rejection: MagneticRejection | None = MagneticRejection()
    delay: float | str | tuple[float, ...] = "auto"

    label = "magnetometer heading (disturbance rejection)"
    claims = ("magnetometer heading",)

    def __post_init__(self) -> None:
        positive("Magnetometer.heading_std", self.heading_std, unit="rad")
        positive("Magnetometer.tau", self.tau, unit="s")
        if not (isinstance(self.declination, (int, float)) and math.isfinite(self.declination)
                and abs(self.declination) <= math.pi):
            raise ValueError("Magnetometer.declination must be an angle in rad within +-pi; "
                             f"got {self.declination!r}")
        def seconds(d: Any) -> bool:
            return (isinstance(d, (int, float)) and not isinstance(d, bool)
                    and math.isfinite(d) and abs(d) <= 1.0)

        if not (self.delay == "auto" or seconds(self.delay)
                or (isinstance(self.delay, tuple) and self.delay
                    and all(seconds(d) for d in self.delay))):
            raise ValueError("Magnetometer.delay must be 'auto', a delay in s within +-1 or a "
                             f"tuple of them (one per run); got {self.delay!r}")
        if self.rejection is not None and not isinstance(self.rejection, MagneticRejection):
            raise TypeError("Magnetometer.rejection must be a MagneticRejection or None; got "
                            f"{self.rejection!r}")

    def initial_state(self, x0: np.ndarray) -> None:
        # the disturbance detector: no field seen, no reference, disturbed until one exists
        x0[:, X_MAG : X_MAG + 2] = np.nan
        x0[:, X_MAG + 4] = -1.0
        x0[:, X_MAG + 8] = -1.0
        x0[:, X_MAG + 9] = 1.0
        x0[:, X_MPERS : X_MPERS + 2] = np.nan
        x0[:, X_MINC] = 0.0
        x0[:, X_MFOLLOW : X_MFOLLOW + 2] = np.nan

    def available(self, log: Any) -> bool:
        m = getattr(log, "magnetometer", None)
        return m is not None and any_finite(m)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        m = self.values if self.values is not None else getattr(log, "magnetometer", None)
        if m is None:
            raise ValueError("Magnetometer needs log.magnetometer or values=(N, 3) field "
                             "readings; the log has none")
        y = per_sample_vectors("Magnetometer.values", m, inputs, whole=True)
        if not inputs.carry.get("checked"):
            if not any_field(y):
                raise ValueError("Magnetometer.values: no finite, non-zero field sample")
            inputs.carry["checked"] = True
        lags = self._lags(log, y, inputs)
        inputs.put(COL_MAG, _delayed(y, inputs, lags))
        cfg = inputs.cfg
        cfg[C_MAG_R] = self.heading_std**2 * 2.0 * self.tau / inputs.dt
        if cfg[K.C_GATE] > 0.0:
            cfg[C_MAG_GATE] = scalar_gate(float(cfg[K.C_GATE]))
        cfg[C_MAG_DECL] = float(self.declination)
        rej = self.rejection
        cfg[C_MAG_REJECT] = 0.0 if rej is None else 1.0
        if rej is not None:
            cfg[C_MAG_NORM_TH] = rej.norm_tolerance
            cfg[C_MAG_DIP_TH] = rej.dip_tolerance
            cfg[C_MAG_CUR_TAU] = rej.current_tau
            cfg[C_MAG_REF_TAU] = rej.reference_tau
            cfg[C_MAG_NEW_TIME] = rej.new_field_time
            cfg[C_MAG_NEW_FIRST] = rej.first_field_time
            cfg[C_MAG_NEW_MIN_GYR] = rej.new_field_min_rate
            cfg[C_MAG_MIN_UNDIST] = rej.min_undisturbed_time
            cfg[C_MAG_MAX_REJ_T] = rej.max_rejection_time
            cfg[C_MAG_REJ_FACTOR] = rej.rejection_factor
            cfg[C_MAG_PW] = rej.heading_window
            cfg[C_MAG_PTH] = persistence_threshold(rej.heading_false_alarm, 1)
            cfg[C_MAG_PFOLLOW] = 1.0 if rej.follow_test else 0.0
        label = self.label if rej is not None else "magnetometer heading"
        if np.any(lags != 0.0):
            ms = ", ".join(f"{1e3 * lag * inputs.dt:.1f}" for lag in lags)
            label += (f" (its samples {ms} ms behind the gyro"
                      + (": found in the log)" if self.delay == "auto" else ")"))
        inputs.labels.append(label)

    def _lags(self, log: Any, y: Any, inputs: KernelInputs) -> np.ndarray:
        """The delay (samples) of each run of ``inputs`` (:attr:`delay`), kept per log run in
        ``inputs.carry[DELAY_CARRY]`` (a dict: run -> samples), so that a run is fitted once
        whatever the slices it is prepared in, and only the runs a slice holds are."""
        runs = _runs(y, inputs)
        known = inputs.carry.setdefault(DELAY_CARRY, {})
        gyro = getattr(log, "gyro", None)
        for r in runs:
            if r in known:
                continue
            if self.delay != "auto":
                d = np.broadcast_to(np.asarray(self.delay, dtype=float), (y.shape[0],))[r]
                known[r] = float(d) / inputs.dt
            elif gyro is not None and gyro.shape[:2] == y.shape[:2]:
                known[r] = magnetometer_delay(
                    gyro[r], y[r], inputs.dt,
                    interval_mean=bool(inputs.cfg[K.C_GYRO_MEAN] > 0.5))[0]
            else:
                known[r] = 0.0
        return np.array([known[r] for r in runs])


def _runs(y: Any, inputs: KernelInputs) -> range:
    """The log runs of the field ``y`` (the whole log's, (B, N, 3)) that ``inputs`` holds."""
    return range(y.shape[0]) if inputs.log_shape is None else range(y.shape[0])[inputs.runs]


def _delayed(y: Any, inputs: KernelInputs, lags: np.ndarray) -> np.ndarray:
    """``inputs``' slice of the field ``y`` (the whole log's, (B, N, 3)), each run read its
    delay ``lags`` (samples, :meth:`Magnetometer._lags`) later."""
    if not np.any(lags != 0.0):
        return inputs.part(y)
    start = 0 if inputs.log_shape is None else inputs.start
    return np.stack([delayed_rows(y[r], start, inputs.n_samples, lag)
                     for r, lag in zip(_runs(y, inputs), lags, strict=True)])


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit
def mag_disturbance(x, cfg, nrm, dip, rate, dt_k):
    """VQF's magnetic disturbance detector (Laidig & Seel 2023, Sec. 2.4): the field's norm and
    dip angle, low-passed, against a reference that follows them while undisturbed; a new,
    stable field becomes the reference after ``C_MAG_NEW_TIME`` s of rotation (the first one
    after ``C_MAG_NEW_FIRST``).  Updates the detector state at ``x[X_MAG:]``; returns True
    while disturbed."""
    m = X_MAG
    if not math.isfinite(x[m]):
        x[m], x[m + 1] = nrm, dip
    else:
        tau = cfg[C_MAG_CUR_TAU]
        c = 1.0 - math.exp(-dt_k / tau) if tau > 0.0 else 1.0
        x[m] += c * (nrm - x[m])
        x[m + 1] += c * (dip - x[m + 1])
    cn, cd = x[m], x[m + 1]
    tau_ref = cfg[C_MAG_REF_TAU]
    kref = 1.0 - math.exp(-dt_k / tau_ref) if tau_ref > 0.0 else 1.0
    th, dip_th = cfg[C_MAG_NORM_TH], cfg[C_MAG_DIP_TH]
    if abs(cn - x[m + 2]) < th * x[m + 2] and abs(cd - x[m + 3]) < dip_th:
        x[m + 7] += dt_k
        if x[m + 7] >= cfg[C_MAG_MIN_UNDIST]:
            x[m + 9] = 0.0
            x[m + 2] += kref * (cn - x[m + 2])
            x[m + 3] += kref * (cd - x[m + 3])
    else:
        x[m + 7] = 0.0
        x[m + 9] = 1.0
    if abs(cn - x[m + 4]) < th * x[m + 4] and abs(cd - x[m + 5]) < dip_th:
        if rate >= cfg[C_MAG_NEW_MIN_GYR]:
            x[m + 6] += dt_k
        x[m + 4] += kref * (cn - x[m + 4])
        x[m + 5] += kref * (cd - x[m + 5])
        if x[m + 9] > 0.5 and (x[m + 6] >= cfg[C_MAG_NEW_TIME] or (
                x[m + 2] == 0.0 and x[m + 6] >= cfg[C_MAG_NEW_FIRST])):
            x[m + 2], x[m + 3] = x[m + 4], x[m + 5]
            x[m + 9] = 0.0
            x[m + 7] = cfg[C_MAG_MIN_UNDIST]
    else:
        x[m + 6] = 0.0
        x[m + 4], x[m + 5] = cn, cd
    return x[m + 9] > 0.5


@K.njit_inline
def update_heading(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """Heading from the magnetometer (its field ``o[COL_MAG]``, where finite), VQF-style: the
    field is brought into the navigation frame with the current attitude and only its
    horizontal direction is used, so that a magnetic disturbance can turn the heading but
    never tilt the estimate.  The observation is the
    heading error ``e3^T R(q) dalpha`` (a rotation about the navigation vertical; its
    correlation with the gyro bias makes the body-z bias observable).  Returns flag bits."""
    mag = o[COL_MAG : COL_MAG + 3]
    if not (math.isfinite(mag[0]) and math.isfinite(mag[1]) and math.isfinite(mag[2])):
        return 0
    dt_k, dt_upd, scale = ctx[CTX_DT], ctx[CTX_DT_UPD], ctx[CTX_SCALE]
    due = ctx[CTX_DUE] > 0.5
    R = ws[WS_MAG_R][:, 0:3]
    dcm(x[X_Q : X_Q + 4], R)
    me0 = R[0, 0] * mag[0] + R[0, 1] * mag[1] + R[0, 2] * mag[2]
    me1 = R[1, 0] * mag[0] + R[1, 1] * mag[1] + R[1, 2] * mag[2]
    me2 = R[2, 0] * mag[0] + R[2, 1] * mag[1] + R[2, 2] * mag[2]
    nrm = math.sqrt(me0 * me0 + me1 * me1 + me2 * me2)
    if not (nrm > 0.0) or not math.isfinite(nrm):
        return 0
    flags = 0
    disturbed = False
    dtp = dt_k if dt_k > 0.0 else 0.0
    if cfg[C_MAG_REJECT] > 0.5:
        wx = gyro[0] - x[X_B]
        wy = gyro[1] - x[X_B + 1]
        wz = gyro[2] - x[X_B + 2]
        rate = math.sqrt(wx * wx + wy * wy + wz * wz)
        s = me2 / nrm
        s = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
        disturbed = mag_disturbance(x, cfg, nrm, math.asin(s), rate, dtp)
    r = cfg[C_MAG_R] * scale
    inconsistent = x[X_MINC] > 0.5
    skip = False
    if disturbed:
        flags |= F_MAG_DISTURBED
        if x[X_MAG + 8] <= cfg[C_MAG_MAX_REJ_T]:
            x[X_MAG + 8] += dtp
            return flags
        r *= cfg[C_MAG_REJ_FACTOR] * cfg[C_MAG_REJ_FACTOR]
    elif inconsistent:
        # the heading disagrees with the gyro beyond its variance: a disturbance too (its
        # innovation is still computed, to see when it ends)
        flags |= F_MAG_INCONSISTENT
        if x[X_MAG + 8] <= cfg[C_MAG_MAX_REJ_T]:
            x[X_MAG + 8] += dtp
            skip = True
        else:
            r *= cfg[C_MAG_REJ_FACTOR] * cfg[C_MAG_REJ_FACTOR]
    else:
        x[X_MAG + 8] = max(x[X_MAG + 8] - cfg[C_MAG_REJ_FACTOR] * dtp, 0.0)
    if not due:
        return flags
    hz = math.hypot(me0, me1)
    if not (hz > 0.05 * nrm):
        return flags  # the field is nearly vertical: no heading in it
    nu = cfg[C_MAG_DECL] - math.atan2(me1, me0)
    nu = math.atan2(math.sin(nu), math.cos(nu))
    # H = e3^T R (the body components of the navigation vertical), on the attitude columns
    H = ws[WS_MAG_H][0:3]
    for i in range(3):
        H[i] = R[2, i]
    U = ws[WS_MAG_U][:n]
    for j in range(n):
        U[j] = H[0] * P[0, j] + H[1] * P[1, j] + H[2] * P[2, j]
    S = U[0] * H[0] + U[1] * H[1] + U[2] * H[2] + r
    innov[I_MAG] = nu
    if not (S > 0.0):
        nis[NIS_MAG] = math.nan
        return flags
    v = nu * nu / S
    nis[NIS_MAG] = v
    gate = cfg[C_MAG_GATE]
    if cfg[C_MAG_PW] > 0.0 and cfg[C_MAG_REJECT] > 0.5 and dt_upd > 0.0 and not disturbed:
        d = persistence1(x, X_MPERS, nu, S, persistence_weight(dt_upd, cfg[C_MAG_PW]), gate)
        if cfg[C_MAG_PFOLLOW] > 0.5:
            # a field turned slowly (or by less than the 10 s test sees) is followed by the
            # heading as fast as the magnetometer's information per second against the
            # heading's variance allows: the innovations it leaves last about that long, the
            # window of this second test (never shorter than the first's)
            r_c = r * dt_upd  # the heading noise density, rad^2 s
            p_hh = S - r
            follow = r_c / p_hh if p_hh > 0.0 else cfg[C_MAG_PW]
            if not (follow > cfg[C_MAG_PW]):
                follow = cfg[C_MAG_PW]
            d2 = persistence1(x, X_MFOLLOW, nu, S, persistence_weight(dt_upd, follow), gate)
            if d2 > d:
                d = d2
        now = d > cfg[C_MAG_PTH]
        x[X_MINC] = 1.0 if now else 0.0
        if now and not inconsistent:
            flags |= F_MAG_INCONSISTENT
            skip = x[X_MAG + 8] <= cfg[C_MAG_MAX_REJ_T]
    if skip:
        return flags
    if gate > 0.0 and not (v <= gate):
        flags |= F_MAG_GATED
        if rejected(x, cfg, X_MREJ):
            # re-align the heading on the magnetometer (a turn about the vertical)
            quat_step(x, X_Q, nu * H[0], nu * H[1], nu * H[2])
            x[X_NREAL] += 1.0
            flags |= F_REALIGN
        return flags
    x[X_MREJ] = 0.0
    # gain K = U / S, its attitude and bias rows kept along the vertical only (the heading
    # never tilts the estimate, nor corrects the bias it cannot see); Joseph form for that
    # gain: P - K U^T - U K^T + K S K^T
    Kg = ws[WS_MAG_K][:n]
    for i in range(n):
        Kg[i] = U[i] / S
    for blk in range(2):
        d = H[0] * Kg[3 * blk] + H[1] * Kg[3 * blk + 1] + H[2] * Kg[3 * blk + 2]
        for i in range(3):
            Kg[3 * blk + i] = d * H[i]
    apply_scalar_gain(x, P, n, Kg, U, S, nu, ws)
    return flags | F_MAG_USED
