"""A per-axis Kalman filter on the Euler angles: the hypothesis that the thesis's "EKF" treated
pitch and roll as independent axes, ``theta_dot = q - b_q`` and ``phi_dot = p - b_p``.

This is the hypothesis ``ThesisHypotheses.ekf_model = "euler-axes"``
(:mod:`dualarc.studies.hypotheses`), not the Table 2.5 filter (:mod:`.thesis_mekf`, the
default).  It drops the kinematic coupling of Eq 2.22 (``theta_dot = q cos phi - r sin phi``,
``phi_dot = p + (q sin phi + r cos phi) tan theta``), so in a banked or pitched manoeuvre the
bias states absorb the coupling terms and the "bias error" grows with the manoeuvre, not with
the gyro.

Per axis, state ``[angle, bias]``, sampled at the log's interval::

    x_{k+1} = [[1, -dt], [0, 1]] x_k + [dt, 0] w_k,
    Q = [[sv^2 dt + su^2 dt^3/3, -su^2 dt^2/2], [-su^2 dt^2/2, su^2 dt]],

the measurement the array's angle with standard deviation ``sigma_angle`` (rad), P0 from the
:class:`~.thesis_mekf.MekfParameters` (attitude, bias).  The measurement is fed by the truth
where the array's reference is (labels ``TRUTH-FED``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..validation import as_array, describe, positive
from .thesis_mekf import MekfParameters

__all__ = ["EulerAxesEstimate", "EulerAxesTuning", "euler_axes_filter"]


@dataclass(frozen=True)
class EulerAxesEstimate:
    """Roll, pitch (and the yaw passed in) as ``euler`` (B, N, 3) rad; ``bias`` (B, N, 3) rad/s
    (body x and y estimated, z zero); ``std`` (B, N, 4): one-sigma of roll, pitch, p-bias,
    q-bias."""

    time: np.ndarray
    euler: np.ndarray
    bias: np.ndarray
    std: np.ndarray
    label: str
    metadata: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class EulerAxesTuning:
    """The per-axis filter's tuning: ``params`` the process noise (``sigma_v``, ``sigma_u``)
    and ``P_0`` (:class:`~.thesis_mekf.MekfParameters`); ``sigma_angle`` (rad) the standard
    deviation of the measured angle; ``initial_bias`` (3,) rad/s (default zero)."""

    params: MekfParameters
    sigma_angle: float
    initial_bias: ArrayLike | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.params, MekfParameters):
            raise TypeError(f"argument 'params' must be a MekfParameters; got "
                            f"{describe(self.params)}")
        positive("sigma_angle", self.sigma_angle, unit="rad")
        b0 = np.zeros(3) if self.initial_bias is None else as_array(
            "initial_bias", self.initial_bias, trailing=(3,), ndim=1)
        object.__setattr__(self, "initial_bias", b0)


def _first(value: float | tuple[float, float, float], axis: int) -> float:
    v = np.atleast_1d(np.asarray(value, dtype=float))
    return float(v[axis] if v.size == 3 else v[0])


def euler_axes_filter(time: ArrayLike, gyro: ArrayLike, roll_meas: ArrayLike,
                      pitch_meas: ArrayLike, tuning: EulerAxesTuning, *,
                      yaw: ArrayLike | None = None,
                      label: str = "per-axis Euler-angle filter") -> EulerAxesEstimate:
    """Run the two independent axis filters over a record.

    ``gyro`` (B, N, 3) rad/s; ``roll_meas``/``pitch_meas`` (B, N) rad; ``tuning`` the process
    and measurement noise, the prior and the initial bias (:class:`EulerAxesTuning`); ``yaw``
    (B, N) carried into ``euler`` (default 0).  The angles start at zero (the thesis starts
    its filter at zero, Section 3.4.1)."""
    if not isinstance(tuning, EulerAxesTuning):
        raise TypeError(f"argument 'tuning' must be an EulerAxesTuning; got "
                        f"{describe(tuning)}")
    t = as_array("time", time, ndim=1)
    w = as_array("gyro", gyro, trailing=(3,), ndim=3)
    b, n = w.shape[:2]
    meas = [as_array("roll_meas", roll_meas, ndim=2), as_array("pitch_meas", pitch_meas, ndim=2)]
    params, sigma_angle, b0 = tuning.params, tuning.sigma_angle, tuning.initial_bias
    dt = np.diff(t)
    sv2, su2 = params.sigma_v**2, params.sigma_u**2
    r2 = sigma_angle**2
    euler = np.zeros((b, n, 3))
    bias = np.zeros((b, n, 3))
    std = np.zeros((b, n, 4))
    for axis in (0, 1):  # roll (p), pitch (q)
        x = np.zeros((b, 2))
        x[:, 1] = b0[axis]
        p11 = np.full(b, _first(params.p0_attitude, axis))
        p12 = np.zeros(b)
        p22 = np.full(b, _first(params.p0_bias, axis))
        z = meas[axis]
        for k in range(n):
            if k > 0:
                h = dt[k - 1]
                x[:, 0] = x[:, 0] + h * (w[:, k - 1, axis] - x[:, 1])
                q11 = sv2 * h + su2 * h**3 / 3.0
                q12 = -su2 * h**2 / 2.0
                q22 = su2 * h
                # P <- F P F' + Q with F = [[1, -h], [0, 1]]
                n11 = p11 - 2.0 * h * p12 + h * h * p22 + q11
                n12 = p12 - h * p22 + q12
                p11, p12, p22 = n11, n12, p22 + q22
            s = p11 + r2
            k1, k2 = p11 / s, p12 / s
            innov = z[:, k] - x[:, 0]
            x[:, 0] = x[:, 0] + k1 * innov
            x[:, 1] = x[:, 1] + k2 * innov
            p11, p12, p22 = (1.0 - k1) * p11, (1.0 - k1) * p12, p22 - k2 * p12
            euler[:, k, axis] = x[:, 0]
            bias[:, k, axis] = x[:, 1]
            std[:, k, axis] = np.sqrt(np.maximum(p11, 0.0))
            std[:, k, 2 + axis] = np.sqrt(np.maximum(p22, 0.0))
    # euler holds (roll, pitch) in slots 0, 1; bias (p, q) in 0, 1
    if yaw is not None:
        euler[..., 2] = np.broadcast_to(as_array("yaw", yaw, ndim=2), (b, n))
    return EulerAxesEstimate(t, euler, bias, std, label,
                             {"model": "euler-axes", "sigma_angle_rad": sigma_angle})
