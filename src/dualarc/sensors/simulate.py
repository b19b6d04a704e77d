"""The sensor simulator: :func:`measure` turns a truth record into a sensor log.

:func:`measure` simulates, along a :class:`~dualarc.trajectory.Trajectory`, the rate gyros, the
accelerometer array (or a separate centre triad), the air data and GNSS velocity, with the
error models of :mod:`dualarc.sensors.errors`, and returns a
:class:`~dualarc.sensors.log.SensorLog` (the log format, :mod:`dualarc.sensors.log`) whose
``truth`` holds what the scoring needs.

Random streams
--------------
``rng`` is split with ``rng.spawn(5)`` into [gyro, array accelerometers, separate centre
triad, air data, GNSS], each split further as in :mod:`dualarc.sensors.errors`: the same seed
gives the same log, and switching a sensor group off leaves the others' draws unchanged.

What the log holds
------------------
``truth``, batch first: ``gyro_bias`` (B, N, 3) rad/s (true total bias at the sample times),
``gyro_scale_factor`` (B, 3), ``gyro_saturated`` (B, N, 3); ``array_ideal`` (B, N, M)
noise-free readings, ``array_bias`` (B, M), ``array_scale_factor`` (B, M), ``array_axes``
(B, M, 3) actual sensing axes; ``accel_bias``, ``accel_scale_factor``, ``accel_axes``,
``accel_saturated`` for the centre triad; and the trajectory's ``omega``, ``omega_dot``,
``specific_force``, ``quaternion``, ``euler``, ``velocity_ned``, ``velocity_body``,
``position_ned``, ``acceleration_body``, ``airspeed``, ``alpha``, ``beta``,
``gust_velocity``, ``gust_rates``.  ``metadata``: ``source``, ``units``, ``spec``,
``spec_parameters``, ``accel_noise_std`` / ``gyro_noise_std`` / ``gnss_velocity_std`` (SI),
``reference``, ``sample_rate_hz``, ``dt``, ``accel_source``, ``air_data_noise``, ``gnss``,
``rng`` (entropy and spawn key of the seed), ``streams`` and the trajectory's own
``trajectory``.

With the thesis array, ``accel`` and the array's ``cx, cy, cz`` columns are the same readings
(same noise); an estimator combining all accelerometers must count them once.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any

import numpy as np

from ..trajectory import Trajectory
from ..units import DEG
from ..validation import choice, describe, generator, positive
from .array import AccelerometerArray, thesis_array
from .errors import (
    AccelerometerModel,
    SensorSpec,
    get_preset,
    simulate_accelerometers,
    simulate_gyro,
)
from .log import UNITS, SensorLog

__all__ = ["measure"]

#: The trajectory's fields copied into the log's ``truth``.
_TRUTH_FIELDS = ("omega", "omega_dot", "specific_force", "quaternion", "euler", "velocity_ned",
                 "velocity_body", "position_ned", "acceleration_body", "airspeed", "alpha",
                 "beta", "gust_velocity", "gust_rates")


def measure(
    traj: Trajectory,
    spec: str | SensorSpec = "thesis",
    rng: np.random.Generator | None = None,
    *,
    array: AccelerometerArray | str | None = "thesis",
    air_data_noise: tuple[float, float] | None = (0.5, 0.2 * DEG),
    gnss_velocity_std: float | None = 0.1,
    gnss_rate_hz: float = 10.0,
    reference: bool = True,
) -> SensorLog:
    """Simulate the sensors along a truth record; each run of the batch gets its own noise.

    Parameters
    ----------
    traj:
        :class:`~dualarc.trajectory.Trajectory` (``B`` runs, ``N`` samples).
    spec:
        Preset name (:data:`~dualarc.sensors.errors.PRESETS`, default ``"thesis"``) or a
        :class:`~dualarc.sensors.errors.SensorSpec`.
    rng:
        ``numpy.random.Generator`` (required; its streams: the module docstring).
    array:
        ``"thesis"`` (default: :func:`~dualarc.sensors.array.thesis_array`), any
        :class:`~dualarc.sensors.array.AccelerometerArray`, or ``None`` (no array).  The log's
        ``accel`` is the array's centre triad (sensors at the origin along +x, +y, +z) where it
        has one, else a separate triad with the same error model, from its own stream.
    air_data_noise:
        ``(airspeed_std m/s, angle_std rad)`` white noise on true airspeed and on alpha and
        beta; default ``(0.5 m/s, 0.2 deg)``.  ``None``: no air data in the log.
    gnss_velocity_std, gnss_rate_hz:
        m/s, white noise on each NED velocity component (default 0.1; ``None``: no GNSS), and
        the fix rate (default 10 Hz): a fix at the first sample at or after each
        ``t_0 + j / rate``; rows between fixes are NaN.
    reference:
        Put the true attitude in ``reference_quaternion`` (``metadata['reference'] =
        'truth (simulation)'``).  ``False``: no reference.

    Returns a :class:`~dualarc.sensors.log.SensorLog` (its ``truth`` and ``metadata``: the
    module docstring).
    """
    spec, array = _checked_sensors(traj, spec, rng, array)
    air_sd, gnss_velocity_std, gnss_rate_hz = _checked_noise(
        air_data_noise, gnss_velocity_std, gnss_rate_hz, reference)
    _check_finite(traj)

    s_gyro, s_array, s_triad, s_air, s_gnss = rng.spawn(5)
    time = np.asarray(traj.time, dtype=float)
    gy = simulate_gyro(time, traj.omega, spec.gyro, s_gyro)
    truth = _truth(traj, gy)
    arr_readings, saturated, accel, accel_source = _accelerometers(
        traj, array, spec.accelerometer, (s_array, s_triad), truth)
    air = _air_data(traj, air_sd, s_air)
    gnss, gnss_meta = _gnss(traj, time, gnss_velocity_std, gnss_rate_hz, s_gnss)
    meta = _metadata(traj, spec, rng, reference=reference, accel_source=accel_source,
                     air_sd=air_sd, gnss_velocity_std=gnss_velocity_std, gnss_meta=gnss_meta)
    return SensorLog(
        time=time, gyro=gy.readings, accel=accel, array=arr_readings, geometry=array, **air,
        gnss_velocity=gnss, saturated=saturated, truth=truth, metadata=meta,
        reference_quaternion=np.array(traj.quaternion, dtype=float) if reference else None)


def _truth(traj: Trajectory, gy: Any) -> dict[str, np.ndarray]:
    """The gyro's truth (bias, scale factor, saturation) and the trajectory's fields of
    :data:`_TRUTH_FIELDS` (copies)."""
    truth: dict[str, np.ndarray] = {
        "gyro_bias": gy.bias,
        "gyro_scale_factor": gy.scale_factor,
        "gyro_saturated": gy.saturated,
    }
    for name in _TRUTH_FIELDS:
        truth[name] = np.array(getattr(traj, name), dtype=float)
    return truth


# ---------------------------------------------------------------------------------- checks


def _checked_sensors(traj: Any, spec: Any, rng: Any, array: Any
                     ) -> tuple[SensorSpec, AccelerometerArray | None]:
    """The checked sensor spec (a preset name resolved) and array; ``traj`` and ``rng``
    checked."""
    if not isinstance(traj, Trajectory):
        raise TypeError(f"argument 'traj' must be a Trajectory; got {describe(traj)}")
    if isinstance(spec, str):
        spec = get_preset(spec)
    elif not isinstance(spec, SensorSpec):
        raise TypeError(
            f"argument 'spec' must be a preset name or a SensorSpec; got {describe(spec)}"
        )
    if rng is None:
        raise TypeError(
            "argument 'rng' must be a numpy.random.Generator (e.g. numpy.random.default_rng(seed))"
            "; got None"
        )
    generator("rng", rng)
    if isinstance(array, str):
        choice("array", array, ("thesis",))
        array = thesis_array()
    elif array is not None and not isinstance(array, AccelerometerArray):
        raise TypeError(
            "argument 'array' must be 'thesis', an AccelerometerArray or None; "
            f"got {describe(array)}"
        )
    return spec, array


def _checked_noise(air_data_noise: Any, gnss_velocity_std: Any, gnss_rate_hz: Any,
                   reference: Any) -> tuple[tuple[float, float] | None, float | None, float]:
    """``((airspeed_std, angle_std) or None, gnss_velocity_std or None, gnss_rate_hz)``,
    checked; ``reference`` checked."""
    air_sd = None
    if air_data_noise is not None:
        if isinstance(air_data_noise, str) or len(tuple(air_data_noise)) != 2:
            raise ValueError(
                "argument 'air_data_noise' must be (airspeed_std m/s, angle_std rad) or None; "
                f"got {air_data_noise!r}"
            )
        sd_v = positive("air_data_noise[0]", air_data_noise[0], allow_zero=True, unit="m/s")
        sd_a = positive("air_data_noise[1]", air_data_noise[1], allow_zero=True, unit="rad")
        air_sd = (sd_v, sd_a)
    if gnss_velocity_std is not None:
        gnss_velocity_std = positive("gnss_velocity_std", gnss_velocity_std, allow_zero=True,
                                     unit="m/s")
    gnss_rate_hz = positive("gnss_rate_hz", gnss_rate_hz, unit="Hz")
    if not isinstance(reference, bool):
        raise TypeError(f"argument 'reference' must be True or False; got {describe(reference)}")
    return air_sd, gnss_velocity_std, gnss_rate_hz


def _check_finite(traj: Trajectory) -> None:
    """Reject a trajectory with non-finite values in the fields the sensors read."""
    fields_needed = ("specific_force", "omega", "omega_dot", "quaternion", "velocity_ned",
                     "airspeed", "alpha", "beta")
    bad_runs = sorted({int(b) for name in fields_needed
                       for b in np.flatnonzero(~np.all(np.isfinite(
                           getattr(traj, name).reshape(traj.n_runs, -1)), axis=1))})
    if bad_runs:
        raise ValueError(
            f"argument 'traj' has non-finite values in run(s) {bad_runs} (diverged?); measure "
            "the finite runs only, e.g. traj.run(i)"
        )


# ---------------------------------------------------------------------------------- sensors


def _accelerometers(traj: Trajectory, array: AccelerometerArray | None,
                    model: AccelerometerModel,
                    streams: tuple[np.random.Generator, np.random.Generator],
                    truth: dict[str, np.ndarray]
                    ) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray, str]:
    """``(array readings, array saturated, centre triad readings, accel_source)``; the
    array's and the triad's truth go into ``truth``.  ``streams``: (array, separate triad)."""
    s_array, s_triad = streams
    f, w, wd = traj.specific_force, traj.omega, traj.omega_dot
    arr_readings = saturated = None
    triad = array.centre_triad() if array is not None else None
    if array is not None:
        acc = simulate_accelerometers(array, f, w, wd, model, s_array)
        arr_readings, saturated = acc.readings, acc.saturated
        truth.update(array_ideal=acc.ideal, array_bias=acc.bias,
                     array_scale_factor=acc.scale_factor, array_axes=acc.axes)
    if triad is not None:
        sel = list(triad)
        accel = arr_readings[..., sel]
        truth.update(accel_bias=acc.bias[:, sel], accel_scale_factor=acc.scale_factor[:, sel],
                     accel_axes=acc.axes[:, sel], accel_saturated=acc.saturated[..., sel])
        accel_source = (f"array centre sensors {', '.join(array.names[i] for i in sel)} "
                        "(same readings as the corresponding array columns)")
    else:
        centre = thesis_array(longitudinal=False, transverse=False, centre=True)
        tri = simulate_accelerometers(centre, f, w, wd, model, s_triad)
        accel = tri.readings
        truth.update(accel_bias=tri.bias, accel_scale_factor=tri.scale_factor,
                     accel_axes=tri.axes, accel_saturated=tri.saturated)
        accel_source = "separate centre triad (own random stream)"
    return arr_readings, saturated, accel, accel_source


def _air_data(traj: Trajectory, air_sd: tuple[float, float] | None,
              stream: np.random.Generator) -> dict[str, np.ndarray | None]:
    """Airspeed, alpha and beta with white noise (all ``None`` without air data)."""
    air: dict[str, np.ndarray | None] = {"airspeed": None, "alpha": None, "beta": None}
    if air_sd is not None:
        sd_v, sd_a = air_sd
        nb, n = traj.n_runs, traj.n_samples
        g_v, g_a, g_b = stream.spawn(3)
        air["airspeed"] = traj.airspeed + sd_v * g_v.standard_normal((nb, n))
        air["alpha"] = traj.alpha + sd_a * g_a.standard_normal((nb, n))
        air["beta"] = traj.beta + sd_a * g_b.standard_normal((nb, n))
    return air


def _gnss_indices(time: np.ndarray, rate_hz: float) -> np.ndarray:
    """First sample at or after each fix time ``t_0 + j / rate``."""
    t0, t_end = float(time[0]), float(time[-1])
    dt = float(np.median(np.diff(time))) if time.size > 1 else 1.0
    n_fix = math.floor((t_end - t0) * rate_hz + 1e-9) + 1
    fix_times = t0 + np.arange(n_fix) / rate_hz
    idx = np.searchsorted(time, fix_times - 1e-6 * dt, side="left")
    return np.unique(idx[idx < time.size])


def _gnss(traj: Trajectory, time: np.ndarray, std: float | None, rate_hz: float,
          stream: np.random.Generator) -> tuple[np.ndarray | None, dict[str, Any] | None]:
    """The NED velocity fixes (NaN rows between fixes) and their metadata (``None``,
    ``None`` without GNSS)."""
    if std is None:
        return None, None
    nb, n = traj.n_runs, traj.n_samples
    fix_idx = _gnss_indices(time, rate_hz)
    comps = stream.spawn(3)
    noise = np.stack([g.standard_normal((nb, fix_idx.size)) for g in comps], axis=-1)
    gnss = np.full((nb, n, 3), np.nan)
    gnss[:, fix_idx, :] = traj.velocity_ned[:, fix_idx, :] + std * noise
    return gnss, {"velocity_std_m_s": std, "rate_hz": rate_hz, "n_fixes": int(fix_idx.size)}


# ---------------------------------------------------------------------------------- metadata


def _rng_info(rng: np.random.Generator) -> dict[str, Any] | None:
    """The bit generator, entropy and spawn key of the seed (``None`` without a seed
    sequence)."""
    seed_seq = getattr(rng.bit_generator, "seed_seq", None)
    if seed_seq is None:
        return None
    return {"bit_generator": type(rng.bit_generator).__name__,
            "entropy": getattr(seed_seq, "entropy", None),
            "spawn_key": list(getattr(seed_seq, "spawn_key", ()))}


def _metadata(traj: Trajectory, spec: SensorSpec, rng: np.random.Generator, *,
              reference: bool, accel_source: str, air_sd: tuple[float, float] | None,
              gnss_velocity_std: float | None, gnss_meta: dict[str, Any] | None
              ) -> dict[str, Any]:
    """The simulated log's metadata (see the module docstring)."""
    air_meta = None if air_sd is None else {"airspeed_std_m_s": air_sd[0],
                                            "angle_std_rad": air_sd[1]}
    return {
        "source": "simulation (dualarc.sensors.measure)",
        "units": dict(UNITS),
        "spec": spec.name,
        "spec_parameters": asdict(spec),
        # Flat copies of the noise levels, SI, for estimator tuning.
        "accel_noise_std": spec.accelerometer.noise_std,
        "gyro_noise_std": spec.gyro.noise_std,
        "gyro_sample": "instantaneous",
        "vehicle": "aircraft",
        "gnss_velocity_std": gnss_velocity_std,
        "reference": "truth (simulation)" if reference else None,
        "sample_rate_hz": 1.0 / traj.dt if traj.dt > 0 else None,
        "dt": traj.dt,
        "accel_source": accel_source,
        "air_data_noise": air_meta,
        "gnss": gnss_meta,
        "rng": _rng_info(rng),
        "streams": "rng.spawn(5) = [gyro, array accelerometers, separate centre triad, "
                   "air data, GNSS]",
        "trajectory": dict(traj.metadata),
    }
