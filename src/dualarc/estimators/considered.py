"""An error the filter does not estimate but reports: the accelerometer bias, considered.

A filter without accelerometer-bias states takes its tilt from the accelerometer (low-passed
gravity, the air-data or turn-compensated specific force, an INS aided by velocity without
bias states).  A constant bias ``b`` (body frame) then tilts the estimate until the biased
specific force reads vertical: to first order the navigation-frame error is
``(eps_N, eps_E) = (-b_E, b_N) / g``, the bias's horizontal components over ``g`` (the
levelling error of an inertial alignment).  No observation the filter makes separates it
from a tilt, so the filter's own covariance (which the gains need as it is) never carries
it, and on a real sensor the tilt error has that floor whatever the filter's sigma says.

This module adds it to the *reported* covariance, after the filter (a consider analysis of
the unestimated bias, taken at its steady state: the tilt follows the accelerometer within
its low-pass window): for a bias of std ``s`` per axis, isotropic, the horizontal error has
covariance ``(s/g)^2 I_2`` whatever the attitude, in the body error state
``(s/g)^2 (I - u u^T)`` with ``u`` the body components of the navigation vertical.  ``s``
is :attr:`.filter.FilterConfig.accel_bias_sigma`: the sensor spec's bias std (0 for a
sensor without bias, as the simulated ones of the consistency matrix), else
``metadata['accel_bias_std']``, else 0.1 m/s^2 for a log that names no sensor (a calibrated
consumer MEMS accelerometer's offset, about 10 mg); behind an accelerometer array it is the
combined specific force's (:func:`.filter.combined_accel_bias`: the sensors' independent
biases average down through the least-squares combination as their noise does).
Where the filter estimates the bias (:class:`~.models.GnssVelocity` with its bias states)
the filter's covariance holds it already and nothing is added.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["add_tilt_variance", "considered_record", "tilt_variance"]


def tilt_variance(models: tuple[Any, ...], accel_bias_sigma: float, gravity: float) -> float:
    """The considered tilt variance (rad^2 per horizontal axis) of a run of ``models``:
    ``(accel_bias_sigma / gravity)^2`` where a model takes the tilt from the accelerometer
    (``reads_accelerometer``) and none estimates its bias (``estimates_accel_bias``), else 0."""
    if any(getattr(m, "estimates_accel_bias", False) for m in models):
        return 0.0
    if not any(getattr(m, "reads_accelerometer", False) for m in models):
        return 0.0
    return float(accel_bias_sigma / gravity) ** 2


def add_tilt_variance(quaternion: np.ndarray, P: np.ndarray, var: float) -> None:
    """Add the considered tilt covariance ``var (I - u u^T)`` to the attitude block of ``P``
    in place: ``P`` (..., n, n) covariances or (..., n, 1) variances (the diagonal alone), at
    the attitudes ``quaternion`` (..., 4) body -> NED; ``u = A(q) e_3`` the body components of
    the navigation vertical (``q`` a unit quaternion, as the filter's are).  Nothing happens
    for ``var == 0``."""
    if not var > 0.0:
        return
    q0, qx, qy, qz = (quaternion[..., i] for i in range(4))
    u = np.stack([2.0 * (qx * qz - q0 * qy), 2.0 * (qy * qz + q0 * qx),
                  q0 * q0 - qx * qx - qy * qy + qz * qz], axis=-1)
    np.nan_to_num(u, copy=False)  # a failed run's NaN rows get var I: their P is no better
    if P.shape[-1] == 1:
        P[..., :3, 0] += var * (1.0 - u * u)
    else:
        P[..., :3, :3] += var * (np.eye(3) - u[..., :, None] * u[..., None, :])


def considered_record(var: float, accel_bias_sigma: float) -> dict[str, float] | None:
    """What the result's ``metadata['considered']`` says (None: nothing was added)."""
    if not var > 0.0:
        return None
    return {"accel_bias_sigma_m_s2": float(accel_bias_sigma),  # of the specific force read
            "tilt_sigma_rad": float(np.sqrt(var)),
            "note": "the accelerometer bias, not estimated, added to the reported tilt "
                    "covariance (sigma/g on each horizontal axis): the tilt error's floor"}
