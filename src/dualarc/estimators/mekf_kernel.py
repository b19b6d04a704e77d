"""Compiled core of the multiplicative EKF (scalar-first, body-frame attitude error).

Error state ``dx = [dalpha (3), dbeta (3)]`` (n = 6), or ``[dalpha, dbeta, dv (3)]`` (n = 9)
when the NED velocity is carried for GNSS aiding.  True attitude ``q = q_hat (x) [1, dalpha/2]``
(right-multiplicative, errors in body axes), true bias ``beta = beta_hat + dbeta``, true
velocity ``v = v_hat + dv``.  Equations: ``shared/notes/mekf.md`` and thesis Table 2.5 in the
project's scalar-first convention.

One sample ``k`` = :func:`propagate_held` from ``t_{k-1}`` to ``t_k`` with the trapezoidal mean
of the gyro (and specific force) samples at both ends (causal, second order), then
:func:`update_all` (measurement updates at ``t_k``: vector observation, then velocity, each
skipped when its input is NaN and optionally gated on the NIS); the posterior at ``t_k`` is the
output.  The batch loop :func:`run_batch` and the streaming filter call
the same two functions, so their results are identical.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .filter_core import dcm as _dcm_body_to_ned
from .filter_core import inv3 as _inv3_into

# flags (bit field per sample)
F_VEC_USED = 1
F_VEC_GATED = 2
F_VEL_USED = 4
F_VEL_GATED = 8
F_VEC_MISSING = 16
F_GYRO_HELD = 32
F_VEL_MISSING = 64

# state slots of the packed filter state: q (4), beta (3), v (3), previous gyro (3), previous
# specific force (3)
S_Q = 0
S_B = 4
S_V = 7
S_G = 10
S_F = 13
N_STATE = 16

#: Gauss-Newton iterations of the vector-observation update (1 = plain EKF).
VEC_ITERATIONS = 3


@njit
def _skew(v, out, r0, c0):
    out[r0 + 0, c0 + 0] = 0.0
    out[r0 + 0, c0 + 1] = -v[2]
    out[r0 + 0, c0 + 2] = v[1]
    out[r0 + 1, c0 + 0] = v[2]
    out[r0 + 1, c0 + 1] = 0.0
    out[r0 + 1, c0 + 2] = -v[0]
    out[r0 + 2, c0 + 0] = -v[1]
    out[r0 + 2, c0 + 1] = v[0]
    out[r0 + 2, c0 + 2] = 0.0


@njit
def _qmul_rotvec(q, a):
    """q <- q (x) exp([0, a/2]) in place, renormalised."""
    ang = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    half = 0.5 * ang
    if ang < 1e-4:
        k = 0.5 - ang * ang / 48.0
    else:
        k = math.sin(half) / ang
    pw = math.cos(half)
    px, py, pz = k * a[0], k * a[1], k * a[2]
    w, x, y, z = q[0], q[1], q[2], q[3]
    q[0] = w * pw - x * px - y * py - z * pz
    q[1] = w * px + x * pw + y * pz - z * py
    q[2] = w * py - x * pz + y * pw + z * px
    q[3] = w * pz + x * py - y * px + z * pw
    nq = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for i in range(4):
        q[i] /= nq


@njit
def transition(w, dt, n, f_body, R, Phi):
    """State transition ``Phi`` (n x n) over ``dt`` at estimated rate ``w`` (closed form,
    Taylor series for small ``|w| dt``), with the velocity block for n = 9."""
    for i in range(n):
        for j in range(n):
            Phi[i, j] = 0.0
        Phi[i, i] = 1.0
    W = np.zeros((3, 3))
    _skew(w, W, 0, 0)
    W2 = W @ W
    wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    x = wn * dt
    if x < 1e-3:
        # series of sin(x)/|w|, (1 - cos x)/|w|^2, (x - sin x)/|w|^3 in powers of x
        x2 = x * x
        c1 = dt * (1.0 - x2 / 6.0 + x2 * x2 / 120.0)
        c2 = dt * dt * (0.5 - x2 / 24.0 + x2 * x2 / 720.0)
        c3 = dt * dt * dt * (1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0)
    else:
        c1 = math.sin(x) / wn
        c2 = (1.0 - math.cos(x)) / (wn * wn)
        c3 = (x - math.sin(x)) / (wn * wn * wn)
    for i in range(3):
        for j in range(3):
            eye = 1.0 if i == j else 0.0
            Phi[i, j] = eye - W[i, j] * c1 + W2[i, j] * c2
            Phi[i, 3 + j] = W[i, j] * c2 - eye * dt - W2[i, j] * c3
    if n == 9:
        F = np.zeros((3, 3))
        _skew(f_body, F, 0, 0)
        RF = R @ F
        for i in range(3):
            for j in range(3):
                Phi[6 + i, j] = -RF[i, j] * dt
                Phi[6 + i, 3 + j] = RF[i, j] * dt * dt * 0.5


@njit
def process_noise(dt, n, sv2, su2, sa2, Q):
    """Discrete process noise (exact for w = 0, mekf.md), plus ``sa2 dt`` on velocity."""
    for i in range(n):
        for j in range(n):
            Q[i, j] = 0.0
    for i in range(3):
        Q[i, i] = sv2 * dt + su2 * dt * dt * dt / 3.0
        Q[i, 3 + i] = -su2 * dt * dt / 2.0
        Q[3 + i, i] = -su2 * dt * dt / 2.0
        Q[3 + i, 3 + i] = su2 * dt
        if n == 9:
            Q[6 + i, 6 + i] = sa2 * dt


@njit
def _joseph(P, H, K, Rm, n, m):
    IKH = np.eye(n) - K @ H
    Pn = IKH @ P @ IKH.T + K @ Rm @ K.T
    for i in range(n):
        for j in range(n):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit
def _apply(state, dx, n):
    a = np.empty(3)
    for i in range(3):
        a[i] = dx[i]
    _qmul_rotvec(state[S_Q : S_Q + 4], a)
    for i in range(3):
        state[S_B + i] += dx[3 + i]
    if n == 9:
        for i in range(3):
            state[S_V + i] += dx[6 + i]


@njit
def _inv3(S):
    """Inverse of a 3x3 matrix by cofactors (the filter kernel's; NaN when singular)."""
    out = np.empty((3, 3))
    if not _inv3_into(S, out):
        out[:] = np.nan
    return out


@njit
def _kalman_update(state, P, H, nu, Rm, gate, n, innov, out_nis):
    """Joseph-form update with innovation ``nu`` (3,) and model ``H`` (3, n); gated on NIS."""
    S = H @ P @ H.T + Rm
    Si = _inv3(S)
    nis = nu @ Si @ nu
    for i in range(3):
        innov[i] = nu[i]
    out_nis[0] = nis
    if gate > 0.0 and nis > gate:
        return False
    K = P @ H.T @ Si
    dx = K @ nu
    _joseph(P, H, K, Rm, n, 3)
    _apply(state, dx, n)
    return True


@njit
def _rotvec_between(qa, qb, out):
    """Rotation vector of ``qa^-1 (x) qb`` (body frame of ``qa``)."""
    w = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3]
    x = qa[0] * qb[1] - qa[1] * qb[0] - qa[2] * qb[3] + qa[3] * qb[2]
    y = qa[0] * qb[2] + qa[1] * qb[3] - qa[2] * qb[0] - qa[3] * qb[1]
    z = qa[0] * qb[3] - qa[1] * qb[2] + qa[2] * qb[1] - qa[3] * qb[0]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    k = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, w) / s
    out[0] = k * x
    out[1] = k * y
    out[2] = k * z


@njit
def update_vector(state, P, y, ref, Rm, gate, n, innov, out_nis):
    """Vector observation ``y = A(q) ref + noise`` (body axes); H = [[A(q_hat) ref x], 0].

    Iterated EKF update (thesis Eqs 2.66-2.68; Gauss-Newton on the attitude manifold),
    relinearised ``VEC_ITERATIONS`` times at the updated attitude, so that a tight measurement
    (the least-squares specific force of 29 sensors) does not keep a linearisation error larger
    than its own noise.  The innovation, its NIS and the gate are those of the final iterate
    (``y - h(x_i) + H_i (x_i - x_prior)``); with one iteration this is the plain EKF.
    A rejected update leaves state and covariance untouched."""
    prior = state.copy()
    R = np.empty((3, 3))
    H = np.zeros((3, n))
    d = np.zeros(n)
    da = np.empty(3)
    K = np.zeros((n, 3))
    nu = np.zeros(3)
    Si = np.zeros((3, 3))
    for it in range(VEC_ITERATIONS):
        _dcm_body_to_ned(state[S_Q : S_Q + 4], R)
        b = R.T @ ref
        _skew(b, H, 0, 0)
        nu = y - b
        if it > 0:
            # correct for the step already taken from the prior (d = x_i - x_prior)
            _rotvec_between(prior[S_Q : S_Q + 4], state[S_Q : S_Q + 4], da)
            for i in range(3):
                d[i] = da[i]
                d[3 + i] = state[S_B + i] - prior[S_B + i]
                if n == 9:
                    d[6 + i] = state[S_V + i] - prior[S_V + i]
            nu = nu + H @ d
        S = H @ P @ H.T + Rm
        Si = _inv3(S)
        K = P @ H.T @ Si
        dx = K @ nu
        for i in range(N_STATE):
            state[i] = prior[i]
        _apply(state, dx, n)
    nis = nu @ Si @ nu
    for i in range(3):
        innov[i] = nu[i]
    out_nis[0] = nis
    if gate > 0.0 and nis > gate:
        for i in range(N_STATE):
            state[i] = prior[i]
        return False
    _joseph(P, H, K, Rm, n, 3)
    return True


@njit
def update_velocity(state, P, y, Rm, gate, n, innov, out_nis):
    """NED velocity observation (GNSS); H = [0, 0, I]."""
    H = np.zeros((3, n))
    nu = np.empty(3)
    for i in range(3):
        H[i, 6 + i] = 1.0
        nu[i] = y[i] - state[S_V + i]
    return _kalman_update(state, P, H, nu, Rm, gate, n, innov, out_nis)


@njit
def propagate(state, P, w_meas, f_body, dt, sv2, su2, sa2, g_ned, n):
    """Propagate state and covariance over ``dt`` with the measured rate ``w_meas`` (the
    trapezoidal mean of the two gyro samples bounding the step) and specific force."""
    w = np.empty(3)
    for i in range(3):
        w[i] = w_meas[i] - state[S_B + i]
    R = np.empty((3, 3))
    _dcm_body_to_ned(state[S_Q : S_Q + 4], R)
    Phi = np.empty((n, n))
    transition(w, dt, n, f_body, R, Phi)
    Q = np.empty((n, n))
    process_noise(dt, n, sv2, su2, sa2, Q)
    a = np.empty(3)
    for i in range(3):
        a[i] = w[i] * dt
    _qmul_rotvec(state[S_Q : S_Q + 4], a)
    if n == 9:
        # NED velocity: v <- v + (R_mean f + g) dt, R_mean the mean of the start and end attitude
        R1 = np.empty((3, 3))
        _dcm_body_to_ned(state[S_Q : S_Q + 4], R1)
        for i in range(3):
            acc = g_ned[i]
            for j in range(3):
                acc += 0.5 * (R[i, j] + R1[i, j]) * f_body[j]
            state[S_V + i] += acc * dt
    Pn = Phi @ P @ Phi.T + Q
    for i in range(n):
        for j in range(n):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit
def update_all(state, P, y_vec, R_vec, y_vel, R_vel, ref, gate_vec, gate_vel, n, innov, nis):
    """Measurement updates at t_k: vector observation, then velocity (n = 9).

    Each is skipped when its input has a NaN and rejected when ``gate > 0`` and its NIS exceeds
    the gate.  Returns the flag bit field; ``innov`` (6,) and ``nis`` (2,) receive the vector and
    velocity innovations and NIS (NaN when not formed).
    """
    flags = 0
    for i in range(6):
        innov[i] = math.nan
    nis[0] = math.nan
    nis[1] = math.nan
    vec_ok = math.isfinite(y_vec[0]) and math.isfinite(y_vec[1]) and math.isfinite(y_vec[2])
    if vec_ok:
        if update_vector(state, P, y_vec, ref, R_vec, gate_vec, n, innov[0:3], nis[0:1]):
            flags |= F_VEC_USED
        else:
            flags |= F_VEC_GATED
    else:
        flags |= F_VEC_MISSING
    if n == 9:
        vel_ok = math.isfinite(y_vel[0]) and math.isfinite(y_vel[1]) and math.isfinite(y_vel[2])
        if vel_ok:
            if update_velocity(state, P, y_vel, R_vel, gate_vel, n, innov[3:6], nis[1:2]):
                flags |= F_VEL_USED
            else:
                flags |= F_VEL_GATED
        else:
            flags |= F_VEL_MISSING
    return flags


@njit
def propagate_held(state, P, gyro, f_body, dt, sv2, su2, sa2, g_ned, n):
    """Propagate from the previous sample to this one (``dt`` s) with the trapezoidal mean of
    the previous and this sample's gyro and specific force, then store this sample's values.

    A gyro sample with a NaN is replaced by the last finite one (flag ``F_GYRO_HELD``); a NaN
    specific force by zero (n = 9).  ``dt <= 0`` (the first sample) only stores the inputs.
    """
    gyro_ok = math.isfinite(gyro[0]) and math.isfinite(gyro[1]) and math.isfinite(gyro[2])
    w = np.empty(3)
    fb = np.zeros(3)
    for i in range(3):
        g_new = gyro[i] if gyro_ok else state[S_G + i]
        w[i] = 0.5 * (state[S_G + i] + g_new)
        state[S_G + i] = g_new
        if n == 9:
            f_new = f_body[i] if math.isfinite(f_body[i]) else 0.0
            fb[i] = 0.5 * (state[S_F + i] + f_new)
            state[S_F + i] = f_new
    if dt > 0.0:
        propagate(state, P, w, fb, dt, sv2, su2, sa2, g_ned, n)
    return 0 if gyro_ok else F_GYRO_HELD


@njit
def stream_step(state, P, gyro, f_body, dt, sv2, su2, sa2, g_ned, n, y_vec, R_vec, y_vel,
                R_vel, ref, gate_vec, gate_vel, innov, nis):
    """One streaming sample: :func:`propagate_held` then :func:`update_all` (one call)."""
    fl = propagate_held(state, P, gyro, f_body, dt, sv2, su2, sa2, g_ned, n)
    fl |= update_all(state, P, y_vec, R_vec, y_vel, R_vel, ref, gate_vec, gate_vel, n, innov,
                     nis)
    return fl


@njit
def healthy(state, P, n):
    """True while the state is finite and the covariance has a positive diagonal."""
    for i in range(N_STATE):
        if not math.isfinite(state[i]):
            return False
    for i in range(n):
        if not (P[i, i] > 0.0) or not math.isfinite(P[i, i]):
            return False
    return True


@njit
def _fill_nan(q_out, b_out, v_out, b, k0, ns):
    for kk in range(k0, ns):
        for i in range(4):
            q_out[b, kk, i] = math.nan
        for i in range(3):
            b_out[b, kk, i] = math.nan
            v_out[b, kk, i] = math.nan


@njit
def run_batch(gyro, f_body, y_vec, R_vec_base, R_vec_add, y_vel, R_vel, dts, sv2, su2, sa2,
              ref, g_ned, gate_vec, gate_vel, state0, P0, n, store_full,
              q_out, b_out, v_out, P_out, innov_out, nis_out, flags_out):
    """Run every batch member over every sample (see :func:`step`).

    Returns ``status`` (B,): -1 healthy, else the first sample where the state or covariance
    stopped being finite/positive (outputs are NaN from there on).
    """
    nb, ns = gyro.shape[0], gyro.shape[1]
    status = np.full(nb, -1, dtype=np.int64)
    state = np.empty(N_STATE)
    P = np.empty((n, n))
    innov = np.empty(6)
    nis = np.empty(2)
    Rv = np.empty((3, 3))
    for b in range(nb):
        for i in range(N_STATE):
            state[i] = state0[b, i]
        for i in range(n):
            for j in range(n):
                P[i, j] = P0[b, i, j]
        for k in range(ns):
            for i in range(3):
                for j in range(3):
                    Rv[i, j] = R_vec_base[b, i, j]
                Rv[i, i] += R_vec_add[b, k]
            dt = dts[k - 1] if k > 0 else 0.0
            fl = propagate_held(state, P, gyro[b, k], f_body[b, k], dt, sv2[b], su2[b], sa2[b],
                                g_ned, n)
            if not healthy(state, P, n):
                flags_out[b, k] = fl
                status[b] = k
                _fill_nan(q_out, b_out, v_out, b, k, ns)
                break
            fl |= update_all(state, P, y_vec[b, k], Rv, y_vel[b, k], R_vel[b], ref, gate_vec,
                             gate_vel, n, innov, nis)
            flags_out[b, k] = fl
            for i in range(4):
                q_out[b, k, i] = state[S_Q + i]
            for i in range(3):
                b_out[b, k, i] = state[S_B + i]
                v_out[b, k, i] = state[S_V + i]
            if store_full:
                for i in range(n):
                    for j in range(n):
                        P_out[b, k, i, j] = P[i, j]
            else:
                for i in range(n):
                    P_out[b, k, i, 0] = P[i, i]
            for i in range(6):
                innov_out[b, k, i] = innov[i]
            nis_out[b, k, 0] = nis[0]
            nis_out[b, k, 1] = nis[1]
            if not healthy(state, P, n):
                status[b] = k
                _fill_nan(q_out, b_out, v_out, b, k, ns)
                break
    return status
