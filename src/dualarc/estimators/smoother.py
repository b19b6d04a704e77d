"""The best offline answer: a two-filter (forward-backward) smoother over the attitude filter.

A recorded log is offline data: the attitude at sample ``k`` may use the samples after ``k``
too.  :func:`smooth` runs the filter of :mod:`dualarc.estimators.filter` forward, and once more
on the time-reversed log (a *backward filter*), and fuses the two per sample in information form
on the filter's own error state::

    from dualarc.estimators.smoother import smooth
    est = smooth(log)                     # the same models, config and shapes as estimate(log)

Why two filters and not Rauch-Tung-Striebel
-------------------------------------------
An error-state RTS pass needs, per covariance step, the prior and posterior covariances and the
transition ``Phi`` the filter used.  The public seam (:func:`~.filter.run`) outputs the posterior
only; ``Phi`` and ``Q`` would have to be rebuilt outside the kernel from the gyro, the bias
estimate and the update schedule (the 200 Hz covariance steps, the mean rate over each step,
the gyro sample convention), and so would the parts of the kernel that are not a plain
linear-Gaussian step: the bias-variance cap in ``Q``, the scale-factor noise, re-alignments,
the low-pass shifts after a bias correction.  Any mismatch makes ``P[k+1|k]^-1`` wrong and RTS
amplifies it; a refactoring of the kernel would silently break it.  The two-filter form needs
nothing but :func:`~.filter.prepare` and :func:`~.filter.run`: each pass is the filter itself,
with its own ``Phi``, ``Q``, gates and Joseph updates. Its costs: the sample ``k``'s own
observation enters both passes (the forward low-passed gravity uses the samples up to ``k``,
the backward one those from ``k``: one shared sample of a 3 s low-pass, a negligible double
count; an event observation at ``k`` would count twice at that sample only), and each pass is
linearised about its own estimate.

The backward pass
-----------------
* Time reversed: ``t' = t[-1] - t[::-1]``; the gyro negated and reversed.  With interval-mean
  gyro samples (the mean rate over ``(t[k-1], t[k]]``, the default) the reversed interval
  ``(t'[j-1], t'[j]]`` is the original ``(t[N-1-j], t[N-j]]``, whose mean rate is ``gyro[N-j]``:
  the reversed gyro is shifted by one sample (``-gyro[N-j]``); instantaneous samples are not.
  The accelerometer (and the accelerometer array) and the magnetometer are reversed, unchanged.
  The attitude (body -> NED) is the same state in both directions; the backward gyro bias is
  ``-bias``, its bias error ``-dbeta`` (signs flipped before the fusion).
* Only models that reverse correctly run backward (:data:`REVERSIBLE_MODELS`):
  :class:`~.models.Gravity`, :class:`~.models.ZeroRate`, :class:`~.models.CoordinatedTurn`,
  :class:`~.models.Magnetometer` (a lone IMU's physics is the same backward in time),
  :class:`~.models.GnssVelocity` and :class:`~.models.AirData`: a log flown backwards has its
  velocity negated (``dv/dt' = dv/dt`` and ``w' x v' = w x v``: the INS's specific-force
  kinematics and the air-data acceleration ``dV_b/dt + w x V_b`` are the forward ones), so
  the reversed log carries ``-v`` as GNSS velocity and ``metadata['time_reversed']``, which
  turns the air-relative velocity round (:func:`~.models.gravity.air_velocity_body`).  The
  truth-fed or given-vector models and the air-data INS are left out of the backward pass
  (named in ``metadata['smoother']['dropped_backward']``; ``ZeroRate`` alone when nothing
  else reverses); the INS states (velocity, accelerometer bias or wind) are the forward
  pass's.
* Its start: the forward estimate's attitude at the last sample (the linearisation point a
  backward pass started in a turn or a pull could not find by levelling: the accelerometer
  there reads load factor), with the turn-on prior's covariance plus the forward's final
  attitude covariance (it inherits the forward's error there; the start's information, less
  than either, is counted twice in the fusion only until the backward pass's own
  observations outweigh it); the bias prior ``N(-b_N, bias_sigma^2)``, ``b_N`` the forward
  estimate's bias at the last sample (``initial_bias`` or 0 where that is not finite): an
  artificial prior of the two-filter smoother, divided out in the fusion below, so its mean
  changes nothing in a linear-Gaussian filter, while in this one it gives the backward pass a
  linearisation point near the bias from its first sample.  Started at the forward prior's
  mean instead (``-b0``), the backward pass had to learn the bias through a nonlinear
  transient its covariance did not follow: where it starts after a roll-out with air data
  (``turn60``, calm) the smoothed bias NEES was over its band on every seed
  (``benchmarks/bench_air_turn.py``; docs/estimators.md).  The backward pass therefore runs
  after the forward one.

The fusion (``fusion="attitude"``, the default without velocity states)
-----------------------------------------------
Per sample, the backward estimate is expressed as an error about the forward one (body frame,
right-multiplicative as in the kernel: ``q = q_f (x) exp(da)``): ``d = [log(q_f^-1 (x) q_b),
b_b - b_f]``, its covariance ``A P_b A^T`` with ``A = diag(J_r^-1(d_a), I)`` (SO(3)'s right
Jacobian), both passes' attitude errors rotated onto two tilt axes and the heading axis (the
navigation vertical in body axes).  Then, block by block, the two-filter fusion of the marginals:

* tilt (2): ``P_s = (P_f^-1 + P_b^-1)^-1``, ``dx = P_s P_b^-1 d`` (the backward start's
  tilt prior is not removed: see its start above);
* bias (3): each pass has a prior of information ``Y_0 = bias_sigma^-2 I`` (the filter caps
  the bias variance at ``bias_sigma^2``: its prior holds at every sample), the forward one
  about ``b0``, the backward one about ``b_N``; the backward prior is divided out:
  ``P_s = (P_f^-1 + P_b^-1 - Y_0)^-1``, ``dx = P_s (P_b^-1 d - Y_0 (b_N - b_f))`` (where that
  is not positive definite the prior stays counted twice; the count is in
  ``metadata['smoother']['prior_twice_samples']``);
* heading: not fused (:data:`FUSE_HEADING`): a 6-axis log has none, and with a magnetometer
  the fused heading measured worse than the forward one; the smoothed heading is the forward
  pass's (turned only by the tilt correction's rotation).

``q_s = q_f (x) exp(dx_a)``, ``b_s = b_f + dx_b``.  The smoothed covariance: each block's fused
covariance, the forward pass's correlations between the blocks kept (a congruence ``T P_f
T^T`` with ``T`` block-diagonal, ``T_i = chol(P_s,i) chol(P_f,i)^-1``: positive definite).

Why block by block and not jointly (``fusion="joint"``, the default for the INS): the joint form
(tilt and bias together, ``Y_s = P_f^-1 + P_b^-1 - Y_0``) is the exact two-filter smoother for a
linear-Gaussian filter, but it trusts each pass's tilt-bias cross-covariance, and the filter's is
not honest while it converges (its first 20 s on a tumble: a joint tilt + bias NEES over 100 for
5 dof while the tilt and bias marginals have 14 and 11).  Measured on the tumble of
``tests/test_smoother.py`` (4 seeds): joint fusion tilt RMS 0.24 deg with a NEES of 65, block
fusion 0.13 deg with 4.7 (forward 0.56 deg, 9.4).  The block form uses less than all the
information (it ignores the cross-correlations between the passes' blocks), never more.

The INS (:class:`~.models.GnssVelocity`: a filter with velocity states) is the other way
round: there the GNSS velocity reaches the tilt through the tilt-velocity-bias coupling, and
the cross-covariances that carry it are honest (the smoothed NEES of
``tests/test_consistency.py``'s GNSS cases inside their bands).  Its joint fusion
(:func:`_fuse_ins`) takes the tilt, the gyro bias and the velocity together (eight states in
the rotated basis; the heading is not fused, the accelerometer bias keeps the forward
estimate), the backward velocity and its error of the opposite sign (the reversed log flies
with ``-v``), the backward pass's bias prior divided out as above; the velocity is smoothed
too, and the full covariance follows by the congruence of :func:`_with_ins_states`'s kind on
the fused rows.  Measured against the block fusion on the 16 aircraft cases of
``benchmarks/bench_gnss_aiding.py`` (seed 21, 3 runs) the largest roll and pitch errors of
the smoothed GNSS estimate are at or below the block fusion's in all 32 cells, equal in two
(docs/estimators.md has the table), and
``benchmarks/bench_smoothing_bound.py`` puts it nearer its Cramer-Rao bound.  So
``fusion="auto"`` (the default) fuses the GNSS INS jointly, where both passes carry the
velocity, and the others block by block: the air-data INS too, whose backward pass is the
6-state filter (``"joint"`` fuses the tilt and bias of those jointly, without velocity).

Where either pass is not finite (a failed run) the forward estimate is kept
(``metadata['smoother']['forward_only_samples']``).

Fused by the 6-state forms (``fusion="attitude"``, or ``"joint"`` where the backward pass is
not the INS), the smoothed covariance of a 9- or 12-state filter is the forward one with its
first 6 x 6 block replaced by the fused one and the cross-covariances carried by the same
congruence (:func:`_with_ins_states`), and the velocity is the forward pass's.

Memory: both passes keep their full covariance at every sample (n x n floats each); a log of
tens of millions of samples needs a chunked form that this module does not provide.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._jit import njit
from ..attitude import (
    quat_conjugate,
    quat_multiply,
    quat_to_dcm,
    quat_to_euler,
    quat_to_rotvec,
    rotvec_to_quat,
)
from ..validation import as_array, choice
from .attitude_estimate import AttitudeEstimate
from .filter import FilterConfig, FilterPlan, prepare, run
from .models import (
    AirData,
    CoordinatedTurn,
    GnssVelocity,
    Gravity,
    Magnetometer,
    MeasurementModel,
    ZeroRate,
)

__all__ = ["FUSIONS", "REVERSIBLE_MODELS", "SMOOTH_MAX_SAMPLES", "causal_note", "reversed_log",
           "smooth", "smooth_limit"]

#: Samples (runs x samples) of a 6-state filter up to which ``dualarc estimate`` and
#: ``dualarc.estimate`` smooth by default; a longer log is estimated causally, with a note
#: saying so.  Both passes and the fusion keep per-sample covariances and estimates (about
#: 2.2 KiB per sample for the 6-state default with a magnetometer: 980-1,005 MiB peak at
#: 400,000 samples, ``benchmarks/bench_memory.py``), so this keeps the default under 1 GB;
#: :func:`smooth_limit` scales it for the INS's 9 or 12 states.
SMOOTH_MAX_SAMPLES = 300_000


def smooth_limit(models: tuple[MeasurementModel, ...], base: int = SMOOTH_MAX_SAMPLES) -> int:
    """The most samples the default smooths with these ``models``: ``base`` for a 6-state
    filter, times ``(6 / n)^2`` for ``n`` error states (the covariances grow as ``n^2``)."""
    n = 6
    for m in models:
        if isinstance(m, GnssVelocity):
            n = max(n, 12 if m.accel_bias else 9)
        elif "error states 9:12" in m.claims:
            n = 12
    return int(base * (6.0 / n) ** 2)


def causal_note(samples: int, limit: int) -> str:
    """What a log too long to smooth (``samples`` > ``limit``) is told."""
    return (f"causal estimate: the log has {samples} samples, more than the {limit} that are "
            "smoothed in memory with these models")

#: Model types whose observation is the same physics backward in time (exact types: a
#: subclass such as ``AirData`` does not reverse with a sign).
REVERSIBLE_MODELS: tuple[type, ...] = (Gravity, ZeroRate, CoordinatedTurn, Magnetometer,
                                       GnssVelocity, AirData)

#: How the backward pass is fused (:func:`smooth`'s ``fusion``; the module docstring):
#: ``"auto"`` is ``"joint"`` where both passes are the INS (velocity states), else
#: ``"attitude"`` (the air-data INS, whose backward pass is the 6-state filter, included).
FUSIONS = ("auto", "attitude", "joint")

#: Fuse the backward pass's heading where it has a heading source (its magnetometer).  Off:
#: on the synthetic 9-axis tumble of ``tests/test_magnetometer.py`` the fused heading was worse
#: than the forward one (0.41 -> 0.48 and 0.47 -> 0.64 deg RMS, seeds 0 and 1), the
#: magnetometer heading's covariance not honest enough to fuse; the smoothed heading is the
#: forward pass's, the tilt and the bias are smoothed.
FUSE_HEADING = False

#: Error states the smoother fuses: attitude (3) and gyro bias (3).
N_FUSED = 6


def _flip(x: np.ndarray | None) -> np.ndarray | None:
    return None if x is None else np.ascontiguousarray(np.flip(np.asarray(x), axis=1))


def _flip1(x: np.ndarray | None) -> np.ndarray | None:
    """A per-sample (B, N) or (N,) series reversed in time."""
    return None if x is None else np.ascontiguousarray(np.flip(np.asarray(x), axis=-1))


def reversed_log(log: Any, gyro_sample: str) -> Any:
    """The time-reversed lone-IMU part of ``log`` (a :class:`~dualarc.sensors.log.SensorLog`):
    time ``t[-1] - t[::-1]``, the gyro negated and reversed (shifted by one sample for
    ``gyro_sample == "interval-mean"``, see the module docstring), the accelerometer (and the
    array), the magnetometer reversed; GNSS, air data, reference and truth left out."""
    from ..sensors.log import SensorLog

    if gyro_sample not in ("instantaneous", "interval-mean"):
        raise ValueError(f"argument 'gyro_sample' must be 'instantaneous' or 'interval-mean'; "
                         f"got {gyro_sample!r}")
    t = np.asarray(log.time, dtype=float)
    gyro = np.asarray(log.gyro, dtype=float)
    g_rev = -np.flip(gyro, axis=1)
    if gyro_sample == "interval-mean":
        # reversed sample j >= 1 is the mean over original (t[N-1-j], t[N-j]]: gyro[N-j]
        g_rev = np.concatenate([g_rev[:, :1], -np.flip(gyro[:, 1:], axis=1)], axis=1)
    meta = dict(getattr(log, "metadata", {}) or {})
    meta["time_reversed"] = True
    gv = getattr(log, "gnss_velocity", None)
    gv_rev = None if gv is None else -_flip(gv)
    air = {k: _flip1(getattr(log, k, None)) for k in ("airspeed", "alpha", "beta")}
    return SensorLog(time=t[-1] - t[::-1], gyro=np.ascontiguousarray(g_rev),
                     gnss_velocity=gv_rev, **air,
                     accel=_flip(log.accel), array=_flip(getattr(log, "array", None)),
                     geometry=getattr(log, "geometry", None),
                     saturated=_flip(getattr(log, "saturated", None)),
                     magnetometer=_flip(getattr(log, "magnetometer", None)), metadata=meta)


def _backward_models(models: tuple[MeasurementModel, ...], log_b: Any
                     ) -> tuple[tuple[MeasurementModel, ...], list[str]]:
    keep = tuple(m for m in models if type(m) in REVERSIBLE_MODELS and m.available(log_b))
    dropped = [type(m).__name__ for m in models if m not in keep]
    if not keep:
        keep = (ZeroRate(),)
    return keep, dropped


@njit
def _chol_inv(A, m, out, L) -> bool:
    """``out[:m, :m] = A[:m, :m]^-1`` for a symmetric positive-definite ``A`` (Cholesky, ``L``
    scratch); False (``out`` undefined) when ``A`` is not positive definite."""
    if not _chol(A, m, L):
        return False
    # L^-1 (lower), then out = L^-T L^-1
    for i in range(m):
        for j in range(m):
            out[i, j] = 0.0
    for j in range(m):
        out[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, m):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * out[k, j]
            out[i, j] = s / L[i, i]
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for k in range(i, m):
                s += out[k, i] * out[k, j]
            L[i, j] = s
    for i in range(m):
        for j in range(i + 1):
            out[i, j] = L[i, j]
            out[j, i] = L[i, j]
    return True


@njit
def _chol(A, m, L) -> bool:
    """Lower Cholesky factor of ``A[:m, :m]`` into ``L`` (upper part zeroed)."""
    for i in range(m):
        for j in range(m):
            L[i, j] = 0.0
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not (s > 0.0):
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return True


@njit
def _sub(P, idx, m, out) -> None:
    """``out[:m, :m] = P[idx, idx]`` (a principal submatrix)."""
    for i in range(m):
        for j in range(m):
            out[i, j] = P[idx[i], idx[j]]


@njit
def _fuse_block(Pf, Pb, d, idx, m, prior, y0, mu0, joint_out, dx, Pn, Yf, Yb, Ys, L) -> int:
    """Two-filter fusion of the block ``idx`` (m states) of the rotated error state: the
    forward marginal (mean 0, ``Pf[idx, idx]``) and the backward one (mean ``d[idx]``,
    ``Pb[idx, idx]``), the prior (information ``y0``, mean ``mu0`` in the same coordinates;
    ``prior`` False: none) counted once where that stays positive definite.  Writes the
    correction ``dx[idx]`` and the fused covariance ``Pn[:m, :m]``; returns 0, 1 (the prior
    left counted twice), or -1 (a marginal not positive definite: nothing written)."""
    _sub(Pf, idx, m, Pn)
    if not _chol_inv(Pn, m, Yf, L):
        return -1
    _sub(Pb, idx, m, Pn)
    if not _chol_inv(Pn, m, Yb, L):
        return -1
    twice = 0
    for i in range(m):
        for j in range(m):
            Ys[i, j] = Yf[i, j] + Yb[i, j]
        if prior:
            Ys[i, i] -= y0[i]
    if not _chol_inv(Ys, m, Pn, L):
        if not prior:
            return -1
        twice = 1
        prior = False
        for i in range(m):
            Ys[i, i] += y0[i]
        if not _chol_inv(Ys, m, Pn, L):
            return -1
    for i in range(m):
        v = 0.0
        for j in range(m):
            v += Yb[i, j] * d[idx[j]]
        if prior:
            v -= y0[i] * mu0[i]
        joint_out[i] = v
    for i in range(m):
        v = 0.0
        for j in range(m):
            v += Pn[i, j] * joint_out[j]
        dx[idx[i]] = v
    return twice


@njit(nogil=True)
def _fuse_run(qf, bf, Pf, qb, bb, Pb, b0, y0, heading, joint, q_s, b_s, P_s):
    """One run (the module docstring): fills ``q_s`` (N, 4), ``b_s`` (N, 3), ``P_s`` (N, 6, 6);
    returns ``(samples where the bias prior stayed counted twice, forward-only samples)``.

    ``qf, bf, Pf`` the forward estimate; ``qb, bb, Pb`` the backward one in forward time, its
    bias and bias covariance rows already of the forward sign; ``b0`` (3,) and ``y0`` (3,) the
    mean (of the forward sign) and information of the backward pass's bias prior, divided
    out; ``heading``: the backward pass has a heading source (else its heading is
    marginalised out); ``joint``: fuse the tilt, heading and bias jointly
    (else block by block: tilt, heading, bias)."""
    n_s = qf.shape[0]
    twice = 0
    fwd_only = 0
    d = np.empty(6)
    dx = np.zeros(6)
    tmp = np.empty(6)
    J = np.empty((3, 3))
    S = np.empty((3, 3))
    G = np.zeros((6, 6))   # body error -> rotated error [tilt1, tilt2, heading, bias]
    Pfr = np.empty((6, 6))
    Pbr = np.empty((6, 6))
    M = np.empty((6, 6))
    Pn = np.empty((6, 6))
    T = np.zeros((6, 6))
    Lf = np.empty((6, 6))
    Ln = np.empty((6, 6))
    W0 = np.empty((6, 6))
    W1 = np.empty((6, 6))
    W2 = np.empty((6, 6))
    W3 = np.empty((6, 6))
    mu0 = np.empty(6)
    y0v = np.empty(6)
    m_att = 3 if heading else 2
    all_idx = np.array([0, 1, 2, 3, 4, 5]) if heading else np.array([0, 1, 3, 4, 5, 2])
    m_all = m_att + 3
    tilt_idx = np.array([0, 1])
    head_idx = np.array([2])
    bias_idx = np.array([3, 4, 5])
    for k in range(n_s):
        acc = 0.0  # NaN or inf anywhere makes the sum non-finite
        for i in range(4):
            acc += qf[k, i] + qb[k, i]
        for i in range(3):
            acc += bf[k, i] + bb[k, i]
        for i in range(6):
            for j in range(6):
                acc += Pf[k, i, j] * 0.0 + Pb[k, i, j] * 0.0
        ok = math.isfinite(acc)
        for i in range(4):
            q_s[k, i] = qf[k, i]
        for i in range(3):
            b_s[k, i] = bf[k, i]
        for i in range(6):
            for j in range(6):
                P_s[k, i, j] = Pf[k, i, j]
        if not ok:
            fwd_only += 1
            continue
        # ---- the backward estimate as an error about the forward one (body frame) ----
        w0, x0, y0_, z0 = qf[k, 0], -qf[k, 1], -qf[k, 2], -qf[k, 3]
        w1, x1, y1, z1 = qb[k, 0], qb[k, 1], qb[k, 2], qb[k, 3]
        ew = w0 * w1 - x0 * x1 - y0_ * y1 - z0 * z1
        ex = w0 * x1 + x0 * w1 + y0_ * z1 - z0 * y1
        ey = w0 * y1 - x0 * z1 + y0_ * w1 + z0 * x1
        ez = w0 * z1 + x0 * y1 - y0_ * x1 + z0 * w1
        if ew < 0.0:
            ew, ex, ey, ez = -ew, -ex, -ey, -ez
        sv = math.sqrt(ex * ex + ey * ey + ez * ez)
        ang = 2.0 * math.atan2(sv, ew)
        kk = ang / sv if sv > 1e-12 else 2.0 / ew
        tmp[0], tmp[1], tmp[2] = kk * ex, kk * ey, kk * ez
        for i in range(3):
            tmp[3 + i] = bb[k, i] - bf[k, i]
        # J_r^-1(d_a) = I + S/2 + c S^2: the backward error covariance about q_f
        c = (1.0 / 12.0 if ang < 1e-4 else
             1.0 / (ang * ang) - (1.0 + math.cos(ang)) / (2.0 * ang * math.sin(ang)))
        S[0, 0], S[0, 1], S[0, 2] = 0.0, -tmp[2], tmp[1]
        S[1, 0], S[1, 1], S[1, 2] = tmp[2], 0.0, -tmp[0]
        S[2, 0], S[2, 1], S[2, 2] = -tmp[1], tmp[0], 0.0
        for i in range(3):
            for j in range(3):
                s2 = S[i, 0] * S[0, j] + S[i, 1] * S[1, j] + S[i, 2] * S[2, j]
                J[i, j] = (1.0 if i == j else 0.0) + 0.5 * S[i, j] + c * s2
        # ---- rotated basis: two tilt axes and the heading axis (the navigation vertical in
        # body axes, the third row of R(q_f)), then the bias ----
        qw, qx, qy, qz = qf[k, 0], qf[k, 1], qf[k, 2], qf[k, 3]
        ux = 2.0 * (qx * qz - qw * qy)
        uy = 2.0 * (qy * qz + qw * qx)
        uz = qw * qw - qx * qx - qy * qy + qz * qz
        nu = math.sqrt(ux * ux + uy * uy + uz * uz)
        ux, uy, uz = ux / nu, uy / nu, uz / nu
        if abs(ux) < 0.9:
            ax, ay, az = 1.0, 0.0, 0.0
        else:
            ax, ay, az = 0.0, 1.0, 0.0
        t1x, t1y, t1z = uy * az - uz * ay, uz * ax - ux * az, ux * ay - uy * ax
        nt = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
        t1x, t1y, t1z = t1x / nt, t1y / nt, t1z / nt
        t2x, t2y, t2z = uy * t1z - uz * t1y, uz * t1x - ux * t1z, ux * t1y - uy * t1x
        G[0, 0], G[0, 1], G[0, 2] = t1x, t1y, t1z
        G[1, 0], G[1, 1], G[1, 2] = t2x, t2y, t2z
        G[2, 0], G[2, 1], G[2, 2] = ux, uy, uz
        for i in range(3):
            G[3 + i, 3 + i] = 1.0
        # forward: G Pf G^T; backward: (G A) Pb (G A)^T with A = diag(J, I); d = G tmp
        for i in range(6):
            v = 0.0
            for j in range(6):
                v += G[i, j] * tmp[j]
            d[i] = v
        for i in range(6):
            for j in range(6):
                M[i, j] = 0.0
        for i in range(3):
            for j in range(3):
                v = 0.0
                for u in range(3):
                    v += G[i, u] * J[u, j]
                M[i, j] = v
            M[3 + i, 3 + i] = 1.0
        _abat(G, Pf[k], Ln, Pfr)
        _abat(M, Pb[k], Ln, Pbr)
        for i in range(6):
            dx[i] = 0.0
        for i in range(3):
            y0v[i] = y0[i]
            mu0[i] = b0[i] - bf[k, i]
        bad = False
        if joint:
            # the prior on the bias rows of the joint block (tilt, [heading,] bias)
            for i in range(m_all):
                y0v[i] = y0[all_idx[i] - 3] if all_idx[i] >= 3 else 0.0
                mu0[i] = (b0[all_idx[i] - 3] - bf[k, all_idx[i] - 3]) if all_idx[i] >= 3 else 0.0
            r = _fuse_block(Pfr, Pbr, d, all_idx, m_all, True, y0v, mu0, tmp, dx, Pn,
                            W0, W1, W2, W3)
            bad = r < 0
            if not bad:
                twice += r
                # the fused covariance of the fused rows; a row left out (heading) keeps
                # its forward variance and its correlations scaled with the congruence below
                _sub(Pfr, all_idx, m_all, M)
                bad = not (_chol(M, m_all, Lf) and _chol(Pn, m_all, Ln))
                if not bad:
                    for i in range(6):
                        for j in range(6):
                            T[i, j] = 0.0
                        T[i, i] = 1.0
                    _congruence_rows(T, Lf, Ln, all_idx, m_all)
        else:
            r = _fuse_block(Pfr, Pbr, d, tilt_idx, 2, False, y0v, mu0, tmp, dx, Pn,
                            W0, W1, W2, W3)
            bad = r < 0
            for i in range(6):
                for j in range(6):
                    T[i, j] = 0.0
                T[i, i] = 1.0
            if not bad:
                _sub(Pfr, tilt_idx, 2, M)
                bad = not (_chol(M, 2, Lf) and _chol(Pn, 2, Ln))
                if not bad:
                    _congruence_rows(T, Lf, Ln, tilt_idx, 2)
            if not bad and heading:
                r = _fuse_block(Pfr, Pbr, d, head_idx, 1, False, y0v, mu0, tmp, dx, Pn,
                            W0, W1, W2, W3)
                bad = r < 0
                if not bad:
                    T[2, 2] = math.sqrt(Pn[0, 0] / Pfr[2, 2])
            if not bad:
                r = _fuse_block(Pfr, Pbr, d, bias_idx, 3, True, y0v, mu0, tmp, dx, Pn,
                            W0, W1, W2, W3)
                bad = r < 0
                if not bad:
                    twice += r
                    _sub(Pfr, bias_idx, 3, M)
                    bad = not (_chol(M, 3, Lf) and _chol(Pn, 3, Ln))
                    if not bad:
                        _congruence_rows(T, Lf, Ln, bias_idx, 3)
        if bad:
            fwd_only += 1
            continue
        # P_s = G^T T (G Pf G^T) T^T G: each block's fused covariance, the forward
        # correlations between the blocks kept (a congruence: positive definite)
        _abat(T, Pfr, Ln, Pn)
        for i in range(6):
            for j in range(6):
                Lf[i, j] = G[j, i]
        _abat(Lf, Pn, Ln, M)
        for i in range(6):
            for j in range(6):
                Pn[i, j] = M[i, j]
        for i in range(6):
            for j in range(6):
                P_s[k, i, j] = 0.5 * (Pn[i, j] + Pn[j, i])
        # the correction back into the body frame: da = G_att^T dx_att
        for i in range(3):
            tmp[i] = G[0, i] * dx[0] + G[1, i] * dx[1] + G[2, i] * dx[2]
        th = math.sqrt(tmp[0] * tmp[0] + tmp[1] * tmp[1] + tmp[2] * tmp[2])
        ch = math.cos(0.5 * th)
        sk = 0.5 - th * th / 48.0 if th < 1e-6 else math.sin(0.5 * th) / th
        rw, rx, ry, rz = ch, sk * tmp[0], sk * tmp[1], sk * tmp[2]
        nw = qw * rw - qx * rx - qy * ry - qz * rz
        nx = qw * rx + qx * rw + qy * rz - qz * ry
        ny = qw * ry - qx * rz + qy * rw + qz * rx
        nz = qw * rz + qx * ry - qy * rx + qz * rw
        nn = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        q_s[k, 0], q_s[k, 1], q_s[k, 2], q_s[k, 3] = nw / nn, nx / nn, ny / nn, nz / nn
        for i in range(3):
            b_s[k, i] = bf[k, i] + dx[3 + i]
    return twice, fwd_only


@njit
def _abat(A, P, W, out) -> None:
    """``out = A P A^T`` (6 x 6; the zeros of ``A`` skipped; ``W`` scratch)."""
    for i in range(6):
        for j in range(6):
            W[i, j] = 0.0
        for u in range(6):
            a = A[i, u]
            if a != 0.0:
                for j in range(6):
                    W[i, j] += a * P[u, j]
    for i in range(6):
        for j in range(6):
            out[i, j] = 0.0
    for j in range(6):
        for u in range(6):
            a = A[j, u]
            if a != 0.0:
                for i in range(6):
                    out[i, j] += W[i, u] * a


@njit
def _congruence_rows(T, Lf, Ln, idx, m) -> None:
    """``T[idx, idx] = Ln Lf^-1`` (``Lf``, ``Ln`` lower Cholesky factors of the forward and
    the fused covariance of the block): ``T Pf T^T`` then has the fused block."""
    for i in range(m):
        for j in range(m - 1, -1, -1):
            v = Ln[i, j]
            for u in range(j + 1, m):
                v -= T[idx[i], idx[u]] * Lf[u, j]
            T[idx[i], idx[j]] = v / Lf[j, j]


#: Samples per thread of the fusion below which it runs in one thread.
FUSE_THREAD_MIN = 50_000


def _fuse_threads(ins, b0, y0, heading: bool, joint: bool, outs) -> tuple[int, int]:
    """:func:`_fuse_run` over contiguous slices of the samples in threads (each sample is
    independent; the compiled loop releases the GIL)."""
    n_s = ins[0].shape[0]
    workers = max(1, min(os.cpu_count() or 1, n_s // FUSE_THREAD_MIN))
    edges = np.linspace(0, n_s, workers + 1).round().astype(int)

    def call(lo: int, hi: int) -> tuple[int, int]:
        return _fuse_run(*(a[lo:hi] for a in ins), b0, y0, heading, joint,
                         *(o[lo:hi] for o in outs))

    if workers == 1:
        return call(0, n_s)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        parts = list(pool.map(call, edges[:-1], edges[1:]))
    return sum(p[0] for p in parts), sum(p[1] for p in parts)


def _yaw_quat(psi: float) -> np.ndarray:
    """A rotation by ``psi`` (rad) about the navigation vertical."""
    return np.array([math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi)])


def _positive_definite(M: np.ndarray) -> np.ndarray:
    """Per matrix of the stack ``M`` (..., m, m): finite and positive definite."""
    m = M.shape[-1]
    with np.errstate(invalid="ignore"):
        ok = np.all(np.isfinite(M), axis=(-2, -1))
        ok &= np.linalg.eigvalsh(np.where(ok[..., None, None], M, np.eye(m))).min(-1) > 0.0
    return ok


def _congruence(P_new: np.ndarray, P_old: np.ndarray) -> np.ndarray:
    """``T = chol(P_new) chol(P_old)^-1`` per matrix of the stacks (positive definite), so that
    ``T P_old T^T = P_new``: the congruence that carries a fused block's new covariance onto
    the correlations of the states left out of it."""
    Lo, Ln = np.linalg.cholesky(P_old), np.linalg.cholesky(P_new)
    # T^T = solve(Lo^T, Ln^T)
    return np.swapaxes(np.linalg.solve(np.swapaxes(Lo, -1, -2), np.swapaxes(Ln, -1, -2)),
                       -1, -2)


def _with_ins_states(P_f: np.ndarray, P6: np.ndarray) -> np.ndarray:
    """The full smoothed covariance of a 9- or 12-state filter: ``T P_f T^T`` with ``T =
    diag(T6, I)``, ``T6 = chol(P6) chol(P_f[:6, :6])^-1`` (so its first block is the fused
    ``P6``, the INS states keep the forward covariance, their correlations with attitude and
    bias carried through ``T6``: positive semi-definite).  Samples where either factor fails
    (a failed run) keep the forward covariance."""
    out = np.array(P_f, dtype=float)
    m = N_FUSED
    Pf6 = P_f[..., :m, :m]
    ok = _positive_definite(Pf6) & _positive_definite(P6)
    T6 = _congruence(np.where(ok[..., None, None], P6, np.eye(m)),
                     np.where(ok[..., None, None], Pf6, np.eye(m)))
    cross = T6 @ P_f[..., :m, m:]
    out[..., :m, :m] = np.where(ok[..., None, None], P6, Pf6)
    out[..., :m, m:] = np.where(ok[..., None, None], cross, P_f[..., :m, m:])
    out[..., m:, :m] = np.swapaxes(out[..., :m, m:], -1, -2)
    return out


def _backward_prior(P0: np.ndarray, P_end: np.ndarray) -> np.ndarray:
    """The backward pass's initial covariance: its own turn-on prior ``P0`` (B, n, n) with the
    forward pass's final attitude covariance added (the backward pass starts at the forward's
    final attitude, and so inherits its error): the start's information is less than either,
    and counted twice in the fusion only until the backward pass's own observations outweigh
    it."""
    P = np.array(P0, dtype=float)
    add = np.nan_to_num(np.asarray(P_end, dtype=float)[:, :3, :3])
    P[:, :3, :3] += 0.5 * (add + np.swapaxes(add, -1, -2))
    return np.ascontiguousarray(P)


def _backward_bias_prior(b_end: np.ndarray, b0: np.ndarray) -> np.ndarray:
    """The mean (B, 3), of the forward sign, of the backward pass's bias prior: the forward
    estimate at the last sample, or the forward prior's mean ``b0`` where that is not finite.
    Its spread is the filter's ``bias_sigma`` either way.  Any prior of the backward pass gives
    the smoothed answer once divided out of the fusion (the two-filter smoother's artificial
    prior): dividing it out is exact whatever its mean, and a mean near the bias gives the
    backward filter a linearisation point near it from its first sample, so it does not learn
    the bias through a nonlinear transient the linearised covariance does not follow."""
    b = np.array(b_end, dtype=float)
    bad = ~np.all(np.isfinite(b), axis=-1)
    b[bad] = np.asarray(b0, dtype=float)[bad]
    return b


def _backward_start(q_end: np.ndarray) -> np.ndarray:
    """The backward pass's initial attitude: the forward estimate at the last sample (B, 4),
    or level with heading 0 where it is not finite."""
    q = np.array(q_end, dtype=float)
    bad = ~np.all(np.isfinite(q), axis=-1)
    q[bad] = [1.0, 0.0, 0.0, 0.0]
    return q


def _has_heading_source(models: tuple[MeasurementModel, ...], log: Any) -> bool:
    return any(type(m) is Magnetometer and m.available(log) for m in models)


def smooth(log: Any, *models: MeasurementModel, config: FilterConfig | None = None,
           initial=None, initial_bias=None, fusion: str = "auto") -> AttitudeEstimate:
    """The smoothed attitude and gyro bias of every run of ``log``: the forward filter
    (:func:`~.filter.estimate` with the same ``models``, ``config``, ``initial`` and
    ``initial_bias``) fused per sample with a filter run backward over the time-reversed log
    (method and its limits: the module docstring).  ``fusion`` (:data:`FUSIONS`): ``"auto"``
    (default) fuses the INS jointly where its backward pass is the INS too (GNSS velocity)
    and the others block by block (``"attitude"``); ``"joint"`` fuses jointly whatever the
    models.

    Returns an :class:`~.attitude_estimate.AttitudeEstimate` of the forward one's shapes and
    conventions: ``quaternion``, ``euler``, ``bias``, ``std`` and ``covariance`` smoothed,
    and the INS's ``velocity`` where it is fused jointly (its accelerometer bias, and the INS
    states of the 6-state fusions, are the forward pass's); ``nis``, ``flags``, ``status``
    and ``metadata['health']`` are the forward pass's;
    ``label`` starts with ``smoothed``; ``metadata['smoother']`` says how it was made."""
    fusion = choice("fusion", fusion, FUSIONS)
    if config is not None and not isinstance(config, FilterConfig):
        raise TypeError(f"argument 'config' must be a FilterConfig or None; got {config!r}")
    p = _two_passes(log, models, config, initial, initial_bias)
    if fusion == "auto":  # jointly where both passes are the INS (GNSS velocity)
        fusion = "joint" if _ins_fusable(p) else "attitude"
    est_f, n = p.est_f, p.n_states
    velocity = est_f.velocity
    if fusion == "joint" and _ins_fusable(p):
        q_out, b_out, velocity, cov, kept, forward_only, psis = _fuse_ins_runs(p)
        std = np.array(est_f.std)
        std[..., :n] = np.sqrt(np.maximum(np.einsum("bnii->bni", cov), 0.0))
    else:
        q_out, b_out, P6, kept, forward_only, psis = _fuse_passes(p, fusion)
        std = np.array(est_f.std)
        std[..., :N_FUSED] = np.sqrt(np.maximum(np.einsum("bnii->bni", P6), 0.0))
        cov = P6 if n == N_FUSED else _with_ins_states(est_f.covariance, P6)
    meta = dict(est_f.metadata)
    meta["estimator"] = "dualarc.estimators.smoother"
    meta["forward_label"] = est_f.label
    meta["smoother"] = _smoother_record(p, fusion, kept, forward_only, psis)
    return AttitudeEstimate(
        time=est_f.time, quaternion=q_out, euler=quat_to_euler(q_out, unit=True), bias=b_out,
        velocity=velocity, covariance=cov, std=std,
        innovations=None, nis=est_f.nis, flags=est_f.flags, status=est_f.status,
        label=f"smoothed (two-filter) {est_f.label}", metadata=meta,
        truth_fed=est_f.truth_fed)


@dataclass
class _TwoPasses:
    """The forward and backward passes of :func:`smooth` and what made them."""

    est_f: AttitudeEstimate
    est_b: AttitudeEstimate
    cfg_f: FilterConfig
    models_b: tuple[MeasurementModel, ...]
    dropped: Any
    heading_b: bool
    gyro_sample: str
    b_prior: np.ndarray  # the backward pass's bias prior mean (B, 3), of the forward sign
    n_states: int


def _two_passes(log: Any, models: tuple[MeasurementModel, ...], config: FilterConfig | None,
                initial: Any, initial_bias: Any) -> _TwoPasses:
    """The forward filter over ``log`` and the backward one over the time-reversed log,
    started from the forward one's final attitude and covariance."""
    plan_f = prepare(log, *models, config=config, initial=initial, initial_bias=initial_bias)
    models = plan_f.models
    cfg_f = plan_f.config
    est_meta_sample = (cfg_f.gyro_sample if cfg_f.gyro_sample is not None else
                       str(dict(getattr(log, "metadata", {}) or {}).get("gyro_sample",
                                                                        "interval-mean")))
    log_b = reversed_log(log, est_meta_sample)
    models_b, dropped = _backward_models(models, log_b)
    heading_b = FUSE_HEADING and _has_heading_source(models_b, log_b)
    cfg_b = replace(cfg_f, gyro_sample=est_meta_sample)
    b = plan_f.runs
    b0 = (np.zeros((b, 3)) if initial_bias is None else
          np.broadcast_to(as_array("initial_bias", initial_bias, trailing=(3,)), (b, 3)))
    est_f = run(plan_f, covariance="full")
    b_prior = _backward_bias_prior(est_f.bias[:, -1], b0)
    plan_b: FilterPlan = prepare(log_b, *models_b, config=cfg_b,
                                 initial=_backward_start(est_f.quaternion[:, -1]),
                                 initial_bias=-b_prior)
    plan_b = replace(plan_b, P0=_backward_prior(plan_b.P0, est_f.covariance[:, -1]))
    est_b = run(plan_b, covariance="full")
    return _TwoPasses(est_f, est_b, cfg_f, models_b, dropped, heading_b, est_meta_sample,
                      b_prior, plan_f.n_states)


def _backward_run(p: _TwoPasses, r: int):
    """Run ``r`` of the backward pass in forward time: attitude (turned about the vertical
    onto the forward heading at the last sample unless the backward heading is fused), bias
    and fused-state covariance (signs of the bias block turned).  Returns (q, bias, P, the
    heading turned through in rad or None)."""
    est_f, est_b = p.est_f, p.est_b
    sign = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])
    qb = np.flip(est_b.quaternion[r], axis=0)
    psi = None
    if not p.heading_b:
        # the backward heading onto the forward one at the last sample (navigation frame
        # turned about the vertical: the body-frame error state is unchanged)
        dq = quat_multiply(est_f.quaternion[r, -1], quat_conjugate(qb[-1]))
        psi = float(2.0 * np.arctan2(dq[3], dq[0])) if np.all(np.isfinite(dq)) else 0.0
        qb = quat_multiply(_yaw_quat(psi), qb)
    bb = -np.flip(est_b.bias[r], axis=0)
    Pb = np.flip(est_b.covariance[r, :, :N_FUSED, :N_FUSED], axis=0) * np.outer(sign, sign)
    return qb, bb, Pb, psi


def _fuse_passes(p: _TwoPasses, fusion: str):
    """The two passes fused run by run.  Returns (quaternion, bias, fused covariance, samples
    with the prior counted twice, forward-only samples, heading alignments)."""
    est_f, est_b = p.est_f, p.est_b
    sig_b = np.broadcast_to(np.asarray(p.cfg_f.bias_sigma, dtype=float), (3,))
    y0 = 1.0 / sig_b**2
    q_out = np.empty_like(est_f.quaternion)
    b_out = np.empty_like(est_f.bias)
    P6 = np.empty((*est_f.quaternion.shape[:2], N_FUSED, N_FUSED))
    kept = forward_only = 0
    psis = []
    assert est_f.covariance is not None and est_b.covariance is not None
    for r in range(est_f.quaternion.shape[0]):
        qb, bb, Pb, psi = _backward_run(p, r)
        if psi is not None:
            psis.append(float(psi))
        k_, f_ = _fuse_threads(
            (np.ascontiguousarray(est_f.quaternion[r]), np.ascontiguousarray(est_f.bias[r]),
             np.ascontiguousarray(est_f.covariance[r, :, :N_FUSED, :N_FUSED]),
             np.ascontiguousarray(qb), np.ascontiguousarray(bb), np.ascontiguousarray(Pb)),
            np.ascontiguousarray(p.b_prior[r]), y0, p.heading_b, fusion == "joint",
            (q_out[r], b_out[r], P6[r]))
        kept += k_
        forward_only += f_
    return q_out, b_out, P6, kept, forward_only, psis


#: The INS's jointly fused error states in the rotated basis ``[tilt north, tilt east,
#: heading, bias (3), velocity (3), accelerometer bias (3)]``: the tilt, the gyro bias and the
#: velocity (the heading is not fused, :data:`FUSE_HEADING`; the accelerometer bias, barely
#: observable, keeps the forward pass's estimate).
INS_FUSED = (0, 1, 3, 4, 5, 6, 7, 8)


def _jr_inv(phi: np.ndarray) -> np.ndarray:
    """SO(3)'s inverse right Jacobian (N, 3, 3) at the rotation vectors ``phi`` (N, 3)."""
    a = np.linalg.norm(phi, axis=-1)
    Sx = np.zeros((*phi.shape[:-1], 3, 3))
    Sx[..., 0, 1], Sx[..., 0, 2], Sx[..., 1, 2] = -phi[..., 2], phi[..., 1], -phi[..., 0]
    Sx = Sx - np.swapaxes(Sx, -1, -2)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(a < 1e-4, 1.0 / 12.0,
                     1.0 / a**2 - (1.0 + np.cos(a)) / (2.0 * a * np.sin(a)))
    return np.eye(3) + 0.5 * Sx + c[..., None, None] * (Sx @ Sx)


def _ins_fusable(p: _TwoPasses) -> bool:
    """Both passes are the INS with velocity states (the backward pass may have dropped it)."""
    cb = p.est_b.covariance
    return (p.n_states >= 9 and p.est_f.velocity is not None and p.est_b.velocity is not None
            and cb is not None and cb.shape[-1] == p.n_states)


def _information_fusion(Pf: np.ndarray, Pb: np.ndarray, d: np.ndarray, Y0: np.ndarray,
                        mu0: np.ndarray, ok: np.ndarray):
    """The two-filter fusion per sample of a forward marginal ``N(0, Pf)`` and a backward one
    ``N(d, Pb)`` (stacks, positive definite where ``ok``), the backward prior (information
    ``Y0``, mean ``mu0``) divided out where that stays positive definite.  Returns the fused
    covariance, the correction ``dx`` (0 where not ``ok``), where the prior stayed counted
    twice, and ``ok`` less the samples whose fused information is not positive definite."""
    Yf, Yb = np.linalg.inv(Pf), np.linalg.inv(Pb)
    Ys = Yf + Yb - Y0
    twice = ~_positive_definite(Ys)
    Ys = np.where(twice[:, None, None], Yf + Yb, Ys)
    Y0s = np.where(twice[:, None, None], 0.0, Y0)
    ok = ok & _positive_definite(Ys)
    P = np.linalg.inv(np.where(ok[:, None, None], Ys, np.eye(Ys.shape[-1])))
    P = 0.5 * (P + np.swapaxes(P, 1, 2))
    h = np.einsum("nij,nj->ni", Yb, d) - np.einsum("nij,nj->ni", Y0s, mu0)
    dx = np.where(ok[:, None], np.einsum("nij,nj->ni", P, h), 0.0)
    return P, dx, twice, ok


def _fuse_ins(p: _TwoPasses, r: int, y0: np.ndarray, qb: np.ndarray, bb: np.ndarray):
    """Run ``r`` of an INS fused jointly over :data:`INS_FUSED` (the module docstring's
    two-filter fusion, with the velocity), ``qb`` and ``bb`` the backward attitude and bias in
    forward time (:func:`_backward_run`): returns the smoothed quaternion (N, 4), bias,
    velocity (N, 3), covariance (N, n, n), the samples where the bias prior stayed counted
    twice and the samples where either pass is not finite (the forward estimate kept)."""
    est_f, est_b, n = p.est_f, p.est_b, p.n_states
    qf, bf, vf = est_f.quaternion[r], est_f.bias[r], est_f.velocity[r]
    Pf = est_f.covariance[r]
    vb = -np.flip(est_b.velocity[r], axis=0)  # the reversed log flies with -v
    sign = np.ones(n)
    sign[3:9] = -1.0  # the bias and velocity errors change sign backward, the accel bias not
    Pb = np.flip(est_b.covariance[r], axis=0) * np.outer(sign, sign)
    ok = (np.all(np.isfinite(qb), -1) & np.all(np.isfinite(bb), -1)
          & np.all(np.isfinite(vb), -1) & np.all(np.isfinite(Pb), (-2, -1))
          & np.all(np.isfinite(Pf), (-2, -1)) & np.all(np.isfinite(vf), -1))
    N = qf.shape[0]
    T = np.zeros((N, n, n))
    T[:, :3, :3] = quat_to_dcm(np.where(ok[:, None], qf, [1.0, 0.0, 0.0, 0.0]))
    T[:, 3:, 3:] = np.eye(n - 3)
    da = quat_to_rotvec(quat_multiply(quat_conjugate(qf), np.where(ok[:, None], qb, qf)))
    A = np.tile(np.eye(n), (N, 1, 1))
    A[:, :3, :3] = _jr_inv(np.where(ok[:, None], da, 0.0))
    S = list(INS_FUSED)
    Pfr = (T @ np.where(ok[:, None, None], Pf, np.eye(n)) @ np.swapaxes(T, 1, 2))
    TA = T @ A
    Pbr = (TA @ np.where(ok[:, None, None], Pb, np.eye(n)) @ np.swapaxes(TA, 1, 2))
    d = np.concatenate([np.einsum("nij,nj->ni", T[:, :3, :3], da), bb - bf, vb - vf], axis=1)
    d = np.where(ok[:, None], d, 0.0)[:, S]  # d covers the rotated indices 0..8
    eye = np.eye(len(S))
    Pf_S, Pb_S = Pfr[:, S][:, :, S], Pbr[:, S][:, :, S]
    # a marginal that is not positive definite keeps the forward estimate there (as the
    # 6-state fusion does)
    ok &= _positive_definite(Pf_S) & _positive_definite(Pb_S)
    Pf_S = np.where(ok[:, None, None], Pf_S, eye)
    Y0 = np.zeros((len(S), len(S)))
    Y0[2:5, 2:5] = np.diag(y0)
    mu0 = np.zeros((N, len(S)))
    mu0[:, 2:5] = p.b_prior[r] - bf
    P_S, dx, twice, ok = _information_fusion(Pf_S, np.where(ok[:, None, None], Pb_S, eye),
                                             d, Y0, mu0, ok)
    e_n = np.concatenate([dx[:, :2], np.zeros((N, 1))], axis=1)
    e_b = np.einsum("nji,nj->ni", T[:, :3, :3], e_n)
    q_s = np.where(ok[:, None], quat_multiply(qf, rotvec_to_quat(e_b)), qf)
    b_s, v_s = bf + dx[:, 2:5], vf + dx[:, 5:8]
    # the covariance: the fused block by a congruence that keeps the forward correlations of
    # the states left out (K P_f K^T, K = chol(P_S) chol(P_f,S)^-1 on the fused rows)
    K = np.tile(np.eye(n), (N, 1, 1))
    K[:, np.ix_(S, S)[0], np.ix_(S, S)[1]] = _congruence(P_S, Pf_S)
    Pout = np.swapaxes(T, 1, 2) @ (K @ Pfr @ np.swapaxes(K, 1, 2)) @ T
    Pout = np.where(ok[:, None, None], 0.5 * (Pout + np.swapaxes(Pout, 1, 2)), Pf)
    return q_s, b_s, v_s, Pout, int(np.sum(twice & ok)), int(np.sum(~ok))


def _fuse_ins_runs(p: _TwoPasses):
    """:func:`_fuse_ins` over every run: (quaternion, bias, velocity, covariance, samples with
    the prior counted twice, forward-only samples, heading alignments)."""
    est_f = p.est_f
    sig_b = np.broadcast_to(np.asarray(p.cfg_f.bias_sigma, dtype=float), (3,))
    q, b = np.empty_like(est_f.quaternion), np.empty_like(est_f.bias)
    v, P = np.empty_like(est_f.velocity), np.empty_like(est_f.covariance)
    kept = forward_only = 0
    psis = []
    for r in range(q.shape[0]):
        qb, bb, _, psi = _backward_run(p, r)
        if psi is not None:
            psis.append(float(psi))
        q[r], b[r], v[r], P[r], k_, f_ = _fuse_ins(p, r, 1.0 / sig_b**2, qb, bb)
        kept += k_
        forward_only += f_
    return q, b, v, P, kept, forward_only, psis


def _smoother_record(p: _TwoPasses, fusion: str, kept: int, forward_only: int,
                     psis: list[float]) -> dict[str, Any]:
    """``metadata['smoother']``: how the smoothed estimate was made."""
    return {
        "method": "two-filter: forward filter + backward filter on the time-reversed log, "
                  "fused per sample in information form on the body-frame error state "
                  "[dalpha, dbeta], the backward pass's bias prior divided out",
        "fused_states": N_FUSED,
        "backward_models": [type(m).__name__ for m in p.models_b],
        "dropped_backward": p.dropped,
        "gyro_sample": p.gyro_sample,
        "backward_start": "the forward estimate's final attitude, its covariance added to the "
                          "turn-on prior's; the bias prior about the forward estimate's "
                          "final bias (divided out in the fusion)",
        "backward_heading": ("own (magnetometer): fused" if p.heading_b else
                             "not fused: the backward estimate turned about the vertical onto "
                             "the forward heading at the last sample, its heading "
                             "marginalised out (the smoothed heading is the forward one, "
                             "corrected only through the tilt)"),
        "heading_alignment_rad": psis,
        "fusion": fusion,
        "prior_twice_samples": kept,
        "forward_only_samples": forward_only,
        "backward_status": [int(s) for s in p.est_b.status],
        "backward_health": p.est_b.metadata.get("health"),
        "states_not_smoothed": list(range(N_FUSED, p.n_states)),
    }
