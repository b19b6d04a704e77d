"""The zero-rate update at rest, with VQF's rest detector."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._jit import kernel_input, njit
from ...units import DEG, G0
from ...validation import describe, positive, probability
from .. import filter_core as K
from ..filter_core import (
    C_REST_R,
    C_TILT_ONLY,
    COLUMNS,
    CONFIG,
    CTX_DT_UPD,
    CTX_DUE,
    CTX_REST,
    FLAGS,
    SCRATCH,
    SLOTS,
    STATE,
    WS_CROSS,
    X_AG,
    X_AN,
    X_B,
    inv3,
    observation_scratch,
    persistence3,
    persistence_weight,
    reset_covariance,
    update3,
)
from .base import KernelInputs, MeasurementModel, persistence_threshold
from .gravity import filled_air_velocity
from .signals import (
    butterworth2,
    highpass_gain,
    highpass_power,
    lp_load,
    lp_save,
    lp_start,
)

# ---- what the zero-rate update owns of the filter ----
(C_REST_OW,  # the onset test's window (s; 0: off)
 C_REST_OTH,  # its threshold (the chi-square(3) quantile of its false-alarm probability)
 ) = CONFIG.block("zero rate", "ow oth")
#: The onset test's exponential mean of the innovations and its covariance (12).
(X_REST_ONSET,) = STATE.block("zero rate", "onset:12")
F_REST = FLAGS.bit("zero rate", 64, "at rest: zero-rate update")
I_REST, NIS_REST = SLOTS.declare("zero rate", 9, 3, 3)
SLOTS.health_fraction("rest_fraction", F_REST)
#: Input column: at rest, the observation's variance per sample ((rad/s)^2); 0 elsewhere.
COL_REST = COLUMNS.column("zero rate", "at rest", 1, fill=0.0)
#: The workspace rows of the onset test (the update's cross-covariance with the attitude
#: error goes to update3 in the core's shared block :data:`~.filter_core.WS_CROSS`, whose
#: column 3 holds the update's rotation).
(WS_REST_S,  # the onset test's innovation covariance (3, 3)
 WS_REST_SI,  # its inverse (3, 3)
 WS_REST_C,  # the persistence test's covariance (3, 3)
 ) = SCRATCH.rows("zero rate", "S:3 Si:3 C:3")


@dataclass(frozen=True)
class RestDetector:
    """The thresholds of :func:`rest_detection` (VQF's rest detector, Laidig & Seel 2023, and
    the tests added here); the defaults are VQF's, and :class:`ZeroRate`'s.

    ``gyro_threshold`` (rad/s, 2 deg/s) and ``accel_threshold`` (m/s^2, 0.5): the gyro's and
    the accelerometer's largest deviation from their own low-pass; ``min_duration`` (s, 1.5):
    how long both must stay within them; ``tau`` (s, 0.5): the low-passes' time constant;
    ``max_rate`` (rad/s, 2 deg/s): the largest low-passed rate; ``load_tolerance`` (0.02): the
    low-passed specific force's largest relative departure from gravity; ``steady_rate``
    (rad/s, 0.5 deg/s): the low-passed rate's largest range over the stretch;
    ``steady_tilt`` (rad, 0.5 deg): the low-passed specific force's largest range over it,
    as a tilt (``gravity sin(steady_tilt)`` per axis)."""

    gyro_threshold: float = 2.0 * DEG
    accel_threshold: float = 0.5
    min_duration: float = 1.5
    tau: float = 0.5
    max_rate: float = 2.0 * DEG
    load_tolerance: float = 0.02
    steady_rate: float = 0.5 * DEG
    steady_tilt: float = 0.5 * DEG

    def __post_init__(self) -> None:
        for name, unit in (("gyro_threshold", "rad/s"), ("accel_threshold", "m/s^2"),
                           ("min_duration", "s"), ("tau", "s"), ("max_rate", "rad/s"),
                           ("load_tolerance", ""), ("steady_rate", "rad/s"),
                           ("steady_tilt", "rad")):
            positive(name, getattr(self, name), unit=unit)


def rest_detection(gyro, accel, dt: float, detector: RestDetector | None = None, *,
                   gravity: float = G0, state: np.ndarray | None = None,
                   excess: np.ndarray | None = None,
                   gyro_noise: float = 0.0) -> np.ndarray:
    """Rest mask (B, N) as VQF detects rest (Laidig & Seel 2023), with the thresholds of
    ``detector`` (:class:`RestDetector`; default its defaults): the gyro and accelerometer
    each stay within ``gyro_threshold`` (rad/s) and ``accel_threshold`` (m/s^2) of their own
    low-pass (``tau`` s) and the low-passed rate within ``max_rate``, for ``min_duration`` s;
    and (added here) the low-passed specific force within ``load_tolerance`` of ``gravity``:
    a slow steady turn (a vehicle turning at under 2 deg/s) is steady too, but its
    centripetal acceleration shows in the load factor, and taking it for rest would put the
    turn rate into the gyro bias; and (added here too) the low-passed rate steady, within a
    range of ``steady_rate`` over the stretch: at rest it reads the bias, while a motion passing
    through zero rate (the turning point of an oscillation, slower than ``max_rate`` there for
    seconds) sweeps it by its angular acceleration times the stretch, and taking that for rest
    would put the passing rate into the gyro bias; and (added here too) the low-passed
    specific force steady, within ``gravity sin(steady_tilt)`` per axis over the stretch: the
    accelerometer of a sensor at rest does not turn, while one turning at ``w`` about a
    horizontal axis sweeps its reading by about ``g w`` per second (a sensor whose gyro bias
    has grown to cancel its true rate reads a steady near-zero rate at the peaks of a motion:
    the rate test alone takes that for rest).

    ``state``: (B, :data:`REST_STATE`) float array from :func:`rest_state`, updated in place:
    the detector's low-passes and its counter, so that a log detected slice by slice with
    the same ``state`` gives the mask of one call on the whole log.

    ``excess`` (B, N), filled in place when given: at each rest sample, the white-equivalent
    variance per sample ((rad/s)^2) of the true rate the detector admitted.  Its variance
    ``s^2`` per axis is measured over the stretch so far: the mean square of the gyro about
    its low-pass, less what the white noise of std ``gyro_noise`` (rad/s per sample) puts
    there (the fraction :func:`highpass_gain` of its variance), counted only where it exceeds
    that by three standard errors of the mean square (so a still sensor reads 0 but for a
    0.1 % false alarm).  Nothing in the data says how long such a rate stays one way, so it
    is taken as one unknown offset over the whole stretch: correlated over the ``m`` samples
    of the stretch so far, its white-equivalent is ``2 m s^2`` per sample (the whole stretch
    then tells the bias to about ``s``, not to ``s / sqrt(m)``).  0 elsewhere."""
    g = np.ascontiguousarray(gyro, dtype=float)
    a = np.ascontiguousarray(accel, dtype=float)
    if state is None:
        state = rest_state(g.shape[0])
    elif state.shape != (g.shape[0], REST_STATE):
        raise ValueError(f"argument 'state' must have shape ({g.shape[0]}, {REST_STATE}); got "
                         f"{state.shape}")
    out = np.zeros(g.shape[:2], dtype=np.bool_)
    ex = np.zeros(g.shape[:2]) if excess is None else excess
    if ex.shape != g.shape[:2]:
        raise ValueError(f"argument 'excess' must have shape {g.shape[:2]}; got {ex.shape}")
    d = RestDetector() if detector is None else detector
    if not isinstance(d, RestDetector):
        raise TypeError(f"argument 'detector' must be a RestDetector; got {describe(d)}")
    lp = butterworth2(d.tau, dt)
    _rest_loop(kernel_input(g), kernel_input(a), *lp, d.gyro_threshold**2,
               d.accel_threshold**2, d.max_rate, max(1, round(d.min_duration / dt)), gravity,
               d.load_tolerance * gravity, d.steady_rate, gravity * math.sin(d.steady_tilt),
               highpass_gain(*lp) * gyro_noise**2, out, state, ex)
    return out


#: Length of a run's state in :func:`rest_detection`: the gyro and specific-force low-passes
#: (2 x 3 x 2), their held inputs (2 x 3), the length of the candidate stretch (NaN: not
#: started), the low-passed rate's range over it (3 minima, 3 maxima), the sum over it of
#: the squared gyro deviations from the low-pass, and the low-passed specific force's range
#: over it (3 minima, 3 maxima).
REST_STATE = 32


def rest_state(b: int) -> np.ndarray:
    """A fresh state for :func:`rest_detection` (``b`` runs): not started."""
    return np.full((b, REST_STATE), np.nan)


@njit
def _rest_loop(g, a, b0, b1, b2, a1, a2, thg2, tha2, max_rate, need, grav, load_tol,
               steady, steady_f, noise_hp, out, state, excess):
    """One pass per run: the two low-passes of :func:`lowpass` (same start), the deviations,
    the length of the current candidate stretch and the sum of the squared deviations over it;
    ``state`` (B, :data:`REST_STATE`) carries them between slices (NaN in slot 18: start on
    this slice)."""
    nb, n = g.shape[0], g.shape[1]
    zg = np.zeros((3, 2))
    za = np.zeros((3, 2))
    ug = np.zeros(3)
    ua = np.zeros(3)
    lo = np.zeros(3)
    hi = np.zeros(3)
    flo = np.zeros(3)
    fhi = np.zeros(3)
    for b in range(nb):
        if math.isnan(state[b, 18]):
            lp_start(g, b, zg, ug, b0, b2, a2)
            lp_start(a, b, za, ua, b0, b2, a2)
            run = 0
        else:
            lp_load(state, b, 0, zg, ug)
            lp_load(state, b, 9, za, ua)
            run = int(state[b, 18])
        sum_dg = state[b, 25] if run > 0 and math.isfinite(state[b, 25]) else 0.0
        for c in range(3):
            lo[c] = state[b, 19 + c]
            hi[c] = state[b, 22 + c]
            flo[c] = state[b, 26 + c]
            fhi[c] = state[b, 29 + c]
        for k in range(n):
            finite = True
            dg = 0.0
            da = 0.0
            big = 0.0
            fa2 = 0.0
            for c in range(3):
                vg = g[b, k, c]
                va = a[b, k, c]
                if math.isfinite(vg):
                    ug[c] = vg
                else:
                    finite = False
                if math.isfinite(va):
                    ua[c] = va
                else:
                    finite = False
                yg = b0 * ug[c] + zg[c, 0]
                zg[c, 0] = b1 * ug[c] - a1 * yg + zg[c, 1]
                zg[c, 1] = b2 * ug[c] - a2 * yg
                ya = b0 * ua[c] + za[c, 0]
                za[c, 0] = b1 * ua[c] - a1 * ya + za[c, 1]
                za[c, 1] = b2 * ua[c] - a2 * ya
                dg += (vg - yg) * (vg - yg)
                da += (va - ya) * (va - ya)
                fa2 += ya * ya
                if abs(yg) > big:
                    big = abs(yg)
                # the low-passed rate's range over the candidate stretch
                if run == 0 or not (yg >= lo[c]):
                    lo[c] = yg if run == 0 or not math.isfinite(lo[c]) else min(lo[c], yg)
                if run == 0 or not (yg <= hi[c]):
                    hi[c] = yg if run == 0 or not math.isfinite(hi[c]) else max(hi[c], yg)
                if hi[c] - lo[c] > steady:
                    steady_now = False
                    lo[c] = yg
                    hi[c] = yg
                else:
                    steady_now = True
                # and the low-passed specific force's
                if run == 0 or not (ya >= flo[c]):
                    flo[c] = ya if run == 0 or not math.isfinite(flo[c]) else min(flo[c], ya)
                if run == 0 or not (ya <= fhi[c]):
                    fhi[c] = ya if run == 0 or not math.isfinite(fhi[c]) else max(fhi[c], ya)
                if fhi[c] - flo[c] > steady_f:
                    steady_now = False
                    flo[c] = ya
                    fhi[c] = ya
                if c == 0:
                    steady_all = steady_now
                else:
                    steady_all = steady_all and steady_now
            if (finite and dg < thg2 and da < tha2 and big <= max_rate
                    and abs(math.sqrt(fa2) - grav) < load_tol and steady_all):
                run += 1
                sum_dg += dg
            else:
                run = 0
                sum_dg = 0.0
            out[b, k] = run >= need
            excess[b, k] = 0.0
            if run >= need and noise_hp > 0.0:
                # 3 run squared deviations, each of mean noise_hp for white noise alone;
                # the standard error of their mean: sqrt(2 / (3 run)) of it
                m = sum_dg / (3.0 * run)
                floor = noise_hp * (1.0 + 3.0 * math.sqrt(2.0 / (3.0 * run)))
                if m > floor:
                    excess[b, k] = 2.0 * run * (m - noise_hp)
        lp_save(state, b, 0, zg, ug)
        lp_save(state, b, 9, za, ua)
        state[b, 18] = run
        state[b, 25] = sum_dg
        for c in range(3):
            state[b, 19 + c] = lo[c]
            state[b, 22 + c] = hi[c]
            state[b, 26 + c] = flo[c]
            state[b, 29 + c] = fhi[c]


@dataclass(frozen=True)
class ZeroRate(MeasurementModel):
    """At rest the gyro reads its bias: ``w_meas = beta + noise + w_true``.  Rest is detected
    as VQF does (:func:`rest_detection`), from the raw gyro and accelerometer: thresholds in
    rad/s and m/s^2, ``min_duration`` s, plus a load factor within ``load_tolerance`` of 1 g
    and a steady low-passed rate (within ``steady_rate`` over the stretch: not the turning
    point of a motion) and specific force (within ``g sin(steady_tilt)``: not turning).

    The variance of the observation is the gyro's white noise per sample plus that of the true
    rate the detector admitted, measured on the stretch (``excess`` of :func:`rest_detection`:
    the gyro's scatter about its low-pass beyond its white noise, taken as one unknown offset
    over the stretch): still, it is the noise alone and the bias is learnt at the full rate; "at
    rest" in turbulence (an aircraft in level flight, a hand holding a sensor) the true rates
    make it larger and the update does not read them as bias with the confidence of a still
    sensor
    (``tests/test_consistency.py``).  Where the log has air data (``airspeed``, ``alpha``,
    ``beta``), rest also needs them steady over ``air_tau`` s (:meth:`air_steady`; 0: not
    tested).

    ``onset_window`` (s, 0.1) and ``onset_false_alarm`` (1e-6): a motion that starts while the
    detector still reports rest (its low-passes lag: 0.14-0.27 s into a roll-in) raises the
    rate slowly, each innovation inside the gate; the exponential mean of the innovations
    over ``onset_window``, normalised by its own covariance, beyond its chi-square(3)
    quantile for ``onset_false_alarm`` withholds the update (:func:`onset`; the calm
    30-deg turn without aiding: tilt NEES 3.48 -> 1.83 on seed 1).  ``onset_window = 0``:
    off."""

    gyro_threshold: float = 2.0 * DEG
    accel_threshold: float = 0.5
    min_duration: float = 1.5
    tau: float = 0.5
    load_tolerance: float = 0.02
    steady_rate: float = 0.5 * DEG
    steady_tilt: float = 0.5 * DEG
    air_tau: float = 2.0
    onset_window: float = 0.1
    onset_false_alarm: float = 1e-6

    label = "zero rate at rest"
    claims = ("rest detection",)

    def __post_init__(self) -> None:
        positive("air_tau", self.air_tau, allow_zero=True, unit="s")
        positive("onset_window", self.onset_window, allow_zero=True, unit="s")
        probability("onset_false_alarm", self.onset_false_alarm)

    def initial_state(self, x0: np.ndarray) -> None:
        # the onset test starts on the first innovation of a rest stretch
        x0[:, X_REST_ONSET : X_REST_ONSET + 12] = np.nan

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        noise2 = float(inputs.cfg[C_REST_R])  # the gyro's white noise per sample, squared
        inputs.cfg[C_REST_OW] = self.onset_window
        inputs.cfg[C_REST_OTH] = persistence_threshold(self.onset_false_alarm, 3)
        excess = np.zeros((inputs.b, inputs.n_samples))
        detector = RestDetector(gyro_threshold=self.gyro_threshold,
                                accel_threshold=self.accel_threshold,
                                min_duration=self.min_duration, tau=self.tau,
                                load_tolerance=self.load_tolerance,
                                steady_rate=self.steady_rate, steady_tilt=self.steady_tilt)
        rest = rest_detection(inputs.gyro, inputs.f, inputs.dt, detector,
                              gravity=inputs.gravity,
                              state=inputs.carry.setdefault("rest", rest_state(inputs.b)),
                              excess=excess, gyro_noise=math.sqrt(noise2))
        # the observation's variance per sample at rest (0: not at rest)
        var = noise2 + excess
        if self.air_tau > 0.0 and all(getattr(log, k, None) is not None
                                      for k in ("airspeed", "alpha", "beta")):
            rest &= self.air_steady(log, inputs)
        inputs.put(COL_REST, np.where(rest, var, 0.0))
        inputs.labels.append(self.label)

    def air_steady(self, log: Any, inputs: KernelInputs) -> np.ndarray:
        """(B, N) True where the log's air-relative velocity is steady: its scatter about its
        low-pass (``air_tau``) no more than its own white noise explains
        (:func:`.signals.highpass_power`).  A sensor at rest sees still air (or none,
        on the ground); an aircraft in turbulence, whose gyro and accelerometer can read
        steady for a second or two, sees gusts, and the rates they drive are no bias."""
        _, vb = filled_air_velocity(log, inputs)
        total, floor = highpass_power(vb, self.air_tau, inputs.dt,
                                      inputs.carry.setdefault("air_gusts", {}))
        return total <= floor


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit
def onset(x, P, cfg, nu, Rm, dt_upd, ws):
    """The zero-rate update's onset test (:func:`update_zero_rate`): whether the exponential
    mean of its innovations ``nu`` (covariance ``S = P_bb + Rm``: the observation reads the
    bias) over ``cfg[C_REST_OW]`` s has left its chi-square(3) bound ``cfg[C_REST_OTH]``."""
    S = ws[WS_REST_S][:, 0:3]
    Si = ws[WS_REST_SI][:, 0:3]
    for i in range(3):
        for j in range(3):
            S[i, j] = P[3 + i, 3 + j] + Rm[i, j]
    if not inv3(S, Si):
        return False
    nis_k = 0.0
    for i in range(3):
        for j in range(3):
            nis_k += nu[i] * Si[i, j] * nu[j]
    d = persistence3(x, X_REST_ONSET, nu, S, persistence_weight(dt_upd, cfg[C_REST_OW]),
                     nis_k, cfg[K.C_GATE], ws[WS_REST_C][:, 0:3], Si)
    return d > cfg[C_REST_OTH]


@K.njit_inline
def update_zero_rate(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """The zero-rate update at rest (``o[COL_REST]``, its variance per sample): the mean gyro
    since the last update reads the bias.  It runs first: where it is applied it sets
    ``ctx[CTX_REST]``, which the gravity update reads.

    Two things set it apart from an independent observation of the bias:

    * Its noise is the mean of the very gyro samples the propagation integrated over the
      ``dt_upd`` s since the last update.  White noise ``n_j`` (variance ``cfg[C_REST_R]``
      per sample of ``dt = cfg[C_DT]`` s) turned the attitude error by ``-dt n_j`` and
      enters the reading as ``n_j / m`` (``m`` samples), so the attitude error and the
      observation's noise have the covariance ``M = -cfg[C_REST_R] dt I`` (body axes; the
      filter's own angle random walk, ``cfg[C_REST_R] dt`` per second, whatever ``m``: over
      a gap in time too, where ``dt_upd / m`` would exceed what its process noise holds and
      leave ``P`` indefinite), which the update
      carries (:func:`~.filter_core.update3` with ``cross``; with instantaneous samples the
      trapezoid puts half of the last sample's noise into the next interval, which ``M``
      counts now: the error it leaves, ``dt n / 2``, does not accumulate).  Without it the
      update counts that noise twice, through the bias and again through every later tilt
      observation, which saw it as tilt (calm level flight with GNSS velocity: bias NEES 4.15
      against 3 over seeds 1-10, above the band on seed 2; with it 2.90, and the tilt error
      after 10 s 0.065 -> 0.013 deg).  The true rate the detector admitted (``rest`` beyond
      the white noise) is not in the attitude error: the propagation integrated it.
    * At rest the true rate is zero, and the body-frame error turns at the mean of the true
      and the estimated rates (``d(e)/dt = -[(w + w_hat)/2 x] e - (w_hat - w)``), half the
      estimated rotation ``a = w_hat dt_upd`` that the covariance step, which cannot know
      rest, applied: ``P`` is turned back by ``a / 2``
      (:func:`~.filter_core.reset_covariance` with ``-a``).

    With the noise's covariance carried the update holds the attitude (it removes the rotation
    the noise caused), so a rest the detector still reports for a moment after a motion
    starts (its low-passes lag: 0.14-0.27 s into a roll-in at up to 1.9 deg/s) would hold it
    against a real rotation: the update is gated by its NIS as every other observation is
    (``cfg[C_GATE]``; the calm 30-deg turn without aiding, seeds 11-15: tilt NEES 3.73-5.00
    ungated, 3.17-3.81 gated).
    The gate sees one update; a motion that starts while the detector still reports rest
    raises the rate slowly, each innovation inside the gate.  So the innovations also feed a
    persistence test over ``cfg[C_REST_OW]`` s (:func:`~.filter_core.persistence3`, as
    ``Gravity``'s: at rest a consistent filter's innovations are white with the covariance
    ``S = P_bb + R`` it computes, and their exponential mean is chi-square(3) normalised by
    its own covariance); beyond the quantile of its false-alarm probability
    (``cfg[C_REST_OTH]``) the update is withheld (as a gated one: no ``F_REST``) until the
    mean falls back or the detector ends the stretch, where the test starts again.
    Returns flag bits."""
    flags = 0
    rest = o[COL_REST]
    due = ctx[CTX_DUE] > 0.5
    dt_upd = ctx[CTX_DT_UPD]
    H, _, nu, Rm = observation_scratch(ws)
    if not (rest > 0.0):
        x[X_REST_ONSET] = math.nan  # the onset test starts again with the next stretch
    if due and rest > 0.0 and x[X_AN] > 0.5:
        cnt = x[X_AN]
        M = ws[WS_CROSS, :n, 0:3]
        # the rotation, in the column after M's (where the update always kept it: in a row
        # of its own, one compiled reset_covariance served both its callers and the loop
        # ran about 1 % slower)
        a = ws[WS_CROSS, 0:3, 3]
        c = -cfg[C_REST_R] * cfg[K.C_DT]
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
                M[j, i] = 0.0
            H[i, 3 + i] = 1.0
            M[i, i] = c
            nu[i] = x[X_AG + i] / cnt - x[X_B + i]
            a[i] = -nu[i] * dt_upd
            for j in range(3):
                Rm[i, j] = rest / cnt if i == j else 0.0
        withheld = (cfg[C_REST_OW] > 0.0 and dt_upd > 0.0
                    and onset(x, P, cfg, nu, Rm, dt_upd, ws))
        if not withheld and update3(x, P, n, H, nu, Rm, cfg[K.C_GATE], ws, innov, nis, I_REST,
                                    NIS_REST, True, 3, 6, cfg[C_TILT_ONLY] > 0.5, True):
            # at rest indeed (not gated): the half turn the covariance step applied too much
            # (first order in the small a: before or after the update alike)
            reset_covariance(P, n, a)
            flags |= F_REST
            ctx[CTX_REST] = 1.0
    return flags
