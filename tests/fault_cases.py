"""The fault suite of issue 20 ("Health that tells the truth"): synthetic logs with a known
truth, each with one fault, shared by ``tests/test_faults.py`` and
``benchmarks/fault_table.py`` (which prints the table of ``docs/reliability.md``).

Every case is a :class:`FaultCase`: the log, the true attitude (N, 4) body -> NED, the
models to run (``None``: the defaults) and the samples on which the claim is checked.  The
motion is the roll oscillation of :func:`oscillation` (a rotation about the sensor, so the
accelerometer sees gravity only) or a still sensor, both at 100 Hz with white noise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dualarc.attitude import (
    euler_to_quat,
    quat_conjugate,
    quat_multiply,
    quat_propagate,
    quat_rotate,
    quat_to_dcm,
    quat_to_rotvec,
)
from dualarc.sensors.log import SensorLog
from dualarc.units import DEG, G0

RATE = 100.0
#: The logs' sensor: its noise, and no accelerometer bias (none is simulated, so none is
#: considered in the reported tilt covariance: dualarc.estimators.considered).
META = {"gyro_noise_std": 0.003, "accel_noise_std": 0.03, "accel_bias_std": 0.0}


def oscillation(seconds=120.0, amplitude=20.0 * DEG, period=30.0, bias=(0.0, 0.0, 0.0),
                seed=3, phase=0.0):
    """A sensor rolling ``amplitude sin(2 pi t / period + phase)`` about body x (rotation
    about the sensor, so the accelerometer sees gravity only): gyro and accelerometer with
    white noise, the true roll."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * RATE) + 1) / RATE
    w = 2.0 * np.pi / period
    roll = amplitude * np.sin(w * t + phase)
    q = euler_to_quat(roll, np.zeros_like(t), np.zeros_like(t))
    gyro = np.zeros((t.size, 3))
    gyro[:, 0] = amplitude * w * np.cos(w * t + phase)
    gyro += np.asarray(bias) + 0.003 * rng.standard_normal(gyro.shape)
    f = np.einsum("nji,j->ni", quat_to_dcm(q), np.array([0.0, 0.0, -G0]))
    f += 0.03 * rng.standard_normal(f.shape)
    meta = dict(META)
    return t, gyro, f, roll, meta


def still(seconds=120.0, seed=0):
    """A still, level sensor: (t, gyro, f, roll = 0, meta)."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * RATE) + 1) / RATE
    gyro = 0.003 * rng.standard_normal((t.size, 3))
    f = np.array([0.0, 0.0, -G0]) + 0.03 * rng.standard_normal((t.size, 3))
    return t, gyro, f, np.zeros_like(t), dict(META)


def roll_quaternion(roll: np.ndarray) -> np.ndarray:
    z = np.zeros_like(roll)
    return euler_to_quat(roll, z, z)


@dataclass(frozen=True)
class FaultCase:
    """One case of the suite: ``log``, its true attitude ``q_true`` (N, 4), ``models``
    (``None``: :func:`~dualarc.estimators.filter.default_models`), ``check`` (samples on which
    the error is compared with the filter's sigma; default all), ``heading``: the heading is
    observed (a magnetometer) and checked against its sigma too, ``fault``: what was done,
    ``expect``: ``"recovered"`` where the filter should stay within its sigma without
    degrading (clean runs), else ``None`` (recovered or flagged)."""

    name: str
    log: SensorLog
    q_true: np.ndarray
    fault: str
    models: Callable[[SensorLog], tuple] | None = None
    check: np.ndarray | None = None
    heading: bool = False
    expect: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def _log(t, gyro, f, meta, **fields) -> SensorLog:
    return SensorLog.from_arrays(gyro, f, time=t, metadata=meta, **fields)


def bias_change(kind: str, where: str, size: float, t0: float = 30.0,
                t1: float = 90.0, axis: int = 0) -> FaultCase:
    """A gyro bias ``step`` of ``size`` rad/s at ``t0``, or a ``ramp`` from 0 at ``t0`` to
    ``size`` at ``t1``, on body ``axis``, on the roll ``oscillation`` or a ``still`` sensor
    (120 s)."""
    t, gyro, f, roll, meta = oscillation() if where == "motion" else still()
    b = np.zeros_like(t)
    if kind == "step":
        b[t >= t0] = size
    else:
        b = size * np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    gyro = gyro.copy()
    gyro[:, axis] += b
    return FaultCase(f"bias_{kind}_{where}", _log(t, gyro, f, meta), roll_quaternion(roll),
                     f"gyro bias {kind} {'0 -> ' if kind == 'ramp' else ''}"
                     f"{np.degrees(size):.0f} deg/s on {'xyz'[axis]}, {where}")


def gyro_nan_block(seconds: float = 1.0, t0: float = 10.0) -> FaultCase:
    """The gyro missing (NaN) for ``seconds`` from ``t0`` on a 20 s roll oscillation of
    +-40 deg every 10 s, started at a turning point (a 1 s block is 5 % of the log; at
    t = 10 s the sensor is at a turning point: the held rate is 0 while it speeds up)."""
    t, gyro, f, roll, meta = oscillation(seconds=20.0, amplitude=40.0 * DEG, period=10.0,
                                         phase=np.pi / 2)
    gyro = gyro.copy()
    gyro[(t >= t0) & (t < t0 + seconds)] = np.nan
    meta["allow_missing"] = True
    return FaultCase("gyro_nan_block", _log(t, gyro, f, meta), roll_quaternion(roll),
                     f"gyro NaN for {seconds:g} s at t = {t0:g} s "
                     f"({100 * seconds / t[-1]:.0f} % of the log)",
                     extra={"after_s": t0 + seconds + 5.0})


def gyro_stuck(seconds: float = 3.0, t0: float = 20.0) -> FaultCase:
    """The gyro frozen at its reading of ``t0`` for ``seconds`` on a 60 s roll oscillation of
    +-40 deg every 10 s started at a turning point; at ``t0`` = 20 s the sensor is at one
    (it reads about 0 while the sensor swings back 52 deg)."""
    t, gyro, f, roll, meta = oscillation(seconds=60.0, amplitude=40.0 * DEG, period=10.0,
                                         phase=np.pi / 2)
    gyro = gyro.copy()
    k0 = int(np.searchsorted(t, t0))
    stuck = (t >= t0) & (t < t0 + seconds)
    gyro[stuck] = gyro[k0]
    return FaultCase("gyro_stuck", _log(t, gyro, f, meta), roll_quaternion(roll),
                     f"gyro frozen for {seconds:g} s at t = {t0:g} s",
                     extra={"after_s": t0 + seconds + 5.0})


def gyro_spikes() -> FaultCase:
    t, gyro, f, roll, meta = oscillation()
    rng = np.random.default_rng(11)
    at = np.sort(rng.choice(np.arange(100, t.size - 100), 20, replace=False))
    g = gyro.copy()
    g[at] += 5.0 * rng.choice([-1.0, 1.0], (20, 3)) / np.sqrt(3.0)
    return FaultCase("gyro_spikes", _log(t, g, f, meta), roll_quaternion(roll),
                     "20 single-sample 5 rad/s gyro spikes")


def gyro_clipped() -> FaultCase:
    t, gyro, f, roll, meta = oscillation(amplitude=40.0 * DEG, period=10.0)
    clipped = np.clip(gyro, -20.0 * DEG, 20.0 * DEG)
    return FaultCase("gyro_clipped", _log(t, clipped, f, meta), roll_quaternion(roll),
                     "gyro clipped at 20 deg/s (peaks of 25 deg/s)")


def accel_flipped() -> FaultCase:
    """The accelerometer's sign flipped: with the roll about x and no x acceleration these
    are exactly the readings of a sensor rolled 180 deg about x (upside down; its gyro y
    and z flip too, but they read noise only), so that is the truth the data support."""
    t, gyro, f, roll, meta = oscillation()
    return FaultCase("accel_flipped", _log(t, gyro, -f, meta), roll_quaternion(roll + np.pi),
                     "accelerometer sign flipped (+g on z): indistinguishable from a sensor "
                     "upside down")


def flu_with_reference() -> FaultCase:
    t, gyro, f, roll, meta = oscillation()
    q_true = roll_quaternion(roll)
    flu = np.array([1.0, -1.0, -1.0])
    return FaultCase("flu_with_reference",
                     _log(t, gyro * flu, f * flu, meta, reference_quaternion=q_true), q_true,
                     "FLU axes, the log's own reference FRD")


def bias_step_5_rest() -> FaultCase:
    rng = np.random.default_rng(0)
    n = 12000
    g = 0.002 * rng.standard_normal((n, 3))
    a = np.array([0.0, 0.0, -G0]) + 0.03 * rng.standard_normal((n, 3))
    g[3000:, 0] += 5.0 * DEG
    log = SensorLog.from_arrays(g, a, rate_hz=RATE, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03, "accel_bias_std": 0.0})
    return FaultCase("bias_step_5_rest", log, roll_quaternion(np.zeros(n)),
                     "gyro bias step 5 deg/s on x, at rest")


def clean(where: str) -> FaultCase:
    if where == "motion":
        t, gyro, f, roll, meta = oscillation(seconds=300.0, bias=(0.2 * DEG, 0.0, 0.0))
    else:
        t, gyro, f, roll, meta = still()
    return FaultCase(f"clean_{where}", _log(t, gyro, f, meta), roll_quaternion(roll),
                     "no fault" + (" (0.2 deg/s x bias)" if where == "motion" else ""),
                     expect="recovered")


#: Earth field in NED (uT): 48 uT, dip 65 deg, pointing to magnetic north.
FIELD = 48.0 * np.array([np.cos(65 * DEG), 0.0, np.sin(65 * DEG)])


def _turning_recording(seconds: float, field_ned: Callable[[np.ndarray], np.ndarray],
                       seed: int = 0):
    """A slow tumble (the heading sweeps round while the tilt goes to +-30 deg, as in
    ``tests/test_magnetometer.py``) with a gyro bias (0.1, -0.1, 0.3) deg/s; the
    magnetometer sees ``field_ned(t)`` (N, 3) NED."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE) + 1
    t = np.arange(n) / RATE
    w = np.stack([0.4 * np.sin(0.3 * t), 0.3 * np.cos(0.23 * t), 0.25 + 0.0 * t], axis=-1)
    q = np.empty((n, 4))
    q[0] = euler_to_quat(0.0, 0.0, 0.0)
    for k in range(1, n):
        q[k] = quat_propagate(q[k - 1], 0.5 * (w[k - 1] + w[k]), 1.0 / RATE)
    a_q = quat_conjugate(q)
    gyro = w + np.array([0.1, -0.1, 0.3]) * DEG + rng.normal(0.0, 0.003, (n, 3))
    accel = quat_rotate(a_q, np.array([0.0, 0.0, -G0])) + rng.normal(0.0, 0.02, (n, 3))
    mag = quat_rotate(a_q, field_ned(t)) + rng.normal(0.0, 0.3, (n, 3))
    return t, gyro, accel, mag, q


def mag_turned(angle: float = 20.0 * DEG, t0: float = 60.0, ramp: float = 0.0,
               seconds: float = 120.0) -> FaultCase:
    """A magnetic disturbance that keeps the field's norm and dip: from ``t0`` the field
    the magnetometer sees turns about the vertical by ``angle`` (at once, or over ``ramp``
    s), as a steel structure that bends the horizontal field does; the tumble of
    :func:`_turning_recording`."""
    def field_ned(t):
        a = angle * (np.clip((t - t0) / ramp, 0.0, 1.0) if ramp > 0 else (t >= t0))
        c, s = np.cos(a), np.sin(a)
        return np.stack([c * FIELD[0] - s * FIELD[1], s * FIELD[0] + c * FIELD[1],
                         np.full_like(t, FIELD[2])], axis=-1)

    t, gyro, accel, mag, q = _turning_recording(seconds, field_ned)
    log = SensorLog.from_arrays(gyro, accel, time=t, magnetometer=mag,
                                metadata={"gyro_noise_std": 0.003, "accel_noise_std": 0.02,
                                          "accel_bias_std": 0.0})
    how = f"over {ramp:g} s" if ramp > 0 else "at once"
    name = "mag_turned" + ("" if angle == 20.0 * DEG else f"_{np.degrees(angle):.0f}")
    return FaultCase(name + ("_ramp" if ramp > 0 else ""), log, q,
                     f"magnetic field turned {np.degrees(angle):.0f} deg about the vertical "
                     f"{how} at t = {t0:g} s (norm and dip kept)", heading=True)


def suite() -> list[FaultCase]:
    """Every case of the suite, clean runs first."""
    return [
        clean("motion"), clean("rest"),
        gyro_spikes(), gyro_clipped(), accel_flipped(), flu_with_reference(),
        bias_step_5_rest(),
        bias_change("step", "motion", 2.0 * DEG), bias_change("step", "rest", 2.0 * DEG),
        bias_change("ramp", "motion", 3.0 * DEG), bias_change("ramp", "rest", 3.0 * DEG),
        gyro_nan_block(), gyro_stuck(),
        mag_turned(), mag_turned(ramp=30.0),
    ]


def table() -> list[FaultCase]:
    """The suite and the cases it leaves out because the filter neither recovers nor flags
    them (``docs/reliability.md`` gives their numbers): the field turned 10 deg in the
    tumble, at once or over 30 s (the heading follows it before the innovations it leaves
    stand out of their own variance: ``MagneticRejection``)."""
    return [*suite(), mag_turned(angle=10.0 * DEG), mag_turned(angle=10.0 * DEG, ramp=30.0)]


# ---------------------------------------------------------------------------------------
# the errors against the filter's own sigma
# ---------------------------------------------------------------------------------------
def errors(est, q_true: np.ndarray) -> dict[str, np.ndarray]:
    """Per sample of run 0: the attitude error rotated into NED (``e_n``, rad, (N, 3); the
    estimate's error state is body-axis, ``q_true = q_hat (x) exp(dalpha)``), its tilt
    (north, east) NEES against the filter's own tilt covariance ``R P_aa R^T`` (2 dof), the
    tilt error ``|e_n[:2]|`` and its sigma (the larger std of the tilt covariance), the
    heading error ``e_n[2]`` and its sigma.  ``est`` must carry the full covariance."""
    q_hat = est.quaternion[0]
    e_b = quat_to_rotvec(quat_multiply(quat_conjugate(q_hat), q_true))
    R = quat_to_dcm(q_hat)
    e_n = np.einsum("nij,nj->ni", R, e_b)
    P_n = np.einsum("nij,njk,nlk->nil", R, est.covariance[0, :, 0:3, 0:3], R)
    Pt = P_n[:, 0:2, 0:2]
    det = Pt[:, 0, 0] * Pt[:, 1, 1] - Pt[:, 0, 1] ** 2
    ex, ey = e_n[:, 0], e_n[:, 1]
    nees = (Pt[:, 1, 1] * ex * ex - 2 * Pt[:, 0, 1] * ex * ey + Pt[:, 0, 0] * ey * ey) / det
    tr = Pt[:, 0, 0] + Pt[:, 1, 1]
    lam = 0.5 * tr + np.sqrt(np.maximum(0.25 * tr * tr - det, 0.0))
    return {"e_n": e_n, "tilt_nees": nees, "tilt": np.hypot(ex, ey),
            "tilt_sigma": np.sqrt(lam), "heading": np.abs(e_n[:, 2]),
            "heading_sigma": np.sqrt(P_n[:, 2, 2])}
