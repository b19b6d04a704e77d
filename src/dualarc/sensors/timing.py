"""How late a magnetometer's samples, or an in-log reference attitude, are against the gyro's,
found from the log itself.

A magnetometer reads the Earth's field in body axes, ``m = R^T m_n + b`` (``b``: what is left
of the hard iron), so while the body turns at ``w`` its reading turns the other way:
``dm/dt = -w x (m - b)``.  Over a short window of ``w`` samples, with ``theta`` the gyro's
rotation over it, ``m(k + w) - m(k) = -theta x (m(k) - b)`` to first order.  A magnetometer
whose sample ``k`` describes the attitude of ``delay`` samples earlier (a slower sensor
sampled and held, a filter inside it, a bus) fits that relation best with the gyro taken
``delay`` samples earlier.  :func:`magnetometer_delay` fits ``b`` and the residual for every
whole-sample delay within ``+-max_delay``, refines the best by a parabola through its
neighbours, and keeps it only where it beats no delay by more than ``z_min`` standard errors
(the residuals' improvement summed over 1 s blocks: errors correlated within a block,
independent between them); elsewhere the answer is 0.  A field that does not stay put in
the navigation frame (a magnet in the room, one fixed to the sensor) breaks the relation,
and its fit is ambiguous: 0 there too.

A reference attitude recorded beside the IMU (an optical motion capture, resampled at the
IMU's times) turns as the gyro says, ``q_ref(k - 1)^-1 q_ref(k) = exp(w dt)`` for the
interval's mean rate, but its clock need not be the IMU's: a sensor's internal low-pass
delays its samples, a capture system its frames.  :func:`reference_delay` finds the lag at
which the reference's rates, read off consecutive reference attitudes, best match the gyro
(no attitude estimate enters), and :func:`aligned_reference` reads the reference that much
later or earlier, at the gyro's times.  What it is for: scoring an estimate against a
reference whose clock is not the IMU's counts their offset as the estimate's error, which
in fast rotation dominates it (1 ms at 20 rad/s is 1.1 deg).
"""

from __future__ import annotations

import numpy as np

from ..attitude import quat_conjugate, quat_multiply, quat_to_rotvec
from ..validation import as_array, positive

#: Samples of the log the fit reads at most (from the start): the delay is a property of the
#: sensor, not of the motion, and a minute or more of turning fixes it.
FIT_SAMPLES = 60_000


def magnetometer_delay(gyro: np.ndarray, mag: np.ndarray, dt: float, *,
                       interval_mean: bool = True, max_delay: float = 0.05,
                       window: float = 0.1, z_min: float = 5.0) -> tuple[float, float]:
    """(delay in samples, its z score): how many samples the magnetometer ``mag`` (N, 3, any
    unit, NaN where absent) lags the gyro ``gyro`` (N, 3, rad/s) sampled every ``dt`` s, from
    the module's fit over at most :data:`FIT_SAMPLES` samples; the delay is 0 where its
    improvement over no delay is not ``z_min`` standard errors (or the log too short to
    tell).  Positive: the magnetometer is late (its sample ``k`` describes the attitude at
    ``k - delay``).  ``interval_mean``: gyro sample ``k`` is the mean rate over the interval
    that ends at sample ``k`` (the filter's default convention, VQF's); else the rate at the
    sample, the interval's rotation the trapezoid of its two ends (the filter's
    ``gyro_sample="instantaneous"``).  A rate that never changes makes every delay fit alike
    (the delay is then a constant heading offset, which no fit can see): 0."""
    g = as_array("gyro", np.asarray(gyro[:FIT_SAMPLES], dtype=float), ndim=2, trailing=(3,),
                 finite=False)
    m = as_array("mag", np.asarray(mag[:FIT_SAMPLES], dtype=float), ndim=2, trailing=(3,),
                 finite=False)
    if g.shape != m.shape:
        raise ValueError(f"arguments 'gyro' and 'mag' must have the same shape; got "
                         f"{g.shape} and {m.shape}")
    positive("dt", dt, unit="s")
    positive("max_delay", max_delay, unit="s")
    positive("window", window, unit="s")
    w = max(1, round(window / dt))
    lags = np.arange(-int(max_delay / dt), int(max_delay / dt) + 1)
    block = max(1, round(1.0 / dt))
    pad = int(np.abs(lags).max()) + w + 1
    if len(lags) < 3 or g.shape[0] < 2 * pad + 3 * block + 1:
        return 0.0, 0.0
    # window starts a few samples apart: neighbouring windows share nearly all their samples
    step = max(1, w // 8)
    k = np.arange(pad, g.shape[0] - 1 - pad, step)
    block = max(1, block // step)
    m0, dm = m[k], m[k + w] - m[k]
    ok = np.all(np.isfinite(dm), axis=1) & np.all(np.isfinite(g[k]), axis=1)
    keep = None if ok.all() else ok
    m0, dm = (m0, dm) if keep is None else (m0[ok], dm[ok])
    if int(ok.sum()) < 3 * block:
        return 0.0, 0.0
    # the rotation over each interval (i, i + 1), summed: turned[j] - turned[i] is the
    # rotation from sample i to sample j
    rate = np.nan_to_num(g)
    step_rate = rate[1:] if interval_mean else 0.5 * (rate[:-1] + rate[1:])
    turned = np.concatenate([np.zeros((1, 3)), np.cumsum(step_rate, axis=0) * dt])
    res = np.empty((lags.size, m0.shape[0]))
    for i, lag in enumerate(lags):
        res[i] = _residual(_grid_rows(turned, k, step, keep, w - lag)
                           - _grid_rows(turned, k, step, keep, -lag), m0, dm)
    total = res.sum(axis=1)
    best = int(np.argmin(total))
    zero = int(np.flatnonzero(lags == 0)[0])
    z = _block_z(res[zero] - res[best], block)
    if best in (0, lags.size - 1) or not z > z_min:
        return 0.0, z
    a, c, e = total[best - 1], total[best], total[best + 1]
    return float(lags[best] + 0.5 * (a - e) / (a - 2.0 * c + e)), z


def _grid_rows(values: np.ndarray, k: np.ndarray, step: int, keep: np.ndarray | None,
               offset: int) -> np.ndarray:
    """``values[k + offset]`` for the regular grid ``k`` (``step`` apart), the rows where
    ``keep`` holds (every row where it is ``None``): a strided view of ``values``, gathered
    only where rows are dropped."""
    view = values[k[0] + offset: k[-1] + offset + 1: step]
    return view if keep is None else view[keep]


def _block_z(gain: np.ndarray, block: int) -> float:
    """The z score of a fit's improvement ``gain`` (per sample): its sums over blocks of
    ``block`` samples, their mean over its standard error; 0 where fewer than two blocks
    or no spread leave it unknown."""
    n_blocks = gain.size // block
    sums = gain[: n_blocks * block].reshape(n_blocks, block).sum(axis=1)
    spread = sums.std(ddof=1) if n_blocks > 1 else 0.0
    return float(sums.mean() / (spread / np.sqrt(n_blocks))) if spread > 0.0 else 0.0


def _residual(theta: np.ndarray, m0: np.ndarray, dm: np.ndarray) -> np.ndarray:
    """Per sample, ``|dm + theta x m0 - theta x b|^2`` with the hard iron ``b`` fitted by least
    squares (``theta x b = [theta x] b``, normal equations ``sum (|theta|^2 I - theta
    theta^T) b = sum (y x theta)``)."""
    y = dm + _cross(theta, m0)
    normal = np.eye(3) * np.sum(theta * theta) - theta.T @ theta
    try:
        b = np.linalg.solve(normal, _cross(y, theta).sum(axis=0))
    except np.linalg.LinAlgError:
        b = np.zeros(3)
    r = y - _cross(theta, b)
    return r[:, 0] * r[:, 0] + r[:, 1] * r[:, 1] + r[:, 2] * r[:, 2]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` for rows ``a`` (N, 3) and rows or one vector ``b``, term by term as
    numpy forms it (the same values to the last bit) without its general-axis machinery,
    which took six times as long on the fit's rows."""
    b0, b1, b2 = (b[..., 0], b[..., 1], b[..., 2])
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a[:, 1] * b2, a[:, 2] * b1, out=out[:, 0])
    np.subtract(a[:, 2] * b0, a[:, 0] * b2, out=out[:, 1])
    np.subtract(a[:, 0] * b1, a[:, 1] * b0, out=out[:, 2])
    return out


def delayed_rows(values: np.ndarray, start: int, n: int, delay: float) -> np.ndarray:
    """Rows ``start .. start + n`` of ``values`` (N, 3) read ``delay`` samples later: what the
    sensor read of the attitude at those samples when its sample ``k`` describes ``k -
    delay``.  Linear interpolation between the two rows around each position where both are
    finite; where one is not (a field sampled slower than the log, NaN between its samples),
    the nearer finite one of the two within half a sample, else NaN; NaN beyond the log's
    ends.  A field given on some rows only thus keeps as many rows, moved by the delay."""
    n_log = values.shape[0]
    out = np.full((n, values.shape[1]), np.nan)
    at = np.arange(start, start + n) + delay  # positions in the whole log's rows
    i0 = np.floor(at).astype(np.int64)
    inside = (i0 >= 0) & (i0 + 1 <= n_log - 1) | (at == n_log - 1)
    if not np.any(inside):
        return out
    lo, hi = int(i0[inside].min()), int(min(n_log, i0[inside].max() + 2))
    part = np.asarray(values[lo:hi], dtype=float)
    a = np.clip(i0 - lo, 0, part.shape[0] - 1)
    b = np.clip(i0 + 1 - lo, 0, part.shape[0] - 1)
    f = (at - i0)[:, None]
    va, vb = part[a], part[b]
    ok_a = np.all(np.isfinite(va), axis=1)[:, None]
    ok_b = np.all(np.isfinite(vb), axis=1)[:, None]
    mixed = (1.0 - f) * np.where(ok_a, va, 0.0) + f * np.where(ok_b, vb, 0.0)
    near = np.where(ok_a & (f <= 0.5), va, np.where(ok_b & (f >= 0.5), vb, np.nan))
    both = ok_a & ok_b
    out[inside] = np.where(both, mixed, near)[inside]
    return out


def reference_rates(reference_quaternion: np.ndarray, dt: float) -> np.ndarray:
    """The body-axis mean rate (N, 3, rad/s) of a reference attitude over each interval
    ending at a sample (row 0 and rows next to a missing reference NaN), from consecutive
    body-to-navigation quaternions ``reference_quaternion`` (N, 4, NaN where absent):
    ``2 log(q(k - 1)^-1 q(k)) / dt``, the interval-mean convention of the gyro."""
    q = as_array("reference_quaternion", np.asarray(reference_quaternion, dtype=float),
                 ndim=2, trailing=(4,), finite=False)
    positive("dt", dt, unit="s")
    rates = np.full((q.shape[0], 3), np.nan)
    ok = np.all(np.isfinite(q[:-1]), axis=1) & np.all(np.isfinite(q[1:]), axis=1)
    if np.any(ok):
        step = quat_multiply(quat_conjugate(q[:-1][ok]), q[1:][ok])
        rates[1:][ok] = quat_to_rotvec(step) / dt
    return rates


def reference_delay(gyro: np.ndarray, reference_quaternion: np.ndarray, dt: float, *,
                    interval_mean: bool = True, max_delay: float = 0.02,
                    min_rate: float = 0.5, z_min: float = 5.0) -> tuple[float, float]:
    """(delay in samples, its z score): how many samples a reference attitude
    ``reference_quaternion`` (N, 4, body to navigation, NaN where absent) lags the gyro
    ``gyro`` (N, 3, rad/s) sampled every ``dt`` s, found from their rates alone (at most
    :data:`FIT_SAMPLES` samples): the lag, within ``+-max_delay`` s, at which the reference's
    rates (:func:`reference_rates`, interpolated linearly between samples) are nearest the
    gyro's in the mean square over the samples turning faster than ``min_rate`` rad/s.
    Positive: the reference is late (its sample ``k`` describes the attitude at ``k -
    delay``); negative: it is early, or the IMU late.  ``interval_mean``: as
    :func:`magnetometer_delay`'s.  0 where the best lag's improvement over none is not
    ``z_min`` standard errors (summed over 1 s blocks), or too few samples turn."""
    from scipy.optimize import minimize_scalar  # not on the estimate's import path

    g = as_array("gyro", np.asarray(gyro[:FIT_SAMPLES], dtype=float), ndim=2, trailing=(3,),
                 finite=False)
    q = np.asarray(reference_quaternion[:FIT_SAMPLES], dtype=float)
    if q.shape != (g.shape[0], 4):
        raise ValueError(f"argument 'reference_quaternion' must be ({g.shape[0]}, 4), one "
                         f"quaternion per gyro sample; got {q.shape}")
    positive("max_delay", max_delay, unit="s")
    positive("min_rate", min_rate, unit="rad/s")
    wr = reference_rates(q, dt)
    if not interval_mean:  # an instantaneous rate is the mean of the interval around it
        wr = np.vstack([0.5 * (wr[1:] + wr[:-1]), np.full((1, 3), np.nan)])
    span = max(1, int(np.ceil(max_delay / dt)))
    n = g.shape[0]
    k = np.arange(span, n - span - 1)
    turning = np.linalg.norm(np.nan_to_num(g[k]), axis=1) > min_rate
    k = k[turning & np.all(np.isfinite(g[k]), axis=1)]
    block = max(1, round(1.0 / dt))

    def residual(lag: float, rows: np.ndarray) -> np.ndarray:
        at = rows + lag
        i0 = np.floor(at).astype(np.int64)
        f = (at - i0)[:, None]
        r = g[rows] - ((1.0 - f) * wr[i0] + f * wr[i0 + 1])
        return np.sum(r * r, axis=1)

    # the samples whose residual is finite at every lag tried (a missing reference row
    # leaves them out whatever the lag)
    lags = np.arange(-span, span + 1, dtype=float)
    res = np.array([residual(lag, k) for lag in lags])
    ok = np.all(np.isfinite(res), axis=0)
    k, res = k[ok], res[:, ok]
    if k.size < 3 * block:
        return 0.0, 0.0
    best = int(np.argmin(res.mean(axis=1)))
    lo, hi = lags[max(best - 1, 0)], lags[min(best + 1, lags.size - 1)]
    found = minimize_scalar(lambda lag: float(residual(lag, k).mean()), bounds=(lo, hi),
                            method="bounded", options={"xatol": 1e-3}).x
    z = _block_z(residual(0.0, k) - residual(float(found), k), block)
    if not z > z_min or abs(found) >= span:
        return 0.0, z
    return float(found), z


def aligned_reference(reference_quaternion: np.ndarray, delay: float) -> np.ndarray:
    """The reference attitude (N, 4) at the gyro's times, for a reference ``delay`` samples
    late (:func:`reference_delay`): row ``k`` is the reference at ``k + delay``, interpolated
    between its two neighbouring rows (component-wise in one hemisphere, normalised), NaN
    where either is missing or beyond the log's ends."""
    q = as_array("reference_quaternion", np.asarray(reference_quaternion, dtype=float),
                 ndim=2, trailing=(4,), finite=False)
    if not np.isfinite(delay):
        raise ValueError(f"argument 'delay' must be a finite number of samples; got {delay!r}")
    n = q.shape[0]
    at = np.arange(n) + float(delay)
    i0 = np.floor(at).astype(np.int64)
    f = at - i0
    inside = (i0 >= 0) & ((i0 <= n - 2) | ((i0 == n - 1) & (f == 0.0)))
    i0 = np.clip(i0, 0, n - 1)
    a, b = q[i0], q[np.minimum(i0 + 1, n - 1)]
    b = np.where((np.sum(a * b, axis=1) < 0.0)[:, None], -b, b)
    mixed = (1.0 - f)[:, None] * a + f[:, None] * b
    out = np.where((f == 0.0)[:, None], a, mixed / np.linalg.norm(mixed, axis=1,
                                                                 keepdims=True))
    out[~inside] = np.nan
    return out
