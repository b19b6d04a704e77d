"""One attitude filter, many measurements: the estimator a user runs.

An error-state (multiplicative) Kalman filter for attitude and gyro bias, with NED velocity and
accelerometer bias when GNSS velocity is fused, that combines any of the measurement models of
:mod:`dualarc.estimators.models` in one run::

    from dualarc.estimators.filter import estimate
    from dualarc.estimators.models import Gravity, ZeroRate, CoordinatedTurn

    est = estimate(log)                                    # every aiding source the log holds
    est = estimate(log, Gravity(), ZeroRate())             # a chosen set
    est = estimate_arrays(gyro, accel, rate_hz=285.7)      # one recording as (N, 3) arrays

Frames and units as in ``docs/conventions.md``: SI, radians, body x forward / y right / z down,
NED, scalar-first Hamilton quaternions rotating body vectors into NED.  The compiled loop is
:mod:`.filter_kernel`; :class:`AttitudeFilter` is the streaming form (one sample at a time, the
same compiled step, the same numbers).

What each default model does and why is documented in ``docs/estimators.md``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._jit import kernel_input
from .._jit import njit as _njit
from ..attitude import euler_to_quat, quat_rotate, quat_to_dcm, quat_to_euler, tilt_angle
from ..provenance import TRUTH_FED
from ..sensors.blocks import sliceable
from ..units import DEG, G0
from ..validation import as_array, choice, positive
from . import filter_core as L
from . import filter_kernel as K
from .attitude_estimate import AttitudeEstimate
from .chi2 import chi2
from .considered import add_tilt_variance, considered_record, tilt_variance
from .mapped import MappedFolder
from .metrics import by_sample_blocks
from .models import (
    AirData,
    CoordinatedTurn,
    GnssVelocity,
    Gravity,
    KernelInputs,
    Magnetometer,
    MeasurementModel,
    ZeroRate,
    check_claims,
)
from .models.air_velocity import COL_AIRV, COL_WIND_S2
from .models.gnss import COL_VEL_Y
from .models.magnetometer import C_MAG_DECL, COL_MAG
from .models.turn import F_TURN

__all__ = [
    "GYRO_SAMPLE_CONVENTIONS",
    "LONG_LOG_SAMPLES",
    "AttitudeFilter",
    "FilterConfig",
    "FilterPlan",
    "LoopOutputs",
    "default_models",
    "estimate",
    "estimate_arrays",
    "estimate_mapped",
    "estimate_to_disk",
    "health_record",
    "is_long",
    "kernel_columns",
    "load_every_kth",
    "loop_outputs",
    "models_for",
    "prepare",
    "run",
    "run_loop",
    "vehicle_of",
]

GYRO_SAMPLE_CONVENTIONS = ("instantaneous", "interval-mean")

#: Gyro white noise per sample (rad/s) assumed when a log does not say (a consumer MEMS gyro
#: at 100-1000 Hz, about 0.29 deg/s).
DEFAULT_GYRO_NOISE = 0.005
#: Accelerometer white noise per sample (m/s^2) assumed when a log does not say.
DEFAULT_ACCEL_NOISE = 0.04


@dataclass(frozen=True)
class FilterConfig:
    """Tuning of :func:`estimate` (SI units; ``None`` = from the log, then the default).

    * ``gyro_noise`` rad/s per sample (white; ``sigma_v = gyro_noise sqrt(dt)``), default
      ``metadata['gyro_noise_std']``, else :data:`DEFAULT_GYRO_NOISE`.
    * ``bias_walk`` sigma_u (rad/s^1.5; default from the log's sensor spec, else 1e-4: the
      thermal drift of a consumer MEMS gyro).
    * ``bias_sigma`` initial gyro-bias std per axis (rad/s, scalar or 3), also the cap of its
      variance (the bias is never less certain than at turn-on); ``bias_clip`` (rad/s) bound
      on the estimate.
    * ``attitude_sigma`` initial std of the attitude error about the navigation axes north,
      east and down (rad): the two tilt errors of the initial levelling and the heading
      error.  The covariance is set in the navigation frame and rotated into the body error
      state, so that the heading uncertainty lies about the vertical whatever the initial
      attitude (set about the body z axis, a sensor started tilted or upside down would leak
      heading uncertainty into tilt, and every tilt correction would turn the heading).
    * GNSS mode: ``velocity_sigma`` (m/s), ``accel_noise`` (m/s^2 per sample, default
      ``metadata['accel_noise_std']``), ``accel_bias_walk`` (m/s^2.5).
    * ``accel_bias_sigma`` the accelerometer bias std per axis (m/s^2; default the sensor
      spec's ``bias_std`` with ``g`` times its axes' ``misalignment_std`` (a misaligned axis
      reads gravity's share as a bias would), else ``metadata['accel_bias_std']``, else 0.1
      for a log that names no sensor: a calibrated consumer MEMS accelerometer's offset): the
      prior of the bias states where GNSS velocity carries them (floored at
      :data:`ACCEL_BIAS_PRIOR_FLOOR`), and, where no state estimates the bias, an error
      considered in the reported tilt covariance, ``accel_bias_sigma / g`` on each horizontal
      axis (:mod:`.considered`; 0: none).
    * ``gravity`` (m/s^2, default ``metadata['gravity_m_s2']``, else standard gravity).
    * ``gyro_sample``: ``"instantaneous"`` (a rate at ``t_k``: trapezoidal mean over each
      step) or ``"interval-mean"`` (the mean rate over ``(t_{k-1}, t_k]``, as integrating IMUs
      and PX4 deliver); default ``metadata['gyro_sample']``, else interval-mean.
    * ``gate`` chi-square probability of the NIS gate (``None`` off); ``max_rejection_time``
      (s) of consecutive rejections of one source before the attitude covariance is
      re-inflated to ``attitude_sigma`` (re-alignment; 0 never).
    * ``scale_factor`` gyro scale-factor and misalignment uncertainty (fraction; default from
      the sensor spec, else 0.02) treated as attitude noise over ``scale_factor_time`` (s).
    * ``update_rate_hz`` rate of the covariance steps and of the dense observations (gravity,
      zero rate, turn; default 200 Hz, ``None``: every sample); the nominal attitude is
      integrated at the sensor rate and event observations (GNSS fixes) update at their own
      samples.  A log at 200 Hz or slower updates at every sample.
    * ``decouple_heading`` (default True): gravity and turn observations never correct the
      heading (VQF's decoupling of inclination and heading): they carry no heading, but with
      the plain EKF gain (False) the linearisation leaks tilt corrections into it wherever
      the heading is far less certain than the tilt (every 6-axis run): a still sensor's
      heading then wanders (0.83 deg in 30 s with the error-state reset below, 1.8 without;
      ``tests/test_magnetometer.py``).
    * ``held_rate_time`` (s, default 2): where the gyro is held (missing, frozen, a spike:
      the last good rate stands in), the true rate differs from the held one by about the
      gyro's recent spread, its variance about its mean over this time; the attitude
      variance grows by that variance times the time held squared (a constant error of the
      held rate; :func:`.filter_kernel.hold_rate`).  0: by the angle random walk only.
    * ``error_reset`` (default True): after each sample's corrections the covariance follows
      the error-state reset, ``P <- G P G^T`` with ``G = I - [a/2 x]`` for the rotation ``a``
      the corrections turned the estimate by (:func:`.filter_core.reset_covariance`): the new
      error is measured from the corrected attitude, in its turned axes.  It matters where
      the heading is far less certain than the tilt: each tilt correction turns a share of
      the heading variance into tilt (calm level flight with GNSS velocity, seeds 1-10:
      heading NEES 1.77 without it, above the band on 2 seeds; 1.31 with it, on none).
      False: the plain MEKF (the thesis's, Table 2.5).

    "The sensor spec" is ``metadata['spec_parameters']``, which
    :func:`~dualarc.sensors.simulate.measure` records; a recorded log has none.
    """

    gyro_noise: float | None = None
    bias_walk: float | None = None
    bias_sigma: float | tuple[float, float, float] = 0.5 * DEG
    bias_clip: float = 5.0 * DEG
    attitude_sigma: tuple[float, float, float] = (2.0 * DEG, 2.0 * DEG, 10.0 * DEG)
    velocity_sigma: float = 1.0
    accel_noise: float | None = None
    accel_bias_sigma: float | None = None
    accel_bias_walk: float = 1e-4
    gravity: float | None = None
    gyro_sample: str | None = None
    gate: float | None = 0.9999
    max_rejection_time: float = 2.0
    scale_factor: float | None = None
    scale_factor_time: float = 1.0
    update_rate_hz: float | None = 200.0
    decouple_heading: bool = True
    held_rate_time: float = 2.0
    error_reset: bool = True

    def __post_init__(self) -> None:
        if self.gyro_noise is not None:
            positive("gyro_noise", self.gyro_noise, unit="rad/s")
        if self.bias_walk is not None:
            positive("bias_walk", self.bias_walk, allow_zero=True, unit="rad/s^1.5")
        for i, s in enumerate(np.broadcast_to(np.asarray(self.bias_sigma, dtype=float), (3,))):
            positive(f"bias_sigma[{i}]", float(s), unit="rad/s")
        positive("bias_clip", self.bias_clip, allow_zero=True, unit="rad/s")
        att = np.asarray(self.attitude_sigma, dtype=float)
        if att.shape != (3,):
            raise ValueError("argument 'attitude_sigma' must be 3 angles (rad) about north, "
                             f"east, down; got {self.attitude_sigma!r}")
        for i, s in enumerate(att):
            positive(f"attitude_sigma[{i}]", float(s), unit="rad")
        positive("velocity_sigma", self.velocity_sigma, unit="m/s")
        if self.accel_noise is not None:
            positive("accel_noise", self.accel_noise, unit="m/s^2")
        if self.accel_bias_sigma is not None:
            positive("accel_bias_sigma", self.accel_bias_sigma, allow_zero=True,
                     unit="m/s^2")
        positive("accel_bias_walk", self.accel_bias_walk, allow_zero=True, unit="m/s^2.5")
        if self.gravity is not None:
            _local_gravity("argument 'gravity'", self.gravity)
        if self.gyro_sample is not None:
            choice("gyro_sample", self.gyro_sample, GYRO_SAMPLE_CONVENTIONS)
        if self.gate is not None and not 0.0 < self.gate < 1.0:
            raise ValueError(f"argument 'gate' must be a probability in (0, 1) or None; got "
                             f"{self.gate!r}")
        positive("max_rejection_time", self.max_rejection_time, allow_zero=True, unit="s")
        if self.scale_factor is not None:
            positive("scale_factor", self.scale_factor, allow_zero=True)
        positive("scale_factor_time", self.scale_factor_time, unit="s")
        if self.update_rate_hz is not None:
            positive("update_rate_hz", self.update_rate_hz, unit="Hz")
        positive("held_rate_time", self.held_rate_time, allow_zero=True, unit="s")


def _local_gravity(what: str, value: Any) -> float:
    """``value`` as a local gravity magnitude (m/s^2), or an error naming ``what``."""
    try:
        g = float(value)
    except (TypeError, ValueError):
        g = math.nan
    if not (math.isfinite(g) and 9.0 <= g <= 10.5):
        raise ValueError(f"{what} must be the local gravity magnitude in m/s^2 (9.0 to 10.5 "
                         f"anywhere near the Earth); got {value!r}")
    return g


def _meta(log: Any) -> dict[str, Any]:
    return dict(getattr(log, "metadata", {}) or {})


def gravity_of(log: Any, config: FilterConfig) -> float:
    if config.gravity is not None:
        return float(config.gravity)
    meta = _meta(log)
    value = meta.get("gravity_m_s2") or dict(meta.get("trajectory") or {}).get("gravity_m_s2")
    if value is None:
        return G0
    return _local_gravity("log metadata 'gravity_m_s2'", value)


def _gyro_sample(log: Any, config: FilterConfig) -> str:
    if config.gyro_sample is not None:
        return config.gyro_sample
    value = _meta(log).get("gyro_sample", "interval-mean")
    return choice("metadata['gyro_sample']", str(value), GYRO_SAMPLE_CONVENTIONS)


VEHICLES = ("generic", "aircraft")
MODES = ("auto", "gravity", "gnss", "thesis")
ACCELERATIONS = ("none", "air-data", "reference")


def vehicle_of(log: Any) -> str:
    """``metadata['vehicle']`` (``"aircraft"`` for the simulated aircraft logs and a PX4
    fixed-wing log), else ``"aircraft"`` when the log carries air data (airspeed, angle of
    attack and sideslip), else ``"generic"`` (a handheld or unknown IMU)."""
    value = _meta(log).get("vehicle")
    if value is None:
        air = all(getattr(log, k, None) is not None for k in ("airspeed", "alpha", "beta"))
        return "aircraft" if air else "generic"
    return choice("metadata['vehicle']", str(value), VEHICLES)


#: A generic log whose coordinated-turn detector fires on more than this fraction of the
#: samples, and for longer than :data:`TURNS_SUGGEST_S` s, is likely an aircraft's.
TURNS_SUGGEST_FRACTION = 0.05
TURNS_SUGGEST_S = 10.0


def aircraft_suggestion(models: tuple[MeasurementModel, ...], flags: np.ndarray,
                         dt: float) -> list[str]:
    """A warning when a lone IMU run as a generic vehicle (gravity without acceleration
    compensation, turns not discounted) shows sustained coordinated turns: in an aircraft the
    accelerometer then reads load factor, not gravity, and ``--vehicle aircraft`` (or air
    data, or GNSS) is what keeps the attitude."""
    lone = any(type(m) is Gravity for m in models) and any(
        isinstance(m, CoordinatedTurn) and not m.discount_manoeuvres for m in models)
    if not lone:
        return []
    turning = (flags & F_TURN) > 0
    frac = turning.mean(axis=1) if turning.size else np.zeros(0)
    runs = np.flatnonzero((frac > TURNS_SUGGEST_FRACTION)
                          & (turning.sum(axis=1) * dt > TURNS_SUGGEST_S))
    if not runs.size:
        return []
    return [f"run(s) {_runs_text(runs)}: sustained coordinated turns on "
            f"{100 * frac[runs[0]]:.0f} % of the samples, as an aircraft flies them; the "
            "log is estimated as a generic IMU (accelerometer = gravity outside the detected "
            "turns): if it is an aircraft's, pass --vehicle aircraft (API: "
            "models_for(log, vehicle='aircraft')), or give it air data or GNSS velocity"]


def default_models(log: Any, vehicle: str | None = None, magnetometer: bool = True
                   ) -> tuple[MeasurementModel, ...]:
    """The models :func:`estimate` uses when none are given: every aiding source the log holds.

    * GNSS velocity in the log: :class:`GnssVelocity` + :class:`ZeroRate` (the INS uses every
      accelerometer sample through the velocity; a separate gravity observation would count
      the accelerometer twice).
    * Otherwise air data (airspeed, alpha, beta): :class:`AirData` + :class:`ZeroRate` +
      :class:`CoordinatedTurn`.
    * Otherwise (a lone IMU): :class:`Gravity` + :class:`ZeroRate` + :class:`CoordinatedTurn`.

    * A magnetometer in the log (``log.magnetometer``) adds :class:`Magnetometer` (heading,
      with magnetic disturbance rejection) to any of these, unless ``magnetometer=False``.

    ``vehicle`` (default :func:`vehicle_of`): ``"aircraft"`` adds the flight-regime logic of
    :class:`CoordinatedTurn` (``discount_manoeuvres``) to the lone-IMU case: the accelerometer
    observes gravity in straight unaccelerated flight only.
    """
    vehicle = vehicle_of(log) if vehicle is None else choice("vehicle", vehicle, VEHICLES)
    mag = (Magnetometer(),) if magnetometer and Magnetometer().available(log) else ()
    if GnssVelocity().available(log):
        return (GnssVelocity(), ZeroRate(), *mag)
    if AirData().available(log):
        return (AirData(), ZeroRate(), CoordinatedTurn(), *mag)
    return (Gravity(), ZeroRate(), CoordinatedTurn(discount_manoeuvres=vehicle == "aircraft"),
            *mag)


def models_for(log: Any, mode: str = "auto", acceleration: str = "none",
               vehicle: str | None = None, magnetometer: bool = True
               ) -> tuple[MeasurementModel, ...]:
    """Models from the command-line vocabulary (``dualarc estimate --mode --acceleration
    --no-magnetometer``): ``mode`` ``auto`` (:func:`default_models`), ``gravity`` (with
    ``acceleration`` ``none``, ``air-data`` or ``reference``: the simulation's true
    acceleration, ``TRUTH-FED``), ``gnss``, or ``thesis`` (the thesis pipeline fed the true
    attitude, ``TRUTH-FED``).  ``magnetometer``: add :class:`Magnetometer` when the log has
    one (not to the two TRUTH-FED modes, which reproduce fixed experiments)."""
    from .models import ReferenceAcceleration, ThesisPipeline

    mode = choice("mode", mode, MODES)
    acceleration = choice("acceleration", acceleration, ACCELERATIONS)
    vehicle = vehicle_of(log) if vehicle is None else choice("vehicle", vehicle, VEHICLES)
    turn = CoordinatedTurn(discount_manoeuvres=vehicle == "aircraft")
    if mode == "auto":
        if acceleration != "none":
            return models_for(log, "gravity", acceleration, vehicle, magnetometer)
        return default_models(log, vehicle, magnetometer)
    if mode == "thesis":
        return (ThesisPipeline(),)
    if acceleration == "reference" and mode == "gravity":
        return (ReferenceAcceleration(),)
    mag = (Magnetometer(),) if magnetometer and Magnetometer().available(log) else ()
    if mode == "gnss":
        return (GnssVelocity(), ZeroRate(), *mag)
    if acceleration == "air-data":
        return (AirData(), ZeroRate(), CoordinatedTurn(), *mag)
    return (Gravity(), ZeroRate(), turn, *mag)


def _specific_force(log: Any, convert: bool = True) -> tuple[np.ndarray, float, int]:
    """Specific force at the CG (B, N, 3), its per-component noise std, and the number of
    accelerometers behind it: the least-squares combination of every accelerometer when the log
    carries an array, else the centre triad (``convert=False``: the log's own array, whatever
    its float type, or its block-read field, converted slice by slice by the caller; for a
    log with an array a :class:`~.specific_force.SlicedSpecificForce`, combined slice by
    slice as the caller asks, its noise std taken in one pass of slices)."""
    meta = _meta(log)
    s = float(meta.get("accel_noise_std") or DEFAULT_ACCEL_NOISE)
    if getattr(log, "array", None) is not None and getattr(log, "geometry", None) is not None:
        from .specific_force import SlicedSpecificForce, specific_force_lsq

        if not convert:
            sliced = SlicedSpecificForce(log)
            return sliced, sliced.noise_std(), int(log.geometry.M)
        f, cov = specific_force_lsq(log)
        m = int(log.geometry.M)
        std = float(np.sqrt(np.nanmedian(np.trace(cov, axis1=-2, axis2=-1)) / 3.0))
        return f, std, m
    return (np.asarray(log.accel, dtype=float) if convert else sliceable(log.accel)), s, 3


#: The least accelerometer-bias prior std of the bias states (m/s^2): a sensor spec of no
#: bias still starts them uncertain.
ACCEL_BIAS_PRIOR_FLOOR = 1e-3


def accel_bias_prior(config: FilterConfig) -> float:
    """The prior std (m/s^2) of the accelerometer-bias states: ``accel_bias_sigma``,
    floored at :data:`ACCEL_BIAS_PRIOR_FLOOR`."""
    return max(float(config.accel_bias_sigma), ACCEL_BIAS_PRIOR_FLOOR)


def combined_accel_bias(config: FilterConfig, log: Any, f_std: float) -> float:
    """The bias std (m/s^2 per axis) of the specific force the filter reads: the sensor's
    ``accel_bias_sigma``, through the least-squares combination of an accelerometer array
    as its noise goes through it (``f_std``, the combined noise std, over the one sensor's
    ``metadata['accel_noise_std']``: independent biases of the array's accelerometers
    average down as their noise does; 1 for the centre triad)."""
    single = float(_meta(log).get("accel_noise_std") or DEFAULT_ACCEL_NOISE)
    return float(config.accel_bias_sigma) * float(f_std) / single


def _metadata_bias(value: Any) -> float:
    """``metadata['accel_bias_std']`` checked: a finite std >= 0 in m/s^2."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and 0.0 <= v <= 20.0):
        raise ValueError("metadata['accel_bias_std'] must be the accelerometer bias std in "
                         f"m/s^2, finite, 0 to 20; got {value!r}")
    return v


#: Defaults of the spec-derived fields for a log without a sensor spec.
_UNSPECIFIED = {"bias_walk": 1e-4, "accel_bias_sigma": 0.1, "scale_factor": 0.02}


def resolved(config: FilterConfig, log: Any) -> FilterConfig:
    """``config`` with its ``None`` fields filled from the log's sensor spec
    (``metadata['spec_parameters']``) or the defaults of a log without one: the gyro bias
    random walk (floor 1e-6 rad/s^1.5), the accelerometer bias std with its axes'
    misalignment times g (as the spec gives them: the bias states' prior is floored where it
    is used, :func:`accel_bias_prior`) and the gyro scale-factor plus misalignment std (floor
    1e-4)."""
    spec = _meta(log).get("spec_parameters")
    changes: dict[str, Any] = {}
    if isinstance(spec, dict):
        gy = dict(spec.get("gyro") or {})
        ac = dict(spec.get("accelerometer") or {})
        from_spec = {
            "bias_walk": max(float(gy.get("rate_random_walk") or 0.0), 1e-6),
            # a misaligned sensing axis reads g times its tilt from gravity: at rest the
            # same error as a bias (of each horizontal axis of a level sensor), and as
            # inseparable from a tilt
            "accel_bias_sigma": math.hypot(float(ac.get("bias_std") or 0.0),
                                           G0 * float(ac.get("misalignment_std") or 0.0)),
            "scale_factor": max(math.hypot(float(gy.get("scale_factor_std") or 0.0),
                                           float(gy.get("misalignment_std") or 0.0)), 1e-4),
        }
    else:
        from_spec = dict(_UNSPECIFIED)
        if _meta(log).get("accel_bias_std") is not None:  # a log that knows its sensor's
            from_spec["accel_bias_sigma"] = _metadata_bias(_meta(log)["accel_bias_std"])
    for name, value in from_spec.items():
        if getattr(config, name) is None:
            changes[name] = value
    return replace(config, **changes) if changes else config


def config_vector(log: Any, config: FilterConfig, dt: float, g: float) -> np.ndarray:
    meta = _meta(log)
    cfg = L.CONFIG.vector()  # every block's declared defaults
    s_g = config.gyro_noise
    if s_g is None:
        s_g = float(meta.get("gyro_noise_std") or DEFAULT_GYRO_NOISE)
    s_a = config.accel_noise
    if s_a is None:
        s_a = float(meta.get("accel_noise_std") or DEFAULT_ACCEL_NOISE)
    bias_sig = np.broadcast_to(np.asarray(config.bias_sigma, dtype=float), (3,))
    cfg[L.C_SV2] = s_g * s_g * dt
    cfg[L.C_SU2] = config.bias_walk**2
    cfg[L.C_SA2] = s_a * s_a * dt
    cfg[L.C_SBA2] = config.accel_bias_walk**2
    cfg[L.C_G] = g
    cfg[L.C_GYRO_MEAN] = 1.0 if _gyro_sample(log, config) == "interval-mean" else 0.0
    cfg[L.C_GATE] = float(chi2.ppf(config.gate, 3)) if config.gate is not None else 0.0
    cfg[L.C_REST_R] = s_g * s_g
    cfg[L.C_P0_BIAS] = float(np.max(bias_sig)) ** 2
    cfg[L.C_BIAS_CLIP] = config.bias_clip
    cfg[L.C_MAX_REJ] = float(round(config.max_rejection_time / dt))
    cfg[L.C_P0_ATT] = float(np.max(config.attitude_sigma)) ** 2
    cfg[L.C_P0_VEL] = config.velocity_sigma**2
    cfg[L.C_P0_BA] = accel_bias_prior(config) ** 2
    cfg[L.C_SF2] = config.scale_factor**2
    cfg[L.C_SF_T] = config.scale_factor_time
    cfg[L.C_DT] = dt
    cfg[L.C_UPD_DT] = 1.0 / config.update_rate_hz if config.update_rate_hz else 0.0
    cfg[L.C_TILT_ONLY] = 1.0 if config.decouple_heading else 0.0
    cfg[L.C_RESET] = 1.0 if config.error_reset else 0.0
    cfg[L.C_HOLD_A] = (1.0 - math.exp(-dt / config.held_rate_time)
                       if config.held_rate_time > 0.0 else 0.0)
    return cfg


#: A sample interval this many times the median is a gap.
GAP_FACTOR = 5.0
#: Identical consecutive samples for this long (s) mean a frozen sensor.
FROZEN_TIME = 0.2
#: Gaps in time up to this long (s) are recorded in the health record without degrading it.
MAX_TOLERATED_GAP = 0.1
#: A specific force farther than this from the median of its neighbours (m/s^2, 5 g) is a
#: spike; so is one beyond 100 g.
SPIKE_JUMP = 49.0
SPIKE_LIMIT = 981.0
#: A gyro sample farther than this from both its neighbours (rad/s, about 170 deg/s in one
#: sample), and farther than :data:`GYRO_SPIKE_CONTRAST` times their distance from each
#: other, is a spike: a lone corrupted sample between two that agree.  No rigid body turns
#: that fast and back within two sample intervals (the largest such jump on the shared real
#: logs is 1.16 rad/s, BROAD trial 15 at 286 Hz); a sensor tapped or shaken that hard, whose
#: rate changes as fast between the neighbours too, is measuring its motion (BROAD trial 24,
#: tapping: 3.05 rad/s jumps with neighbours 1.9 rad/s apart; holding them cost 1.5 deg).
GYRO_SPIKE_JUMP = 3.0
GYRO_SPIKE_CONTRAST = 2.0


def clip_level(blocks: Callable[[], Iterable[np.ndarray]]) -> float:
    """The gyro's full-scale plateau (rad/s) when the log shows one, else 0.

    ``blocks()`` yields the gyro (any shape, rad/s) block by block; it is called up to three
    times (the peak, the samples at it, those near it; once where it yields a single block).
    The log's largest absolute rate is a plateau when more than one sample sits exactly at it
    and either it is above 1 rad/s (a rate only a full-scale range stops at), or the samples
    exactly at it outnumber twice those just below it (within 1 % of it or two quantisation
    steps): a clipped signal piles up at its limit, a smooth one passes its maximum once."""
    peak = 0.0
    first: list[np.ndarray] = []  # a single block's absolute values, kept for the next pass
    for i, c in enumerate(blocks()):
        a = np.abs(np.asarray(c, dtype=float))
        first = [a] if i == 0 else []
        if a.size:
            m = float(np.fmax.reduce(a, axis=None))  # the largest, NaN left out
            if m == math.inf and not np.any(np.isfinite(a)):
                continue  # a block of infinities and NaN: no reading
            if m > peak:
                peak = m
    if not peak > 0.0:
        return 0.0

    def absolute() -> Iterable[np.ndarray]:
        return first if first else (np.abs(np.asarray(c, dtype=float)) for c in blocks())

    exact = sum(int(np.count_nonzero(a == peak)) for a in absolute())
    if exact < 2:
        return 0.0
    if peak > 1.0:
        return peak
    near = [a[(a >= 0.95 * peak) & (a < peak)] for a in absolute()]
    below = np.concatenate(near) if near else np.empty(0)
    levels = np.unique(np.append(below, peak))
    lsb = float(np.min(np.diff(levels))) if levels.size > 1 else 0.0
    width = max(0.01 * peak, 2.0 * lsb)
    band = int(np.sum(below >= peak - width))
    return peak if exact >= 5 and exact > 2 * band else 0.0


def screen_inputs(time: np.ndarray, gyro: np.ndarray, f: np.ndarray,
                  dts: np.ndarray | None = None):
    """Input faults found before the filter runs: frozen or saturated gyro, accelerometer
    spikes and frozen or dead accelerometer, gaps in time.  Returns ``(gyro, f, flags)``: the
    faulty gyro samples replaced by NaN (the filter holds the last good rate), the faulty
    specific-force samples by NaN (skipped), and the flag bits (B, N) of
    :mod:`.filter_kernel` (``F_GYRO_FROZEN`` ...).  Arrays without a fault are returned as
    given (no copy).

    * frozen: identical consecutive 3-vectors for at least ``FROZEN_TIME`` s (NaN never
      repeats: a missing stretch is missing, not frozen);
    * saturated gyro: consecutive samples at the log's full-scale plateau
      (:func:`clip_level`);
    * gyro spike: a rate farther than ``GYRO_SPIKE_JUMP`` from both neighbours (the filter
      holds the last good rate over it);
    * dead accelerometer: ``|f| < 0.5 m/s^2`` for at least ``FROZEN_TIME`` s;
    * accelerometer spike: farther than ``SPIKE_JUMP`` from both neighbours (a step or a steep
      ramp is close to one of them), or beyond ``SPIKE_LIMIT``;
    * gap: an interval longer than ``GAP_FACTOR`` median intervals.

    ``dts``: ``numpy.diff(time)`` where the caller has it already.
    """
    dts = np.diff(time) if dts is None else dts
    dt = float(np.median(dts)) if dts.size else 0.01
    frozen_n = max(3, round(FROZEN_TIME / dt))
    clip = clip_level(lambda: (gyro,))
    gyro, f, flags = screen_block(gyro, f, frozen_n, clip)
    if dts.size:
        gap = np.concatenate([[False], dts > GAP_FACTOR * dt])
        flags |= np.where(gap[None, :], L.F_TIME_GAP, 0)
    return gyro, f, flags


def screen_block(gyro: np.ndarray, f: np.ndarray, need: int, clip: float):
    """:func:`screen_inputs` on a block of samples (B, n, 3) without the gap check:
    ``need`` samples make a frozen or dead stretch, ``clip`` is the gyro's full-scale plateau
    (0: none).  Returns ``(gyro, f, flags)`` as :func:`screen_inputs` does."""
    g = np.ascontiguousarray(gyro, dtype=float)
    fa = np.ascontiguousarray(f, dtype=float)
    flags = np.zeros(g.shape[:2], dtype=np.int64)
    _screen_loop(kernel_input(g), kernel_input(fa), need, clip, SPIKE_JUMP, SPIKE_LIMIT,
                 GYRO_SPIKE_JUMP, flags)
    return _screened(g, fa, flags)


def _screened(gyro: np.ndarray, f: np.ndarray, flags: np.ndarray):
    """``(gyro, f, flags)`` with the faulty samples of :func:`screen_inputs` set to NaN."""
    gf = (flags & (L.F_GYRO_FROZEN | L.F_GYRO_SPIKE)) > 0
    if gf.any():
        gyro = np.where(gf[..., None], np.nan, gyro)
    bad_f = (flags & (L.F_ACC_FROZEN | L.F_ACC_OUTLIER)) > 0
    if bad_f.any():
        f = np.where(bad_f[..., None], np.nan, f)
    return gyro, f, flags


@_njit
def _mark_run(flags, b, start, stop, need, bit):
    if stop - start >= need:
        for j in range(start, stop):
            flags[b, j] |= bit


@_njit
def _screen_loop(g, f, need, clip, jump, limit, gyro_jump, flags):
    """One pass per run for :func:`screen_inputs` (``clip``: the gyro's full-scale plateau,
    0: none)."""
    nb, n = g.shape[0], g.shape[1]
    for b in range(nb):
        gs = 0  # start of the current run of identical gyro samples
        fs = 0
        ds = -1  # start of the current dead stretch (-1: none)
        for k in range(n + 1):
            if k < n:
                g_same = k > 0 and g[b, k, 0] == g[b, k - 1, 0] and g[b, k, 1] == g[b, k - 1, 1] \
                    and g[b, k, 2] == g[b, k - 1, 2]
                f_same = k > 0 and f[b, k, 0] == f[b, k - 1, 0] and f[b, k, 1] == f[b, k - 1, 1] \
                    and f[b, k, 2] == f[b, k - 1, 2]
            else:
                g_same = False
                f_same = False
            if not g_same:
                _mark_run(flags, b, gs, k, need, L.F_GYRO_FROZEN)
                gs = k
            if not f_same:
                _mark_run(flags, b, fs, k, need, L.F_ACC_FROZEN)
                fs = k
            if k == n:
                if ds >= 0:
                    _mark_run(flags, b, ds, n, need, L.F_ACC_FROZEN)
                break
            nf = math.sqrt(f[b, k, 0] ** 2 + f[b, k, 1] ** 2 + f[b, k, 2] ** 2)
            if nf < 0.5:
                if ds < 0:
                    ds = k
            elif ds >= 0:
                _mark_run(flags, b, ds, k, need, L.F_ACC_FROZEN)
                ds = -1
            # saturation: this and a neighbouring sample at the plateau
            if clip > 0.0:
                at = (abs(g[b, k, 0]) >= clip or abs(g[b, k, 1]) >= clip
                      or abs(g[b, k, 2]) >= clip)
                if at and k > 0 and (abs(g[b, k - 1, 0]) >= clip or abs(g[b, k - 1, 1]) >= clip
                                     or abs(g[b, k - 1, 2]) >= clip):
                    flags[b, k] |= L.F_GYRO_SATURATED
                    flags[b, k - 1] |= L.F_GYRO_SATURATED
            # gyro spike: far from both neighbours (a finite sample beside a missing one is
            # judged by its other neighbour alone; at the ends by the one it has)
            if n > 1:
                gl = math.inf
                gr = math.inf
                if k > 0:
                    gl = math.sqrt((g[b, k, 0] - g[b, k - 1, 0]) ** 2 + (g[b, k, 1]
                                   - g[b, k - 1, 1]) ** 2 + (g[b, k, 2] - g[b, k - 1, 2]) ** 2)
                    if not math.isfinite(gl):
                        gl = math.inf
                if k < n - 1:
                    gr = math.sqrt((g[b, k, 0] - g[b, k + 1, 0]) ** 2 + (g[b, k, 1]
                                   - g[b, k + 1, 1]) ** 2 + (g[b, k, 2] - g[b, k + 1, 2]) ** 2)
                    if not math.isfinite(gr):
                        gr = math.inf
                gnear = min(gl, gr)
                if math.isfinite(gnear) and gnear > gyro_jump:
                    across = 0.0  # the neighbours' distance from each other (0 at the ends)
                    if 0 < k < n - 1:
                        across = math.sqrt((g[b, k - 1, 0] - g[b, k + 1, 0]) ** 2
                                           + (g[b, k - 1, 1] - g[b, k + 1, 1]) ** 2
                                           + (g[b, k - 1, 2] - g[b, k + 1, 2]) ** 2)
                        if not math.isfinite(across):
                            across = 0.0
                    if gnear > GYRO_SPIKE_CONTRAST * across:
                        flags[b, k] |= L.F_GYRO_SPIKE
            # spike: far from both neighbours (the ends, and a sample beside a missing one,
            # from their one neighbour); a missing sample is missing, not a spike, and a lone
            # sample between missing ones has no neighbour to be far from
            if not math.isfinite(nf):
                continue
            dl = math.inf
            dr = math.inf
            if k > 0:
                dl = math.sqrt((f[b, k, 0] - f[b, k - 1, 0]) ** 2 + (f[b, k, 1] - f[b, k - 1, 1])
                               ** 2 + (f[b, k, 2] - f[b, k - 1, 2]) ** 2)
                if not math.isfinite(dl):
                    dl = math.inf
            if k < n - 1:
                dr = math.sqrt((f[b, k, 0] - f[b, k + 1, 0]) ** 2 + (f[b, k, 1] - f[b, k + 1, 1])
                               ** 2 + (f[b, k, 2] - f[b, k + 1, 2]) ** 2)
                if not math.isfinite(dr):
                    dr = math.inf
            near = min(dl, dr)
            if (math.isfinite(near) and near > jump) or nf > limit:
                flags[b, k] |= L.F_ACC_OUTLIER


def put_faults(inputs: KernelInputs, faults: np.ndarray) -> None:
    """The screening's flags (B, N) into ``inputs``: kept for the output (``faults``), and
    the saturated gyro samples as the core's input column (the filter treats their rate as
    held for its uncertainty; filled only where there are some)."""
    inputs.faults = faults
    sat = (faults & L.F_GYRO_SATURATED) > 0
    if sat.any():
        inputs.put(L.COL_GYRO_SAT, sat.astype(float))


def _inputs(log: Any, models: tuple[MeasurementModel, ...], config: FilterConfig):
    t = as_array("log.time", log.time, ndim=1)
    gyro = np.asarray(log.gyro, dtype=float)
    b, n_s = gyro.shape[:2]
    dts = np.diff(t)
    dt = float(np.median(dts)) if dts.size else 0.01
    g = gravity_of(log, config)
    f, f_std, m = _specific_force(log)
    gyro, f, faults = screen_inputs(t, gyro, f, dts)
    inputs = KernelInputs(b=b, n_samples=n_s, dt=dt, gravity=g, gyro=gyro, f=f,
                          cfg=config_vector(log, config, dt, g), f_std=f_std)
    put_faults(inputs, faults)
    check_claims(models)
    for model in models:
        model.prepare(log, inputs)
    inputs.notes.append(f"specific force from {m} accelerometer(s)")
    return t, np.concatenate([[0.0], dts]), inputs


def level_samples(inputs: KernelInputs) -> int:
    """Samples the initial levelling takes (0.1 s, at least 3)."""
    return max(3, min(inputs.n_samples, round(0.1 / inputs.dt)))


def level_window(f: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Per run of ``f`` (B, N, 3): the median over the valid samples of the ``k`` beginning
    at its first valid one, and that sample's index (-1: none valid, the median NaN)."""
    b = f.shape[0]
    first = np.array([_first_valid(f[i], k) for i in range(b)], dtype=np.int64)
    f0 = np.full((b, 3), np.nan)
    for i in range(b):
        if first[i] >= 0:
            w = f[i, first[i] : first[i] + k]
            f0[i] = np.median(w[np.all(np.isfinite(w), axis=-1)], axis=0)
    return f0, first


def _first_valid(f: np.ndarray, k: int) -> int:
    """The index of the first all-finite row of ``f`` (N, 3), -1 for none: searched from the
    start in blocks that grow fourfold (the first ``k`` rows first), so that a log whose
    specific force begins at once costs no pass over the whole of it."""
    s0, step = 0, max(k, 64)
    while s0 < f.shape[0]:
        ok = np.all(np.isfinite(f[s0 : s0 + step]), axis=-1)
        if ok.any():
            return s0 + int(ok.argmax())
        s0 += step
        step *= 4
    return -1


def _runs_text(runs: np.ndarray) -> str:
    """``[0, 3, 4]``, or its first ten and a count."""
    shown = ", ".join(str(int(r)) for r in runs[:10])
    return f"[{shown}]" if runs.size <= 10 else f"[{shown}, ...] ({runs.size} runs)"


def _levelled_attitude(inputs: KernelInputs, x0: np.ndarray,
                       y_vel: np.ndarray | None,
                       level: tuple[np.ndarray, np.ndarray] | None):
    """The initial attitude of a log given none: level from the median specific force over
    the first 0.1 s of valid samples (robust to a spike), taken where the log's specific
    force begins when it begins late; the heading from the GNSS course or the magnetometer
    where the log has one.  Starts the quasi-inertial low-pass in ``x0`` at that median.
    Returns (q0, heading_from)."""
    b = inputs.b
    heading_from = "none (heading of a 6-axis estimate is arbitrary: 0 at the start)"
    k = level_samples(inputs)
    if level is None:
        level = level_window(inputs.f, k)
    f0 = _start_specific_force(inputs, *level)
    roll = np.arctan2(-f0[:, 1], -f0[:, 2])
    pitch = np.arctan2(f0[:, 0], np.hypot(f0[:, 1], f0[:, 2]))
    # start the quasi-inertial low-pass at that median too (q_I starts at identity), not
    # at one noisy (or faulty) first sample
    cfg = inputs.cfg
    b0, b2, a2 = cfg[L.C_LP_B0], cfg[L.C_LP_B2], cfg[L.C_LP_A2]
    for i in range(3):
        x0[:, L.X_LP + 2 * i] = f0[:, i] * (1.0 - b0)
        x0[:, L.X_LP + 2 * i + 1] = f0[:, i] * (b2 - a2)
    yaw = np.zeros(b)
    if inputs.get(COL_VEL_Y) is not None:
        yaw, ok = _course(inputs.get(COL_VEL_Y) if y_vel is None else y_vel)
        if np.any(ok):
            heading_from = "GNSS course of the first fix faster than 5 m/s"
    elif inputs.get(COL_MAG) is not None:
        yaw, ok = _magnetic_heading(inputs.get(COL_MAG)[:, :k], roll, pitch,
                                    inputs.cfg[C_MAG_DECL])
        if np.any(ok):
            heading_from = "magnetometer over the first 0.1 s"
    return euler_to_quat(roll, pitch, yaw), heading_from


def _start_specific_force(inputs: KernelInputs, f0: np.ndarray, start: np.ndarray
                          ) -> np.ndarray:
    """The levelling specific force (B, 3), gravity straight down for a run with none; notes
    the runs whose specific force starts late or never, and warns of one upside down."""
    late = np.flatnonzero(start > 0)
    if late.size:
        inputs.notes.append(
            f"run(s) {_runs_text(late)}: no valid specific force at the start; levelled "
            f"from the first valid 0.1 s (from t = {float(start[late[0]]) * inputs.dt:.3g} "
            "s in the first of them)")
    none = np.flatnonzero(start < 0)
    if none.size:
        inputs.notes.append(f"run(s) {_runs_text(none)}: no valid specific force in the "
                            "whole log; started level")
    f0 = np.where(np.isfinite(f0), f0, np.array([0.0, 0.0, -inputs.gravity]))
    _upside_down_warning(f0, inputs)
    return f0


def _initial_covariance(inputs: KernelInputs, config: FilterConfig, q0: np.ndarray,
                        x0: np.ndarray, y_vel: np.ndarray | None) -> np.ndarray:
    """P0 (B, n, n) about the initial attitude ``q0``; the initial velocity (the first GNSS
    fix, or the first air-data velocity) into ``x0`` for a filter with velocity states."""
    b, n = inputs.b, inputs.n_states
    P0 = np.zeros((b, n, n))
    att = np.asarray(config.attitude_sigma, dtype=float)
    # navigation-frame covariance into the body error state: P_b = R^T diag(att^2) R
    Rb = quat_to_dcm(q0)
    P0[:, 0:3, 0:3] = np.einsum("bji,j,bjk->bik", Rb, att**2, Rb)
    P0[:, 3:6, 3:6] = np.diag(np.broadcast_to(np.asarray(config.bias_sigma, float), (3,)) ** 2)
    if n >= 9 and inputs.get(COL_VEL_Y) is not None:
        x0[:, L.X_V : L.X_V + 3] = np.nan_to_num(
            _first_fix(inputs.get(COL_VEL_Y) if y_vel is None else y_vel))
    elif n >= 9 and inputs.get(COL_AIRV) is not None:
        # no GNSS: the first air-data velocity, rotated with the initial attitude (no wind)
        x0[:, L.X_V : L.X_V + 3] = quat_rotate(q0, np.nan_to_num(inputs.get(COL_AIRV)[:, 0]))
    if n >= 9:
        P0[:, 6:9, 6:9] = np.eye(3) * config.velocity_sigma**2
    if n >= 12:
        if inputs.cfg[L.C_WIND] > 0.5:
            P0[:, 9:12, 9:12] = np.eye(3) * np.nan_to_num(inputs.get(COL_WIND_S2)[:, :1, None])
            P0[:, 6:9, 6:9] += P0[:, 9:12, 9:12]
        else:
            P0[:, 9:12, 9:12] = np.eye(3) * accel_bias_prior(config) ** 2
    return P0


def initial_conditions(log: Any, inputs: KernelInputs, config: FilterConfig,
             models: tuple[MeasurementModel, ...], initial, initial_bias,
             y_vel: np.ndarray | None = None,
             level: tuple[np.ndarray, np.ndarray] | None = None):
    """``(x0, P0, heading_from)``.  ``inputs``: the whole log's, or (a long log) its first
    samples, with ``y_vel`` the whole log's GNSS velocity for the initial course and
    ``level`` the levelling window of :func:`level_window` (default: from ``inputs``)."""
    b = inputs.b
    x0 = np.zeros((b, K.NX))
    x0[:, L.X_LP : L.X_LP + 6] = np.nan
    x0[:, L.X_QI] = 1.0
    for model in models:  # each model's own state block
        model.initial_state(x0)
    if initial is None:
        q0, heading_from = _levelled_attitude(inputs, x0, y_vel, level)
    else:
        q0 = np.broadcast_to(as_array("initial", initial, trailing=(4,)), (b, 4))
        q0 = q0 / np.linalg.norm(q0, axis=-1, keepdims=True)
        heading_from = "given"
    x0[:, L.X_Q : L.X_Q + 4] = q0
    if initial_bias is not None:
        x0[:, L.X_B : L.X_B + 3] = np.broadcast_to(
            as_array("initial_bias", initial_bias, trailing=(3,)), (b, 3))
    return x0, _initial_covariance(inputs, config, q0, x0, y_vel), heading_from


#: The specific force on body z at the start above this fraction of gravity (pointing up)
#: means a sensor upside down, or axes z-up, or an accelerometer of the other sign.
UPSIDE_DOWN = 0.5


def _upside_down_warning(f0: np.ndarray, inputs: KernelInputs) -> None:
    """Warn when the initial specific force (B, 3) reads +g on body z: a sensor at rest reads
    ``-g`` on z in body axes x forward, y right, z down."""
    up = np.flatnonzero(f0[:, 2] > UPSIDE_DOWN * inputs.gravity)
    if up.size:
        inputs.warnings.append(
            f"run(s) {_runs_text(up)}: the accelerometer reads +{f0[up[0], 2]:.2f} m/s^2 on "
            "body z at the start (at rest, z down, it reads -g): the sensor starts upside "
            "down, or its axes are z-up (FLU, ENU-style) or its sign is the load-factor "
            "convention (+g up); dualarc takes body x forward, y right, z down and the "
            "specific force (docs/conventions.md): convert the axes (y and z negated for "
            "FLU) or the sign before estimating, unless the sensor really is upside down")


#: A median tilt difference to the log's own reference attitude above this (rad) means a
#: frame or sign error, not an estimation error.
REFERENCE_DISAGREES = math.pi / 2.0


def reference_disagreement(quaternion: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per run, the median tilt difference (rad) between an estimate and a reference attitude
    (B, N, 4 each, body -> NED; :func:`~dualarc.attitude.tilt_angle`, heading-free) over the
    samples where both are finite; NaN where there are none."""
    inc = by_sample_blocks(tilt_angle, quaternion, reference)
    out = np.full(inc.shape[0], np.nan)
    for i in range(inc.shape[0]):
        ok = np.isfinite(inc[i])
        if ok.any():
            out[i] = float(np.median(inc[i][ok]))
    return out


def _reference_warnings(quaternion: np.ndarray, reference: Any) -> list[str]:
    """A warning per run whose estimate (B, N, 4) disagrees with the log's own reference
    attitude (``log.reference_quaternion``, the same shape, or None) by more than
    :data:`REFERENCE_DISAGREES`."""
    if reference is None or np.shape(reference) != np.shape(quaternion):
        return []
    d = reference_disagreement(quaternion, reference)
    bad = np.flatnonzero(d > REFERENCE_DISAGREES)
    if not bad.size:
        return []
    return [f"run(s) {_runs_text(bad)}: the estimate's tilt disagrees with the log's own "
            f"reference attitude by {np.degrees(d[bad[0]]):.0f} deg (median over the log): "
            "a frame or sign error is likely (z-up axes, a flipped accelerometer sign, or a "
            "reference in another frame); dualarc takes body x forward, y right, z down and "
            "a reference body -> NED (docs/conventions.md)"]


def log_findings(log: Any) -> list[str]:
    """The reader's findings about the log that make an estimate of it ``degraded``: rows
    missing from a file whose time comes from its rate, where the reference shows them
    (``metadata['rows_missing']``, :func:`dualarc.readers_rows.check_missing_rows`)."""
    meta = getattr(log, "metadata", None) or {}
    found = meta.get("rows_missing")
    return [str(found["warning"])] if isinstance(found, dict) and "warning" in found else []


def _reference_warnings_on_disk(folder: Any, log: Any, n_s: int) -> list[str]:
    """:func:`_reference_warnings` for an estimate written by :func:`estimate_to_disk`, on
    every k-th sample (at most 200,000 per run: a median needs no more)."""
    ref = getattr(log, "reference_quaternion", None)
    if ref is None:
        return []
    step = max(1, n_s // 200_000)
    q = load_every_kth(folder / "quaternion.npy", step)
    return _reference_warnings(q, sliceable(ref)[:, ::step])


def load_every_kth(path: Any, k: int, *, block: int = 262_144) -> np.ndarray:
    """Every ``k``-th sample (axis 1) of a (B, N, ...) ``.npy`` file, as ``estimate_to_disk``
    writes them: ``numpy.load(path)[:, ::k]``, read ``block`` samples at a time with plain
    reads.  Not through a memory map: every page read through one stays resident until it is
    unmapped (a strided read of a 10-million-sample quaternion file: 320 MB)."""
    m = np.load(path, mmap_mode="r")
    if not (isinstance(m, np.memmap) and m.flags.c_contiguous and m.ndim >= 2):
        return np.array(m[:, ::k])
    shape, dtype, offset = m.shape, m.dtype, int(m.offset)
    del m
    b, n, tail = shape[0], shape[1], shape[2:]
    width = math.prod(tail)
    out = np.empty((b, len(range(0, n, k)), *tail), dtype=dtype)
    step = max(k, block // k * k)  # a multiple of k: every block starts on a kept sample
    with open(path, "rb") as fh:
        for r in range(b):
            j = 0
            for s0 in range(0, n, step):
                s1 = min(n, s0 + step)
                fh.seek(offset + (r * n + s0) * width * dtype.itemsize)
                a = np.fromfile(fh, dtype=dtype, count=(s1 - s0) * width)
                a = a.reshape(s1 - s0, *tail)[::k]
                out[r, j : j + a.shape[0]] = a
                j += a.shape[0]
    return out


def _first_fix(y_vel: np.ndarray) -> np.ndarray:
    """The first complete row of ``y_vel`` (B, N, 3) per run (the first row where none is),
    scanned in blocks."""
    from .models import BLOCK

    out = np.array(y_vel[:, 0], dtype=float)
    found = np.zeros(y_vel.shape[0], dtype=bool)
    for s0 in range(0, y_vel.shape[1], BLOCK):
        c = y_vel[:, s0 : s0 + BLOCK]
        full = np.all(np.isfinite(c), axis=-1) & ~found[:, None]
        new = np.any(full, axis=1)
        if np.any(new):
            r = np.flatnonzero(new)
            out[r] = c[r, np.argmax(full[r], axis=1)]
            found |= new
        if found.all():
            break
    return out


def _magnetic_heading(mag: np.ndarray, roll: np.ndarray, pitch: np.ndarray, declination: float):
    """Heading (rad) per run from the median field of ``mag`` (B, k, 3) and the initial
    roll and pitch: the field levelled with them points ``declination - heading`` away from
    north.  Returns ``(yaw, ok)``; 0 where no finite sample."""
    b = mag.shape[0]
    yaw = np.zeros(b)
    ok = np.zeros(b, dtype=bool)
    level = euler_to_quat(roll, pitch, np.zeros(b))
    for i in range(b):
        good = np.all(np.isfinite(mag[i]), axis=-1) & (np.abs(mag[i]).sum(axis=-1) > 0.0)
        if not good.any():
            continue
        me = quat_rotate(level[i], np.median(mag[i][good], axis=0))
        if np.hypot(me[0], me[1]) > 0.05 * np.linalg.norm(me):
            yaw[i] = declination - math.atan2(me[1], me[0])
            ok[i] = True
    return yaw, ok


def _course(y_vel: np.ndarray, min_speed: float = 5.0):
    """Course over ground (rad) of the first GNSS fix faster than ``min_speed`` per run (the
    fixes scanned in blocks: a long log's are never copied whole)."""
    from .models import BLOCK

    nb = y_vel.shape[0]
    yaw = np.zeros(nb)
    ok = np.zeros(nb, dtype=bool)
    for s0 in range(0, y_vel.shape[1], BLOCK):
        c = np.asarray(y_vel[:, s0 : s0 + BLOCK], dtype=float)
        vh = np.hypot(c[..., 0], c[..., 1])
        fast = np.isfinite(vh) & (vh > min_speed) & ~ok[:, None]
        new = np.any(fast, axis=1)
        if np.any(new):
            r = np.flatnonzero(new)
            k = np.argmax(fast[r], axis=1)
            yaw[r] = np.arctan2(c[r, k, 1], c[r, k, 0])
            ok |= new
        if ok.all():
            break
    return yaw, ok


@dataclass(frozen=True)
class KernelColumns:
    """The models' input columns as the compiled loop takes them (:func:`kernel_columns`):
    ``held`` (B, C) every column's value for a whole run (its fill where no model gave it),
    ``dense`` (B, N, k) the columns given per sample, at the row offsets ``dense_at`` (k,)."""

    held: np.ndarray
    dense: np.ndarray
    dense_at: np.ndarray

    def runs(self, sl: slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(dense, dense_at, held)`` of the runs ``sl``, in the loop's argument order."""
        return self.dense[sl], self.dense_at, self.held[sl]

    def row(self, run: int, k: int) -> np.ndarray:
        """Sample ``k``'s row of run ``run`` (what the loop hands to each step)."""
        o = self.held[run].copy()
        o[self.dense_at] = self.dense[run, k]
        return o


def kernel_columns(inputs: KernelInputs) -> KernelColumns:
    """The kernel's inputs from what the models put in their columns
    (:data:`.filter_core.COLUMNS`): per-run values into ``held``, per-sample ones packed into
    ``dense`` (no memory for a column no model gave)."""
    b, n = inputs.b, inputs.n_samples
    held = np.array(np.broadcast_to(L.COLUMNS.held_row(), (b, L.COLUMNS.size)))
    parts, at = [], []
    for col in sorted(inputs.columns):
        v = inputs.columns[col]
        if col in inputs.per_run:
            held[:, col : col + v.shape[-1]] = v
        else:
            parts.append(v)
            at.extend(range(col, col + v.shape[-1]))
    dense = (np.concatenate(parts, axis=-1) if len(parts) > 1 else
             np.ascontiguousarray(parts[0], dtype=float) if parts else np.empty((b, n, 0)))
    return KernelColumns(held=held, dense=dense, dense_at=np.array(at, dtype=np.int64))


@dataclass
class FilterPlan:
    """A log prepared for the compiled loop: the public seam between the measurement models
    and the filter (``plan = prepare(log, *models)``, then :func:`run`; the benchmarks time
    :func:`run_loop` alone).

    ``time`` (N,) s and ``dt`` (N,) its intervals (``dt[0] = 0``); ``inputs`` what the models
    prepared (screened gyro and specific force, configuration vector, labels, notes);
    ``columns`` the models' input columns (:func:`kernel_columns`); ``x0`` (B, NX) and
    ``P0`` (B, n, n) the initial state and covariance (never changed by a run: each run starts
    from copies); ``heading_from`` where the initial heading came from; ``config`` the
    resolved :class:`FilterConfig`; ``considered`` the tilt variance (rad^2 per horizontal
    axis) of the unestimated accelerometer bias that :func:`estimate_of` adds to the reported
    covariance (:mod:`.considered`; 0: none)."""

    log: Any
    models: tuple[MeasurementModel, ...]
    config: FilterConfig
    time: np.ndarray
    dt: np.ndarray
    inputs: KernelInputs
    columns: KernelColumns
    x0: np.ndarray
    P0: np.ndarray
    heading_from: str
    considered: float = 0.0

    @property
    def n_states(self) -> int:
        """Error states (6, 9 or 12)."""
        return self.inputs.n_states

    @property
    def runs(self) -> int:
        return self.inputs.b

    @property
    def samples(self) -> int:
        return self.inputs.n_samples


def checked_config(config: FilterConfig | None, log: Any) -> FilterConfig:
    config = FilterConfig() if config is None else config
    if not isinstance(config, FilterConfig):
        raise TypeError(f"argument 'config' must be a FilterConfig; got {config!r}")
    return resolved(config, log)


#: The fewest samples the filter runs on (:func:`level_samples`).
MIN_SAMPLES = 3


def _check_length(log: Any) -> None:
    """Refuse a log of fewer than :data:`MIN_SAMPLES` samples, naming its file if it has one."""
    n_time = int(np.size(getattr(log, "time", ())))
    if hasattr(log, "time") and n_time < MIN_SAMPLES:
        meta = getattr(log, "metadata", None) or {}
        where = f" ({meta['file']})" if isinstance(meta, dict) and meta.get("file") else ""
        raise ValueError(
            f"argument 'log'{where} holds {n_time} sample(s); the filter needs at least "
            f"{MIN_SAMPLES} (it levels the initial attitude from the median specific force of "
            f"the first 0.1 s, at least {MIN_SAMPLES} samples); give a longer log")


def prepare(log: Any, *models: MeasurementModel, config: FilterConfig | None = None,
            initial=None, initial_bias=None) -> FilterPlan:
    """Prepare ``log`` for the filter: the models' per-sample inputs, the input screening and
    the initial state (arguments as :func:`estimate`, which is ``run(prepare(...))``).

    A log of fewer than 3 samples is refused: the initial levelling takes the median specific
    force of the first 0.1 s and at least 3 samples (:func:`level_samples`), and fewer give no
    estimate worth a health record."""
    _check_length(log)
    config = checked_config(config, log)
    if not models:
        models = default_models(log)
    t, dt, inputs = _inputs(log, tuple(models), config)
    x0, P0, heading_from = initial_conditions(log, inputs, config, tuple(models), initial,
                                              initial_bias)
    return FilterPlan(log=log, models=tuple(models), config=config, time=t,
                      dt=dt, inputs=inputs,
                      columns=kernel_columns(inputs), x0=x0,
                      P0=np.ascontiguousarray(P0), heading_from=heading_from,
                      considered=tilt_variance(tuple(models),
                                               combined_accel_bias(config, log, inputs.f_std),
                                               inputs.gravity))


@dataclass
class LoopOutputs:
    """The compiled loop's output buffers for a plan (:func:`loop_outputs`)."""

    quaternion: np.ndarray
    bias: np.ndarray
    velocity: np.ndarray
    accel_bias: np.ndarray
    covariance: np.ndarray
    innovations: np.ndarray
    nis: np.ndarray
    flags: np.ndarray

    def arrays(self) -> tuple[np.ndarray, ...]:
        """In the kernel's argument order."""
        return (self.quaternion, self.bias, self.velocity, self.accel_bias, self.covariance,
                self.innovations, self.nis, self.flags)


def loop_outputs(plan: FilterPlan, covariance: str = "diag",
                 innovations: bool = False) -> LoopOutputs:
    """Output buffers for :func:`run_loop`: ``covariance`` ``"diag"`` (the variances) or
    ``"full"``; ``innovations`` keeps every observation's innovation."""
    covariance = choice("covariance", covariance, ("full", "diag"))
    b, n_s, n = plan.runs, plan.samples, plan.n_states
    full = covariance == "full"
    return LoopOutputs(
        quaternion=np.empty((b, n_s, 4)), bias=np.empty((b, n_s, 3)),
        velocity=np.empty((b, n_s if n >= 9 else 0, 3)),
        accel_bias=np.empty((b, n_s if n >= 9 else 0, 3)),
        covariance=np.empty((b, n_s, n, n if full else 1)),
        innovations=np.empty((b, n_s if innovations else 0, K.N_INNOV)),
        nis=np.empty((b, n_s, K.N_NIS)), flags=np.zeros((b, n_s), dtype=np.int64))


def run_loop(plan: FilterPlan, outputs: LoopOutputs) -> np.ndarray:
    """The compiled loop over every run of ``plan`` into ``outputs`` (the runs split over the
    cores); returns ``status`` (B,): -1 healthy, else the first failing sample."""
    inputs = plan.inputs
    return _run_threads(np.array(plan.x0), np.array(plan.P0), plan.n_states, inputs.cfg,
                        plan.dt, np.ascontiguousarray(inputs.gyro),
                        np.ascontiguousarray(inputs.f), plan.columns,
                        outputs.covariance.shape[-1] == 1, outputs.arrays())


#: Samples per chunk of :func:`estimate_to_disk` (65,536: some 30 MB of inputs and outputs
#: per chunk, as fast as 262,144, which held 105 MB: measured when the default was lowered,
#: in commit 781ff00's ``docs/reliability.md``).
CHUNK = 1 << 16


#: Above this many samples per run :func:`estimate` runs the filter chunk by chunk into files
#: and returns its result memory-mapped (:func:`estimate_mapped`), and
#: ``dualarc estimate`` writes its chunked ``.npy`` files (the command's own
#: ``LONG_LOG_SAMPLES`` is this value); ``dualarc.read_log`` reads a longer BROAD or PX4 log
#: block by block.  A test may lower it to take the long-log path on a short log.
LONG_LOG_SAMPLES = 2_000_000


def is_long(log: Any) -> bool:
    """Whether :func:`estimate` maps its result for ``log``: runs of more than
    :data:`LONG_LOG_SAMPLES` samples, or a log read block by block
    (:class:`~dualarc.sensors.log.BlockSensorLog`, which only the chunked path reads).

    Per run, not all runs together: a Monte Carlo batch of many short runs stays in memory,
    its runs split over the cores (the chunked path runs them one after another and returns
    read-only arrays); its memory is the batch's own (the caller holds the batch's arrays
    already)."""
    n = np.shape(log.gyro)[1]
    return bool(getattr(log, "block_fields", False)) or n > LONG_LOG_SAMPLES


def estimate(log: Any, *models: MeasurementModel, config: FilterConfig | None = None,
             initial=None, initial_bias=None, covariance: str = "diag",
             innovations: bool = False, out_dir: Any = None) -> AttitudeEstimate:
    """Run the filter over every run of ``log`` (a :class:`~dualarc.sensors.log.SensorLog`).

    ``models``: measurement models (default :func:`default_models`: every aiding source the log
    holds).  ``config``: :class:`FilterConfig`.  ``initial``: quaternion (4,) or (B, 4) body
    -> NED; default levelled from the first 0.1 s of specific force, heading from the GNSS
    course when there is GNSS, else 0.  ``initial_bias`` (3,) or (B, 3) rad/s.
    ``covariance``: ``"diag"`` keeps the error-state variances (``std``), ``"full"`` the whole
    covariance at every sample.  ``innovations``: keep every observation's innovation (B, N,
    :data:`.filter_kernel.N_INNOV`; each model's slots, e.g. ``models.gravity.I_GRAV``); by
    default only the NIS (B, N, :data:`.filter_kernel.N_NIS`) is kept.
    The result's ``metadata['health']`` is :func:`health_record`.

    A long log (:func:`is_long`: more than :data:`LONG_LOG_SAMPLES` samples, or one read block
    by block) is estimated in chunks (:func:`estimate_mapped`): the same result, every array
    the same to the last bit, its per-sample arrays read-only memory maps of files in a
    private temporary folder that is removed once they are mapped
    (:mod:`.mapped`; ``metadata['notes']`` says so).  ``out_dir`` (a folder, created): the
    files are written there and kept, for any log.  ``covariance="full"`` and
    ``innovations=True`` are written the same way (``covariance.npy``, ``innovations.npy``
    beside the others), chunk by chunk.
    """
    covariance = choice("covariance", covariance, ("full", "diag"))
    if out_dir is not None or is_long(log):
        with MappedFolder(out_dir) as folder:
            return folder.own(estimate_mapped(log, folder, *models, config=config,
                                              initial=initial, initial_bias=initial_bias,
                                              covariance=covariance, innovations=innovations))
    plan = prepare(log, *models, config=config, initial=initial, initial_bias=initial_bias)
    outs = loop_outputs(plan, covariance, innovations)
    status = run_loop(plan, outs)
    # the plan is this call's own: its per-sample inputs (screened gyro and specific force,
    # the models' columns, the intervals: some 64 bytes a sample) go before the result is
    # packaged, which needs their faults and labels only
    plan = replace(plan, dt=np.empty(0), columns=None,
                   inputs=replace(plan.inputs, gyro=np.empty((0, 0, 3)),
                                  f=np.empty((0, 0, 3)), columns={}))
    return estimate_of(plan, outs, status, covariance, innovations)


def estimate_mapped(log: Any, folder: MappedFolder, *models: MeasurementModel,
                    config: FilterConfig | None = None, initial=None, initial_bias=None,
                    chunk: int = CHUNK, covariance: str = "diag",
                    innovations: bool = False) -> AttitudeEstimate:
    """:func:`estimate` of ``log`` in chunks (:func:`estimate_to_disk` with
    ``dtypes="full"``) into ``folder`` (a :class:`~.mapped.MappedFolder`, which removes or
    keeps the files when it is left), returned as the :class:`AttitudeEstimate` that
    :func:`estimate` gives: the same fields and values, its per-sample arrays
    (``quaternion``, ``euler``, ``bias``, ``velocity``, ``std``, ``nis``, ``flags``,
    ``metadata['accel_bias']``, and ``covariance`` with ``covariance="full"``,
    ``innovations`` with ``innovations=True``) read-only memory maps of the files, ``time``
    the log's own; ``metadata['notes']`` says where they are mapped from.  The health
    record's mean NIS are sums taken chunk by chunk, in another order than
    :func:`estimate`'s (``tests/test_long_log_api.py`` compares them to 1e-12)."""
    try:
        run = _estimate_files(log, folder.path, tuple(models), config, initial, initial_bias,
                              chunk, _Kept(covariance, innovations, "full"))
    except FileExistsError as exc:  # the user's out_dir
        raise FileExistsError(str(exc).replace("argument 'folder'", "argument 'out_dir'")
                              ) from None
    meta, n = run.meta, run.meta["n_states"]
    arrays = {name[: -len(".npy")]: folder.map(name[: -len(".npy")]) for name in meta["files"]}
    md: dict[str, Any] = {
        "estimator": "dualarc.estimators.filter",
        "models": meta["models"], "config": _config_record(run.config),
        "gravity_m_s2": meta["gravity_m_s2"], "gyro_sample": meta["gyro_sample"],
        "n_states": n, "heading_from": meta["heading_from"],
        "notes": [*meta["notes"], folder.note()], "failed_runs": meta["failed_runs"],
        "accel_bias": arrays.get("accel_bias"), "health": meta["health"],
        "considered": meta["considered"],
    }
    return AttitudeEstimate(
        time=run.time, quaternion=arrays["quaternion"], euler=arrays["euler"],
        bias=arrays["bias"], velocity=arrays.get("velocity"),
        covariance=arrays.get("covariance"), std=arrays["std"],
        innovations=arrays.get("innovations"), nis=arrays["nis"], flags=arrays["flags"],
        status=run.status, label=meta["label"], metadata=md, truth_fed=run.truth_fed)


def run(plan: FilterPlan, *, covariance: str = "diag",
        innovations: bool = False) -> AttitudeEstimate:
    """Run the filter over a prepared log (:func:`prepare`); ``covariance`` and
    ``innovations`` as in :func:`estimate`.  A plan may be run any number of times, with the
    same result."""
    covariance = choice("covariance", covariance, ("full", "diag"))
    outs = loop_outputs(plan, covariance, innovations)
    status = run_loop(plan, outs)
    return estimate_of(plan, outs, status, covariance, innovations)


def estimate_of(plan: FilterPlan, outs: LoopOutputs, status: np.ndarray, covariance: str,
                innovations: bool) -> AttitudeEstimate:
    """The :class:`AttitudeEstimate` of a plan's loop outputs (:func:`run_loop`), with its
    metadata and health record; the variances in ``outs`` become the sigmas in place, the
    considered tilt variance (``plan.considered``) added to them first."""
    inputs, config, n = plan.inputs, plan.config, plan.n_states
    flags = outs.flags
    flags |= inputs.faults
    add_tilt_variance(outs.quaternion, outs.covariance, plan.considered)
    if covariance == "full":
        cov = outs.covariance
        std = np.sqrt(np.maximum(np.einsum("bnii->bni", cov), 0.0))
    else:
        cov = None
        std = outs.covariance[..., 0]  # the variances turned into sigmas in place
        np.sqrt(np.maximum(std, 0.0, out=std), out=std)
    # one TRUTH-FED mark, first, however many of the models say it in their own labels
    label = " + ".join(lb.replace(f"{TRUTH_FED} ", "") for lb in inputs.labels)
    if inputs.truth_fed:
        label = f"{TRUTH_FED} {label}"
    meta: dict[str, Any] = {
        "estimator": "dualarc.estimators.filter",
        "models": [type(m).__name__ for m in plan.models],
        "config": _config_record(config),
        "gravity_m_s2": inputs.gravity,
        "gyro_sample": _gyro_sample(plan.log, config),
        "n_states": n,
        "heading_from": plan.heading_from,
        "notes": inputs.notes,
        "failed_runs": [int(i) for i in np.flatnonzero(status >= 0)],
        "accel_bias": outs.accel_bias if n >= 12 else None,
        "considered": considered_record(plan.considered, config.accel_bias_sigma),
    }
    q_out = outs.quaternion
    est = AttitudeEstimate(
        time=plan.time, quaternion=q_out, euler=euler_of(q_out),
        bias=outs.bias, velocity=outs.velocity if n >= 9 else None, covariance=cov, std=std,
        innovations=outs.innovations if innovations else None, nis=outs.nis, flags=flags,
        status=status, label=f"filter: {label}", metadata=meta, truth_fed=inputs.truth_fed)
    warnings = [*inputs.warnings, *aircraft_suggestion(plan.models, flags, inputs.dt)]
    meta["health"] = health_record(est, inputs.dt, warnings=warnings,
                                   disagreeing=[*log_findings(plan.log), *_reference_warnings(
                                       q_out, getattr(plan.log, "reference_quaternion", None))])
    return est


def _config_record(config: FilterConfig) -> dict[str, Any]:
    """A configuration as the result's ``metadata['config']`` records it."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in config.__dict__.items()}


def euler_of(q: np.ndarray, block: int = 1 << 14) -> np.ndarray:
    """:func:`~dualarc.attitude.quat_to_euler` (``unit=True``) of an estimate's quaternions
    (B, N, 4), ``block`` samples at a time into one (B, N, 3) array: the same angles (each
    row its own), without the full-length temporaries (about 57 bytes per sample at once;
    16,384 samples a block keep them in the cache: 8.9 ms for 200,000 samples against 11.2
    with 65,536, measured on the 2-core KVM guest)."""
    out = np.empty((*q.shape[:-1], 3))
    for s0 in range(0, q.shape[1], block):
        quat_to_euler(q[:, s0 : s0 + block], unit=True, out=out[:, s0 : s0 + block])
    return out


#: A batch with fewer samples in all runs together runs in one thread.
THREAD_MIN_SAMPLES = 200_000


def _run_threads(x0, P0, n, cfg, dt, gyro, f, columns, diag_only, outs) -> np.ndarray:
    """:func:`.filter_kernel.run` over the batch, the runs split into one contiguous slice per
    core and run in threads (the compiled loop releases the GIL); each run is independent, so
    the numbers do not depend on the split."""
    b = gyro.shape[0]

    def call(lo: int, hi: int) -> np.ndarray:
        sl = slice(lo, hi)
        return K.run_batch(x0[sl], P0[sl], n, cfg, dt, gyro[sl], f[sl], *columns.runs(sl),
                           diag_only,
                     *(o[sl] for o in outs), K.workspace())

    workers = min(b, os.cpu_count() or 1)
    if workers <= 1 or b * gyro.shape[1] < THREAD_MIN_SAMPLES:
        return call(0, b)
    edges = np.linspace(0, b, workers + 1).round().astype(int)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=workers) as pool:
        parts = list(pool.map(call, edges[:-1], edges[1:]))
    return np.concatenate(parts)


class _Slicer:
    """A long log's model inputs slice by slice for :func:`estimate_to_disk`: the statistics
    of the whole log first (median interval, peak rate: one pass in blocks), then per slice
    the screened gyro and specific force and every model's arrays, each model's causal state
    carried from the previous slice of the same run (``carries``), so that the slices hold
    exactly the numbers of the one-shot :func:`_inputs`."""

    def __init__(self, log: Any, models: tuple[MeasurementModel, ...], config: FilterConfig):
        from .models import BLOCK

        check_claims(models)
        self.log, self.models, self.config = log, models, config
        self.t = as_array("log.time", log.time, ndim=1)
        self.gyro = sliceable(log.gyro)  # an array, or a field read block by block
        self.b, self.n = self.gyro.shape[:2]
        if self.n > 1:
            d = np.diff(self.t)
            self.dt = float(np.median(d, overwrite_input=True))
            del d
        else:
            self.dt = 0.01
        self.need = max(3, round(FROZEN_TIME / self.dt))
        self.clip = clip_level(lambda: (self.gyro[:, s0 : s0 + BLOCK]
                                        for s0 in range(0, self.n, BLOCK)))
        self.g = gravity_of(log, config)
        self.f, self.f_std, self.m = _specific_force(log, convert=False)

    def fresh(self) -> list[dict[str, Any]]:
        """Empty carried states, one per model (the start of a run)."""
        return [{} for _ in self.models]

    def screen(self, r: int, s0: int, s1: int):
        """Screened gyro, specific force and fault flags of run ``r``, samples ``s0:s1``:
        :func:`screen_inputs` on the slice with ``need`` samples of context on each side
        (a frozen or dead stretch is decided within that many samples, a spike or a
        saturated pair by its neighbours), so the flags are those of the whole log."""
        w0, w1 = max(0, s0 - self.need), min(self.n, s1 + self.need)
        g = np.ascontiguousarray(self.gyro[r : r + 1, w0:w1], dtype=float)
        fa = np.ascontiguousarray(self.f[r : r + 1, w0:w1], dtype=float)
        flags = np.zeros((1, w1 - w0), dtype=np.int64)
        _screen_loop(kernel_input(g), kernel_input(fa), self.need, self.clip, SPIKE_JUMP,
                     SPIKE_LIMIT, GYRO_SPIKE_JUMP, flags)
        lo, hi = s0 - w0, s1 - w0
        g, fa, flags = g[:, lo:hi], fa[:, lo:hi], np.ascontiguousarray(flags[:, lo:hi])
        if self.n > 1:
            d = np.diff(self.t[max(0, s0 - 1) : s1])
            gap = d > GAP_FACTOR * self.dt
            flags[0, (1 if s0 == 0 else 0):] |= np.where(gap, L.F_TIME_GAP, 0)
        return _screened(g, fa, flags)

    def level(self, k: int, block: int) -> tuple[np.ndarray, np.ndarray]:
        """:func:`level_window` of the whole log: the first ``k`` samples, then (a run whose
        specific force begins later) ``block`` samples at a time until it begins."""
        f0 = np.full((self.b, 3), np.nan)
        start = np.full(self.b, -1)
        for r in range(self.b):
            s0 = 0
            while s0 < self.n:
                s1 = min(self.n, s0 + (k if s0 == 0 else max(block, k)))
                w = self.screen(r, s0, min(self.n, s1 + k))[1]
                fr, first = level_window(w, k)
                if 0 <= first[0] < s1 - s0:  # its whole window lies in w
                    f0[r], start[r] = fr[0], first[0] + s0
                    break
                s0 = s1
        return f0, start

    def inputs(self, runs: range, s0: int, s1: int,
               carries: list[list[dict[str, Any]]]) -> KernelInputs:
        """Model inputs of runs ``runs`` (contiguous), samples ``s0:s1``; ``carries[i][j]``:
        model ``j``'s state for the ``i``-th of those runs (updated)."""
        parts = [self.screen(r, s0, s1) for r in runs]
        gyro = parts[0][0] if len(parts) == 1 else np.concatenate([p[0] for p in parts])
        f = parts[0][1] if len(parts) == 1 else np.concatenate([p[1] for p in parts])
        faults = parts[0][2] if len(parts) == 1 else np.concatenate([p[2] for p in parts])
        inputs = KernelInputs(b=len(runs), n_samples=s1 - s0, dt=self.dt, gravity=self.g,
                              gyro=gyro, f=f, cfg=config_vector(self.log, self.config,
                                                                 self.dt, self.g),
                              f_std=self.f_std, start=s0,
                              runs=slice(runs.start, runs.stop), log_shape=(self.b, self.n))
        put_faults(inputs, faults)
        for j, model in enumerate(self.models):
            if len(runs) == 1:
                inputs.carry = carries[0][j]
            else:  # several runs (the head of the log only): a fresh state each
                inputs.carry = {}
            model.prepare(self.log, inputs)
        inputs.carry = {}
        inputs.notes.append(f"specific force from {self.m} accelerometer(s)")
        return inputs


def can_start(inputs: KernelInputs) -> bool:
    """Whether a run's first slice holds a finite value of every gyro and specific-force
    channel and a complete specific-force row: where the models' low-passes start."""
    g, f = inputs.gyro, inputs.f
    return bool(np.all(np.any(np.isfinite(g), axis=1)) and np.all(np.any(np.isfinite(f), axis=1))
                and np.all(np.any(np.all(np.isfinite(f), axis=-1), axis=1)))


_DISK_FILES = {"quaternion": (np.float64, 4), "euler": (np.float64, 3),
               "bias": (np.float64, 3), "std": (np.float32, None), "nis": (np.float32, K.N_NIS),
               "flags": (np.uint32, 0)}
"""The files :func:`estimate_to_disk` writes: name -> (dtype, width); a width of None is the
number of states, 0 a (B, N) file."""

#: What :func:`estimate_to_disk` writes with ``dtypes="full"`` (the dtypes of
#: :func:`estimate`'s result): float64 sigmas and NIS, int64 flags, and the INS's velocity (9
#: or more states) and accelerometer bias (12).
_FULL_FILES = {**_DISK_FILES, "std": (np.float64, None), "nis": (np.float64, K.N_NIS),
               "flags": (np.int64, 0)}
DISK_DTYPES = ("compact", "full")
#: The optional files: the whole covariance (B, N, n, n) and the innovations (B, N,
#: :data:`.filter_kernel.N_INNOV`), float64 as :func:`estimate` keeps them.
_KEPT_FILES = {"covariance": (np.float64, -1), "innovations": (np.float64, K.N_INNOV)}
#: Samples of a chunk with ``covariance="full"``: at most this many covariance values
#: (2**21: 16 MiB of float64) in the chunk's buffer, whatever the chunk asked for.
FULL_COVARIANCE_VALUES = 1 << 21


@dataclass(frozen=True)
class _Kept:
    """What :func:`estimate_to_disk` writes: its ``dtypes`` (:data:`DISK_DTYPES`) and, beside
    the sigmas, ``covariance`` ``"diag"`` or ``"full"`` (the whole covariance),
    ``innovations`` (every observation's innovation)."""

    covariance: str = "diag"
    innovations: bool = False
    dtypes: str = "compact"

    @property
    def full(self) -> bool:
        return self.covariance == "full"

    def checked(self) -> _Kept:
        """This, its ``covariance`` and ``dtypes`` checked and ``innovations`` a bool."""
        return _Kept(choice("covariance", self.covariance, ("full", "diag")),
                     bool(self.innovations), choice("dtypes", self.dtypes, DISK_DTYPES))


#: What :func:`estimate_to_disk`'s ``keep`` may name.
KEEP_FILES = ("covariance", "innovations")


def _kept_of(keep: Any, dtypes: str) -> _Kept:
    """``keep`` (a sequence of :data:`KEEP_FILES`) and ``dtypes`` as a :class:`_Kept`."""
    names = (keep,) if isinstance(keep, str) else tuple(keep)
    bad = [k for k in names if k not in KEEP_FILES]
    if bad:
        raise ValueError(f"argument 'keep' must name files of {KEEP_FILES}; got {keep!r}")
    return _Kept("full" if "covariance" in names else "diag", "innovations" in names, dtypes)


def _disk_files(n: int, kept: _Kept = _Kept()) -> dict[str, tuple[Any, Any]]:
    """The files of :func:`estimate_to_disk` for ``n`` states and ``kept``."""
    dtypes = kept.dtypes
    files = dict(_DISK_FILES if dtypes == "compact" else _FULL_FILES)
    if dtypes == "full" and n >= 9:
        files["velocity"] = (np.float64, 3)
    if dtypes == "full" and n >= 12:
        files["accel_bias"] = (np.float64, 3)
    if kept.full:
        files["covariance"] = _KEPT_FILES["covariance"]
    if kept.innovations:
        files["innovations"] = _KEPT_FILES["innovations"]
    return files


def _checked_chunk(folder: Any, chunk: Any) -> int:
    """``chunk`` as an int, after refusing a ``folder`` that holds estimate files already."""
    if any((folder / f"{k}.npy").exists() for k in (*_DISK_FILES, *_KEPT_FILES, "velocity",
                                                     "accel_bias")):
        raise FileExistsError(f"argument 'folder': {folder} already holds estimate files; "
                              "choose an empty folder")
    if isinstance(chunk, bool) or not (isinstance(chunk, (int, np.integer)) and chunk >= 1):
        raise ValueError(f"argument 'chunk' must be a positive integer; got {chunk!r}")
    return int(chunk)


def _open_estimate_files(folder: Any, b: int, n_s: int, n: int, files: dict
                         ) -> dict[str, tuple[Any, Any]]:
    """``folder`` created and one ``.npy`` file per entry of ``files`` (:func:`_disk_files`;
    a width of -1 is an (n, n) matrix per sample) opened with its header written: name ->
    (open file, dtype); the caller closes them."""
    folder.mkdir(parents=True, exist_ok=True)
    handles = {}
    for name, (dtype, width) in files.items():
        shape = ((b, n_s) if width == 0 else (b, n_s, n, n) if width == -1 else
                 (b, n_s, n if width is None else width))
        fh = open(folder / f"{name}.npy", "wb")  # closed by the caller
        np.lib.format.write_array_header_1_0(fh, {"descr": np.lib.format.dtype_to_descr(
            np.dtype(dtype)), "fortran_order": False, "shape": shape})
        handles[name] = (fh, dtype)
    return handles


class _ChunkBuffers:
    """The kernel's output buffers for one chunk of one run (``m`` samples, ``n`` states;
    the whole covariance and the innovations as ``kept`` asks)."""

    def __init__(self, m: int, n: int, kept: _Kept = _Kept()):
        self.n, self.kept = n, kept
        self.q, self.b = np.empty((1, m, 4)), np.empty((1, m, 3))
        self.v = np.empty((1, m if n >= 9 else 0, 3))
        self.ba = np.empty_like(self.v)
        self.P = np.empty((1, m, n, n if kept.full else 1))
        self.innov = np.empty((1, m if kept.innovations else 0, K.N_INNOV))
        self.nis = np.empty((1, m, K.N_NIS))
        self.fl = np.empty((1, m), dtype=np.int64)

    def fit(self, m: int) -> _ChunkBuffers:
        """These buffers, or new ones of ``m`` samples where they hold fewer."""
        return self if m <= self.q.shape[1] else _ChunkBuffers(m, self.n, self.kept)


def _chunk_inputs(sl: _Slicer, r: int, s0: int, s1: int, carries: list):
    """The inputs of samples ``s0:s1`` of run ``r``, with the carries they leave; a first chunk
    whose inputs are missing throughout is doubled (fresh carries) until they can start, so that
    every low-pass starts on its first finite sample as in one run.  Returns (inputs, s1,
    carries)."""
    inputs = sl.inputs(range(r, r + 1), s0, s1, carries)
    while s0 == 0 and s1 < sl.n and not can_start(inputs):
        s1 = min(sl.n, 2 * s1)
        carries = [sl.fresh()]
        inputs = sl.inputs(range(r, r + 1), s0, s1, carries)
    return inputs, s1, carries


def _run_chunk(inputs: KernelInputs, x: np.ndarray, P: np.ndarray, t: np.ndarray, s0: int,
               s1: int, buf: _ChunkBuffers, ws: Any):
    """The filter over samples ``s0:s1`` of one run (``x`` and ``P`` carried in place).
    Returns the kernel's status and the views of ``buf`` by name (quaternion, bias, velocity,
    accel_bias, P, nis, flags), the flags with the inputs' faults."""
    m = s1 - s0
    columns = kernel_columns(inputs)
    dt = np.diff(t[max(0, s0 - 1) : s1])
    if s0 == 0:
        dt = np.concatenate([[0.0], dt])
    out = {"quaternion": buf.q[:, :m], "bias": buf.b[:, :m], "velocity": buf.v[:, :m],
           "accel_bias": buf.ba[:, :m], "P": buf.P[:, :m], "innovations": buf.innov[:, :m],
           "nis": buf.nis[:, :m], "flags": buf.fl[:, :m]}
    out["flags"][...] = 0
    st = K.run_batch(x, P, buf.n, inputs.cfg, dt, inputs.gyro, inputs.f,
                     *columns.runs(slice(None)), not buf.kept.full, out["quaternion"],
                     out["bias"], out["velocity"], out["accel_bias"], out["P"],
                     out["innovations"], out["nis"], out["flags"], ws)
    out["flags"] |= inputs.faults
    return st, out


def _add_nis(nis_sum: dict, r: int, nis: np.ndarray, fl: np.ndarray) -> None:
    """Add one chunk of run ``r`` to the (sum, count) of every health source's NIS."""
    for _, (used, _g, slot, _w) in L.SLOTS.health_sources().items():
        v = nis[0, :, slot]
        sel = np.isfinite(v) & ((fl[0] & used) > 0)
        s_, c_ = nis_sum.get((r, slot), (0.0, 0))
        nis_sum[(r, slot)] = (s_ + float(v[sel].sum()), c_ + int(sel.sum()))


def _write_chunk(handles: dict, outputs: dict, considered: float) -> None:
    """Append one chunk's outputs to the files of ``handles`` (the sigmas from the variances
    or the whole covariance's diagonal, the considered tilt variance added, the Euler angles
    from the quaternions, as :func:`estimate` takes them)."""
    P = outputs["P"]
    add_tilt_variance(outputs["quaternion"], P, considered)
    for name, (fh, dtype) in handles.items():
        if name == "euler":
            arr = quat_to_euler(outputs["quaternion"], unit=True)
        elif name == "std":
            var = P[..., 0] if P.shape[-1] == 1 else np.einsum("bnii->bni", P)
            arr = np.sqrt(np.maximum(var, 0.0))
        elif name == "covariance":
            arr = P
        else:
            arr = outputs[name]
        fh.write(np.ascontiguousarray(arr, dtype=dtype).tobytes())


def _filter_to_files(sl: _Slicer, x0: np.ndarray, P0: np.ndarray, n: int, chunk: int,
                     handles: dict, kept: _Kept = _Kept(), considered: float = 0.0):
    """Every run, chunk by chunk, its outputs appended to ``handles`` (``considered``: the
    tilt variance added to the reported covariance).  Returns (status, flags, NIS sums by
    (run, slot))."""
    b, n_s = sl.b, sl.n
    status = np.full(b, -1, dtype=np.int64)
    flags_all = np.zeros((b, n_s), dtype=np.uint32)
    nis_sum: dict[tuple[int, int], tuple[float, int]] = {}
    ws = K.workspace()
    buf = _ChunkBuffers(min(chunk, n_s), n, kept)
    for r in range(b):  # run by run: each run's samples are contiguous in the files
        x = np.ascontiguousarray(x0[r : r + 1])
        P = np.ascontiguousarray(P0[r : r + 1])
        carries = [sl.fresh()]
        s0 = 0
        while s0 < n_s:
            inputs, s1, carries = _chunk_inputs(sl, r, s0, min(n_s, s0 + chunk), carries)
            buf = buf.fit(s1 - s0)
            if inputs.n_states != n:
                raise RuntimeError("the models changed the number of states between chunks")
            st, outputs = _run_chunk(inputs, x, P, sl.t, s0, s1, buf, ws)
            del inputs  # before the next chunk's inputs are prepared
            if status[r] < 0 and st[0] >= 0:
                status[r] = st[0] + s0
            flags_all[r, s0:s1] = outputs["flags"][0]
            _add_nis(nis_sum, r, outputs["nis"], outputs["flags"])
            _write_chunk(handles, outputs, considered)
            s0 = s1
    return status, flags_all, nis_sum


def _disk_start(log: Any, sl: _Slicer, config: FilterConfig,
                models: tuple[MeasurementModel, ...], initial: Any, initial_bias: Any,
                chunk: int):
    """The inputs of the first samples (0.1 s) of every run and the initial state taken from
    them, as :func:`estimate` takes it.  Returns (head inputs, x0, P0, heading_from)."""
    b, n_s = sl.b, sl.n
    head = sl.inputs(range(b), 0, min(n_s, max(3, min(n_s, round(0.1 / sl.dt)))),
                     [sl.fresh() for _ in range(b)])
    y_vel = None if head.get(COL_VEL_Y) is None else sliceable(log.gnss_velocity)
    x0, P0, heading_from = initial_conditions(
        log, head, config, models, initial, initial_bias, y_vel=y_vel,
        level=None if initial is not None else sl.level(level_samples(head), chunk))
    return head, x0, P0, heading_from


def _disk_proxy(t: np.ndarray, head: KernelInputs, n: int, flags: np.ndarray,
                status: np.ndarray) -> AttitudeEstimate:
    """An estimate holding no samples but the flags and status, for :func:`health_record`."""
    b = flags.shape[0]
    label = " + ".join(head.labels)
    if head.truth_fed:
        label = f"{TRUTH_FED} {label}"
    return AttitudeEstimate(
        time=t, quaternion=np.empty((b, 0, 4)), euler=np.empty((b, 0, 3)),
        bias=np.empty((b, 0, 3)), velocity=None, covariance=None, std=np.empty((b, 0, n)),
        innovations=None, nis=np.empty((b, 0, K.N_NIS)), flags=flags, status=status,
        label=f"filter: {label}", metadata={})


def estimate_to_disk(log: Any, folder, *models: MeasurementModel,
                     config: FilterConfig | None = None, initial=None, initial_bias=None,
                     chunk: int = CHUNK, dtypes: str = "compact",
                     keep: tuple[str, ...] = ()) -> dict[str, Any]:
    """:func:`estimate` for a log too long to keep in memory whole: the models prepare their
    per-sample inputs and the filter runs ``chunk`` samples at a time, run by run, every causal
    state carried across (the models' low-passes and detectors, the filter's state: the same
    numbers as one run), and the outputs are appended to ``.npy`` files in ``folder``
    (created; one that holds them already is refused): ``quaternion`` (B, N, 4), ``euler``
    (B, N, 3, rad), ``bias`` (B, N, 3), ``std`` (B, N, n, float32), ``nis`` (B, N,
    :data:`.filter_kernel.N_NIS`, float32) and ``flags`` (B, N, uint32: the flag bits reach
    2**31).  ``dtypes="full"`` writes the dtypes of :func:`estimate`'s result instead
    (``std`` and ``nis`` float64, ``flags`` int64) and, for the INS, ``velocity`` (B, N, 3;
    9 or more states) and ``accel_bias`` (B, N, 3; 12 states): what :func:`estimate` maps
    for a long log.  ``keep`` (of :data:`KEEP_FILES`): ``"covariance"`` also writes the whole
    covariance, ``covariance`` (B, N, n, n, float64; a chunk then holds at most
    :data:`FULL_COVARIANCE_VALUES` of its values), and ``"innovations"`` every observation's
    innovation, ``innovations`` (B, N, :data:`.filter_kernel.N_INNOV`, float64), as
    :func:`estimate` keeps them with ``covariance="full"`` and ``innovations=True``.

    Memory beyond the log itself: one chunk of inputs and outputs (about 450 bytes per
    sample of ``chunk``: 30 MB at the default), the flags (4 bytes per sample) and, before the
    loop, one float per sample for the median interval; a log of an accelerometer array
    combines its accelerometers chunk by chunk too
    (:class:`.specific_force.SlicedSpecificForce`; its noise std keeps 8 bytes per sample
    whose sensors are not all valid).  Measured per path on 10 million samples in
    ``docs/reliability.md`` ("Long logs"; ``benchmarks/bench_memory.py``,
    ``benchmarks/bench_long_log.py``).  Statistics of the whole log (the median interval, the
    peak rate, the first GNSS fix) are taken in a first pass; the models' causal states
    (``KernelInputs.carry``) cross the chunks; a run whose inputs are missing for longer than
    a chunk at its start gets a longer first chunk (the low-passes start on the first finite
    sample, as in one run).

    ``log`` may be a :class:`~dualarc.sensors.log.BlockSensorLog` (a long recorded log whose
    fields are read from their file as the chunks slice them; nothing of it is converted
    whole).

    Returns the metadata :func:`estimate` puts on its result (label, models, health, ...); the
    arrays open with ``numpy.load(path, mmap_mode='r')``."""
    return _estimate_files(log, folder, models, config, initial, initial_bias, chunk,
                           _kept_of(keep, dtypes)).meta


@dataclass(frozen=True)
class _DiskRun:
    """What :func:`_estimate_files` leaves: the metadata of :func:`estimate_to_disk`, the
    status (B,), the time (N,), the checked configuration, whether the truth fed it."""

    meta: dict[str, Any]
    status: np.ndarray
    time: np.ndarray
    config: FilterConfig
    truth_fed: bool


def _estimate_files(log: Any, folder: Any, models: tuple[MeasurementModel, ...],
                    config: FilterConfig | None, initial: Any, initial_bias: Any, chunk: Any,
                    kept: _Kept = _Kept()) -> _DiskRun:
    """:func:`estimate_to_disk`; returns its metadata with the status, time, configuration
    and provenance of the run."""
    from pathlib import Path

    folder = Path(folder)
    kept = kept.checked()
    chunk = _checked_chunk(folder, chunk)
    _check_length(log)
    config = checked_config(config, log)
    if not models:
        models = default_models(log)
    sl = _Slicer(log, tuple(models), config)
    b, n_s, t = sl.b, sl.n, sl.t
    head, x0, P0, heading_from = _disk_start(log, sl, config, tuple(models), initial,
                                             initial_bias, chunk)
    n = head.n_states
    files = _disk_files(n, kept)
    if kept.full:
        chunk = max(1, min(chunk, FULL_COVARIANCE_VALUES // (n * n)))
    handles = _open_estimate_files(folder, b, n_s, n, files)
    var = tilt_variance(tuple(models), combined_accel_bias(config, log, sl.f_std), sl.g)
    try:
        status, flags_all, nis_sum = _filter_to_files(sl, x0, P0, n, chunk, handles, kept,
                                                      var)
    finally:
        for fh, _ in handles.values():
            fh.close()
    proxy = _disk_proxy(t, head, n, flags_all, status)
    warnings = [*head.warnings, *aircraft_suggestion(tuple(models), flags_all, sl.dt)]
    meta = {
        "estimator": "dualarc.estimators.filter (chunked, to disk)",
        "label": proxy.label, "folder": str(folder), "files": [f"{k}.npy" for k in files],
        "models": [type(m).__name__ for m in models], "gravity_m_s2": sl.g,
        "gyro_sample": _gyro_sample(log, config), "n_states": n, "heading_from": heading_from,
        "notes": head.notes, "chunk": chunk,
        "failed_runs": [int(i) for i in np.flatnonzero(status >= 0)],
        "considered": considered_record(var, config.accel_bias_sigma),
        "health": health_record(proxy, sl.dt, nis_sums=nis_sum, warnings=warnings,
                                disagreeing=[*log_findings(log),
                                             *_reference_warnings_on_disk(folder, log, n_s)]),
    }
    return _DiskRun(meta=meta, status=status, time=t, config=config,
                    truth_fed=head.truth_fed)


def estimate_arrays(gyro, accel, *models: MeasurementModel, rate_hz: float | None = None,
                    time=None, config: FilterConfig | None = None, initial=None,
                    initial_bias=None, **log_fields: Any) -> AttitudeEstimate:
    """:func:`estimate` on one recording given as plain arrays, as ``vqf``, ``imufusion`` and
    ``ahrs`` take it: ``gyro`` (N, 3) rad/s, ``accel`` (N, 3) m/s^2 (specific force), and
    either ``rate_hz`` or ``time`` (N,) s.  Other :class:`~dualarc.sensors.log.SensorLog`
    fields (``gnss_velocity`` (N, 3), ``airspeed`` (N,), ..., ``metadata``) may be given as
    keywords.  The result is batch first with one run (``est.quaternion[0]`` is (N, 4))."""
    from ..sensors.log import SensorLog

    log = SensorLog.from_arrays(gyro, accel, rate_hz=rate_hz, time=time, **log_fields)
    return estimate(log, *models, config=config, initial=initial, initial_bias=initial_bias)


#: Fraction of missing gyro or accelerometer samples above which a run is ``degraded``.
MISSING_DEGRADES = 0.05


def _held_gyro(f: np.ndarray, time: np.ndarray) -> dict[str, Any] | None:
    """The stretches of one run's flags ``f`` where the gyro was missing (NaN: held by the
    filter), the frozen and spike samples left out (they are faults of their own): their
    number, the longest (s, the time from its last reading to the next, over which the rate
    was held) and when it began; ``None`` where there is none."""
    held = ((f & L.F_GYRO_HELD) > 0) & ((f & (L.F_GYRO_FROZEN | L.F_GYRO_SPIKE)) == 0)
    idx = np.flatnonzero(held)
    if not idx.size:
        return None
    cut = np.flatnonzero(np.diff(idx) > 1)
    first = idx[np.concatenate([[0], cut + 1])]
    last = idx[np.concatenate([cut, [idx.size - 1]])]
    # held from the reading before the stretch to the one after it
    t0 = time[np.maximum(first - 1, 0)]
    t1 = time[np.minimum(last + 1, time.size - 1)]
    k = int(np.argmax(t1 - t0))
    return {"stretches": int(first.size), "longest_s": float(t1[k] - t0[k]),
            "longest_at_s": float(time[first[k]])}


def health_record(est: AttitudeEstimate, dt: float,
                  nis_sums: dict[tuple[int, int], tuple[float, int]] | None = None,
                  warnings: list[str] | None = None,
                  disagreeing: list[str] | None = None) -> dict[str, Any]:
    """Per-run health of an estimate: fraction of samples at rest, in a detected turn, of each
    source used and gated, the mean NIS of each source (against its chi-square(3) 95 % band
    for that many samples where the source's noise is white: GNSS velocity, direct vectors;
    the low-passed gravity observation is correlated by design, its variance is the
    white-equivalent, so its NIS sits far below 3),
    re-alignments with the times of the first ones, clipped-bias and missing-input samples,
    failures, the gyro's missing stretches (``gyro_held``: the rate held over them), each
    model's events (``SLOTS.health_event``: the gravity model's persistent innovations, the
    magnetometer's heading inconsistent with the gyro; their samples, episodes and first
    times), and a ``verdict``: ``ok``, ``degraded`` (a source gated on more than 5 % of its
    samples, the gyro or the accelerometer missing on more than ``MISSING_DEGRADES`` of them,
    the gyro missing for longer than ``MAX_TOLERATED_GAP`` at a stretch, re-alignments, a
    clipped bias, an event, or a fault) or ``failed``.  ``warnings``: what the user
    must see (a likely frame or sign error at the start), kept in the record's ``warnings``;
    ``disagreeing``: warnings that the estimate disagrees with the log's own reference
    attitude, or that the log itself does (rows missing: :func:`log_findings`), which also
    make the verdict ``degraded``."""
    names = L.SLOTS.health_sources()  # each model's, as it declares them
    runs = [_run_health(est, i, names, nis_sums) for i in range(est.flags.shape[0])]
    worst = ("failed" if any(r["verdict"] == "failed" for r in runs) else
             "degraded" if any(r["verdict"] == "degraded" for r in runs) or disagreeing
             else "ok")
    record: dict[str, Any] = {"verdict": worst, "runs": runs}
    if warnings or disagreeing:
        record["warnings"] = [*(warnings or []), *(disagreeing or [])]
    return record


def _run_health(est: AttitudeEstimate, i: int, names: dict,
                nis_sums: dict[tuple[int, int], tuple[float, int]] | None) -> dict[str, Any]:
    """The health record of run ``i`` of ``est`` (see :func:`health_record`)."""
    f = est.flags[i]
    n = f.size
    # every bit any sample carries: a bit no sample carries needs no pass over the flags
    seen = _Seen(f)
    rec: dict[str, Any] = {}
    for key, (bit, when) in L.SLOTS.fractions.items():
        if when == 0 or seen.any(when):
            rec[key] = seen.count(bit) / n
    degraded: list[str] = []
    for name, (used, gated, slot, white) in names.items():
        source = _source_health(est, i, used, gated, slot, white, nis_sums, seen)
        if source is None:
            continue
        rec[name] = source
        if source["gated_fraction"] > 0.05:
            share = 100 * source["gated"] / (source["used"] + source["gated"])
            degraded.append(f"{name} gated on {share:.0f} % of its samples")
    _missing_health(rec, degraded, f, est.time, seen)
    _event_health(rec, degraded, f, est.time, seen)
    rec["faults"] = _fault_health(degraded, f, est.time, seen)
    failed = int(est.status[i]) >= 0
    rec["failed_at_s"] = float(est.time[int(est.status[i])]) if failed else None
    rec["verdict"] = "failed" if failed else ("degraded" if degraded else "ok")
    rec["reasons"] = degraded if not failed else ["non-finite state or covariance"]
    rec["samples"] = n
    return rec


class _Seen:
    """One run's flags (N,) with the bits any of its samples carries (one pass): what a bit
    that no sample carries counts (nothing) is known without another pass."""

    def __init__(self, f: np.ndarray) -> None:
        self.f = f
        self.bits = int(np.bitwise_or.reduce(f)) if f.size else 0

    def any(self, bits: int) -> bool:
        """Whether a sample carries any of ``bits``."""
        return bool(self.bits & bits)

    def count(self, bit: int) -> int:
        """The samples that carry ``bit`` (or any of several bits)."""
        return int(np.count_nonzero(self.f & bit)) if self.bits & bit else 0

    def where(self, bit: int) -> np.ndarray:
        """The indices of the samples that carry ``bit``."""
        return np.flatnonzero(self.f & bit) if self.bits & bit else np.empty(0, np.int64)


def _source_health(est: AttitudeEstimate, i: int, used: int, gated: int, slot: int,
                   white: bool, nis_sums: dict[tuple[int, int], tuple[float, int]] | None,
                   seen: _Seen | None = None) -> dict[str, Any] | None:
    """One source's samples used and gated and its mean NIS (with the chi-square band of a
    white source) in run ``i``; None for a source it never saw.  ``seen``: the run's
    :class:`_Seen` (made here when not given)."""
    f = est.flags[i]
    seen = _Seen(f) if seen is None else seen
    nu = seen.count(used)
    ng = seen.count(gated)
    if nu + ng == 0:
        return None
    if nis_sums is not None:
        total, count = nis_sums.get((i, slot), (0.0, 0))
    else:
        vals = est.nis[i, :, slot]
        vals = vals[np.isfinite(vals) & ((f & used) > 0)]
        total, count = float(np.sum(vals)), int(vals.size)
    mean = total / count if count else None
    lo, hi = (chi2.ppf([0.025, 0.975], 3 * count) / max(count, 1)
              if count and white else (None, None))
    return {"used": nu, "gated": ng, "gated_fraction": ng / (nu + ng), "mean_nis": mean,
            "nis_band_95": None if lo is None else [float(lo), float(hi)]}


def _missing_health(rec: dict[str, Any], degraded: list[str], f: np.ndarray,
                    time: np.ndarray, seen: _Seen | None = None) -> None:
    """Re-alignments, clipped-bias samples and the gyro's and accelerometer's missing samples
    of one run's flags ``f`` into ``rec``, with the reasons they degrade it."""
    n = f.size
    seen = _Seen(f) if seen is None else seen
    realign = seen.where(L.F_REALIGN)
    rec["realignments"] = int(realign.size)
    rec["realignment_times_s"] = [float(time[k]) for k in realign[:10]]
    if realign.size:
        degraded.append(f"{realign.size} re-alignment(s)")
    clipped = seen.count(L.F_BIAS_CLIPPED)
    rec["bias_clipped_samples"] = clipped
    if clipped:
        degraded.append("gyro bias estimate clipped")
    rec["gyro_missing_samples"] = seen.count(L.F_GYRO_HELD)
    rec["accel_missing_samples"] = seen.count(L.F_ACC_MISSING)
    for what, key in (("gyro", "gyro_missing_samples"),
                      ("accelerometer", "accel_missing_samples")):
        if rec[key] > MISSING_DEGRADES * n:
            degraded.append(f"{what} missing on {100 * rec[key] / n:.0f} % of the samples")
    held = _held_gyro(f, time) if seen.any(L.F_GYRO_HELD) else None
    if held is not None:
        rec["gyro_held"] = held
        if held["longest_s"] > MAX_TOLERATED_GAP and not any(
                r.startswith("gyro missing on") for r in degraded):
            degraded.append(f"gyro missing for {held['longest_s']:.2f} s at t = "
                            f"{held['longest_at_s']:.3f} s (the last rate held: the "
                            "attitude is uncertain)")


def _event_health(rec: dict[str, Any], degraded: list[str], f: np.ndarray,
                  time: np.ndarray, seen: _Seen | None = None) -> None:
    """Each model's events (``SLOTS.events``) in one run's flags ``f`` into ``rec``."""
    seen = _Seen(f) if seen is None else seen
    for key, (bit, reason) in L.SLOTS.events.items():
        idx = seen.where(bit)
        if idx.size:
            starts = idx[np.concatenate([[True], np.diff(idx) > 1])]
            rec[key] = {"samples": int(idx.size), "episodes": int(starts.size),
                        "first_at_s": float(time[idx[0]]),
                        "episodes_start_s": [float(time[k]) for k in starts[:10]]}
            degraded.append(f"{reason} at t = {time[idx[0]]:.3f} s")


def _fault_health(degraded: list[str], f: np.ndarray, time: np.ndarray,
                  seen: _Seen | None = None) -> list[dict]:
    """The input faults flagged in one run's flags ``f``, with the reasons they degrade it (a
    time gap no longer than ``MAX_TOLERATED_GAP`` is recorded but does not)."""
    seen = _Seen(f) if seen is None else seen
    faults = []
    for bit in (L.F_GYRO_FROZEN, L.F_GYRO_SATURATED, L.F_GYRO_SPIKE, L.F_ACC_OUTLIER,
                L.F_ACC_FROZEN, L.F_TIME_GAP):
        idx = seen.where(bit)
        if idx.size:
            starts = idx[np.concatenate([[True], np.diff(idx) > 1])]
            rec_f = {"fault": L.FLAG_NAMES[bit], "samples": int(idx.size),
                     "first_at_s": float(time[idx[0]]),
                     "episodes_start_s": [float(time[k]) for k in starts[:10]]}
            if bit == L.F_TIME_GAP:
                longest = float(np.max(time[idx] - time[idx - 1]))
                rec_f["longest_gap_s"] = longest
                if longest <= MAX_TOLERATED_GAP:
                    faults.append(rec_f)  # recorded, but short gaps do not degrade
                    continue
            faults.append(rec_f)
            degraded.append(f"{L.FLAG_NAMES[bit].split(':')[0]} at t = {time[idx[0]]:.3f} s")
    return faults


class AttitudeFilter:
    """Streaming form of :func:`estimate` for one run: ``step`` per sample.

    Built from a log header (``metadata``, the sample interval) and the models; the detectors
    that need a window of past samples (rest, turn, the air-data derivative) run on the fly in
    :meth:`step`.  For bit-identical results with :func:`estimate` on a recorded log use
    :meth:`replay`, which prepares the models on the whole log and then steps through it.
    """

    def __init__(self, log: Any, *models: MeasurementModel, config: FilterConfig | None = None,
                 initial=None, initial_bias=None) -> None:
        if getattr(log, "n_runs", 1) != 1:
            raise ValueError("AttitudeFilter runs one log at a time; pass log.run(i)")
        self.plan = prepare(log, *models, config=config, initial=initial,
                            initial_bias=initial_bias)
        self.config = self.plan.config
        self.models = self.plan.models
        self.time = self.plan.time
        self.inputs = self.plan.inputs
        self.x = self.plan.x0[0].copy()
        self.P = np.array(self.plan.P0[0])
        self.n = self.plan.n_states
        self.ws = K.workspace()
        self.innov = np.empty(K.N_INNOV)
        self.nis = np.empty(K.N_NIS)
        self.k = 0

    def step(self) -> int:
        """Advance one recorded sample; returns its flag bits."""
        k = self.k
        if k >= self.time.size:
            raise IndexError("AttitudeFilter.step: the log has no more samples")
        inp = self.inputs
        dt = float(self.time[k] - self.time[k - 1]) if k > 0 else 0.0
        fl = K.step(self.x, self.P, self.n, inp.cfg, inp.gyro[0, k], inp.f[0, k], dt,
                    self.plan.columns.row(0, k), self.ws, self.innov, self.nis)
        self.k += 1
        return int(fl)

    def replay(self) -> np.ndarray:
        """Step through every sample; returns the quaternions (N, 4)."""
        out = np.empty((self.time.size, 4))
        while self.k < self.time.size:
            k = self.k
            self.step()
            out[k] = self.quaternion
        return out

    @property
    def quaternion(self) -> np.ndarray:
        """Current attitude, body -> NED (a view)."""
        return self.x[L.X_Q : L.X_Q + 4]

    @property
    def bias(self) -> np.ndarray:
        """Current gyro-bias estimate, rad/s (a view)."""
        return self.x[L.X_B : L.X_B + 3]

    @property
    def velocity(self) -> np.ndarray:
        """Current NED velocity, m/s (GNSS mode; a view)."""
        return self.x[L.X_V : L.X_V + 3]


def with_config(config: FilterConfig | None = None, **changes: Any) -> FilterConfig:
    """A :class:`FilterConfig` with fields replaced (``with_config(gate=None)``)."""
    return replace(FilterConfig() if config is None else config, **changes)

