r"""Error models of the accelerometers and the rate gyro, and the thesis's sensor presets.

Every field is SI (m/s^2, rad/s, rad, s); the defaults are the thesis's values (Section 4.1,
Table 4.7), converted from g and deg through :mod:`dualarc.units`.

Accelerometers (each single-axis sensor ``i`` of an array, run ``b``)::

    y = (1 + s_i) * u'_i . f_i  +  b_i  +  noise_std * N        [m/s^2]

with ``f_i`` the specific force at the sensor (:mod:`dualarc.sensors.array`), ``u'_i`` the
sensing axis after a small misalignment rotation, ``s_i`` the scale-factor error and ``b_i``
the bias (all drawn once per run), then quantisation (round to a multiple of the LSB) and
saturation (clip to ``+/- saturation``; the clipped samples are flagged).

Rate gyro (axis ``j``), in the discrete simulation form of Crassidis & Junkins (``mekf.md``)::

    beta_k   = beta_{k-1} + sigma_u sqrt(dt_k) N                (rate random walk, beta_0 = 0)
    w_meas_k = (1 + s_j) w_k + b_j + slope_j (t_k - t_0) + b0_j + (beta_{k-1} + beta_k) / 2
               + sqrt(noise_std^2 + sigma_u^2 dt_k / 12) N

``noise_std`` is the per-sample white noise (``sigma_v^2 / dt`` of the continuous model: the
angle random walk is ``sigma_v = noise_std sqrt(dt)``); ``b_j`` the constant bias and
``slope_j`` its deterministic ramp (thesis: 0.2 deg/s and 0.05 deg/s/hr, Table 4.7
``beta`` and ``Gamma``); ``b0_j`` an optional random turn-on bias.  The measurement at ``t_k``
carries the random-walk bias averaged over the preceding step; the first sample carries
``beta_0``.  The true bias history returned for scoring is the bias *at* the sample times,
``b_j + slope_j (t_k - t_0) + b0_j + beta_k`` (it differs from the interval average by
``sigma_u sqrt(dt) / 2`` rms).

Random streams
--------------
Every draw comes from the ``numpy.random.Generator`` passed in; there is no global state.  The
generator is split with ``rng.spawn`` into one child per *error source*, in a fixed order, and
each child again into one stream per *sensor* (accelerometer) or *axis* (gyro):

* accelerometers: ``rng.spawn(4)`` = [white noise, bias, scale factor, misalignment], each
  ``.spawn(M)``;
* gyro: ``rng.spawn(4)`` = [white noise, rate random walk, scale factor, turn-on bias], each
  ``.spawn(3)``.

Within a stream the draws are ``(B, N)`` (noise), ``(B, N - 1)`` (random walk), ``(B,)``
(per-run constants) or ``(B, 3)`` (misalignment rotation vectors), in C order.  Consequences:
the same seed gives the identical log; switching one source off (std 0: nothing drawn) leaves
the draws of every other source unchanged; sensor ``i``'s draws do not depend on how many
sensors follow it; run ``b`` of a batch gets the same draws whatever the batch size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..units import DEG, G0, HOUR
from ..validation import as_array, choice, describe, generator, positive
from .array import AccelerometerArray

__all__ = [
    "PRESETS",
    "AccelerometerModel",
    "AccelerometerOutput",
    "GyroModel",
    "GyroOutput",
    "SensorSpec",
    "get_preset",
    "simulate_accelerometers",
    "simulate_gyro",
]

#: Thesis accelerometer noise: variance 0.000015 g^2 (Section 4.1), std 0.003873 g, in m/s^2.
THESIS_ACCEL_NOISE_STD = math.sqrt(0.000015) * G0
#: Thesis gyro white noise: variance 0.15 (deg/s)^2 (Section 4.1), std 0.3873 deg/s, in rad/s.
THESIS_GYRO_NOISE_STD = math.sqrt(0.15) * DEG
#: Thesis gyro bias: 0.2 deg/s on each axis (Section 4.1, Table 4.7 beta), rad/s.
THESIS_GYRO_BIAS = 0.2 * DEG
#: Thesis gyro bias slope: 0.05 deg/s/hr (Table 4.7 Gamma), rad/s per s.
THESIS_GYRO_BIAS_SLOPE = 0.05 * DEG / HOUR


def _nonneg(name: str, value: Any, unit: str) -> float:
    return positive(name, value, allow_zero=True, unit=unit)


def _optional_positive(name: str, value: Any, unit: str) -> float | None:
    return None if value is None else positive(name, value, unit=unit)


def _triple(name: str, value: Any, unit: str) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    if arr is None or arr.shape not in ((), (3,)) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"argument '{name}' must be a finite number or three numbers (x, y, z) in {unit}; "
            f"got {describe(value)}"
        )
    arr = np.broadcast_to(arr, (3,))
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class AccelerometerModel:
    """Errors of one kind of single-axis accelerometer (every sensor of an array shares it).

    Defaults are the thesis's (Section 4.1): white noise only.

    Attributes
    ----------
    noise_std:
        m/s^2 per sample, white Gaussian noise.  Default ``sqrt(0.000015) g`` = 0.003873 g =
        0.03798 m/s^2 (thesis: variance 0.000015 g^2).
    bias_std:
        m/s^2, standard deviation of a constant bias drawn once per run and sensor.  Default 0.
    scale_factor_std:
        dimensionless (1e-3 = 1000 ppm), standard deviation of a scale-factor error drawn once
        per run and sensor.  Default 0.
    misalignment_std:
        rad, standard deviation of each of the two components (perpendicular to the nominal
        axis) of a small rotation of the sensing axis, drawn once per run and sensor; the tilt
        angle is then Rayleigh-distributed with mean square ``2 misalignment_std^2``.  Default 0.
    saturation:
        m/s^2, full-scale range: readings are clipped to ``+/- saturation`` and the clipped
        samples flagged (e.g. ``16 g`` for the ADXL326).  Default ``None`` (no limit).
    quantisation:
        m/s^2, one LSB: readings are rounded to the nearest multiple.  Default ``None``.
    """

    noise_std: float = THESIS_ACCEL_NOISE_STD
    bias_std: float = 0.0
    scale_factor_std: float = 0.0
    misalignment_std: float = 0.0
    saturation: float | None = None
    quantisation: float | None = None

    def __post_init__(self) -> None:
        _nonneg("noise_std", self.noise_std, "m/s^2")
        _nonneg("bias_std", self.bias_std, "m/s^2")
        _nonneg("scale_factor_std", self.scale_factor_std, "(dimensionless)")
        _nonneg("misalignment_std", self.misalignment_std, "rad")
        _optional_positive("saturation", self.saturation, "m/s^2")
        _optional_positive("quantisation", self.quantisation, "m/s^2")


@dataclass(frozen=True)
class GyroModel:
    """Errors of the three-axis rate gyro (body axes).  Defaults are the thesis's.

    Attributes
    ----------
    bias:
        rad/s, constant bias ``(x, y, z)`` (a scalar is used on all three axes).  Default
        0.2 deg/s = 3.491e-3 rad/s on each axis (thesis Section 4.1, Table 4.7 ``beta``).
    bias_slope:
        rad/s per s, deterministic bias ramp ``(x, y, z)``, the bias growing as
        ``bias + bias_slope * (t - t_0)``.  Default 0.05 deg/s/hr = 2.424e-7 rad/s^2 on each
        axis (Table 4.7 ``Gamma``).
    noise_std:
        rad/s per sample, white Gaussian noise.  Default ``sqrt(0.15) deg/s`` = 0.3873 deg/s =
        6.760e-3 rad/s (thesis: variance 0.15 (deg/s)^2).  The equivalent angle random walk
        is ``sigma_v = noise_std sqrt(dt)`` (:meth:`angle_random_walk`): 6.76e-4 rad/s^0.5 at
        dt = 0.01 s, not the 1e-2 of Table 4.7 (the two do not fit together; see the
        ``"table-4.7"`` preset and docs/thesis-deviations.md, Tables).
    rate_random_walk:
        rad/s^(3/2), ``sigma_u`` of the bias random walk ``beta_dot = eta_u``.  Default 0
        (the thesis simulates a deterministic bias; its filter assumes 1e-6 or 1e-5).
    bias_std:
        rad/s, standard deviation of a random turn-on bias drawn once per run and axis, added
        to ``bias``.  Default 0 (the thesis uses a fixed bias).
    scale_factor_std:
        dimensionless, standard deviation of a scale-factor error per run and axis.  Default 0.
    saturation:
        rad/s, full-scale range (e.g. 300 deg/s for the ADXRS450).  Default ``None``.
    quantisation:
        rad/s, one LSB.  Default ``None``.
    """

    bias: tuple[float, float, float] = (THESIS_GYRO_BIAS,) * 3
    bias_slope: tuple[float, float, float] = (THESIS_GYRO_BIAS_SLOPE,) * 3
    noise_std: float = THESIS_GYRO_NOISE_STD
    rate_random_walk: float = 0.0
    bias_std: float = 0.0
    scale_factor_std: float = 0.0
    saturation: float | None = None
    quantisation: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "bias", _triple("bias", self.bias, "rad/s"))
        object.__setattr__(self, "bias_slope", _triple("bias_slope", self.bias_slope, "rad/s^2"))
        _nonneg("noise_std", self.noise_std, "rad/s")
        _nonneg("rate_random_walk", self.rate_random_walk, "rad/s^(3/2)")
        _nonneg("bias_std", self.bias_std, "rad/s")
        _nonneg("scale_factor_std", self.scale_factor_std, "(dimensionless)")
        _optional_positive("saturation", self.saturation, "rad/s")
        _optional_positive("quantisation", self.quantisation, "rad/s")

    def angle_random_walk(self, dt: float) -> float:
        """``sigma_v = noise_std sqrt(dt)`` (rad/s^0.5) at sample interval ``dt`` (s)."""
        return self.noise_std * math.sqrt(positive("dt", dt, unit="s"))

    @classmethod
    def from_angle_random_walk(cls, sigma_v: float, dt: float, **changes: Any) -> GyroModel:
        """Model whose per-sample white noise is ``sigma_v / sqrt(dt)`` (``sigma_v`` in
        rad/s^0.5, ``dt`` in s); other fields from ``changes`` or the defaults."""
        sv = positive("sigma_v", sigma_v, allow_zero=True, unit="rad/s^0.5")
        return cls(noise_std=sv / math.sqrt(positive("dt", dt, unit="s")), **changes)


@dataclass(frozen=True)
class SensorSpec:
    """A named sensor set: the accelerometer model (array and centre triad) and the gyro.

    Attributes
    ----------
    name:
        Preset name (recorded in the sensor log's metadata).
    accelerometer:
        :class:`AccelerometerModel` shared by every accelerometer.
    gyro:
        :class:`GyroModel` of the three-axis rate gyro.
    description:
        Where the numbers come from.
    """

    name: str
    accelerometer: AccelerometerModel = field(default_factory=AccelerometerModel)
    gyro: GyroModel = field(default_factory=GyroModel)
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"argument 'name' must be a non-empty string; got {self.name!r}")
        if not isinstance(self.accelerometer, AccelerometerModel):
            raise TypeError(
                "argument 'accelerometer' must be an AccelerometerModel; "
                f"got {describe(self.accelerometer)}"
            )
        if not isinstance(self.gyro, GyroModel):
            raise TypeError(f"argument 'gyro' must be a GyroModel; got {describe(self.gyro)}")


def _adx(study: str, sigma_gyro_deg_s: float, sigma_acc_g: float, note: str) -> SensorSpec:
    return SensorSpec(
        name=f"adxrs450-adxl326-{study}",
        accelerometer=AccelerometerModel(noise_std=sigma_acc_g * G0, saturation=16.0 * G0),
        gyro=GyroModel(noise_std=sigma_gyro_deg_s * DEG, saturation=300.0 * DEG),
        description=(
            f"Thesis Table 4.32, Study {study.upper()}: ADXRS450 (+/-300 deg/s) gyro noise "
            f"{sigma_gyro_deg_s} deg/s, ADXL326 (+/-16 g) accelerometer noise {sigma_acc_g} g; "
            "bias 0.2 deg/s and slope 0.05 deg/s/hr kept (Section 4.4.2); saturation at the "
            f"parts' full-scale ranges.{note}"
        ),
    )


#: Named sensor sets.  Noise values are the printed standard deviations.
PRESETS: dict[str, SensorSpec] = {
    "thesis": SensorSpec(
        name="thesis",
        accelerometer=AccelerometerModel(),
        gyro=GyroModel(),
        description=(
            "Thesis Section 4.1: accelerometer noise variance 0.000015 g^2 (0.00387 g), gyro "
            "noise variance 0.15 (deg/s)^2 (0.387 deg/s), gyro bias 0.2 deg/s with slope "
            "0.05 deg/s/hr (Table 4.7)."
        ),
    ),
    "table-4.26": SensorSpec(
        name="table-4.26",
        accelerometer=AccelerometerModel(noise_std=2.0387e-4 * G0),
        gyro=GyroModel(noise_std=0.03 * DEG),
        description=(
            "Thesis Table 4.26 (alternative values of its reference [50]): accelerometer noise "
            "2.0387e-4 g, gyro noise 0.03 deg/s; bias 0.2 deg/s and slope 0.05 deg/s/hr kept "
            "(Section 4.4.1)."
        ),
    ),
    "adxrs450-adxl326-a": _adx("a", 0.1407, 0.00155, ""),
    "adxrs450-adxl326-b": _adx("b", 0.2814, 0.00310, ""),
    "adxrs450-adxl326-c": _adx(
        "c",
        0.4421,
        0.00465,
        " The printed 0.4421 deg/s is kept although the table heads the column '3 sigma' and "
        "3 x 0.1407 = 0.4221 (likely a transposed digit).",
    ),
    "table-4.7": SensorSpec(
        name="table-4.7",
        accelerometer=AccelerometerModel(),
        gyro=GyroModel.from_angle_random_walk(1e-2, 0.01, rate_random_walk=1e-6),
        description=(
            "Gyro noise of the thesis's filter tuning, Table 4.7 (non-turbulent): sigma_v = "
            "1e-2 rad/s^0.5 at dt = 0.01 s (0.1 rad/s = 5.73 deg/s per sample, 15 times the "
            "simulated 0.387 deg/s; docs/thesis-deviations.md, Tables) and sigma_u = 1e-6 "
            "rad/s^1.5; "
            "accelerometers and bias as 'thesis'.  The per-sample noise assumes dt = 0.01 s."
        ),
    ),
}


def get_preset(name: str) -> SensorSpec:
    """The preset ``name`` (case-insensitive); unknown names raise ``ValueError`` listing the
    options (``thesis``, ``table-4.26``, ``adxrs450-adxl326-a|b|c``, ``table-4.7``)."""
    return PRESETS[choice("name", name, tuple(PRESETS))]


# ----------------------------------------------------------------------------------------
# Simulation
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AccelerometerOutput:
    """What :func:`simulate_accelerometers` returns (``B`` runs, ``N`` samples, ``M`` sensors).

    Attributes
    ----------
    readings:
        ``(B, N, M)`` m/s^2, measured outputs.
    saturated:
        ``(B, N, M)`` bool, samples clipped at the full-scale range.
    bias:
        ``(B, M)`` m/s^2, the drawn constant biases.
    scale_factor:
        ``(B, M)``, the drawn scale-factor errors ``s_i`` (output gain ``1 + s_i``).
    axes:
        ``(B, M, 3)``, the actual (misaligned) unit sensing axes, body axes.
    ideal:
        ``(B, N, M)`` m/s^2, noise-free readings of the nominal geometry.
    """

    readings: np.ndarray
    saturated: np.ndarray
    bias: np.ndarray
    scale_factor: np.ndarray
    axes: np.ndarray
    ideal: np.ndarray


@dataclass(frozen=True)
class GyroOutput:
    """What :func:`simulate_gyro` returns.

    Attributes
    ----------
    readings:
        ``(B, N, 3)`` rad/s, measured body rates.
    bias:
        ``(B, N, 3)`` rad/s, true total bias at the sample times (constant + slope + turn-on +
        random walk), for scoring estimators.
    saturated:
        ``(B, N, 3)`` bool, clipped samples.
    scale_factor:
        ``(B, 3)``, the drawn scale-factor errors.
    """

    readings: np.ndarray
    bias: np.ndarray
    saturated: np.ndarray
    scale_factor: np.ndarray


def _finish(y: np.ndarray, quantisation: float | None, saturation: float | None):
    if quantisation is not None:
        y = np.round(y / quantisation) * quantisation
    if saturation is not None:
        sat = np.abs(y) > saturation
        y = np.clip(y, -saturation, saturation)
    else:
        sat = np.zeros(y.shape, dtype=bool)
    return y, sat


def _per_stream(children: Sequence[np.random.Generator], shape: tuple[int, ...]) -> np.ndarray:
    """Standard normals, one stream per sensor/axis, stacked on the last axis."""
    return np.stack([g.standard_normal(shape) for g in children], axis=-1)


def _batch3(name: str, value: Any) -> np.ndarray:
    arr = as_array(name, value, trailing=(3,), ndim=(2, 3))
    return arr[None] if arr.ndim == 2 else arr


def _project_runs(
    positions: np.ndarray,
    axes: np.ndarray,
    specific_force: np.ndarray,
    omega: np.ndarray,
    omega_dot: np.ndarray,
) -> np.ndarray:
    """Readings with per-run sensing axes (the misaligned sensors of
    :func:`simulate_accelerometers`): ``axes`` (B, M, 3), inputs (B, N, 3) -> (B, N, M)."""
    cross = np.cross(positions[None, :, :], axes)  # (B, M, 3)
    dot = np.einsum("mk,bmk->bm", positions, axes)
    w = omega
    return (
        np.einsum("bnk,bmk->bnm", specific_force, axes)
        + np.einsum("bnk,bmk->bnm", omega_dot, cross)
        + np.einsum("bnk,mk->bnm", w, positions) * np.einsum("bnk,bmk->bnm", w, axes)
        - np.einsum("bnk,bnk->bn", w, w)[..., None] * dot[:, None, :]
    )


def _misaligned_axes(axes: np.ndarray, nb: int, std: float,
                     stream: np.random.Generator) -> np.ndarray:
    """Each run's actual sensing axes (B, M, 3): the nominal ``axes`` (M, 3) tilted by a
    random small rotation perpendicular to each axis, ``N(0, std^2)`` per component (one
    child stream per sensor; the nominal axes when ``std`` is 0)."""
    m = axes.shape[0]
    if not std > 0.0:
        return np.broadcast_to(axes, (nb, m, 3)).copy()
    rot = _per_stream(stream.spawn(m), (nb, 3))  # (B, 3, M)
    rot = np.moveaxis(rot, -1, 1) * std  # (B, M, 3)
    u = axes[None]
    rot = rot - np.einsum("bmk,bmk->bm", rot, u)[..., None] * u  # perpendicular part
    angle = np.linalg.norm(rot, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(angle > 0.0, rot / angle, 0.0)
    # Rodrigues with k perpendicular to u: u' = u cos(a) + (k x u) sin(a)
    out = u * np.cos(angle) + np.cross(k, u) * np.sin(angle)
    out /= np.linalg.norm(out, axis=-1, keepdims=True)
    return out


def _per_sensor_draws(stream: np.random.Generator, nb: int, m: int, std: float) -> np.ndarray:
    """One ``N(0, std^2)`` draw per run and sensor (B, M), one child stream per sensor
    (zeros, nothing drawn, when ``std`` is 0)."""
    return _per_stream(stream.spawn(m), (nb,)) * std if std > 0.0 else np.zeros((nb, m))


def simulate_accelerometers(
    geometry: AccelerometerArray,
    specific_force,
    omega,
    omega_dot,
    model: AccelerometerModel,
    rng: np.random.Generator,
) -> AccelerometerOutput:
    """Measured outputs of every sensor of ``geometry`` along a motion.

    Parameters
    ----------
    geometry:
        :class:`~dualarc.sensors.array.AccelerometerArray` (``M`` sensors).
    specific_force, omega, omega_dot:
        ``(B, N, 3)`` (or ``(N, 3)`` for one run): CG specific force (m/s^2), body rates
        (rad/s) and angular acceleration (rad/s^2), body axes.
    model:
        :class:`AccelerometerModel`.
    rng:
        ``numpy.random.Generator``; split as described in the module docstring.
    """
    if not isinstance(geometry, AccelerometerArray):
        raise TypeError(
            f"argument 'geometry' must be an AccelerometerArray; got {describe(geometry)}"
        )
    if not isinstance(model, AccelerometerModel):
        raise TypeError(f"argument 'model' must be an AccelerometerModel; got {describe(model)}")
    generator("rng", rng)
    f = _batch3("specific_force", specific_force)
    w = _batch3("omega", omega)
    wd = _batch3("omega_dot", omega_dot)
    if not f.shape == w.shape == wd.shape:
        raise ValueError(
            "arguments 'specific_force', 'omega' and 'omega_dot' must have the same shape "
            f"(B, N, 3); got {f.shape}, {w.shape}, {wd.shape}"
        )
    nb, n = f.shape[:2]
    m = geometry.M
    s_noise, s_bias, s_scale, s_mis = rng.spawn(4)

    axes = _misaligned_axes(geometry.axes, nb, model.misalignment_std, s_mis)
    ideal = geometry.readings(f, w, wd)
    true = ideal if model.misalignment_std == 0.0 else _project_runs(
        geometry.positions, axes, f, w, wd
    )
    scale = _per_sensor_draws(s_scale, nb, m, model.scale_factor_std)
    bias = _per_sensor_draws(s_bias, nb, m, model.bias_std)
    y = (1.0 + scale[:, None, :]) * true + bias[:, None, :]
    if model.noise_std > 0.0:
        y = y + model.noise_std * _per_stream(s_noise.spawn(m), (nb, n))
    y, sat = _finish(y, model.quantisation, model.saturation)
    return AccelerometerOutput(
        readings=y, saturated=sat, bias=bias, scale_factor=scale, axes=axes, ideal=ideal
    )


def simulate_gyro(time, omega, model: GyroModel, rng: np.random.Generator) -> GyroOutput:
    """Measured body rates from the true ``omega`` (``(B, N, 3)`` or ``(N, 3)``, rad/s).

    ``time`` is the ``(N,)`` sample grid (s, strictly increasing); the deterministic slope is
    applied from the first sample.  See the module docstring for the model and draw order.
    """
    if not isinstance(model, GyroModel):
        raise TypeError(f"argument 'model' must be a GyroModel; got {describe(model)}")
    generator("rng", rng)
    t = as_array("time", time, ndim=1)
    w = _batch3("omega", omega)
    nb, n = w.shape[:2]
    if t.size != n:
        raise ValueError(f"argument 'time' must have N={n} samples (as 'omega'); got {t.size}")
    dts = np.diff(t)
    if np.any(dts <= 0.0):
        raise ValueError("argument 'time' must be strictly increasing")
    s_noise, s_rrw, s_scale, s_bias = rng.spawn(4)

    det = np.asarray(model.bias) + np.asarray(model.bias_slope) * (t - t[0])[:, None]  # (N, 3)
    turn_on = (
        _per_stream(s_bias.spawn(3), (nb,)) * model.bias_std
        if model.bias_std > 0.0
        else np.zeros((nb, 3))
    )
    beta = np.zeros((nb, n, 3))
    if model.rate_random_walk > 0.0 and n > 1:
        steps = _per_stream(s_rrw.spawn(3), (nb, n - 1))  # (B, N-1, 3)
        steps *= model.rate_random_walk * np.sqrt(dts)[None, :, None]
        beta[:, 1:, :] = np.cumsum(steps, axis=1)
    beta_avg = beta.copy()
    beta_avg[:, 1:, :] = 0.5 * (beta[:, 1:, :] + beta[:, :-1, :])
    scale = (
        _per_stream(s_scale.spawn(3), (nb,)) * model.scale_factor_std
        if model.scale_factor_std > 0.0
        else np.zeros((nb, 3))
    )
    const = det[None] + turn_on[:, None, :]
    y = (1.0 + scale[:, None, :]) * w + const + beta_avg
    if model.noise_std > 0.0 or model.rate_random_walk > 0.0:
        dt_k = np.concatenate([dts[:1], dts]) if n > 1 else np.zeros(1)
        std = np.sqrt(model.noise_std**2 + model.rate_random_walk**2 * dt_k / 12.0)
        if np.any(std > 0.0):
            y = y + std[None, :, None] * _per_stream(s_noise.spawn(3), (nb, n))
    y, sat = _finish(y, model.quantisation, model.saturation)
    return GyroOutput(readings=y, bias=const + beta, saturated=sat, scale_factor=scale)
