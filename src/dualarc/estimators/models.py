"""Measurement models of the composable filter (:mod:`dualarc.estimators.filter`).

Each model is a small frozen dataclass that carries its own physics, noise and validity: it
*prepares* dense per-sample arrays before the compiled loop (:mod:`.filter_kernel`), which
then evaluates the state-dependent parts (``h(x)``, the Jacobian, the gate) sample by sample.
Combine any of them in one run, each at its own rate (a NaN row means "no observation here").

=============================  ==============================================================
model                          what it observes
=============================  ==============================================================
:class:`Gravity`               gravity from the accelerometer, low-passed over ``tau`` in the
                               quasi-inertial (gyro-integrated) frame, weighted by how far the
                               low-passed specific force is from ``g`` (sustained acceleration)
:class:`AirData`               the same after subtracting the air-data acceleration
                               ``dV/dt + (w - beta_hat) x V`` (filtered ``V``-dot, bias-corrected
                               rates), with noise growing with the measured turbulence
:class:`ZeroRate`              at rest (VQF's rest detector): the gyro reads its bias
:class:`CoordinatedTurn`       in a steady level turn the body rate vector is vertical: the
                               gravity direction is ``+-(w - beta_hat)/|w|``
:class:`GnssVelocity`          NED velocity (INS error states, accelerometer bias states)
:class:`VectorObservation`     any body-frame vector ``y = A(q) ref`` given per sample
:class:`BiasObservation`       the gyro bias, from the gyro minus an independent rate
:class:`Magnetometer`          heading only, from the horizontal direction of the magnetic
                               field, with VQF's magnetic disturbance rejection
:class:`ReferenceAcceleration` gravity from ``a - f`` with a given (e.g. true) acceleration
:class:`ThesisPipeline`        the thesis's array attitude turned into a gravity direction
=============================  ==============================================================

Models that are fed the simulation truth say so: their ``label`` starts with ``TRUTH-FED``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._jit import njit
from ..provenance import TRUTH_FED
from ..units import DEG, G0
from ..validation import as_array, positive
from . import filter_kernel as K

__all__ = [
    "AirData",
    "AirDataVelocity",
    "BiasObservation",
    "CoordinatedTurn",
    "GnssVelocity",
    "Gravity",
    "MagneticRejection",
    "Magnetometer",
    "MeasurementModel",
    "ReferenceAcceleration",
    "ThesisPipeline",
    "VectorObservation",
    "ZeroRate",
    "butterworth2",
    "check_claims",
    "lowpass",
    "lowpass_state",
    "rest_detection",
    "rest_state",
]



# ---------------------------------------------------------------------------------------
# filters shared by the models
# ---------------------------------------------------------------------------------------
def butterworth2(tau: float, dt: float) -> tuple[float, float, float, float, float]:
    """Second-order Butterworth low-pass ``(b0, b1, b2, a1, a2)`` by the bilinear transform,
    with the cut-off ``fc = sqrt(2) / (2 pi tau)`` that gives a step response with time
    constant ``tau`` (the convention of VQF's ``tauAcc``)."""
    positive("tau", tau, unit="s")
    positive("dt", dt, unit="s")
    fc = math.sqrt(2.0) / (2.0 * math.pi * tau)
    c = math.tan(math.pi * min(fc * dt, 0.499))
    d = c * c + math.sqrt(2.0) * c + 1.0
    b0 = c * c / d
    return b0, 2.0 * b0, b0, 2.0 * (c * c - 1.0) / d, (1.0 - math.sqrt(2.0) * c + c * c) / d


def lowpass(x: np.ndarray, tau: float, dt: float, state: np.ndarray | None = None
            ) -> np.ndarray:
    """Causal second-order Butterworth low-pass of ``x`` (B, N[, C]) along axis 1 (time),
    started at the steady state of the first finite sample (the initial state the compiled
    filter uses); a NaN sample repeats the previous input (0 before the first finite one).

    ``state``: (B, C, 3) float array (held input, two filter states per run and channel),
    updated in place, so that a long series filtered slice by slice with the same ``state``
    gives the numbers of one call on the whole series; all NaN (:func:`lowpass_state`) starts
    the filter as above, on the first finite sample of the slice."""
    b0, b1, b2, a1, a2 = butterworth2(tau, dt)
    x = np.asarray(x, dtype=float)
    x3 = x.reshape(x.shape[0], x.shape[1], -1)
    if state is None:
        state = lowpass_state(x3.shape[0], x3.shape[2])
    elif state.shape != (x3.shape[0], x3.shape[2], 3):
        raise ValueError(f"argument 'state' must have shape ({x3.shape[0]}, {x3.shape[2]}, 3); "
                         f"got {state.shape}")
    out = np.empty_like(x3)
    _lowpass_series(np.ascontiguousarray(x3), b0, b1, b2, a1, a2, out, state)
    return out.reshape(x.shape)


def lowpass_state(b: int, channels: int = 1) -> np.ndarray:
    """A fresh state for :func:`lowpass` (B runs, ``channels`` channels): not started."""
    return np.full((b, channels, 3), np.nan)


@njit
def _lowpass_series(x, b0, b1, b2, a1, a2, out, state):
    """The loop of :func:`lowpass` (transposed direct form II, per run and channel); ``state``
    (B, C, 3): held input ``u``, ``z1``, ``z2`` (NaN ``u``: start on the first finite sample)."""
    nb, n, nc = x.shape
    for b in range(nb):
        for c in range(nc):
            u = state[b, c, 0]
            if math.isnan(u):
                u = 0.0
                for k in range(n):
                    if math.isfinite(x[b, k, c]):
                        u = x[b, k, c]
                        break
                z1 = u * (1.0 - b0)
                z2 = u * (b2 - a2)
            else:
                z1 = state[b, c, 1]
                z2 = state[b, c, 2]
            for k in range(n):
                v = x[b, k, c]
                if math.isfinite(v):
                    u = v
                y = b0 * u + z1
                z1 = b1 * u - a1 * y + z2
                z2 = b2 * u - a2 * y
                out[b, k, c] = y
            state[b, c, 0] = u
            state[b, c, 1] = z1
            state[b, c, 2] = z2


def norm3(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis (3); faster than ``np.linalg.norm`` on (B, N, 3)."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])


def _ffill(x: np.ndarray, last: np.ndarray | None = None,
           fill: np.ndarray | None = None) -> np.ndarray:
    """Forward-fill NaN along axis 1 (leading NaN from the mean of the finite values; 0 if
    none).  For a slice of a longer series: ``last`` (B, C), updated in place, the last
    filled value before the slice (NaN: none yet), and ``fill`` (B, C) the value of leading
    NaN (the mean over the whole series)."""
    started = last is not None and bool(np.all(np.isfinite(last)))
    if np.all(np.isfinite(x)):
        if last is not None and x.shape[1]:
            last[:] = x[:, -1]
        return x
    out = np.array(x, dtype=float)
    bad = ~np.isfinite(out)
    n = out.shape[1]
    idx = np.where(~bad, np.arange(n).reshape((1, n) + (1,) * (out.ndim - 2)), 0)
    idx = np.maximum.accumulate(idx, axis=1)
    out = np.take_along_axis(out, idx, axis=1)
    still = ~np.isfinite(out)
    if np.any(still):
        if started:
            firsts = last[:, None]
        elif fill is not None:
            firsts = fill[:, None]
        else:
            firsts = np.nan_to_num(np.nanmean(np.where(np.isfinite(x), x, np.nan), axis=1,
                                              keepdims=True))
        out = np.where(still, firsts, out)
    if last is not None and n:
        last[:] = out[:, -1]
    return out


def _held_for(cond: np.ndarray, samples: int, carry: np.ndarray | None = None) -> np.ndarray:
    """True where ``cond`` (B, N) has held for at least ``samples`` consecutive samples.
    ``carry`` (B,) int64, updated in place: how long ``cond`` had held before this slice (0 at
    the start of a log)."""
    n = cond.shape[1]
    k = np.arange(n)
    last_false = np.maximum.accumulate(np.where(~cond, k, -1), axis=1)
    before = 0 if carry is None else carry[:, None]
    length = np.where(last_false >= 0, k - last_false, k + 1 + before)
    if carry is not None and n:
        carry[:] = length[:, -1]
    return length >= samples


def rest_detection(gyro, accel, dt: float, *, gyro_threshold: float = 2.0 * DEG,
                   accel_threshold: float = 0.5, min_duration: float = 1.5,
                   tau: float = 0.5, max_rate: float = 2.0 * DEG,
                   gravity: float = G0, load_tolerance: float = 0.02,
                   state: np.ndarray | None = None) -> np.ndarray:
    """Rest mask (B, N) as VQF detects rest (Laidig & Seel 2023): the gyro and accelerometer
    each stay within ``gyro_threshold`` (rad/s) and ``accel_threshold`` (m/s^2) of their own
    low-pass (``tau`` s) and the low-passed rate within ``max_rate``, for ``min_duration`` s;
    and (added here) the low-passed specific force within ``load_tolerance`` of ``gravity``:
    a slow steady turn (a vehicle turning at under 2 deg/s) is steady too, but its
    centripetal acceleration shows in the load factor, and taking it for rest would put the
    turn rate into the gyro bias.

    ``state``: (B, :data:`REST_STATE`) float array from :func:`rest_state`, updated in place:
    the detector's low-passes and its counter, so that a log detected slice by slice with
    the same ``state`` gives the mask of one call on the whole log."""
    g = np.ascontiguousarray(gyro, dtype=float)
    a = np.ascontiguousarray(accel, dtype=float)
    if state is None:
        state = rest_state(g.shape[0])
    elif state.shape != (g.shape[0], REST_STATE):
        raise ValueError(f"argument 'state' must have shape ({g.shape[0]}, {REST_STATE}); got "
                         f"{state.shape}")
    out = np.zeros(g.shape[:2], dtype=np.bool_)
    _rest_loop(g, a, *butterworth2(tau, dt), gyro_threshold**2, accel_threshold**2, max_rate,
               max(1, round(min_duration / dt)), gravity, load_tolerance * gravity, out, state)
    return out


#: Length of a run's state in :func:`rest_detection`: the gyro and specific-force low-passes
#: (2 x 3 x 2), their held inputs (2 x 3) and the length of the candidate stretch (NaN: not
#: started).
REST_STATE = 19


def rest_state(b: int) -> np.ndarray:
    """A fresh state for :func:`rest_detection` (``b`` runs): not started."""
    return np.full((b, REST_STATE), np.nan)


@njit
def _lp_start(x, b, z, u, b0, b2, a2):
    """Start a low-pass ``z`` of run ``b`` of ``x`` at rest on its first finite sample ``u``."""
    for c in range(3):
        u[c] = 0.0
        for k in range(x.shape[1]):
            if math.isfinite(x[b, k, c]):
                u[c] = x[b, k, c]
                break
        z[c, 0] = u[c] * (1.0 - b0)
        z[c, 1] = u[c] * (b2 - a2)


@njit
def _lp_load(state, b, at, z, u):
    """Low-pass ``z`` (3, 2) and held input ``u`` (3) from ``state[b, at : at + 9]``."""
    for c in range(3):
        z[c, 0] = state[b, at + 2 * c]
        z[c, 1] = state[b, at + 2 * c + 1]
        u[c] = state[b, at + 6 + c]


@njit
def _lp_save(state, b, at, z, u):
    for c in range(3):
        state[b, at + 2 * c] = z[c, 0]
        state[b, at + 2 * c + 1] = z[c, 1]
        state[b, at + 6 + c] = u[c]


@njit
def _rest_loop(g, a, b0, b1, b2, a1, a2, thg2, tha2, max_rate, need, grav, load_tol, out,
               state):
    """One pass per run: the two low-passes of :func:`lowpass` (same start), the deviations,
    and the length of the current candidate stretch; ``state`` (B, 19) carries them between
    slices (NaN in its last slot: start on this slice)."""
    nb, n = g.shape[0], g.shape[1]
    zg = np.zeros((3, 2))
    za = np.zeros((3, 2))
    ug = np.zeros(3)
    ua = np.zeros(3)
    for b in range(nb):
        if math.isnan(state[b, 18]):
            _lp_start(g, b, zg, ug, b0, b2, a2)
            _lp_start(a, b, za, ua, b0, b2, a2)
            run = 0
        else:
            _lp_load(state, b, 0, zg, ug)
            _lp_load(state, b, 9, za, ua)
            run = int(state[b, 18])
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
            if (finite and dg < thg2 and da < tha2 and big <= max_rate
                    and abs(math.sqrt(fa2) - grav) < load_tol):
                run += 1
            else:
                run = 0
            out[b, k] = run >= need
        _lp_save(state, b, 0, zg, ug)
        _lp_save(state, b, 9, za, ua)
        state[b, 18] = min(run, need)


# ---------------------------------------------------------------------------------------
# what the models fill in
# ---------------------------------------------------------------------------------------
@dataclass
class KernelInputs:
    """Dense per-sample arrays handed to :func:`.filter_kernel.run` (batch first)."""

    b: int
    n_samples: int
    dt: float
    gravity: float
    gyro: np.ndarray
    f: np.ndarray
    cfg: np.ndarray
    n_states: int = 6
    air_v: np.ndarray | None = None
    use_grav: np.ndarray | None = None
    rest: np.ndarray | None = None
    turn: np.ndarray | None = None
    y_vec: np.ndarray | None = None
    r_vec: np.ndarray | None = None
    ref_vec: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, G0]))
    y_vel: np.ndarray | None = None
    r_vel: np.ndarray | None = None
    wind_s2: np.ndarray | None = None
    y_bias: np.ndarray | None = None
    r_bias: np.ndarray | None = None
    y_mag: np.ndarray | None = None
    labels: list[str] = field(default_factory=list)
    truth_fed: bool = False
    f_std: float = 0.038
    faults: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)
    #: What the user must see (the health record's ``warnings``, printed by the CLI): a
    #: likely frame or sign error, ...
    warnings: list[str] = field(default_factory=list)
    #: A slice of a longer log (:func:`.filter.estimate_to_disk`): the first sample of these
    #: inputs in the log's runs, which runs, and the log's (B, N); ``None``: the whole log.
    start: int = 0
    runs: slice = field(default_factory=lambda: slice(None))
    log_shape: tuple[int, int] | None = None
    #: The preparing model's state carried from the previous slice (its low-passes, detector
    #: counters, hold-offs, statistics of the whole log): empty on the first slice.
    carry: dict[str, Any] = field(default_factory=dict)

    @property
    def b_log(self) -> int:
        """Runs of the whole log."""
        return self.b if self.log_shape is None else self.log_shape[0]

    @property
    def n_log(self) -> int:
        """Samples per run of the whole log."""
        return self.n_samples if self.log_shape is None else self.log_shape[1]

    def part(self, x: np.ndarray) -> np.ndarray:
        """These inputs' slice of a per-sample array of the whole log (B, N, ...) (a view)."""
        if self.log_shape is None:
            return x
        return x[self.runs, self.start : self.start + self.n_samples]

    def zeros(self, *trailing: int) -> np.ndarray:
        return np.zeros((self.b, self.n_samples, *trailing))

    def nan(self, *trailing: int) -> np.ndarray:
        return np.full((self.b, self.n_samples, *trailing), np.nan)


class MeasurementModel:
    """Base of the measurement models: ``prepare(log, inputs)`` fills :class:`KernelInputs`;
    ``label`` says what the model observes (``TRUTH-FED`` first when the truth feeds it).

    ``inputs`` may be a slice of the log (``inputs.start``, ``inputs.runs``,
    ``inputs.part(x)``): a model then fills the slice only and keeps whatever its causal
    filters need for the next slice in ``inputs.carry``, so that a log prepared slice by
    slice gives the arrays of one call on the whole log."""

    label = "measurement"
    truth_fed = False
    #: What of the filter this model fills, one owner each (:func:`check_claims`): the
    #: kernel carries one channel per kind of observation, so two models that fill the same
    #: one would overwrite each other.
    claims: tuple[str, ...] = ()

    def prepare(self, log: Any, inputs: KernelInputs) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def available(self, log: Any) -> bool:
        """Whether ``log`` holds what this model needs."""
        return True


def check_claims(models: tuple[MeasurementModel, ...]) -> None:
    """Refuse models that are not :class:`MeasurementModel` instances, and two models that
    fill the same part of the filter (:attr:`MeasurementModel.claims`), which would silently
    overwrite each other: ``VectorObservation(A)`` and ``VectorObservation(B)`` (one direct
    vector per run: stack them into one observation or run two estimates), ``AirData`` and
    ``AirDataVelocity`` (one air-relative velocity, two meanings), ``GnssVelocity`` with
    accelerometer-bias states and ``AirDataVelocity`` (error states 9:12 are one or the
    other)."""
    owner: dict[str, MeasurementModel] = {}
    for model in models:
        if not isinstance(model, MeasurementModel):
            raise TypeError("measurement models must be MeasurementModel instances (see "
                            f"dualarc.estimators.models); got {model!r}")
        for what in model.claims:
            if what in owner:
                raise ValueError(
                    f"models {type(owner[what]).__name__} and {type(model).__name__} both "
                    f"fill the filter's {what}; one run fuses one of each (combine them into "
                    f"one model, or estimate twice); got {owner[what]!r} and {model!r}")
            owner[what] = model


# ---------------------------------------------------------------------------------------
# gravity from the accelerometer
# ---------------------------------------------------------------------------------------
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


def _air_velocity(log: Any, inputs: KernelInputs | None = None) -> np.ndarray:
    """Air-relative velocity in body axes (B, N, 3) of the log, or of ``inputs``' slice."""
    def get(name: str) -> np.ndarray:
        x = np.asarray(getattr(log, name))
        return np.asarray(x if inputs is None else inputs.part(x), dtype=float)

    vt, al, be = get("airspeed"), get("alpha"), get("beta")
    return vt[..., None] * np.stack(
        [np.cos(al) * np.cos(be), np.sin(be), np.sin(al) * np.cos(be)], axis=-1)


#: Samples per block of the passes over a whole log (a log's statistics in bounded memory).
BLOCK = 1 << 18


def _air_fill(log: Any, inputs: KernelInputs) -> np.ndarray | None:
    """The value :func:`_ffill` gives a leading NaN of the air-data velocity, for a slice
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
        v = _air_velocity(log, part)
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
            c["air_fill"] = _air_fill(log, inputs)
            c["air_last"] = np.full((inputs.b, 3), np.nan)
            for name, width in (("air_lp", 3), ("air_var", 1), ("air_w", 3)):
                c[name] = lowpass_state(inputs.b, width)
        vb = _ffill(_air_velocity(log, inputs), c["air_last"], c["air_fill"])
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


@dataclass(frozen=True)
class AirDataVelocity(MeasurementModel):
    """INS aided by the air-relative velocity, with wind states: the specific force drives an
    NED velocity, the air data (true airspeed, angle of attack, sideslip) measure that velocity
    minus the wind in body axes, ``V_b = A(q) (v - w)``; the wind (turbulence) is a first-order
    Gauss-Markov process with correlation time ``L / V`` (``scale_length``, MIL-F-8785C:
    2500 ft above 2000 ft) and variance from the measured turbulence: the rms of the
    high-passed air-relative velocity over ``turbulence_tau`` s, at least ``min_wind_std``.
    Tilt is observable because a tilt error makes the velocity drift while the wind stays
    bounded; this is the loosely coupled INS of :class:`GnssVelocity` with gusts as the
    measurement's coloured error.  ``std``: air-data velocity noise per component (default
    from the log's ``metadata['air_data_noise']``, else 0.5 m/s)."""

    scale_length: float = 762.0
    turbulence_tau: float = 2.0
    min_wind_std: float = 0.3
    std: float | None = None

    label = "INS with air-data velocity and wind states"
    claims = ("air-relative velocity", "error states 9:12")

    def available(self, log: Any) -> bool:
        return all(getattr(log, k, None) is not None for k in ("airspeed", "alpha", "beta"))

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        if not self.available(log):
            raise ValueError("AirDataVelocity needs log.airspeed, log.alpha and log.beta")
        dt = inputs.dt
        c = inputs.carry
        if "speed" not in c:  # statistics of the whole log, then the causal filters' states
            c["speed"] = float(np.nanmedian(np.asarray(log.airspeed, dtype=float)))
            c["air_fill"] = _air_fill(log, inputs)
            c["air_last"] = np.full((inputs.b, 3), np.nan)
            c["air_lp"] = lowpass_state(inputs.b, 3)
            c["air_var"] = lowpass_state(inputs.b, 1)
        speed = c["speed"]
        raw = _air_velocity(log, inputs)
        vb = _ffill(raw, c["air_last"], c["air_fill"])
        inputs.air_v = np.where(np.isfinite(raw), vb, np.nan)
        inputs.cfg[K.C_WIND] = 1.0
        inputs.cfg[K.C_WIND_TAU] = max(self.scale_length / max(speed, 1.0), 10 * dt)
        hp = vb - lowpass(vb, self.turbulence_tau, dt, state=c["air_lp"])
        var = lowpass(np.sum(hp**2, axis=-1, keepdims=True) / 3.0, self.turbulence_tau,
                      dt, state=c["air_var"])[..., 0]
        # the high-pass keeps the part of the gust spectrum above 1 / turbulence_tau; the
        # total variance of a process with correlation time L / V is larger by about that ratio
        ratio = max(inputs.cfg[K.C_WIND_TAU] / self.turbulence_tau, 1.0)
        inputs.wind_s2 = np.maximum(var * ratio, self.min_wind_std**2)
        s = self.std
        if s is None:
            air = dict(log.metadata or {}).get("air_data_noise") or {}
            sv = float(air.get("airspeed_std_m_s", 0.5)) if isinstance(air, dict) else 0.5
            sa = float(air.get("angle_std_rad", 0.2 * DEG)) if isinstance(air, dict) else 0.0
            s = math.hypot(sv, speed * sa)
        inputs.cfg[K.C_AIRV_R] = s * s
        inputs.n_states = max(inputs.n_states, 12)
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# rest and turns
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ZeroRate(MeasurementModel):
    """At rest the gyro reads its bias: ``w_meas = beta + noise`` (variance the gyro's white
    noise per sample).  Rest is detected as VQF does (:func:`rest_detection`), from the raw
    gyro and accelerometer: thresholds in rad/s and m/s^2, ``min_duration`` s, plus a load
    factor within ``load_tolerance`` of 1 g."""

    gyro_threshold: float = 2.0 * DEG
    accel_threshold: float = 0.5
    min_duration: float = 1.5
    tau: float = 0.5
    load_tolerance: float = 0.02

    label = "zero rate at rest"
    claims = ("rest detection",)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        inputs.rest = rest_detection(inputs.gyro, inputs.f, inputs.dt,
                                     gyro_threshold=self.gyro_threshold,
                                     accel_threshold=self.accel_threshold,
                                     min_duration=self.min_duration, tau=self.tau,
                                     gravity=inputs.gravity,
                                     load_tolerance=self.load_tolerance,
                                     state=inputs.carry.setdefault("rest", rest_state(inputs.b))
                                     ).astype(float)
        inputs.labels.append(self.label)


@dataclass(frozen=True)
class CoordinatedTurn(MeasurementModel):
    """Flight-regime pseudo-measurement: in a steady, level, coordinated turn the body rate
    vector is vertical, so ``+-(w_meas - beta_hat) / |w|`` is the gravity direction (bank from
    the pitch-to-yaw-rate ratio, ``tan(phi) = q / r``, and pitch with it); the accelerometer,
    which reads "level" in such a turn (its specific force stays on body z), is not used
    there.

    Detected from the low-passed (``tau``) gyro ``w`` and specific force ``f``: ``|w| >
    min_rate``; the rate vector steady (changed by less than ``steadiness`` of its size over
    ``tau``); a sustained acceleration (``|f| > g (1 + min_load)``); and the physics of a level
    turn, whose acceleration is horizontal: the specific force along the rate axis is ``g``
    (``| |f . w/|w|| - g | < level_tolerance g``).  The variance per sample is
    ``(g direction_std)^2`` times the white-equivalent factor ``2 tau / dt``.
    """

    min_rate: float = 1.5 * DEG
    min_load: float = 0.02
    level_tolerance: float = 0.03
    steadiness: float = 0.1
    tau: float = 1.0
    direction_std: float = 0.02
    discount_manoeuvres: bool = False
    manoeuvre_tau: float = 3.0
    onset_tau: float = 0.3
    holdoff: float = 10.0
    max_disturbance: float = 0.05

    label = "steady coordinated turn (rate vector vertical)"
    claims = ("turn detection",)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        dt = inputs.dt
        g = inputs.gravity
        lag = max(1, round(self.tau / dt))
        c = inputs.carry
        if "turn" not in c:
            c["turn"] = np.full((inputs.b, TURN_STATE), np.nan)
            c["ring"] = np.zeros((inputs.b, lag, 3))
            for name, width in (("wm", 3), ("fm", 3), ("fd", 3), ("dist", 1)):
                c[name] = lowpass_state(inputs.b, width)
            c["held"] = np.zeros(inputs.b, dtype=np.int64)
        turn = np.zeros(inputs.gyro.shape[:2])
        _turn_loop(np.ascontiguousarray(inputs.gyro, dtype=float),
                   np.ascontiguousarray(inputs.f, dtype=float), *butterworth2(self.tau, dt),
                   lag, g, self.min_rate, self.min_load, self.level_tolerance,
                   self.steadiness, self.direction_std, turn, c["turn"], c["ring"])
        cond = turn > 0.0
        inputs.turn = turn
        inputs.cfg[K.C_TURN_R] = (g * self.direction_std) ** 2 * 2.0 * self.tau / dt
        off = cond
        if self.discount_manoeuvres:
            # aircraft flight regimes: the accelerometer observes gravity only in straight,
            # unaccelerated, smooth flight; while manoeuvring (sustained rotation or load
            # factor off 1 g) or in turbulence, and for `holdoff` s after (the low-pass still
            # holds the manoeuvre's acceleration), the gyro carries the attitude
            # the onset of a manoeuvre on a short low-pass (a roll-in must stop the gravity
            # observation before its centripetal acceleration builds up), turbulence on the
            # longer one
            wm = lowpass(np.asarray(inputs.gyro, dtype=float), self.onset_tau, dt,
                         state=c["wm"])
            f_raw = np.asarray(inputs.f, dtype=float)
            fm = lowpass(f_raw, self.onset_tau, dt, state=c["fm"])
            fd = lowpass(f_raw, self.manoeuvre_tau, dt, state=c["fd"])
            # turbulence: the specific force fluctuating about its low-pass by more than
            # `max_disturbance` g rms (gusts tilt the low-passed specific force too)
            dist = np.sqrt(np.maximum(lowpass(np.sum((f_raw - fd) ** 2, axis=-1,
                                                     keepdims=True), self.manoeuvre_tau,
                                              dt, state=c["dist"])[..., 0], 0.0))
            with np.errstate(invalid="ignore"):
                man = ((norm3(wm) > self.min_rate)
                       | (np.abs(norm3(fm) - g) > self.min_load * g)
                       | (dist > self.max_disturbance * g))
            # straight and unaccelerated for the last `holdoff` s (the first `holdoff` s of a
            # log included: the detector's own low-passes need that long to settle)
            off = off | ~_held_for(~man, max(1, round(self.holdoff / dt)), c["held"])
        # an accelerometer compensated for the vehicle's acceleration (air data) still
        # observes gravity in a turn; an uncompensated one does not
        if inputs.use_grav is not None and inputs.cfg[K.C_AIR] < 0.5:
            inputs.use_grav = np.where(off, 0.0, inputs.use_grav)
        inputs.labels.append(self.label)


#: Length of a run's state in :func:`_turn_loop` (besides its ring buffer): the rate and
#: specific-force low-passes with their held inputs (2 x 9), the variance low-pass (3), the
#: length of the candidate stretch and the samples seen (NaN: not started).
TURN_STATE = 23


@njit
def _turn_loop(gyro, f, b0, b1, b2, a1, a2, lag, g, min_rate, min_load, level_tol,
               steadiness, direction_std, out, state, ring):
    """The detector of :class:`CoordinatedTurn` in one pass per run: low-passes (``tau``) of
    the rate and the specific force (started as :func:`lowpass`), the rate vector ``lag``
    samples ago (a ring buffer), the level-turn conditions held for ``lag`` samples, and the
    variance weight ``1 + var_hp / (|w|^2 direction_std^2)`` of the rate fluctuations about
    the low-passed rate.  ``out`` (B, N): the weight in a detected turn, 0 elsewhere.
    ``state`` (B, 23) and ``ring`` (B, lag, 3) carry the detector between slices of a log
    (NaN in the last slot of ``state``: start on this slice)."""
    nb, n = gyro.shape[0], gyro.shape[1]
    zw = np.zeros((3, 2))
    zf = np.zeros((3, 2))
    uw = np.zeros(3)
    uf = np.zeros(3)
    yw = np.zeros(3)
    yf = np.zeros(3)
    for b in range(nb):
        if math.isnan(state[b, 22]):
            _lp_start(gyro, b, zw, uw, b0, b2, a2)
            _lp_start(f, b, zf, uf, b0, b2, a2)
            v_u = 0.0
            v_z1 = 0.0
            v_z2 = 0.0
            run = 0
            k0 = 0
        else:
            _lp_load(state, b, 0, zw, uw)
            _lp_load(state, b, 9, zf, uf)
            v_u = state[b, 18]
            v_z1 = state[b, 19]
            v_z2 = state[b, 20]
            run = int(state[b, 21])
            k0 = int(state[b, 22])
        for kk in range(n):
            k = k0 + kk  # the sample's index in the run
            hp = 0.0
            finite = True
            for c in range(3):
                vw = gyro[b, kk, c]
                vf = f[b, kk, c]
                if math.isfinite(vw):
                    uw[c] = vw
                else:
                    finite = False
                if math.isfinite(vf):
                    uf[c] = vf
                yw[c] = b0 * uw[c] + zw[c, 0]
                zw[c, 0] = b1 * uw[c] - a1 * yw[c] + zw[c, 1]
                zw[c, 1] = b2 * uw[c] - a2 * yw[c]
                yf[c] = b0 * uf[c] + zf[c, 0]
                zf[c, 0] = b1 * uf[c] - a1 * yf[c] + zf[c, 1]
                zf[c, 1] = b2 * uf[c] - a2 * yf[c]
                hp += (uw[c] - yw[c]) * (uw[c] - yw[c])
            # variance of the rate about its low-pass, low-passed the same way
            if k == 0:
                v_u = hp
                v_z1 = hp * (1.0 - b0)
                v_z2 = hp * (b2 - a2)
            else:
                v_u = hp
            var = b0 * v_u + v_z1
            v_z1 = b1 * v_u - a1 * var + v_z2
            v_z2 = b2 * v_u - a2 * var
            slot = k % lag
            if k < lag:
                old0, old1, old2 = ring[b, 0, 0], ring[b, 0, 1], ring[b, 0, 2]
                if k == 0:
                    old0, old1, old2 = yw[0], yw[1], yw[2]
                    for j in range(lag):
                        ring[b, j, 0], ring[b, j, 1], ring[b, j, 2] = yw[0], yw[1], yw[2]
            else:
                old0, old1, old2 = ring[b, slot, 0], ring[b, slot, 1], ring[b, slot, 2]
            ring[b, slot, 0], ring[b, slot, 1], ring[b, slot, 2] = yw[0], yw[1], yw[2]
            wn = math.sqrt(yw[0] * yw[0] + yw[1] * yw[1] + yw[2] * yw[2])
            fn = math.sqrt(yf[0] * yf[0] + yf[1] * yf[1] + yf[2] * yf[2])
            ok = finite and wn > min_rate
            if ok:
                d0, d1, d2 = yw[0] - old0, yw[1] - old1, yw[2] - old2
                steady = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < steadiness * wn
                along = abs(yf[0] * yw[0] + yf[1] * yw[1] + yf[2] * yw[2]) / wn
                ok = (steady and fn > g * (1.0 + min_load)
                      and abs(along - g) < level_tol * g)
            run = run + 1 if ok else 0
            if run >= lag:
                out[b, kk] = 1.0 + var / (wn * wn * direction_std * direction_std)
            else:
                out[b, kk] = 0.0
        _lp_save(state, b, 0, zw, uw)
        _lp_save(state, b, 9, zf, uf)
        state[b, 18] = v_u
        state[b, 19] = v_z1
        state[b, 20] = v_z2
        state[b, 21] = min(run, lag)
        state[b, 22] = k0 + n


# ---------------------------------------------------------------------------------------
# GNSS and direct vectors
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GnssVelocity(MeasurementModel):
    """GNSS NED velocity through INS error states (loosely coupled): the specific force drives
    the velocity, the fixes correct it; attitude and heading become observable through the
    accelerations.  ``std`` (m/s per component; default the log's
    ``metadata['gnss_velocity_std']``, else 0.1); ``accel_bias``: carry accelerometer-bias
    states (n = 12)."""

    std: float | None = None
    accel_bias: bool = True

    label = "INS with GNSS velocity aiding"

    @property
    def claims(self) -> tuple[str, ...]:  # type: ignore[override]
        return ("GNSS velocity", "error states 9:12") if self.accel_bias else ("GNSS velocity",)

    def available(self, log: Any) -> bool:
        gv = getattr(log, "gnss_velocity", None)
        return gv is not None and _any_finite(gv)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        gv = getattr(log, "gnss_velocity", None)
        if gv is None:
            raise ValueError("GnssVelocity needs log.gnss_velocity; the log has none")
        s = self.std
        if s is None:
            s = float(dict(log.metadata or {}).get("gnss_velocity_std") or 0.1)
        positive("GnssVelocity.std", s, unit="m/s")
        inputs.y_vel = inputs.part(np.asarray(gv, dtype=float))
        inputs.r_vel = np.broadcast_to(np.eye(3) * s * s, (inputs.b, 3, 3)).copy()
        inputs.n_states = max(inputs.n_states, 12 if self.accel_bias else 9)
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# magnetometer: heading only
# ---------------------------------------------------------------------------------------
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
    ``max_rejection_time``, as VQF does."""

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

    def __post_init__(self) -> None:
        for name in ("norm_tolerance", "dip_tolerance", "new_field_time", "first_field_time",
                     "rejection_factor"):
            positive(f"MagneticRejection.{name}", getattr(self, name))
        for name in ("current_tau", "reference_tau", "new_field_min_rate",
                     "min_undisturbed_time", "max_rejection_time"):
            positive(f"MagneticRejection.{name}", getattr(self, name), allow_zero=True)


@dataclass(frozen=True)
class Magnetometer(MeasurementModel):
    """Heading from the magnetometer; tilt never (a magnetic disturbance cannot tilt the
    estimate, as in VQF's 9D mode).

    The field ``m`` (body axes, any unit: only its direction and its norm relative to a
    reference are used; hard- and soft-iron calibrated) is rotated into the navigation frame
    with the current attitude; the angle of its horizontal part against ``declination`` (rad,
    the heading of the horizontal field: 0 for magnetic north, the local declination for true
    north) is the heading innovation, observed as a rotation about the navigation vertical
    (:func:`.filter_kernel._update_heading`).  Through the covariance it also makes the gyro
    bias about the vertical observable.  ``values``: (B, N, 3) or (N, 3), NaN rows where
    absent; default ``log.magnetometer``.  ``heading_std`` (rad): the heading error of the
    magnetometer (residual calibration, local field distortion), correlated over ``tau`` s;
    as for :class:`Gravity` its variance per sample is the white equivalent
    ``heading_std^2 * 2 tau / dt``; the defaults (3 deg over 5 s) stand for the field
    distortion of a building or an airframe, a few degrees that change as the sensor moves.
    ``rejection``: :class:`MagneticRejection` (``None``:
    every sample is used)."""

    values: Any = None
    heading_std: float = 3.0 * DEG
    tau: float = 5.0
    declination: float = 0.0
    rejection: MagneticRejection | None = MagneticRejection()

    label = "magnetometer heading (disturbance rejection)"
    claims = ("magnetometer heading",)

    def __post_init__(self) -> None:
        positive("Magnetometer.heading_std", self.heading_std, unit="rad")
        positive("Magnetometer.tau", self.tau, unit="s")
        if not (isinstance(self.declination, (int, float)) and math.isfinite(self.declination)
                and abs(self.declination) <= math.pi):
            raise ValueError("Magnetometer.declination must be an angle in rad within +-pi; "
                             f"got {self.declination!r}")
        if self.rejection is not None and not isinstance(self.rejection, MagneticRejection):
            raise TypeError("Magnetometer.rejection must be a MagneticRejection or None; got "
                            f"{self.rejection!r}")

    def available(self, log: Any) -> bool:
        m = getattr(log, "magnetometer", None)
        return m is not None and _any_finite(m)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        m = self.values if self.values is not None else getattr(log, "magnetometer", None)
        if m is None:
            raise ValueError("Magnetometer needs log.magnetometer or values=(N, 3) field "
                             "readings; the log has none")
        y = _per_sample_vectors("Magnetometer.values", m, inputs, whole=True)
        if not inputs.carry.get("checked"):
            if not _any_field(y):
                raise ValueError("Magnetometer.values: no finite, non-zero field sample")
            inputs.carry["checked"] = True
        inputs.y_mag = inputs.part(y)
        cfg = inputs.cfg
        cfg[K.C_MAG_R] = self.heading_std**2 * 2.0 * self.tau / inputs.dt
        gate3 = cfg[K.C_GATE]
        if gate3 > 0.0:
            from scipy.stats import chi2

            cfg[K.C_MAG_GATE] = float(chi2.ppf(chi2.cdf(gate3, 3), 1))
        cfg[K.C_MAG_DECL] = float(self.declination)
        rej = self.rejection
        cfg[K.C_MAG_REJECT] = 0.0 if rej is None else 1.0
        if rej is not None:
            cfg[K.C_MAG_NORM_TH] = rej.norm_tolerance
            cfg[K.C_MAG_DIP_TH] = rej.dip_tolerance
            cfg[K.C_MAG_CUR_TAU] = rej.current_tau
            cfg[K.C_MAG_REF_TAU] = rej.reference_tau
            cfg[K.C_MAG_NEW_TIME] = rej.new_field_time
            cfg[K.C_MAG_NEW_FIRST] = rej.first_field_time
            cfg[K.C_MAG_NEW_MIN_GYR] = rej.new_field_min_rate
            cfg[K.C_MAG_MIN_UNDIST] = rej.min_undisturbed_time
            cfg[K.C_MAG_MAX_REJ_T] = rej.max_rejection_time
            cfg[K.C_MAG_REJ_FACTOR] = rej.rejection_factor
        inputs.labels.append(self.label if rej is not None else "magnetometer heading")


def _per_sample_vectors(name: str, values: Any, inputs: KernelInputs,
                        whole: bool = False) -> np.ndarray:
    """``values`` as (B, N, 3): given as (B, N, 3) or, for a single run, (N, 3), for the whole
    log; returns ``inputs``' slice of it (``whole``: all of it).  Values already of the
    slice's shape (a model handing its slice on to another) are taken as they are."""
    y = np.asarray(values, dtype=float)
    if y.ndim == 2:
        y = y[None]
    if inputs.log_shape is not None and y.shape == (inputs.b, inputs.n_samples, 3):
        return y
    if y.shape != (inputs.b_log, inputs.n_log, 3):
        raise ValueError(f"{name} must have shape ({inputs.b_log}, {inputs.n_log}, 3) or "
                         f"({inputs.n_log}, 3); got {np.shape(values)}")
    return y if whole else inputs.part(y)


def _any_finite(x: np.ndarray) -> bool:
    """Whether ``x`` (B, N, ...) holds a finite value (scanned in blocks)."""
    return any(bool(np.any(np.isfinite(x[:, s0 : s0 + BLOCK])))
               for s0 in range(0, x.shape[1], BLOCK))


def _any_field(y: np.ndarray) -> bool:
    """Whether ``y`` (B, N, 3) holds a finite, non-zero row (scanned in blocks)."""
    for s0 in range(0, y.shape[1], BLOCK):
        c = y[:, s0 : s0 + BLOCK]
        if np.any(np.all(np.isfinite(c), axis=-1) & (np.abs(c).sum(axis=-1) > 0.0)):
            return True
    return False


def _per_sample_std(std: np.ndarray, inputs: KernelInputs, *trailing: int) -> np.ndarray:
    """A noise std that broadcasts to the whole log (B, N, *trailing), as ``inputs``' slice
    (a view)."""
    if inputs.log_shape is not None and np.ndim(std) >= 2 \
            and np.shape(std)[:2] == (inputs.b, inputs.n_samples):
        return np.broadcast_to(std, (inputs.b, inputs.n_samples, *trailing))
    return inputs.part(np.broadcast_to(std, (inputs.b_log, inputs.n_log, *trailing)))


@dataclass(frozen=True)
class VectorObservation(MeasurementModel):
    """A body-frame vector observation ``y = A(q) reference + noise`` given per sample
    (``values`` (B, N, 3) or (N, 3), NaN rows where absent; ``std`` per component, scalar or
    (B, N)).  ``iterations`` > 1 relinearises the update (iterated EKF, thesis Eqs 2.66-2.68),
    worth it when the observation is tighter than the prior."""

    values: Any
    std: Any
    reference: tuple[float, float, float] | None = None
    iterations: int = 1
    name: str = "vector observation"
    is_truth: bool = False

    claims = ("direct vector observation",)

    @property
    def label(self) -> str:  # type: ignore[override]
        return (f"{TRUTH_FED} " if self.is_truth else "") + self.name

    @property
    def truth_fed(self) -> bool:  # type: ignore[override]
        return self.is_truth

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        y = _per_sample_vectors("VectorObservation.values", self.values, inputs)
        std = _per_sample_std(np.asarray(self.std, dtype=float), inputs)
        inputs.y_vec = y
        inputs.r_vec = np.array(std) ** 2
        if self.reference is not None:
            inputs.ref_vec = as_array("VectorObservation.reference", self.reference,
                                      trailing=(3,), ndim=1)
        else:
            inputs.ref_vec = np.array([0.0, 0.0, inputs.gravity])
        inputs.cfg[K.C_ITER] = max(1, int(self.iterations))
        inputs.labels.append(self.label)
        inputs.truth_fed |= self.is_truth


@dataclass(frozen=True)
class BiasObservation(MeasurementModel):
    """A direct observation of the gyro bias, ``y = beta + noise`` per sample (rad/s, body;
    ``values`` (B, N, 3) or (N, 3), NaN rows where absent; ``std`` per component, scalar, (3,)
    or (B, N, 3)): the gyro minus a rate measured independently, e.g. by an accelerometer
    array.  A sample whose innovation fails the NIS gate (gyro and the other rate disagree) is
    flagged, which is what fault detection builds on."""

    values: Any
    std: Any
    name: str = "gyro-bias observation"

    claims = ("gyro-bias observation",)

    @property
    def label(self) -> str:  # type: ignore[override]
        return self.name

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        y = _per_sample_vectors("BiasObservation.values", self.values, inputs)
        std = np.asarray(self.std, dtype=float)
        if std.ndim == 2:
            std = std[None]
        std = _per_sample_std(std, inputs, 3)
        if np.any(~(std > 0.0)):
            raise ValueError("BiasObservation.std must be positive (rad/s)")
        inputs.y_bias = y
        inputs.r_bias = np.array(std) ** 2
        inputs.labels.append(self.label)


@dataclass(frozen=True)
class ReferenceAcceleration(MeasurementModel):
    """Gravity from ``a - f`` with a known inertial acceleration ``a`` (body, m/s^2): the bound
    of what perfect acceleration knowledge allows.  ``acceleration=None`` takes the simulation
    truth ``log.truth['acceleration_body']`` (label ``TRUTH-FED``).  ``std``: the observation
    noise (default the least-squares specific-force noise of the log's accelerometers)."""

    acceleration: Any = None
    std: float | None = None
    iterations: int = 3

    claims = ("direct vector observation",)

    @property
    def truth_fed(self) -> bool:  # type: ignore[override]
        return self.acceleration is None

    @property
    def label(self) -> str:  # type: ignore[override]
        return ((f"{TRUTH_FED} " if self.truth_fed else "")
                + "gravity from a - f with " + ("the true inertial acceleration"
                                                if self.truth_fed else "a given acceleration"))

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        a = self.acceleration
        if a is None:
            truth = getattr(log, "truth", {}) or {}
            if "acceleration_body" not in truth:
                raise ValueError("ReferenceAcceleration() without an acceleration needs "
                                 "log.truth['acceleration_body'] (a simulated log)")
            a = truth["acceleration_body"]
        a = np.asarray(a, dtype=float)
        if a.ndim == 2:
            a = a[None]
        if a.shape[:2] == (inputs.b_log, inputs.n_log):
            a = inputs.part(a)
        std = inputs.f_std if self.std is None else self.std
        VectorObservation(a - inputs.f, std, iterations=self.iterations,
                          name=self.label.replace(f"{TRUTH_FED} ", ""),
                          is_truth=self.truth_fed).prepare(log, inputs)


@dataclass(frozen=True)
class ThesisPipeline(MeasurementModel):
    """The thesis's pipeline (Table 2.5 with one reference vector): the array algorithm's
    pitch and roll, fed the **true** attitude as the thesis did, turned into the gravity
    direction ``g [-sin th, sin ph cos th, cos ph cos th]``.  Always ``TRUTH-FED``: the array
    attitude is an identity map of its reference (``docs/estimators.md``)."""

    method: str = "signal-differencing"
    std: float = math.sqrt(0.000015) * G0

    truth_fed = True
    claims = ("direct vector observation",)

    @property
    def label(self) -> str:  # type: ignore[override]
        return f"{TRUTH_FED} thesis pipeline ({self.method}, reference = true attitude)"

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        from .mekf import _thesis_observation

        if "y" not in inputs.carry:  # the whole log's, once (not bounded in memory)
            inputs.carry["y"] = _thesis_observation(log, self.method, inputs.gravity)[0]
        y = inputs.carry["y"]
        VectorObservation(y, self.std, name=self.label.replace(f"{TRUTH_FED} ", ""),
                          is_truth=True).prepare(log, inputs)
