"""The specific force at the centre of gravity from every accelerometer of a log, by weighted
least squares (the centre triad and the arc sensors; centripetal terms removed with the gyro).

Used by the filter's default specific force (:func:`.filter._specific_force`) and the thesis
MEKF's pipeline; a measurement of the sensors, so it lives beside no one filter."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..units import G0

__all__ = ["SLICE_BLOCK", "SlicedSpecificForce", "lsq_noise_std", "specific_force_lsq"]

#: Samples per slice of :meth:`SlicedSpecificForce.noise_std`'s pass over the log.
SLICE_BLOCK = 1 << 16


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
        cen = _rows(w, u.T) * _rows(w, pos.T) - np.sum(u * pos, axis=1) * np.sum(
            w * w, axis=-1, keepdims=True)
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


def _rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for rows ``a`` (..., K, m), each row's product the same whatever ``K``: a
    single row is multiplied as two (BLAS takes another path for one row, whose sums can
    differ in the last bit), so that a slice of a log gives the whole log's numbers."""
    if a.shape[-2] != 1:
        return a @ b
    return (np.concatenate([a, a], axis=-2) @ b)[..., :1, :]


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
    f[full] = _rows(Y[full], gain.T)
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


class _LogSlice:
    """The fields :func:`_sensor_rows` reads, of runs ``runs`` and samples ``samples`` of
    ``log`` (views where the log holds arrays)."""

    def __init__(self, log: Any, runs: slice, samples: slice) -> None:
        self.metadata = getattr(log, "metadata", {})
        self.geometry = getattr(log, "geometry", None)
        for name in ("accel", "gyro", "array", "saturated"):
            v = getattr(log, name, None)
            setattr(self, name, None if v is None else v[runs, samples])


class SlicedSpecificForce:
    """:func:`specific_force_lsq`'s specific force (B, N, 3) of a log with an array, computed
    for the slice asked for only (``f[r0:r1, s0:s1]``, two slices): every sample's force is
    its own sensors' weighted least squares (no state crosses samples), so a slice holds the
    whole log's numbers to the last bit (``tests/test_long_log_array.py``).  What the long-log
    filter (:func:`.filter.estimate_to_disk`) reads chunk by chunk instead of combining the
    whole log at once (issue 21); :meth:`noise_std` takes the per-component noise std of the
    whole log in one pass of ``block`` (default :data:`SLICE_BLOCK`) samples."""

    def __init__(self, log: Any, *, accel_noise: float | None = None,
                 array_noise: float | None = None, use_array: bool = True) -> None:
        self.log = log
        self._kw = {"accel_noise": accel_noise, "array_noise": array_noise,
                    "use_array": use_array}
        b, n = np.shape(log.gyro)[:2]
        self.shape = (int(b), int(n), 3)
        self.ndim = 3

    def _parts(self, runs: slice, samples: slice) -> tuple[np.ndarray, np.ndarray]:
        U, Y, wgt = _sensor_rows(_LogSlice(self.log, runs, samples), **self._kw)
        return _weighted_lsq(U, Y, wgt)

    def __getitem__(self, key: Any) -> np.ndarray:
        if not (isinstance(key, tuple) and len(key) == 2
                and all(isinstance(k, slice) for k in key)):
            raise TypeError("a sliced specific force takes two slices (f[r0:r1, s0:s1]); got "
                            f"{key!r}")
        return self._parts(*key)[0]

    def noise_std(self, block: int | None = None) -> float:
        """``sqrt(nanmedian(trace(cov)) / 3)`` of the whole log's covariance (B, N, 3, 3),
        as :func:`.filter._specific_force` takes it, slice by slice: the samples whose
        sensors are all valid share one trace (counted), the others' traces are kept (8
        bytes each), and the median of the two is exactly numpy's."""
        b, n = self.shape[:2]
        block = SLICE_BLOCK if block is None else max(1, int(block))
        shared, count, others = np.nan, 0, []
        for r in range(b):
            for s0 in range(0, n, block):
                U, Y, wgt = _sensor_rows(_LogSlice(self.log, slice(r, r + 1),
                                                   slice(s0, s0 + block)), **self._kw)
                full = np.all(np.isfinite(Y), axis=-1)
                count += int(np.count_nonzero(full))
                if count and np.isnan(shared):
                    info0 = (U * wgt[:, None]).T @ U
                    shared = float(np.trace(np.linalg.inv(info0)[None], axis1=-2,
                                            axis2=-1)[0])
                if not np.all(full):
                    _, cov = _weighted_lsq(U, Y[~full][None], wgt)
                    tr = np.trace(cov[0], axis1=-2, axis2=-1)
                    others.append(tr[np.isfinite(tr)])
        return lsq_noise_std(shared, count, np.concatenate(others) if others else
                             np.zeros(0))


def lsq_noise_std(shared: float, count: int, others: np.ndarray) -> float:
    """``sqrt(median / 3)`` of ``count`` traces equal to ``shared`` and the traces
    ``others`` (finite), the median as :func:`numpy.nanmedian` takes it (the mean of the two
    middle values of an even count)."""
    p = np.sort(others)
    total = count + p.size
    if total == 0:
        return float(np.sqrt(np.nan))
    lo = int(np.searchsorted(p, shared, side="left")) if count else p.size

    def kth(k: int) -> float:
        if k < lo:
            return float(p[k])
        if k < lo + count:
            return shared
        return float(p[k - count])

    mid = [kth(total // 2)] if total % 2 else [kth(total // 2 - 1), kth(total // 2)]
    return float(np.sqrt(np.mean(np.array(mid)) / 3.0))
