"""The specific force at the centre of gravity from every accelerometer of a log, by weighted
least squares (the centre triad and the arc sensors; centripetal terms removed with the gyro).

Used by the filter's default specific force (:func:`.filter._specific_force`) and the thesis
MEKF's pipeline; a measurement of the sensors, so it lives beside no one filter."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..units import G0

__all__ = ["specific_force_lsq"]


def specific_force_lsq(log: Any, *, accel_noise: float | None = None,
                       array_noise: float | None = None, use_array: bool = True):
    """Weighted least-squares specific force at the CG from all accelerometers.

    Each arc sensor reads ``u_i . (f + w x (w x r_i))`` (the ``wdot x r`` term vanishes for
    radial sensors and is neglected otherwise); the centripetal term is removed with the gyro.
    Saturated sensors (``log.saturated``) and NaN readings are excluded.  Returns ``f``
    (B, N, 3) m/s^2 and its covariance (B, N, 3, 3).  Where every sensor is valid (the usual
    case) the information matrix is the same at every sample: one gain matrix serves them all;
    the other samples are solved one by one with their valid sensors.
    """
    U, Y, wgt = _sensor_rows(log, accel_noise, array_noise, use_array)
    return _weighted_lsq(U, Y, wgt)


def _sensor_rows(log: Any, accel_noise: float | None, array_noise: float | None,
                 use_array: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every accelerometer's sensing axis (M, 3), its reading less the centripetal term
    (B, N, M; NaN where saturated or missing) and its weight 1/sigma^2 (M,): the log's centre
    triad (unless the array holds it) and the array's sensors."""
    acc = np.asarray(log.accel, dtype=float)
    meta = dict(getattr(log, "metadata", {}) or {})
    s_c = float(accel_noise if accel_noise is not None
                else meta.get("accel_noise_std", np.sqrt(0.000015) * G0))
    s_a = float(array_noise if array_noise is not None else s_c)
    geom = getattr(log, "geometry", None)
    arr = getattr(log, "array", None)
    with_array = use_array and geom is not None and arr is not None
    axes, ys, sig = [], [], []
    # the log's centre triad may be the array's own centre sensors: count them once
    if not (with_array and geom.centre_triad() is not None):
        axes.append(np.eye(3))
        ys.append(acc)
        sig.append(np.full(3, s_c))
    if with_array:
        pos = np.asarray(geom.positions, dtype=float)
        u = np.asarray(geom.axes, dtype=float)
        w = np.asarray(log.gyro, dtype=float)
        # u . (w x (w x r)) = (u . w)(w . r) - (u . r)|w|^2, for every sensor at once
        cen = (w @ u.T) * (w @ pos.T) - np.sum(u * pos, axis=1) * np.sum(w * w, axis=-1,
                                                                        keepdims=True)
        y = np.asarray(arr, dtype=float) - cen
        sat = getattr(log, "saturated", None)
        if sat is not None:
            y = np.where(np.asarray(sat, dtype=bool), np.nan, y)
        axes.append(u)
        ys.append(y)
        sig.append(np.full(u.shape[0], s_a))
    U = np.concatenate(axes, axis=0)  # (M, 3)
    Y = np.concatenate(ys, axis=-1)  # (B, N, M)
    wgt = 1.0 / np.concatenate(sig) ** 2  # (M,)
    return U, Y, wgt


def _weighted_lsq(U: np.ndarray, Y: np.ndarray, wgt: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The weighted least-squares specific force (B, N, 3) and its covariance from the
    readings ``Y`` of sensors with axes ``U`` and weights ``wgt``: one gain for the samples
    whose sensors are all valid, the others solved one by one (NaN where their valid sensors
    do not span all three axes)."""
    valid = np.isfinite(Y)
    full = np.all(valid, axis=-1)  # (B, N): every sensor valid, the usual case
    # every sensor valid: one information matrix, one gain (3, M) for all those samples
    info0 = (U * wgt[:, None]).T @ U
    cov0 = np.linalg.inv(info0)
    gain = cov0 @ (U * wgt[:, None]).T
    f = np.full((*Y.shape[:-1], 3), np.nan)
    cov = np.full((*Y.shape[:-1], 3, 3), np.nan)
    f[full] = Y[full] @ gain.T
    cov[full] = cov0
    part = ~full
    if np.any(part):
        Yp = Y[part]  # (K, M)
        Vp = valid[part]
        Wv = np.where(Vp, wgt, 0.0)
        info = np.einsum("km,mi,mj->kij", Wv, U, U)
        rhs = np.einsum("km,mi,km->ki", Wv, U, np.where(Vp, Yp, 0.0))
        # samples whose valid sensors do not span all three axes give NaN (update skipped)
        scale = np.maximum(np.trace(info, axis1=-2, axis2=-1) / 3.0, 1e-300)
        ok = np.linalg.det(info / scale[..., None, None]) > 1e-9
        cp = np.full(info.shape, np.nan)
        cp[ok] = np.linalg.inv(info[ok])
        f[part] = np.einsum("kij,kj->ki", cp, rhs)
        cov[part] = cp
    return f, cov
