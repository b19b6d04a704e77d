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
  attitude covariance, its tilt part :data:`BACKWARD_TILT_DILUTION` (100) times (it inherits
  the forward's error there: an uninformative start, as the two-filter smoother's backward
  information filter has, holds none of it, and this one holds at most 1 % of the forward's
  final tilt information; added once, the start counted twice in the fusion over-stated the
  smoothed tilt's information where a short log or a turn in turbulence leaves the backward
  pass no time to forget it, :func:`_backward_prior`); the bias prior
  ``N(-b_N, bias_sigma^2)``, ``b_N`` the forward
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
* heading (1), where the backward pass has a heading source (a magnetometer,
  :data:`FUSE_HEADING`): ``P_s = (P_f^-1 + P_b^-1)^-1`` as the tilt (the backward start's
  heading holds the forward's final heading covariance once: counted twice only near the
  end, where the backward magnetometer has not yet taken over).  A 6-axis log has no heading
  source: there the backward heading is turned onto the forward one at the last sample and
  the smoothed heading is the forward pass's (turned only by the tilt correction's rotation).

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
(:func:`_fuse_ins`) takes the attitude (tilt and heading), the gyro bias and the velocity
together (nine states in the rotated basis, :data:`INS_FUSED`; the accelerometer bias keeps
the forward estimate; the heading is the INS's own, so the backward one is not turned onto
the forward's), the backward velocity and its error of the opposite sign (the reversed log flies
with ``-v``), the backward pass's bias prior divided out as above; the velocity is smoothed
too, and the full covariance follows by the congruence of :func:`_with_ins_states`'s kind on
the fused rows.  Measured against the block fusion on the 16 aircraft cases of
``benchmarks/bench_gnss_aiding.py`` (seed 21, 3 runs) the largest roll and pitch errors of
the smoothed GNSS estimate are below the block fusion's in all 32 cells (docs/estimators.md
has the joint fusion's table; the block fusion's largest errors are 1.05-4.8 times them), and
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
    quat_to_rotvec,
    rotvec_to_quat,
)
from ..validation import as_array, choice
from .attitude_estimate import AttitudeEstimate
from .considered import add_tilt_variance, considered_record
from .filter import (
    FilterConfig,
    FilterPlan,
    LoopOutputs,
    estimate_of,
    euler_of,
    initial_conditions,
    loop_outputs,
    prepare,
    run,
    run_loop,
)
from .models import (
    AirData,
    CoordinatedTurn,
    GnssVelocity,
    Gravity,
    KernelInputs,
    Magnetometer,
    MeasurementModel,
    ZeroRate,
)
from .models.magnetometer import DELAY_CARRY

__all__ = ["BACKWARD_TILT_DILUTION", "FUSIONS", "REVERSIBLE_MODELS", "SMOOTH_MAX_SAMPLES",
           "causal_note", "reversed_log", "smooth", "smooth_limit"]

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

#: Fuse the backward pass's heading where it has a heading source (its magnetometer).  It was
#: off from commit 14b2b42 to e5497db: on the synthetic 9-axis tumble of
#: ``tests/test_magnetometer.py`` the fused heading had measured worse than the forward one
#: (0.41 -> 0.48 and 0.47 -> 0.64 deg RMS, seeds 0 and 1) with the filter of then.  With
#: the honest covariances of issue 20 it halves the heading error on every seed of the tumbles
#: (``tests/test_smoother.py``) and lowers it on the BROAD trials (docs/estimators.md).
FUSE_HEADING = True

#: How many times the forward pass's final tilt covariance the backward pass's start adds
#: (:func:`_backward_prior`): its start then holds at most 1 % of the forward's final tilt
#: information.  Added once (1, before issue 20's held-out check), the start counted twice
#: made the smoothed tilt over-confident wherever the backward pass cannot forget it: on the
#: held-out battery's 10 s manoeuvres without aiding and the 60-deg turn in severe
#: turbulence (``benchmarks/bench_heldout_nees.py --smoothed``, seeds 11-15: tilt NEES up to
#: 3.85 and 4.69 against the band's 3.80).  The answer is insensitive to the value once the
#: start is uninformative: 10, 100 and 1000 give tilt NEES within 0.16 of each other on those
#: cases (docs/estimators.md), and the BROAD trials' smoothed RMSE is unchanged.
BACKWARD_TILT_DILUTION = 100.0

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


def _backward_models(models: tuple[MeasurementModel, ...], log_b: Any,
                     inputs_f: KernelInputs | None = None
                     ) -> tuple[tuple[MeasurementModel, ...], list[str]]:
    """The forward ``models`` that run on the reversed log ``log_b`` (a lone
    :class:`ZeroRate` where none does), and the names of those dropped.  A magnetometer late
    by ``d`` samples in the forward log (found or given: ``inputs_f.carry``, the forward
    inputs) is early by ``d`` in the reversed one: its backward model gets ``-d``, not a fit
    of its own."""
    keep = tuple(m for m in models if type(m) in REVERSIBLE_MODELS and m.available(log_b))
    dropped = [type(m).__name__ for m in models if m not in keep]
    if not keep:
        keep = (ZeroRate(),)
    lags = None if inputs_f is None else inputs_f.carry.get(DELAY_CARRY)
    if lags:
        turned = tuple(-lags[r] * inputs_f.dt for r in sorted(lags))
        keep = tuple(replace(m, delay=turned) if type(m) is Magnetometer else m for m in keep)
    return keep, dropped


def _njit_sample(func):
    """``numba.njit`` for the fusion's per-sample functions, as the filter's own
    (:func:`.filter_core.njit`): numpy's error model, and no reference counting (they never
    allocate; with it every array argument and view costs an incref and a decref per call,
    more than the arithmetic of a 3 x 3 block); one specialisation whatever constants a call
    passes (:func:`dualarc._jit.compile_once`)."""
    return njit(error_model="numpy", _nrt=False, unliteral=True)(func)


@_njit_sample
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


@_njit_sample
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


@_njit_sample
def _sub(P, idx, m, out) -> None:
    """``out[:m, :m] = P[idx, idx]`` (a principal submatrix)."""
    for i in range(m):
        for j in range(m):
            out[i, j] = P[idx[i], idx[j]]


@_njit_sample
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


@njit(nogil=True, error_model="numpy")
def _fuse_run(qf, bf, Pf, qb, bb, Pb, yaw, b0, y0, heading, joint, q_s, b_s, P_s):
    """One run (the module docstring): fills ``q_s`` (N, 4), ``b_s`` (N, 3), ``P_s`` (N, 6, 6);
    returns ``(samples where the bias prior stayed counted twice, forward-only samples)``.

    ``qf, bf, Pf`` the forward estimate (``Pf`` (N, n, n), its first 6 x 6 block read);
    ``qb, bb, Pb`` the backward pass's own outputs, in backward time (sample ``k`` of the
    forward is its ``N - 1 - k``; its bias and the bias rows of its covariance of the
    backward sign, turned here), ``yaw`` (4,) the rotation about the vertical applied to its
    attitude (:func:`_yaw_quat`; the identity where its heading is fused); ``b0`` (3,) and
    ``y0`` (3,) the mean (of the forward sign) and information of the backward pass's bias
    prior, divided out; ``heading``: the backward pass has a heading source (else its heading
    is marginalised out); ``joint``: fuse the tilt, heading and bias jointly (else block by
    block: tilt, heading, bias).  The scratch is allocated once per call, not per sample."""
    n_s = qf.shape[0]
    ws = np.zeros((_WS, 6, 6))
    e, dx = np.empty(6), np.empty(6)
    idx = np.empty(6, dtype=np.int64)
    twice = 0
    fwd_only = 0
    for k in range(n_s):
        r = _fuse_sample(k, n_s - 1 - k, qf, bf, Pf, qb, bb, Pb, yaw, b0, y0, heading, joint,
                         ws, e, dx, idx)
        if r < 0:
            fwd_only += 1
            for i in range(4):
                q_s[k, i] = qf[k, i]
            for i in range(3):
                b_s[k, i] = bf[k, i]
            for i in range(6):
                for j in range(6):
                    P_s[k, i, j] = Pf[k, i, j]
            continue
        twice += r
        _corrected(qf, bf, k, ws[_R], dx, q_s, b_s)
        _congruence_out(ws[_V], Pf, k, not joint, ws[_W0], P_s)
    return twice, fwd_only


#: The scratch matrices of :func:`_fuse_run` (6 x 6 each): the rotated basis (its 3 x 3
#: attitude block), ``J_r^-1``, the rotated forward and backward covariances, the body-frame
#: transform ``V`` of the fused covariance, and work space; ``_WS`` of them.
_R, _J, _PFR, _PBR, _V, _T, _W0, _W1, _W2, _W3, _W4, _W5, _WS = range(13)
#: The rows of ``ws[_W1]``, vectors: the error in the rotated basis, the backward prior's
#: information and mean on the fused rows, and work space (the bias fusion's ``h``).
_W1_D, _W1_Y0, _W1_MU0, _W1_TMP = range(4)


@_njit_sample
def _fuse_sample(k, kb, qf, bf, Pf, qb, bb, Pb, yaw, b0, y0, heading, joint, ws, e, dx,
                 idx) -> int:
    """Sample ``k`` (the backward pass's ``kb``) of :func:`_fuse_run`: the correction ``dx``
    (rotated basis) and the transform ``ws[_V]`` of the forward covariance into the fused one
    (``P_s = V P_f V^T``).  Returns 0, 1 (the bias prior left counted twice) or -1 (forward
    only: a pass not finite, or a marginal or the fused information not positive
    definite)."""
    if not _finite_pair(qf, bf, Pf, qb, bb, Pb, k, kb):
        return -1
    R, J = ws[_R], ws[_J]
    _error_about_forward(qf, bf, qb, bb, k, kb, yaw, e, J)
    _rotated_basis(qf, k, R)
    Pfr, Pbr = ws[_PFR], ws[_PBR]
    _rotated_covariances(R, J, Pf, Pb, k, kb, joint, ws[_W0], Pfr, Pbr)
    d = ws[_W1, _W1_D]
    for i in range(3):
        d[i] = R[i, 0] * e[0] + R[i, 1] * e[1] + R[i, 2] * e[2]
        d[3 + i] = e[3 + i]
    for i in range(6):
        dx[i] = 0.0
    if joint:
        return _fuse_jointly(Pfr, Pbr, d, bf, k, b0, y0, heading, ws, dx, idx)
    return _fuse_blockwise(Pfr, Pbr, d, bf, k, b0, y0, heading, ws, dx, idx)


@_njit_sample
def _finite_pair(qf, bf, Pf, qb, bb, Pb, k, kb) -> bool:
    """Both passes' attitude, bias and fused-state covariance finite at the sample."""
    acc = 0.0  # NaN or inf anywhere makes the sum non-finite
    for i in range(4):
        acc += qf[k, i] + qb[kb, i]
    for i in range(3):
        acc += bf[k, i] + bb[kb, i]
    for i in range(6):
        for j in range(6):
            acc += Pf[k, i, j] * 0.0 + Pb[kb, i, j] * 0.0
    return math.isfinite(acc)


@_njit_sample
def _error_about_forward(qf, bf, qb, bb, k, kb, yaw, e, J) -> None:
    """The backward estimate (its attitude turned by ``yaw``, its bias of the forward sign) as
    an error about the forward one, body frame: ``e = [log(q_f^-1 (x) q_b), b_b - b_f]``, and
    ``J = J_r^-1(e[:3])`` (SO(3)'s inverse right Jacobian)."""
    c, s = yaw[0], yaw[3]
    w1 = c * qb[kb, 0] - s * qb[kb, 3]
    x1 = c * qb[kb, 1] - s * qb[kb, 2]
    y1 = c * qb[kb, 2] + s * qb[kb, 1]
    z1 = c * qb[kb, 3] + s * qb[kb, 0]
    w0, x0, y0_, z0 = qf[k, 0], -qf[k, 1], -qf[k, 2], -qf[k, 3]
    ew = w0 * w1 - x0 * x1 - y0_ * y1 - z0 * z1
    ex = w0 * x1 + x0 * w1 + y0_ * z1 - z0 * y1
    ey = w0 * y1 - x0 * z1 + y0_ * w1 + z0 * x1
    ez = w0 * z1 + x0 * y1 - y0_ * x1 + z0 * w1
    if ew < 0.0:
        ew, ex, ey, ez = -ew, -ex, -ey, -ez
    sv = math.sqrt(ex * ex + ey * ey + ez * ez)
    ang = 2.0 * math.atan2(sv, ew)
    kk = ang / sv if sv > 1e-12 else 2.0 / ew
    e[0], e[1], e[2] = kk * ex, kk * ey, kk * ez
    for i in range(3):
        e[3 + i] = -bb[kb, i] - bf[k, i]
    # J_r^-1(d_a) = I + S/2 + c S^2, S = [d_a x]
    c2 = (1.0 / 12.0 if ang < 1e-4 else
          1.0 / (ang * ang) - (1.0 + math.cos(ang)) / (2.0 * ang * math.sin(ang)))
    a0, a1, a2 = e[0], e[1], e[2]
    S00, S01, S02 = 0.0, -a2, a1
    S10, S11, S12 = a2, 0.0, -a0
    S20, S21, S22 = -a1, a0, 0.0
    J[0, 0] = 1.0 + 0.5 * S00 + c2 * (S00 * S00 + S01 * S10 + S02 * S20)
    J[0, 1] = 0.0 + 0.5 * S01 + c2 * (S00 * S01 + S01 * S11 + S02 * S21)
    J[0, 2] = 0.0 + 0.5 * S02 + c2 * (S00 * S02 + S01 * S12 + S02 * S22)
    J[1, 0] = 0.0 + 0.5 * S10 + c2 * (S10 * S00 + S11 * S10 + S12 * S20)
    J[1, 1] = 1.0 + 0.5 * S11 + c2 * (S10 * S01 + S11 * S11 + S12 * S21)
    J[1, 2] = 0.0 + 0.5 * S12 + c2 * (S10 * S02 + S11 * S12 + S12 * S22)
    J[2, 0] = 0.0 + 0.5 * S20 + c2 * (S20 * S00 + S21 * S10 + S22 * S20)
    J[2, 1] = 0.0 + 0.5 * S21 + c2 * (S20 * S01 + S21 * S11 + S22 * S21)
    J[2, 2] = 1.0 + 0.5 * S22 + c2 * (S20 * S02 + S21 * S12 + S22 * S22)


@_njit_sample
def _rotated_basis(qf, k, R) -> None:
    """``R`` (3 x 3): two tilt axes and the heading axis (the navigation vertical in body
    axes, the third row of ``R(q_f)``) as rows: the body attitude error onto the rotated
    basis."""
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
    R[0, 0], R[0, 1], R[0, 2] = t1x, t1y, t1z
    R[1, 0], R[1, 1], R[1, 2] = t2x, t2y, t2z
    R[2, 0], R[2, 1], R[2, 2] = ux, uy, uz


@_njit_sample
def _rotated_covariances(R, J, Pf, Pb, k, kb, cross, W, Pfr, Pbr) -> None:
    """The fused states' covariances in the rotated basis: ``Pfr = G P_f G^T`` and ``Pbr =
    (G A) P_b (G A)^T`` with ``G = diag(R, I)``, ``A = diag(J, I)``, the backward bias rows
    of the forward sign.  Their attitude and bias blocks; the attitude-bias blocks only where
    ``cross`` (the joint fusion: the block one reads none)."""
    M = W[3:6, 0:3]  # R J
    for i in range(3):
        for j in range(3):
            M[i, j] = R[i, 0] * J[0, j] + R[i, 1] * J[1, j] + R[i, 2] * J[2, j]
    _rotate_att(R, Pf[k], W[0:3, 0:3], Pfr)
    _rotate_att(M, Pb[kb], W[0:3, 3:6], Pbr)
    for i in range(3):
        for j in range(3):
            Pfr[3 + i, 3 + j] = Pf[k, 3 + i, 3 + j]
            Pbr[3 + i, 3 + j] = Pb[kb, 3 + i, 3 + j]
    if not cross:
        return
    for i in range(3):
        for j in range(3):
            vf = R[i, 0] * Pf[k, 0, 3 + j] + R[i, 1] * Pf[k, 1, 3 + j] + R[i, 2] * Pf[k, 2, 3 + j]
            vb = -(M[i, 0] * Pb[kb, 0, 3 + j] + M[i, 1] * Pb[kb, 1, 3 + j]
                   + M[i, 2] * Pb[kb, 2, 3 + j])
            Pfr[i, 3 + j], Pfr[3 + j, i] = vf, vf
            Pbr[i, 3 + j], Pbr[3 + j, i] = vb, vb


@_njit_sample
def _rotate_att(M, P, W, out) -> None:
    """``out[:3, :3] = M P[:3, :3] M^T`` (``W`` 3 x 3 scratch)."""
    for i in range(3):
        for j in range(3):
            W[i, j] = M[i, 0] * P[0, j] + M[i, 1] * P[1, j] + M[i, 2] * P[2, j]
    for i in range(3):
        for j in range(3):
            out[i, j] = W[i, 0] * M[j, 0] + W[i, 1] * M[j, 1] + W[i, 2] * M[j, 2]


@_njit_sample
def _fuse_blockwise(Pfr, Pbr, d, bf, k, b0, y0, heading, ws, dx, idx) -> int:
    """The block fusion (tilt, [heading,] bias; the module docstring): the correction ``dx``
    and ``ws[_V] = diag(R^T T_a R, T_b)``, ``T_a`` and ``T_b`` the congruences of the
    attitude and bias blocks in the rotated basis.  Returns :func:`_fuse_sample`'s code."""
    T = ws[_T]
    for i in range(6):
        for j in range(6):
            T[i, j] = 0.0
        T[i, i] = 1.0
    if not _fuse_tilt(Pfr, Pbr, d, dx, T):
        return -1
    if heading:
        y0v, mu0, tmp = ws[_W1, _W1_Y0], ws[_W1, _W1_MU0], ws[_W1, _W1_TMP]
        idx[0] = 2
        if _fuse_block(Pfr, Pbr, d, idx, 1, False, y0v, mu0, tmp, dx, ws[_W0], ws[_W4],
                       ws[_W5], ws[_W2], ws[_W3]) < 0:
            return -1
        T[2, 2] = math.sqrt(ws[_W0, 0, 0] / Pfr[2, 2])
    twice = _fuse_bias(Pfr, Pbr, d, bf, k, b0, y0, dx, T, ws)
    if twice < 0:
        return -1
    # V = G^T T G: its attitude block R^T T_a R, its bias block T_b
    R, V, W = ws[_R], ws[_V], ws[_W4]
    for i in range(3):
        for j in range(3):
            W[i, j] = T[i, 0] * R[0, j] + T[i, 1] * R[1, j] + T[i, 2] * R[2, j]
    for i in range(3):
        for j in range(3):
            V[i, j] = R[0, i] * W[0, j] + R[1, i] * W[1, j] + R[2, i] * W[2, j]
            V[i, 3 + j] = 0.0
            V[3 + i, j] = 0.0
            V[3 + i, 3 + j] = T[3 + i, 3 + j]
    return twice


@_njit_sample
def _fuse_tilt(Pfr, Pbr, d, dx, T) -> bool:
    """The tilt block (2 x 2, no prior) in closed form: with ``a``, ``b`` the forward and
    backward marginals, ``(a^-1 + b^-1)^-1 = a (a + b)^-1 b`` and the correction ``a (a +
    b)^-1 d``; ``T[:2, :2] = chol(P_s) chol(a)^-1``.  False where a marginal or the fused
    covariance is not positive definite."""
    a00, a10, a11 = Pfr[0, 0], Pfr[1, 0], Pfr[1, 1]
    b00, b10, b11 = Pbr[0, 0], Pbr[1, 0], Pbr[1, 1]
    if not (a00 > 0.0 and a00 * a11 - a10 * a10 > 0.0 and b00 > 0.0
            and b00 * b11 - b10 * b10 > 0.0):
        return False
    s00, s10, s11 = a00 + b00, a10 + b10, a11 + b11
    idet = 1.0 / (s00 * s11 - s10 * s10)
    # K = a (a + b)^-1
    k00 = (a00 * s11 - a10 * s10) * idet
    k01 = (a10 * s00 - a00 * s10) * idet
    k10 = (a10 * s11 - a11 * s10) * idet
    k11 = (a11 * s00 - a10 * s10) * idet
    dx[0] = k00 * d[0] + k01 * d[1]
    dx[1] = k10 * d[0] + k11 * d[1]
    p00 = k00 * b00 + k01 * b10
    p10 = 0.5 * ((k00 * b10 + k01 * b11) + (k10 * b00 + k11 * b10))
    p11 = k10 * b10 + k11 * b11
    lf0 = math.sqrt(a00)
    lf1 = a10 / lf0
    lf2 = math.sqrt(a11 - lf1 * lf1)
    if not (p00 > 0.0):
        return False
    ln0 = math.sqrt(p00)
    ln1 = p10 / ln0
    s = p11 - ln1 * ln1
    if not (s > 0.0 and lf2 > 0.0):
        return False
    ln2 = math.sqrt(s)
    T[0, 0] = ln0 / lf0
    T[1, 1] = ln2 / lf2
    T[1, 0] = (ln1 - T[1, 1] * lf1) / lf0
    return True


@_njit_sample
def _fuse_bias(Pfr, Pbr, d, bf, k, b0, y0, dx, T, ws) -> int:
    """The bias block (3 x 3) with the backward pass's prior (information ``diag(y0)``, mean
    ``b0 - b_f``) divided out where that stays positive definite: ``dx[3:6]`` and ``T[3:6,
    3:6] = chol(P_s) chol(P_f)^-1``.  Returns 0, 1 (the prior left counted twice) or -1 (not
    positive definite)."""
    Cf, Cb = Pfr[3:6, 3:6], Pbr[3:6, 3:6]
    Yf, Yb, Ys, Pn = ws[_W0, 0:3, 0:3], ws[_W0, 3:6, 0:3], ws[_W0, 0:3, 3:6], ws[_W0, 3:6, 3:6]
    Lf, Ln = ws[_W2, 0:3, 0:3], ws[_W2, 3:6, 0:3]
    if not (_inv3_spd(Cf, Yf) and _inv3_spd(Cb, Yb)):
        return -1
    for i in range(3):
        for j in range(3):
            Ys[i, j] = Yf[i, j] + Yb[i, j]
        Ys[i, i] -= y0[i]
    twice = 0
    if not _inv3_spd(Ys, Pn):
        twice = 1
        for i in range(3):
            Ys[i, i] += y0[i]
        if not _inv3_spd(Ys, Pn):
            return -1
    h = ws[_W1, _W1_TMP]
    for i in range(3):
        v = Yb[i, 0] * d[3] + Yb[i, 1] * d[4] + Yb[i, 2] * d[5]
        if twice == 0:
            v -= y0[i] * (b0[i] - bf[k, i])
        h[i] = v
    for i in range(3):
        dx[3 + i] = Pn[i, 0] * h[0] + Pn[i, 1] * h[1] + Pn[i, 2] * h[2]
    if not (_chol3(Cf, Lf) and _chol3(Pn, Ln)):
        return -1
    # T_b = Ln Lf^-1 (both lower triangular)
    i00, i11, i22 = 1.0 / Lf[0, 0], 1.0 / Lf[1, 1], 1.0 / Lf[2, 2]
    i10 = -Lf[1, 0] * i00 * i11
    i21 = -Lf[2, 1] * i11 * i22
    i20 = -(Lf[2, 0] * i00 + Lf[2, 1] * i10) * i22
    T[3, 3] = Ln[0, 0] * i00
    T[4, 3] = Ln[1, 0] * i00 + Ln[1, 1] * i10
    T[4, 4] = Ln[1, 1] * i11
    T[5, 3] = Ln[2, 0] * i00 + Ln[2, 1] * i10 + Ln[2, 2] * i20
    T[5, 4] = Ln[2, 1] * i11 + Ln[2, 2] * i21
    T[5, 5] = Ln[2, 2] * i22
    return twice


@_njit_sample
def _inv3_spd(A, out) -> bool:
    """``out = A^-1`` for a symmetric 3 x 3 ``A`` (its lower triangle read), by cofactors;
    False where ``A`` is not positive definite (a leading minor not positive)."""
    a00, a10, a11 = A[0, 0], A[1, 0], A[1, 1]
    a20, a21, a22 = A[2, 0], A[2, 1], A[2, 2]
    m2 = a00 * a11 - a10 * a10
    c00 = a11 * a22 - a21 * a21
    c10 = a21 * a20 - a10 * a22
    c20 = a10 * a21 - a11 * a20
    det = a00 * c00 + a10 * c10 + a20 * c20
    if not (a00 > 0.0 and m2 > 0.0 and det > 0.0):
        return False
    idet = 1.0 / det
    c11 = a00 * a22 - a20 * a20
    c21 = a10 * a20 - a00 * a21
    out[0, 0], out[1, 1], out[2, 2] = c00 * idet, c11 * idet, m2 * idet
    out[1, 0] = out[0, 1] = c10 * idet
    out[2, 0] = out[0, 2] = c20 * idet
    out[2, 1] = out[1, 2] = c21 * idet
    return True


@_njit_sample
def _chol3(A, L) -> bool:
    """The lower Cholesky factor of a symmetric 3 x 3 ``A`` (its lower triangle read) into
    ``L``'s lower triangle; False where ``A`` is not positive definite."""
    s = A[0, 0]
    if not (s > 0.0):
        return False
    L[0, 0] = math.sqrt(s)
    r = 1.0 / L[0, 0]
    L[1, 0] = A[1, 0] * r
    L[2, 0] = A[2, 0] * r
    s = A[1, 1] - L[1, 0] * L[1, 0]
    if not (s > 0.0):
        return False
    L[1, 1] = math.sqrt(s)
    L[2, 1] = (A[2, 1] - L[2, 0] * L[1, 0]) / L[1, 1]
    s = A[2, 2] - L[2, 0] * L[2, 0] - L[2, 1] * L[2, 1]
    if not (s > 0.0):
        return False
    L[2, 2] = math.sqrt(s)
    return True


@_njit_sample
def _block_congruence(T, Pfr, Pn, idx, m, Lf, Ln, W) -> bool:
    """``T[idx, idx] = chol(Pn) chol(Pfr[idx, idx])^-1`` (:func:`_congruence_rows`), the
    fused block's covariance ``Pn`` (m x m); False where either is not positive definite."""
    _sub(Pfr, idx, m, W)
    if not (_chol(W, m, Lf) and _chol(Pn, m, Ln)):
        return False
    _congruence_rows(T, Lf, Ln, idx, m)
    return True


@_njit_sample
def _fuse_jointly(Pfr, Pbr, d, bf, k, b0, y0, heading, ws, dx, idx) -> int:
    """The joint fusion of the tilt, [the heading,] and the bias (the module docstring): the
    correction ``dx`` and ``ws[_V] = G^T T G``.  Returns :func:`_fuse_sample`'s code."""
    T, L0, L1 = ws[_T], ws[_W2], ws[_W3]
    y0v, mu0, tmp = ws[_W1, _W1_Y0], ws[_W1, _W1_MU0], ws[_W1, _W1_TMP]
    m = 6 if heading else 5
    for i in range(m):
        a = i if heading or i < 2 else i + 1  # tilt, [heading,] bias
        idx[i] = a
        y0v[i] = y0[a - 3] if a >= 3 else 0.0
        mu0[i] = (b0[a - 3] - bf[k, a - 3]) if a >= 3 else 0.0
    twice = _fuse_block(Pfr, Pbr, d, idx, m, True, y0v, mu0, tmp, dx, ws[_W0], ws[_W4],
                        ws[_W5], L0, L1)
    if twice < 0:
        return -1
    # the fused covariance of the fused rows; a row left out (heading) keeps its forward
    # variance and its correlations scaled with the congruence
    for i in range(6):
        for j in range(6):
            T[i, j] = 0.0
        T[i, i] = 1.0
    if not _block_congruence(T, Pfr, ws[_W0], idx, m, L0, L1, ws[_W4]):
        return -1
    # V = G^T T G, G = diag(R, I)
    R, V, W = ws[_R], ws[_V], ws[_W4]
    for i in range(6):
        for j in range(6):
            v = 0.0
            if j < 3:
                for u in range(3):
                    v += T[i, u] * R[u, j]
            else:
                v = T[i, j]
            W[i, j] = v
    for i in range(6):
        for j in range(6):
            if i < 3:
                v = 0.0
                for u in range(3):
                    v += R[u, i] * W[u, j]
            else:
                v = W[i, j]
            V[i, j] = v
    return twice


@_njit_sample
def _congruence_out(V, Pf, k, diagonal, W, P_s) -> None:
    """``P_s[k] = V P_f V^T`` (the fused block's covariance, the forward correlations between
    the blocks kept: a congruence, positive definite), symmetrised; ``diagonal``: ``V`` is
    block-diagonal (attitude, bias: the block fusion), its blocks multiplied alone."""
    if not diagonal:
        for i in range(6):
            for j in range(6):
                v = 0.0
                for u in range(6):
                    v += V[i, u] * Pf[k, u, j]
                W[i, j] = v
        for i in range(6):
            for j in range(i + 1):
                v = 0.0
                w = 0.0
                for u in range(6):
                    v += W[i, u] * V[j, u]
                    w += W[j, u] * V[i, u]
                P_s[k, i, j] = 0.5 * (v + w)
                P_s[k, j, i] = 0.5 * (v + w)
        return
    # W[:3] = U P_f[:3, :] (U the attitude block of V), W[3:, 3:] = T_b P_f[3:, 3:]
    for i in range(3):
        for j in range(6):
            W[i, j] = V[i, 0] * Pf[k, 0, j] + V[i, 1] * Pf[k, 1, j] + V[i, 2] * Pf[k, 2, j]
        for j in range(3):
            W[3 + i, 3 + j] = (V[3 + i, 3] * Pf[k, 3, 3 + j] + V[3 + i, 4] * Pf[k, 4, 3 + j]
                               + V[3 + i, 5] * Pf[k, 5, 3 + j])
    for i in range(3):
        for j in range(i + 1):
            a = 0.5 * (W[i, 0] * V[j, 0] + W[i, 1] * V[j, 1] + W[i, 2] * V[j, 2]
                       + W[j, 0] * V[i, 0] + W[j, 1] * V[i, 1] + W[j, 2] * V[i, 2])
            P_s[k, i, j] = a
            P_s[k, j, i] = a
            c = 0.5 * (W[3 + i, 3] * V[3 + j, 3] + W[3 + i, 4] * V[3 + j, 4]
                       + W[3 + i, 5] * V[3 + j, 5] + W[3 + j, 3] * V[3 + i, 3]
                       + W[3 + j, 4] * V[3 + i, 4] + W[3 + j, 5] * V[3 + i, 5])
            P_s[k, 3 + i, 3 + j] = c
            P_s[k, 3 + j, 3 + i] = c
        for j in range(3):
            b = W[i, 3] * V[3 + j, 3] + W[i, 4] * V[3 + j, 4] + W[i, 5] * V[3 + j, 5]
            P_s[k, i, 3 + j] = b
            P_s[k, 3 + j, i] = b


@_njit_sample
def _corrected(qf, bf, k, R, dx, q_s, b_s) -> None:
    """``q_s = q_f (x) exp(R^T dx_att)`` (the correction back into the body frame),
    ``b_s = b_f + dx_bias``."""
    t0 = R[0, 0] * dx[0] + R[1, 0] * dx[1] + R[2, 0] * dx[2]
    t1 = R[0, 1] * dx[0] + R[1, 1] * dx[1] + R[2, 1] * dx[2]
    t2 = R[0, 2] * dx[0] + R[1, 2] * dx[1] + R[2, 2] * dx[2]
    th = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    ch = math.cos(0.5 * th)
    sk = 0.5 - th * th / 48.0 if th < 1e-6 else math.sin(0.5 * th) / th
    rw, rx, ry, rz = ch, sk * t0, sk * t1, sk * t2
    qw, qx, qy, qz = qf[k, 0], qf[k, 1], qf[k, 2], qf[k, 3]
    nw = qw * rw - qx * rx - qy * ry - qz * rz
    nx = qw * rx + qx * rw + qy * rz - qz * ry
    ny = qw * ry - qx * rz + qy * rw + qz * rx
    nz = qw * rz + qx * ry - qy * rx + qz * rw
    nn = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    q_s[k, 0], q_s[k, 1], q_s[k, 2], q_s[k, 3] = nw / nn, nx / nn, ny / nn, nz / nn
    for i in range(3):
        b_s[k, i] = bf[k, i] + dx[3 + i]


@_njit_sample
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


def _fuse_threads(ins, yaw, b0, y0, heading: bool, joint: bool, outs) -> tuple[int, int]:
    """:func:`_fuse_run` over contiguous slices of the samples in threads (each sample is
    independent; the compiled loop releases the GIL).  ``ins``: the forward quaternion, bias,
    covariance, then the backward ones in backward time (a forward slice ``[lo, hi)`` is the
    backward ``[N - hi, N - lo)``)."""
    n_s = ins[0].shape[0]
    workers = max(1, min(os.cpu_count() or 1, n_s // FUSE_THREAD_MIN))
    edges = np.linspace(0, n_s, workers + 1).round().astype(int)

    def call(lo: int, hi: int) -> tuple[int, int]:
        fwd = (a[lo:hi] for a in ins[:3])
        bwd = (a[n_s - hi : n_s - lo] for a in ins[3:])
        return _fuse_run(*fwd, *bwd, yaw, b0, y0, heading, joint, *(o[lo:hi] for o in outs))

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


def _backward_prior(P0: np.ndarray, P_end: np.ndarray, q_end: np.ndarray) -> np.ndarray:
    """The backward pass's initial covariance (B, n, n): its own turn-on prior ``P0`` with
    the forward pass's final attitude covariance ``P_end`` added (the backward pass starts at
    the forward's final attitude ``q_end`` (B, 4), and so inherits its error), the tilt part of
    that covariance (about the two axes normal to the navigation vertical in body axes, the
    third row of ``R(q_end)``) :data:`BACKWARD_TILT_DILUTION` times: the start then holds at
    most 1 / :data:`BACKWARD_TILT_DILUTION` of the forward's final tilt information, so the
    fusion's count of it twice, and the share of the forward's final error that the backward
    estimate keeps, are that small (the uninformative start of the two-filter smoother,
    without the linearisation point it would lose).  The heading part is added once: where
    it is fused (a magnetometer in the 6-state fusions, :data:`FUSE_HEADING`; the INS,
    :data:`INS_FUSED`) the start's heading information, less than the forward's final, is
    counted twice near the end of the log, while a backward pass started with a
    heading that uncertain would be linearised far from its own error (the turn-on attitude
    covariance times 100, a 100-deg heading sigma, diverged on a turn in turbulence:
    docs/estimators.md)."""
    P = np.array(P0, dtype=float)
    add = np.nan_to_num(np.asarray(P_end, dtype=float)[:, :3, :3])
    add = 0.5 * (add + np.swapaxes(add, -1, -2))
    u = quat_to_dcm(_backward_start(q_end))[:, 2, :]  # the vertical in body axes (B, 3)
    T = np.eye(3) - u[:, :, None] * u[:, None, :]
    P[:, :3, :3] += add + (BACKWARD_TILT_DILUTION - 1.0) * (T @ add @ T)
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
        add_tilt_variance(q_out, cov, p.considered)
        std = np.array(est_f.std)
        std[..., :n] = np.sqrt(np.maximum(np.einsum("bnii->bni", cov), 0.0))
    else:
        q_out, b_out, P6, kept, forward_only, psis = _fuse_passes(p, fusion)
        add_tilt_variance(q_out, P6, p.considered)
        std = np.array(est_f.std)
        std[..., :N_FUSED] = np.sqrt(np.maximum(np.einsum("bnii->bni", P6), 0.0))
        cov = P6 if n == N_FUSED else _with_ins_states(est_f.covariance, P6)
    meta = dict(est_f.metadata)
    meta["considered"] = considered_record(p.considered, p.cfg_f.accel_bias_sigma)
    meta["estimator"] = "dualarc.estimators.smoother"
    meta["forward_label"] = est_f.label
    meta["smoother"] = _smoother_record(p, fusion, kept, forward_only, psis)
    return AttitudeEstimate(
        time=est_f.time, quaternion=q_out, euler=euler_of(q_out), bias=b_out,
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
    considered: float  # the forward plan's considered tilt variance, added after the fusion


def _two_passes(log: Any, models: tuple[MeasurementModel, ...], config: FilterConfig | None,
                initial: Any, initial_bias: Any) -> _TwoPasses:
    """The forward filter over ``log`` and the backward one over the time-reversed log,
    started from the forward one's final attitude and covariance.  On two threads (the
    compiled loop releases the GIL): the reversed log and its model inputs are prepared while
    the forward pass runs, the forward estimate is packaged while the backward pass runs;
    each pass's numbers are those of :func:`~.filter.run`, their covariances the filter's
    own (the considered accelerometer bias is added to the smoothed one, :func:`smooth`)."""
    plan_f = prepare(log, *models, config=config, initial=initial, initial_bias=initial_bias)
    considered = plan_f.considered
    plan_f = replace(plan_f, considered=0.0)
    cfg_f = plan_f.config
    gyro_sample = (cfg_f.gyro_sample if cfg_f.gyro_sample is not None else
                   str(dict(getattr(log, "metadata", {}) or {}).get("gyro_sample",
                                                                    "interval-mean")))
    b = plan_f.runs
    b0 = (np.zeros((b, 3)) if initial_bias is None else
          np.broadcast_to(as_array("initial_bias", initial_bias, trailing=(3,)), (b, 3)))
    with ThreadPoolExecutor(max_workers=1) as pool:
        later = pool.submit(_backward_plan, log, plan_f, gyro_sample)
        outs_f = loop_outputs(plan_f, "full")
        status_f = run_loop(plan_f, outs_f)
        log_b, dropped, plan_b = later.result()
        b_prior = _backward_bias_prior(outs_f.bias[:, -1], b0)
        plan_b = _backward_started(plan_b, log_b, outs_f, b_prior)
        packaged = pool.submit(estimate_of, plan_f, outs_f, status_f, "full", False)
        est_b = run(replace(plan_b, considered=0.0), covariance="full")
        est_f = packaged.result()
    heading_b = FUSE_HEADING and _has_heading_source(plan_b.models, log_b)
    return _TwoPasses(est_f, est_b, cfg_f, plan_b.models, dropped, heading_b, gyro_sample,
                      b_prior, plan_f.n_states, considered)


def _backward_plan(log: Any, plan_f: FilterPlan, gyro_sample: str
                   ) -> tuple[Any, list[str], FilterPlan]:
    """The reversed log, the forward models it drops, and its plan (the reversible models'
    inputs), started at a placeholder (the level attitude, zero bias) until the forward pass
    has given its start (:func:`_backward_started`)."""
    log_b = reversed_log(log, gyro_sample)
    models_b, dropped = _backward_models(plan_f.models, log_b, plan_f.inputs)
    b = plan_f.runs
    plan_b = prepare(log_b, *models_b, config=replace(plan_f.config, gyro_sample=gyro_sample),
                     initial=np.tile([1.0, 0.0, 0.0, 0.0], (b, 1)), initial_bias=np.zeros((b, 3)))
    return log_b, dropped, plan_b


def _backward_started(plan_b: FilterPlan, log_b: Any, outs_f: LoopOutputs,
                      b_prior: np.ndarray) -> FilterPlan:
    """The backward plan started where the forward pass ended (its outputs ``outs_f``): the
    forward's final attitude, the bias prior ``-b_prior`` (the module docstring), the
    turn-on covariance plus the forward's final attitude covariance (:func:`_backward_prior`)."""
    x0, P0, heading_from = initial_conditions(log_b, plan_b.inputs, plan_b.config,
                                              plan_b.models,
                                              _backward_start(outs_f.quaternion[:, -1]),
                                              -b_prior)
    return replace(plan_b, x0=x0, heading_from=heading_from,
                   P0=_backward_prior(np.ascontiguousarray(P0), outs_f.covariance[:, -1],
                                      outs_f.quaternion[:, -1]))


def _heading_alignment(p: _TwoPasses, r: int) -> float | None:
    """The rotation about the vertical (rad) that turns run ``r``'s backward heading onto the
    forward one at the last sample (the navigation frame turned about the vertical: the
    body-frame error state is unchanged), 0 where either is not finite; ``None`` where the
    backward heading is fused."""
    if p.heading_b:
        return None
    qf, qb = p.est_f.quaternion[r, -1], p.est_b.quaternion[r, 0]  # the backward pass's first
    if not (np.all(np.isfinite(qf)) and np.all(np.isfinite(qb))):
        return 0.0
    dq = quat_multiply(qf, quat_conjugate(qb))
    return float(2.0 * np.arctan2(dq[3], dq[0]))


def _backward_run(p: _TwoPasses, r: int, align: bool = True):
    """Run ``r`` of the backward pass in forward time: attitude (turned about the vertical
    onto the forward heading at the last sample where ``align`` and the backward heading is
    not fused), bias and fused-state covariance (signs of the bias block turned).  Returns
    (q, bias, P, the heading turned through in rad or None)."""
    est_b = p.est_b
    sign = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])
    qb = np.flip(est_b.quaternion[r], axis=0)
    psi = _heading_alignment(p, r) if align else None
    if psi is not None:
        qb = quat_multiply(_yaw_quat(psi), qb)
    bb = -np.flip(est_b.bias[r], axis=0)
    Pb = np.flip(est_b.covariance[r, :, :N_FUSED, :N_FUSED], axis=0) * np.outer(sign, sign)
    return qb, bb, Pb, psi


def _fuse_passes(p: _TwoPasses, fusion: str):
    """The two passes fused run by run (:func:`_fuse_run` on each pass's own outputs: the
    backward one read in reverse, its signs turned, in the compiled loop).  Returns
    (quaternion, bias, fused covariance, samples with the prior counted twice, forward-only
    samples, heading alignments)."""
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
        psi = _heading_alignment(p, r)
        if psi is not None:
            psis.append(psi)
        yaw = np.array([1.0, 0.0, 0.0, 0.0]) if psi is None else _yaw_quat(psi)
        k_, f_ = _fuse_threads(
            tuple(np.ascontiguousarray(a[r]) for a in (
                est_f.quaternion, est_f.bias, est_f.covariance,
                est_b.quaternion, est_b.bias, est_b.covariance)),
            yaw, np.ascontiguousarray(p.b_prior[r]), y0, p.heading_b, fusion == "joint",
            (q_out[r], b_out[r], P6[r]))
        kept += k_
        forward_only += f_
    return q_out, b_out, P6, kept, forward_only, psis


#: The INS's jointly fused error states in the rotated basis ``[tilt north, tilt east,
#: heading, bias (3), velocity (3), accelerometer bias (3)]``: the attitude, the gyro bias and
#: the velocity (the accelerometer bias, barely observable, keeps the forward pass's
#: estimate).  The heading is fused with them: in the INS it is an absolute state (the GNSS
#: velocity makes it observable through the accelerations), and where the forward pass has
#: not yet found it (a 10 s manoeuvre from the 10-deg prior) its tilt-velocity-bias
#: covariance holds the heading's share; fused without it, Phase I in severe turbulence had
#: a smoothed tilt NEES up to 6.29 against the band's 3.80 on the held-out seeds
#: (``benchmarks/bench_heldout_nees.py --smoothed``).  Fused only where the backward pass has
#: found the heading itself (:func:`_heading_own`); elsewhere over the same states less the
#: heading.
INS_FUSED = (0, 1, 2, 3, 4, 5, 6, 7, 8)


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


@dataclass
class _InsRun:
    """One INS run's two passes in the rotated basis (:func:`_fuse_ins`): the forward
    estimate (``qf``, ``bf``, ``vf``, its covariance ``Pf``), the rotation ``T`` (N, n, n)
    onto ``[tilt north, tilt east, heading, ...]``, both covariances rotated (``Pfr``,
    ``Pbr``), the backward estimate's difference from the forward one ``d`` (N, 9), the
    samples where both are finite (``ok``), and the backward bias prior's information
    ``y0`` (3,) and mean less the forward bias ``mu_b`` (N, 3)."""

    qf: np.ndarray
    bf: np.ndarray
    vf: np.ndarray
    Pf: np.ndarray
    T: np.ndarray
    Pfr: np.ndarray
    Pbr: np.ndarray
    d: np.ndarray
    ok: np.ndarray
    y0: np.ndarray
    mu_b: np.ndarray


def _ins_run(p: _TwoPasses, r: int, y0: np.ndarray, qb: np.ndarray, bb: np.ndarray) -> _InsRun:
    """Run ``r``'s passes in the rotated basis, ``qb`` and ``bb`` the backward attitude and
    bias in forward time (:func:`_backward_run`)."""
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
    Pfr = (T @ np.where(ok[:, None, None], Pf, np.eye(n)) @ np.swapaxes(T, 1, 2))
    TA = T @ A
    Pbr = (TA @ np.where(ok[:, None, None], Pb, np.eye(n)) @ np.swapaxes(TA, 1, 2))
    d = np.concatenate([np.einsum("nij,nj->ni", T[:, :3, :3], da), bb - bf, vb - vf], axis=1)
    return _InsRun(qf, bf, vf, Pf, T, Pfr, Pbr, np.where(ok[:, None], d, 0.0), ok, y0,
                   p.b_prior[r] - bf)


def _fuse_ins_states(u: _InsRun, S: tuple[int, ...]):
    """The two-filter fusion of :func:`_fuse_ins` over the rotated states ``S`` (tilt first,
    then the heading or not, the gyro bias and the velocity): the smoothed quaternion, bias,
    velocity, covariance, the samples where the bias prior stayed counted twice, and ``ok``
    (where both passes are finite and positive definite there)."""
    S = list(S)
    N, n = u.T.shape[0], u.T.shape[1]
    eye = np.eye(len(S))
    Pf_S, Pb_S = u.Pfr[:, S][:, :, S], u.Pbr[:, S][:, :, S]
    # a marginal that is not positive definite keeps the forward estimate there (as the
    # 6-state fusion does)
    ok = u.ok & _positive_definite(Pf_S) & _positive_definite(Pb_S)
    Pf_S = np.where(ok[:, None, None], Pf_S, eye)
    nb, nv = S.index(3), S.index(6)
    Y0 = np.zeros((len(S), len(S)))
    Y0[nb:nb + 3, nb:nb + 3] = np.diag(u.y0)
    mu0 = np.zeros((N, len(S)))
    mu0[:, nb:nb + 3] = u.mu_b
    P_S, dx, twice, ok = _information_fusion(Pf_S, np.where(ok[:, None, None], Pb_S, eye),
                                             u.d[:, S], Y0, mu0, ok)
    e_n = np.zeros((N, 3))
    e_n[:, :nb] = dx[:, :nb]  # tilt, and the heading where it is fused
    e_b = np.einsum("nji,nj->ni", u.T[:, :3, :3], e_n)
    q_s = np.where(ok[:, None], quat_multiply(u.qf, rotvec_to_quat(e_b)), u.qf)
    b_s, v_s = u.bf + dx[:, nb:nb + 3], u.vf + dx[:, nv:nv + 3]
    # the covariance: the fused block by a congruence that keeps the forward correlations of
    # the states left out (K P_f K^T, K = chol(P_S) chol(P_f,S)^-1 on the fused rows)
    K = np.tile(np.eye(n), (N, 1, 1))
    K[:, np.ix_(S, S)[0], np.ix_(S, S)[1]] = _congruence(P_S, Pf_S)
    Pout = np.swapaxes(u.T, 1, 2) @ (K @ u.Pfr @ np.swapaxes(K, 1, 2)) @ u.T
    Pout = np.where(ok[:, None, None], 0.5 * (Pout + np.swapaxes(Pout, 1, 2)), u.Pf)
    return q_s, b_s, v_s, Pout, twice, ok


def _fuse_ins(p: _TwoPasses, r: int, y0: np.ndarray, qb: np.ndarray, bb: np.ndarray):
    """Run ``r`` of an INS fused jointly (the module docstring's two-filter fusion, with the
    velocity), ``qb`` and ``bb`` the backward attitude and bias in forward time
    (:func:`_backward_run`): over :data:`INS_FUSED` where the backward pass has found the
    heading itself (:func:`_heading_own`), without the heading elsewhere.  Returns the smoothed
    quaternion (N, 4), bias, velocity (N, 3), covariance (N, n, n), the samples where the bias
    prior stayed counted twice and the samples where either pass is not finite (the forward
    estimate kept)."""
    u = _ins_run(p, r, y0, qb, bb)
    own = _heading_own(u.Pbr[:, 2, 2])
    no_heading = tuple(i for i in INS_FUSED if i != 2)
    if own.all() or not own.any():  # one fusion serves every sample
        q_s, b_s, v_s, Pout, twice, ok = _fuse_ins_states(u, INS_FUSED if own.all()
                                                          else no_heading)
    else:  # each sample's fusion is its own: each set of states over its samples only
        parts = ((own, _fuse_ins_states(_ins_samples(u, own), INS_FUSED)),
                 (~own, _fuse_ins_states(_ins_samples(u, ~own), no_heading)))
        q_s, b_s, v_s, Pout, twice, ok = (np.empty((own.size, *a.shape[1:]), dtype=a.dtype)
                                          for a in parts[0][1])
        for m, fused in parts:
            for whole, part in zip((q_s, b_s, v_s, Pout, twice, ok), fused, strict=True):
                whole[m] = part
    return q_s, b_s, v_s, Pout, int(np.sum(twice & ok)), int(np.sum(~ok))


def _ins_samples(u: _InsRun, m: np.ndarray) -> _InsRun:
    """The samples ``m`` (N,) bool of an INS run's passes."""
    return _InsRun(u.qf[m], u.bf[m], u.vf[m], u.Pf[m], u.T[m], u.Pfr[m], u.Pbr[m], u.d[m],
                   u.ok[m], u.y0, u.mu_b[m])


def _heading_own(var_h: np.ndarray) -> np.ndarray:
    """Where (N,) the backward INS has found the heading itself: its heading variance
    ``var_h`` (N,, forward time, the start at the last sample) at most half its start's, so
    that its own heading information is at least what its start lent it (the forward's final
    heading, :func:`_backward_prior`, which a fusion of the heading would count twice).
    Where the GNSS velocity hardly sees the heading (level flight) the backward pass keeps
    much of its start and the heading is mostly left out.  The smoothed bias of
    ``tests/test_consistency.py``'s level flight in light turbulence, seed 2: 5.00 with the
    heading never fused, 5.34 fused on every sample, 5.26 with this condition (the band's
    top 5.13; docs/estimators.md)."""
    start = var_h[-1]
    return np.isfinite(var_h) & (var_h <= 0.5 * start) if np.isfinite(start) else \
        np.zeros(var_h.shape, dtype=bool)


def _fuse_ins_runs(p: _TwoPasses):
    """:func:`_fuse_ins` over every run: (quaternion, bias, velocity, covariance, samples with
    the prior counted twice, forward-only samples, heading alignments)."""
    est_f = p.est_f
    sig_b = np.broadcast_to(np.asarray(p.cfg_f.bias_sigma, dtype=float), (3,))
    q, b = np.empty_like(est_f.quaternion), np.empty_like(est_f.bias)
    v, P = np.empty_like(est_f.velocity), np.empty_like(est_f.covariance)
    kept = forward_only = 0
    for r in range(q.shape[0]):
        qb, bb, _, _ = _backward_run(p, r, align=False)  # the INS's heading is fused
        q[r], b[r], v[r], P[r], k_, f_ = _fuse_ins(p, r, 1.0 / sig_b**2, qb, bb)
        kept += k_
        forward_only += f_
    return q, b, v, P, kept, forward_only, []


def _smoother_record(p: _TwoPasses, fusion: str, kept: int, forward_only: int,
                     psis: list[float]) -> dict[str, Any]:
    """``metadata['smoother']``: how the smoothed estimate was made."""
    ins = fusion == "joint" and _ins_fusable(p)
    return {
        "method": "two-filter: forward filter + backward filter on the time-reversed log, "
                  "fused per sample in information form on the body-frame error state "
                  + ("[dalpha, dbeta, dv] (the INS, jointly)" if ins else "[dalpha, dbeta]")
                  + ", the backward pass's bias prior divided out",
        "fused_states": len(INS_FUSED) if ins else N_FUSED,
        "backward_models": [type(m).__name__ for m in p.models_b],
        "dropped_backward": p.dropped,
        "gyro_sample": p.gyro_sample,
        "backward_start": "the forward estimate's final attitude, its covariance added to the "
                          f"turn-on prior's (the tilt part {BACKWARD_TILT_DILUTION:g} times); "
                          "the bias prior about the forward estimate's "
                          "final bias (divided out in the fusion)",
        "backward_heading": ("the INS's own: fused with the tilt, bias and velocity" if ins
                             else "own (magnetometer): fused" if p.heading_b else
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
