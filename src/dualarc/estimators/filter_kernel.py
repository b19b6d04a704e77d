"""Compiled core of :mod:`dualarc.estimators.filter`: one error-state Kalman filter, many
measurement models, no allocation per sample.

Error state (body-frame attitude error, right-multiplicative as in :mod:`.mekf_kernel`)::

    dx = [dalpha (3, rad, body), dbeta (3, rad/s, gyro bias), dv (3, m/s, NED), dba (3, m/s^2,
          accelerometer bias, body)]

``n`` = 6 (attitude + gyro bias), 9 (+ velocity) or 12 (+ accelerometer bias).  True attitude
``q = q_hat (x) [1, dalpha/2]``, ``beta = beta_hat + dbeta``, ``v = v_hat + dv``,
``ba = ba_hat + dba``; true rate ``w = w_meas - beta``, true specific force ``f = f_meas - ba``.

The packed nominal state ``x`` (:data:`NX` floats) also carries what the measurement models
need between samples: the gyro-integrated quaternion ``q_I`` and the second-order low-pass
state of the accelerometer in that quasi-inertial frame (VQF's idea, Laidig & Seel 2023: in a
frame that only the gyro rotates, back-and-forth motion averages out while gravity stays put),
the previous gyro and specific-force samples, and the counters of the recovery logic.

Every sample: :func:`propagate` (closed-form ``Phi``, ``Q_k``; the gyro sample convention
``cfg[C_GYRO_MEAN]``: 0 = instantaneous samples, trapezoidal mean over the step; 1 = interval
means, the sample at ``t_k`` is the mean rate over ``(t_{k-1}, t_k]``), then the measurement
updates of :func:`update_sample` in a fixed order, each skipped when its input is absent and
gated on its NIS.  :func:`run` loops over samples and runs; the streaming filter calls
:func:`step`, the same code, so batch and streaming agree to the last bit.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit as _njit


def njit(func):
    """``numba.njit`` for the kernel's per-sample functions: numpy's error model (a float
    division by zero gives inf or NaN, which the kernel checks itself, instead of an exception
    check on every division) and no reference counting (``_nrt=False``: these functions never
    allocate; with it, every array argument and every view of the scratch space cost an
    indirect incref/decref call per sample, about 20 ns each, more than the arithmetic)."""
    return _njit(error_model="numpy", _nrt=False)(func)


def njit_alloc(func):
    """``numba.njit`` for the functions that allocate (the batch loop); without the GIL, so
    that threads run slices of a batch on every core."""
    return _njit(error_model="numpy", nogil=True)(func)


# ---------------------------------------------------------------------------------------
# packed nominal state
# ---------------------------------------------------------------------------------------
X_Q = 0  # quaternion body -> NED (4)
X_B = 4  # gyro bias (3)
X_V = 7  # NED velocity (3)
X_BA = 10  # accelerometer bias (3), or the NED wind when cfg[C_WIND] = 1
X_QI = 13  # gyro-integrated quaternion (4)
X_LP = 17  # low-pass state: 2 per axis (6)
X_LPY = 23  # low-pass output (3)
X_GP = 26  # previous gyro sample (3)
X_FP = 29  # previous specific-force sample (3)
X_NSEEN = 32  # samples seen
X_REJ = 33  # consecutive rejections: gravity, direct vector, velocity (3)
X_NREAL = 36  # re-alignments so far
X_VLP = 37  # low-pass state of the air-relative velocity in the quasi-inertial frame (6)
X_VLPY = 43  # its low-pass output (3)
X_VLPP = 46  # the previous output (3)
X_CLP = 49  # low-pass state of the bias-change correction of the air-data term (6)
X_CLPY = 55  # its output (3)
X_SR = 58  # step response of the low-pass since the air data started (2 states, output at 60)
X_SRY = 60
X_AW = 61  # since the last covariance step: sum of (w - beta_hat) dt (3)
X_AF = 64  # sum of (f - ba_hat) dt (3)
X_ADT = 67  # elapsed time
X_AG = 68  # sum of the raw gyro samples (3), for the zero-rate update
X_AN = 71  # number of raw gyro samples summed
X_MAG = 72  # magnetometer disturbance detector (10): low-passed field norm and dip (2, NaN
#: until the first sample), reference norm and dip (2; norm 0: none yet), candidate norm and
#: dip (2; norm -1: none), candidate time, undisturbed time, rejection time (s), disturbed (1/0)
X_MREJ = 82  # consecutive heading rejections by the NIS gate
X_NLAG = 83  # lag of the gravity low-pass: N = C - LP[C], C = integral of R(q_I) dt (9, row
#: major), and its filter states (18): :func:`_lag_step`
X_NLS = 92
NX = 110

# ---------------------------------------------------------------------------------------
# configuration vector (floats; indices below)
# ---------------------------------------------------------------------------------------
C_SV2 = 0  # gyro angle random walk sigma_v^2 (rad^2/s)
C_SU2 = 1  # gyro bias random walk sigma_u^2 (rad^2/s^3)
C_SA2 = 2  # velocity random walk (accelerometer white noise) PSD (m^2/s^3)
C_SBA2 = 3  # accelerometer bias random walk PSD (m^2/s^5)
C_G = 4  # local gravity (m/s^2)
C_GYRO_MEAN = 5  # 0 instantaneous, 1 interval mean
C_LP_B0 = 6  # low-pass coefficients (Butterworth, 2nd order)
C_LP_B1 = 7
C_LP_B2 = 8
C_LP_A1 = 9
C_LP_A2 = 10
C_GRAV_R = 11  # base variance of the low-passed gravity observation per sample (m^2/s^4)
C_GRAV_ADAPT = 12  # variance added per (|s| - g)^2 (dimensionless factor)
C_GATE = 13  # chi-square(3) gate (0: off)
C_REST_R = 14  # zero-rate variance per sample ((rad/s)^2)
C_TURN_R = 15  # turn pseudo-measurement variance per sample (m^2/s^4)
C_P0_BIAS = 16  # cap of the gyro-bias variance ((rad/s)^2)
C_BIAS_CLIP = 17  # |beta_hat| clip (rad/s)
C_MAX_REJ = 18  # consecutive rejections before re-alignment (samples; 0: never)
C_P0_ATT = 19  # attitude variance restored at a re-alignment (rad^2)
C_SF2 = 20  # gyro scale-factor uncertainty squared (per unit rate), attitude process noise
C_SF_T = 21  # its correlation time (s)
C_ITER = 22  # iterations of the direct-vector update (>= 1)
C_AIR = 23  # acceleration compensation: 0 none, 1 air data (Vdot + (w - b) x V)
C_P0_VEL = 24  # velocity variance restored at a re-alignment ((m/s)^2)
C_P0_BA = 25  # cap of the accelerometer-bias variance ((m/s^2)^2)
C_GRAV_TOL = 26  # deviation | |s| - g | tolerated before the adaptive term (m/s^2)
C_WIND = 27  # 1: states 9:12 are the NED wind (Gauss-Markov), not the accelerometer bias
C_WIND_TAU = 28  # correlation time of the wind (s)
C_AIRV_R = 29  # variance of each air-relative velocity component ((m/s)^2)
C_DT = 30  # nominal sample interval (s): the per-sample variances above are for it
C_UPD_DT = 31  # interval of the covariance steps and dense updates (s; <= dt: every sample)
C_MAG_R = 32  # heading variance per sample of the magnetometer (rad^2), for dt = C_DT
C_MAG_GATE = 33  # chi-square(1) gate of the heading innovation (0: off)
C_MAG_NORM_TH = 34  # field-norm deviation, fraction of the reference, that means disturbed
C_MAG_DIP_TH = 35  # dip-angle deviation (rad) that means disturbed
C_MAG_CUR_TAU = 36  # low-pass time constant of the norm and dip (s)
C_MAG_REF_TAU = 37  # time constant with which the reference follows the field (s)
C_MAG_NEW_TIME = 38  # rotating time (s) after which a stable new field becomes the reference
C_MAG_NEW_FIRST = 39  # the same for the first reference (s)
C_MAG_NEW_MIN_GYR = 40  # rotation rate (rad/s) above which that time counts
C_MAG_MIN_UNDIST = 41  # undisturbed time (s) before the field counts as undisturbed again
C_MAG_MAX_REJ_T = 42  # longest rejection (s); after it the heading is used, discounted
C_MAG_REJ_FACTOR = 43  # standard deviation factor of that discount
C_MAG_DECL = 44  # heading of the horizontal field in the navigation frame (rad; declination)
C_MAG_REJECT = 45  # 1: disturbance rejection on
C_TILT_ONLY = 46  # 1: gravity, turn and zero-rate updates never correct the heading (the projection
#: of their gain onto the body vertical is removed; VQF's decoupling of tilt and heading)
C_GRAV_LAG = 47  # 1: the gravity observation's Jacobian holds the low-pass lag per bias error
N_CFG = 48

# ---------------------------------------------------------------------------------------
# per-sample flags (bit field)
# ---------------------------------------------------------------------------------------
F_GRAV_USED = 1
F_GRAV_GATED = 2
F_VEC_USED = 4
F_VEC_GATED = 8
F_VEL_USED = 16
F_VEL_GATED = 32
F_REST = 64
F_TURN = 128
F_GYRO_HELD = 256
F_REALIGN = 512
F_BIAS_CLIPPED = 1024
F_ACC_MISSING = 2048
F_FAILED = 4096
# input faults, set before the loop by dualarc.estimators.filter (the kernel skips the input)
F_GYRO_FROZEN = 8192
F_GYRO_SATURATED = 16384
F_ACC_OUTLIER = 32768
F_ACC_FROZEN = 65536
F_TIME_GAP = 131072
F_BIASOBS_USED = 262144
F_BIASOBS_GATED = 524288
F_MAG_USED = 1048576
F_MAG_GATED = 2097152
F_MAG_DISTURBED = 4194304
F_GYRO_SPIKE = 8388608

FLAG_NAMES = {
    F_GRAV_USED: "gravity (low-passed accelerometer) used",
    F_GRAV_GATED: "gravity observation rejected by the NIS gate",
    F_VEC_USED: "direct vector observation used",
    F_VEC_GATED: "direct vector observation rejected by the NIS gate",
    F_VEL_USED: "GNSS velocity used",
    F_VEL_GATED: "GNSS velocity rejected by the NIS gate",
    F_REST: "at rest: zero-rate update",
    F_TURN: "steady coordinated turn: rate-vector pseudo-measurement",
    F_GYRO_HELD: "gyro sample missing: last one held",
    F_REALIGN: "re-alignment after consecutive rejections (covariance inflated)",
    F_BIAS_CLIPPED: "gyro bias estimate clipped",
    F_ACC_MISSING: "accelerometer sample missing",
    F_FAILED: "filter failed (non-finite state or covariance)",
    F_GYRO_FROZEN: "gyro frozen (identical samples): the last good rate is held",
    F_GYRO_SATURATED: "gyro at its full-scale plateau",
    F_ACC_OUTLIER: "accelerometer outlier (spike): sample skipped",
    F_ACC_FROZEN: "accelerometer frozen or dead: sample skipped",
    F_TIME_GAP: "gap in time (more than 5 sample intervals)",
    F_BIASOBS_USED: "gyro-bias observation (gyro minus an independent rate) used",
    F_BIASOBS_GATED: "gyro-bias observation rejected by the NIS gate (gyro and rate disagree)",
    F_MAG_USED: "magnetometer heading used",
    F_MAG_GATED: "magnetometer heading rejected by the NIS gate",
    F_MAG_DISTURBED: "magnetic disturbance detected (field norm or dip off its reference)",
    F_GYRO_SPIKE: "gyro spike (far from both neighbours): the last good rate is held",
}

# innovation / NIS slots
I_GRAV = 0
I_VEC = 3
I_VEL = 6
I_REST = 9
I_TURN = 12
I_BIAS = 15
I_MAG = 18  # one value: the heading innovation (rad)
N_INNOV = 19
N_NIS = 7  # gravity, vector, velocity, rest, turn, bias observation, magnetometer heading


#: The per-sample inputs of :func:`run` and :func:`step`, in their argument order (after
#: ``gyro`` and ``f_meas``), as :func:`dualarc.estimators.filter.kernel_channels` builds them
#: from what the measurement models prepared.  ``ref_vec`` (3,) is shared by every run and
#: ``r_vel`` (B, 3, 3) is per run; every other channel is per sample, (B, N, ...) or one sample
#: (B, 1, ...) that holds for every sample (an absent source).
CHANNELS = ("air_v", "use_grav", "rest", "turn", "y_vec", "r_vec", "ref_vec", "y_vel", "r_vel",
            "y_bias", "r_bias", "y_mag", "wind_s2")
#: Channels shared by every run of a batch (not sliced by run).
SHARED_CHANNELS = ("ref_vec",)
#: Channels given once per run (not per sample).
PER_RUN_CHANNELS = ("r_vel",)


# ---------------------------------------------------------------------------------------
# small helpers (no allocation)
# ---------------------------------------------------------------------------------------
@njit
def dcm(q, R):
    """Body -> NED matrix ``R(q)`` into ``R`` (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R[0, 0] = w * w + x * x - y * y - z * z
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = w * w - x * x + y * y - z * z
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = w * w - x * x - y * y + z * z


@njit
def quat_step(x, i0, ax, ay, az):
    """``q <- q (x) exp([0, a/2])`` for the quaternion at ``x[i0:i0+4]``, renormalised."""
    ang = math.sqrt(ax * ax + ay * ay + az * az)
    half = 0.5 * ang
    k = 0.5 - ang * ang / 48.0 if ang < 1e-4 else math.sin(half) / ang
    pw = math.cos(half)
    _quat_mul_inc(x, i0, pw, k * ax, k * ay, k * az)


@njit
def _quat_mul_inc(x, i0, pw, px, py, pz):
    """``q <- q (x) [pw, px, py, pz]`` at ``x[i0:i0+4]``, renormalised."""
    w, qx, qy, qz = x[i0], x[i0 + 1], x[i0 + 2], x[i0 + 3]
    nw = w * pw - qx * px - qy * py - qz * pz
    nx = w * px + qx * pw + qy * pz - qz * py
    ny = w * py - qx * pz + qy * pw + qz * px
    nz = w * pz + qx * py - qy * px + qz * pw
    nq = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    x[i0] = nw / nq
    x[i0 + 1] = nx / nq
    x[i0 + 2] = ny / nq
    x[i0 + 3] = nz / nq


@njit
def _inv3(S, Si):
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, i = S[2, 0], S[2, 1], S[2, 2]
    A = e * i - f * h
    B = -(d * i - f * g)
    C = d * h - e * g
    det = a * A + b * B + c * C
    if not (det > 0.0 or det < 0.0) or not math.isfinite(det):
        return False
    Si[0, 0] = A / det
    Si[1, 0] = B / det
    Si[2, 0] = C / det
    Si[0, 1] = -(b * i - c * h) / det
    Si[1, 1] = (a * i - c * g) / det
    Si[2, 1] = -(a * h - b * g) / det
    Si[0, 2] = (b * f - c * e) / det
    Si[1, 2] = -(a * f - c * d) / det
    Si[2, 2] = (a * e - b * d) / det
    return True


@njit
def _add_q(P, n, cfg, w, dt, wind_s2, ew):
    """Add the discrete process noise ``Q_k`` (mekf.md; exact for w = 0)."""
    wind = cfg[C_WIND] > 0.5
    sv2, su2 = cfg[C_SV2], cfg[C_SU2]
    sf2, sft = cfg[C_SF2], cfg[C_SF_T]
    cap_b = cfg[C_P0_BIAS]
    for i in range(3):
        qa = sv2 * dt + su2 * dt * dt * dt / 3.0
        if sf2 > 0.0:
            # gyro scale-factor / misalignment error as attitude noise: (k w_i)^2 over its
            # correlation time (a systematic error seen as coloured noise)
            qa += sf2 * (w[i] * w[i]) * sft * dt
        P[i, i] += qa
        if P[3 + i, 3 + i] < cap_b:
            # the bias is never less certain than at turn-on: no growth above the cap
            P[i, 3 + i] -= su2 * dt * dt / 2.0
            P[3 + i, i] -= su2 * dt * dt / 2.0
            P[3 + i, 3 + i] += su2 * dt
        if n >= 9:
            P[6 + i, 6 + i] += cfg[C_SA2] * dt
        if n >= 12:
            if wind:
                P[9 + i, 9 + i] += wind_s2 * (1.0 - ew * ew)
            elif P[9 + i, 9 + i] < cfg[C_P0_BA]:
                P[9 + i, 9 + i] += cfg[C_SBA2] * dt


@njit
def _propagate6(P, Phi, ws):
    """``P <- Phi P Phi^T`` for n = 6 with ``Phi = [[F, G], [0, I]]``: with ``P = [[A, B],
    [B^T, C]]``, ``M1 = F A + G B^T`` and ``M2 = F B + G C``: ``P11 = M1 F^T + M2 G^T``,
    ``P12 = M2``, ``P22 = C`` (about 160 multiplications instead of 430)."""
    M1 = ws[4, 0:3, 0:3]
    M2 = ws[4, 3:6, 0:3]
    for i in range(3):
        for j in range(3):
            v1 = 0.0
            v2 = 0.0
            for k in range(3):
                v1 += Phi[i, k] * P[k, j] + Phi[i, 3 + k] * P[j, 3 + k]
                v2 += Phi[i, k] * P[k, 3 + j] + Phi[i, 3 + k] * P[3 + k, 3 + j]
            M1[i, j] = v1
            M2[i, j] = v2
    for i in range(3):
        for j in range(i, 3):
            v = 0.0
            for k in range(3):
                v += M1[i, k] * Phi[j, k] + M2[i, k] * Phi[j, 3 + k]
            P[i, j] = v
            P[j, i] = v
        for j in range(3):
            P[i, 3 + j] = M2[i, j]
            P[3 + j, i] = M2[i, j]


@njit
def _phi_times(Phi, P, T, n, ew):
    """``T = Phi P`` for the sparse ``Phi`` of :func:`propagate`."""
    for i in range(n):
        if i < 3 or (i >= 6 and i < 9):
            for j in range(n):
                v = 0.0
                for k in range(6):
                    v += Phi[i, k] * P[k, j]
                if i >= 6:
                    v += P[i, j]
                    if n >= 12:
                        for k in range(9, 12):
                            v += Phi[i, k] * P[k, j]
                T[i, j] = v
        elif i < 6:
            for j in range(n):
                T[i, j] = P[i, j]
        else:
            for j in range(n):
                T[i, j] = ew * P[i, j]


# ---------------------------------------------------------------------------------------
# propagation
# ---------------------------------------------------------------------------------------
@njit
def propagate(x, P, n, cfg, gyro, f_meas, dt, wind_s2, ws, due):
    """Propagate the nominal state from the previous sample to this one, and, when ``due``,
    the covariance over the time since its last step (the mean rate and specific force of
    that interval in the closed-form ``Phi``; with one sample per step this is exact as
    before).  The error state evolves slowly: at 100 Hz its linearisation is as good as at
    the sensor rate, and the nominal attitude is still integrated at every sample.

    ``gyro`` and ``f_meas`` are this sample's readings (NaN: held / skipped); ``wind_s2`` the
    wind variance ((m/s)^2, wind mode).  ``ws`` is the workspace (:func:`workspace`).
    Returns flag bits (``F_GYRO_HELD``)."""
    flags = 0
    gyro_ok = math.isfinite(gyro[0]) and math.isfinite(gyro[1]) and math.isfinite(gyro[2])
    f_ok = math.isfinite(f_meas[0]) and math.isfinite(f_meas[1]) and math.isfinite(f_meas[2])
    if not gyro_ok:
        flags |= F_GYRO_HELD
    mean = cfg[C_GYRO_MEAN] > 0.5
    w = ws[0, 0, 0:3]
    fb = ws[0, 1, 0:3]
    for i in range(3):
        g_new = gyro[i] if gyro_ok else x[X_GP + i]
        if mean or x[X_NSEEN] < 0.5:
            w[i] = g_new
        else:
            w[i] = 0.5 * (x[X_GP + i] + g_new)
        x[X_GP + i] = g_new
        f_new = f_meas[i] if f_ok else x[X_FP + i]
        if mean or x[X_NSEEN] < 0.5:
            fb[i] = f_new
        else:
            fb[i] = 0.5 * (x[X_FP + i] + f_new)
        x[X_FP + i] = f_new
        if gyro_ok:
            x[X_AG + i] += gyro[i]
    if gyro_ok:
        x[X_AN] += 1.0
    if not (dt > 0.0):
        return flags
    wind = cfg[C_WIND] > 0.5
    for i in range(3):
        w[i] -= x[X_B + i]
        if not wind:
            fb[i] -= x[X_BA + i]
    R0 = ws[1, 0:3, 0:3]
    if n >= 9:
        dcm(x[X_Q : X_Q + 4], R0)
    # one rotation increment for the estimate and the gyro-integrated frame; its half-angle
    # sine and cosine also give the closed-form Phi below
    wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    th = wn * dt
    sh = math.sin(0.5 * th)
    ch = math.cos(0.5 * th)
    k = 0.5 * dt - th * th * dt / 48.0 if th < 1e-4 else sh / wn
    _quat_mul_inc(x, X_Q, ch, k * w[0], k * w[1], k * w[2])
    _quat_mul_inc(x, X_QI, ch, k * w[0], k * w[1], k * w[2])
    if n >= 9:
        R1 = ws[1, 3:6, 0:3]
        dcm(x[X_Q : X_Q + 4], R1)
        g = cfg[C_G]
        for i in range(3):
            acc = g if i == 2 else 0.0
            for j in range(3):
                acc += 0.5 * (R0[i, j] + R1[i, j]) * fb[j]
            x[X_V + i] += acc * dt
    for i in range(3):
        x[X_AW + i] += w[i] * dt
        x[X_AF + i] += fb[i] * dt
    x[X_ADT] += dt
    if due:
        propagate_cov(x, P, n, cfg, wind_s2, ws)
    return flags


@njit
def propagate_cov(x, P, n, cfg, wind_s2, ws):
    """``P <- Phi P Phi^T + Q`` over the interval accumulated since the last call (mean
    bias-corrected rate and specific force), then reset the accumulators."""
    dt = x[X_ADT]
    if not (dt > 0.0):
        return
    wind = cfg[C_WIND] > 0.5
    w = ws[0, 0, 0:3]
    fb = ws[0, 1, 0:3]
    for i in range(3):
        w[i] = x[X_AW + i] / dt
        fb[i] = x[X_AF + i] / dt
        x[X_AW + i] = 0.0
        x[X_AF + i] = 0.0
    x[X_ADT] = 0.0
    R0 = ws[1, 0:3, 0:3]
    if n >= 9:
        dcm(x[X_Q : X_Q + 4], R0)
    wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    th = wn * dt
    sh = math.sin(0.5 * th)
    ch = math.cos(0.5 * th)
    # ---- Phi (closed form, series for small |w| dt) ----
    Phi = ws[2, :n, :n]
    if th < 1e-3:
        t2 = th * th
        c1 = dt * (1.0 - t2 / 6.0 + t2 * t2 / 120.0)
        c2 = dt * dt * (0.5 - t2 / 24.0 + t2 * t2 / 720.0)
        c3 = dt * dt * dt * (1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0)
    else:
        sth = 2.0 * sh * ch  # sin(th); 1 - cos(th) = 2 sin^2(th / 2)
        c1 = sth / wn
        c2 = 2.0 * sh * sh / (wn * wn)
        c3 = (th - sth) / (wn * wn * wn)
    W = ws[3, 0:3, 0:3]
    W[0, 0], W[0, 1], W[0, 2] = 0.0, -w[2], w[1]
    W[1, 0], W[1, 1], W[1, 2] = w[2], 0.0, -w[0]
    W[2, 0], W[2, 1], W[2, 2] = -w[1], w[0], 0.0
    for i in range(3):
        for j in range(3):
            w2 = W[i, 0] * W[0, j] + W[i, 1] * W[1, j] + W[i, 2] * W[2, j]
            eye = 1.0 if i == j else 0.0
            Phi[i, j] = eye - W[i, j] * c1 + w2 * c2
            Phi[i, 3 + j] = W[i, j] * c2 - eye * dt - w2 * c3
    ew = 1.0
    if n == 6:
        _propagate6(P, Phi, ws)
        _add_q(P, n, cfg, w, dt, wind_s2, ew)
        return
    for i in range(3, n):
        for j in range(n):
            Phi[i, j] = 0.0
        Phi[i, i] = 1.0
    for i in range(3):
        for j in range(6, n):
            Phi[i, j] = 0.0
    if n >= 9:
        # dv_dot = -R [f x] dalpha - R dba ; Phi_vb from integrating -[w] ... (first order)
        F = ws[3, 3:6, 0:3]
        F[0, 0], F[0, 1], F[0, 2] = 0.0, -fb[2], fb[1]
        F[1, 0], F[1, 1], F[1, 2] = fb[2], 0.0, -fb[0]
        F[2, 0], F[2, 1], F[2, 2] = -fb[1], fb[0], 0.0
        for i in range(3):
            for j in range(3):
                rf = R0[i, 0] * F[0, j] + R0[i, 1] * F[1, j] + R0[i, 2] * F[2, j]
                Phi[6 + i, j] = -rf * dt
                Phi[6 + i, 3 + j] = rf * dt * dt * 0.5
                if n >= 12 and not wind:
                    Phi[6 + i, 9 + j] = -R0[i, j] * dt
    if n >= 12 and wind:
        # wind: first-order Gauss-Markov, correlation time cfg[C_WIND_TAU]
        ew = math.exp(-dt / cfg[C_WIND_TAU])
        for i in range(3):
            Phi[9 + i, 9 + i] = ew
            x[X_BA + i] *= ew  # the nominal wind decays with the covariance step
    # ---- P <- Phi P Phi^T + Q, with the structure of Phi: rows 0:3 touch columns 0:6, rows
    # 3:6 are the identity, rows 6:9 touch 0:6, themselves and 9:12, rows 9:12 are diagonal
    T = ws[4, :n, :n]
    _phi_times(Phi, P, T, n, ew)
    for i in range(n):
        for j in range(i, n):
            # (T Phi^T)[i, j] = (Phi T^T)[j, i]
            if j < 3:
                v = 0.0
                for k in range(6):
                    v += T[i, k] * Phi[j, k]
            elif j < 6:
                v = T[i, j]
            elif j < 9:
                v = T[i, j]
                for k in range(6):
                    v += T[i, k] * Phi[j, k]
                if n >= 12:
                    for k in range(9, 12):
                        v += T[i, k] * Phi[j, k]
            else:
                v = T[i, j] * ew
            P[i, j] = v
            P[j, i] = v
    _add_q(P, n, cfg, w, dt, wind_s2, ew)


# ---------------------------------------------------------------------------------------
# measurement update (3-dimensional, Joseph form)
# ---------------------------------------------------------------------------------------
@njit
def update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, slot, nis_slot, apply, c0=0, c1=-1,
            tilt_only=False):
    """Kalman update with a 3-dimensional innovation ``nu`` and model ``H`` (3, n) whose
    non-zero columns are ``c0:c1`` (``c1 = -1``: all ``n``).

    Joseph form ``P = (I - K H) P (I - K H)^T + K R K^T``, expanded as ``P - K U - U^T K^T +
    K S K^T`` with ``U = H P`` and ``S = H P H^T + R`` (the same sum term by term; it costs
    ``9 n^2 / 2`` instead of ``2 n^3``; it stays symmetric positive semi-definite for any gain).
    Gated when ``gate > 0`` and NIS > gate: nothing changes.  With ``apply`` the correction
    ``dx = K nu`` is applied to the nominal state.  Returns True if used."""
    if c1 < 0:
        c1 = n
    U = ws[5, 0:3, :n]
    for r in range(3):
        for j in range(n):
            v = 0.0
            for k in range(c0, c1):
                v += H[r, k] * P[k, j]
            U[r, j] = v
    S = ws[6, 0:3, 0:3]
    Si = ws[6, 3:6, 0:3]
    for r in range(3):
        for c in range(3):
            v = Rm[r, c]
            for k in range(c0, c1):
                v += U[r, k] * H[c, k]
            S[r, c] = v
    for i in range(3):
        innov[slot + i] = nu[i]
    if not _inv3(S, Si):
        nis[nis_slot] = math.nan
        return False
    v = 0.0
    for r in range(3):
        for c in range(3):
            v += nu[r] * Si[r, c] * nu[c]
    nis[nis_slot] = v
    if gate > 0.0 and not (v <= gate):
        return False
    K = ws[7, :n, 0:3]
    for i in range(n):
        for c in range(3):
            K[i, c] = U[0, i] * Si[0, c] + U[1, i] * Si[1, c] + U[2, i] * Si[2, c]
    if tilt_only:
        _tilt_only(K, x)
    KS = ws[9, :n, 0:3]
    for i in range(n):
        for c in range(3):
            KS[i, c] = K[i, 0] * S[0, c] + K[i, 1] * S[1, c] + K[i, 2] * S[2, c]
    for i in range(n):
        for j in range(i, n):
            v = (P[i, j] - (K[i, 0] * U[0, j] + K[i, 1] * U[1, j] + K[i, 2] * U[2, j])
                 - (U[0, i] * K[j, 0] + U[1, i] * K[j, 1] + U[2, i] * K[j, 2])
                 + KS[i, 0] * K[j, 0] + KS[i, 1] * K[j, 1] + KS[i, 2] * K[j, 2])
            P[i, j] = v
            P[j, i] = v
    if apply:
        dx = ws[10, 0, :n]
        for i in range(n):
            dx[i] = K[i, 0] * nu[0] + K[i, 1] * nu[1] + K[i, 2] * nu[2]
        apply_dx(x, dx, n)
    return True


@njit
def _tilt_only(K, x):
    """Remove from the attitude rows of the gain the correction along the body vertical (the
    third row of ``R(q_hat)``): the observation cannot turn the heading.  The bias rows keep
    theirs: past rotations tell about the bias along today's vertical, and without that a
    tumbling sensor learns its bias far too slowly."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    v0 = 2.0 * (qx * qz - qy * w)
    v1 = 2.0 * (qy * qz + qx * w)
    v2 = w * w - qx * qx - qy * qy + qz * qz
    for c in range(3):
        d = v0 * K[0, c] + v1 * K[1, c] + v2 * K[2, c]
        K[0, c] -= d * v0
        K[1, c] -= d * v1
        K[2, c] -= d * v2


@njit
def apply_dx(x, dx, n):
    """Inject the error-state correction into the nominal state (and reset it to zero)."""
    quat_step(x, X_Q, dx[0], dx[1], dx[2])
    for i in range(3):
        x[X_B + i] += dx[3 + i]
        if n >= 9:
            x[X_V + i] += dx[6 + i]
        if n >= 12:
            x[X_BA + i] += dx[9 + i]


@njit
def _gravity_h(x, g, h):
    """``h = A(q_hat) [0, 0, g]``, the predicted gravity in body axes (no Jacobian)."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    h[0] = g * 2.0 * (qx * qz - qy * w)
    h[1] = g * 2.0 * (qy * qz + qx * w)
    h[2] = g * (w * w - qx * qx - qy * qy + qz * qz)


@njit
def _skew_H(H, n, h):
    """``H = [[h x], 0]`` (3, n): the attitude Jacobian of a body vector ``h = A(q) r``."""
    for i in range(3):
        for j in range(n):
            H[i, j] = 0.0
    H[0, 1], H[0, 2] = -h[2], h[1]
    H[1, 0], H[1, 2] = h[2], -h[0]
    H[2, 0], H[2, 1] = -h[1], h[0]


@njit
def _gravity_H(x, n, g, H, h):
    """``h = A(q_hat) [0, 0, g]`` and ``H = [[h x], 0]`` for a gravity-vector observation."""
    _gravity_h(x, g, h)
    _skew_H(H, n, h)


@njit
def _lowpass(x, cfg, a, state, out):
    """Second-order low-pass (transposed direct form II) of the vector ``a`` (3,) in the
    quasi-inertial frame, filter state at ``x[state:state+6]``, output to ``x[out:out+3]``;
    initialised at the steady state of the first sample."""
    b0, b1, b2 = cfg[C_LP_B0], cfg[C_LP_B1], cfg[C_LP_B2]
    a1, a2 = cfg[C_LP_A1], cfg[C_LP_A2]
    for i in range(3):
        s1 = state + 2 * i
        s2 = s1 + 1
        if not math.isfinite(x[s1]):
            # steady state for a constant input a[i]
            x[s1] = a[i] * (1.0 - b0)
            x[s2] = a[i] * (b2 - a2)
        y = b0 * a[i] + x[s1]
        x[s1] = b1 * a[i] - a1 * y + x[s2]
        x[s2] = b2 * a[i] - a2 * y
        x[out + i] = y


@njit
def _lag_step(x, cfg, RI, dt_k):
    """Advance ``N = C - LP[C]`` with ``C`` the running integral of ``R(q_I)`` (the
    quasi-inertial frame's attitude) and LP the gravity low-pass: a constant gyro-bias error
    ``dbeta`` turns that frame by ``R(q_I) dbeta`` per second, and the low-passed gravity then
    lags the current one by ``N dbeta`` (rad, in that frame), which :func:`_gravity_lag_H`
    puts into the observation's Jacobian.  The states are taken relative to ``C``'s steady
    state, so only the increments ``R(q_I) dt`` enter (no growing sum); they start at zero (no
    lag before the first sample)."""
    if not (dt_k > 0.0):
        return
    b0, b2, a1, a2 = cfg[C_LP_B0], cfg[C_LP_B2], cfg[C_LP_A1], cfg[C_LP_A2]
    for i in range(3):
        for j in range(3):
            e = 3 * i + j
            dc = RI[i, j] * dt_k
            nv = (1.0 - b0) * dc - x[X_NLS + 2 * e]
            x[X_NLS + 2 * e] = a1 * nv + x[X_NLS + 2 * e + 1] - (b2 - a2) * dc
            x[X_NLS + 2 * e + 1] = a2 * nv
            x[X_NLAG + e] = nv


@njit
def _lag_matrix(x, RI, M):
    """``M = R(q_I)^T N`` (s): in body axes, the lag of the low-passed gravity per unit bias
    error (``T_g I``, the low-pass's group delay, while the sensor turns slowly)."""
    for i in range(3):
        for j in range(3):
            M[i, j] = (RI[0, i] * x[X_NLAG + j] + RI[1, i] * x[X_NLAG + 3 + j]
                       + RI[2, i] * x[X_NLAG + 6 + j])


@njit
def _direction_only(nu, h, g):
    """Remove the innovation component along ``h`` (|h| = g): a direction observation says
    nothing about it (its size is ``g (1 - cos e)`` for an error ``e``: second order, but far
    larger than the noise of a tight observation when ``e`` is large)."""
    c = (nu[0] * h[0] + nu[1] * h[1] + nu[2] * h[2]) / (g * g)
    for i in range(3):
        nu[i] -= c * h[i]


@njit
def _relevel(x, h, nu, g):
    """Turn the attitude estimate about the body axis ``h x y`` so that the predicted gravity
    ``h`` points along the observed ``y = h + nu`` (shortest arc; heading kept as far as the
    tilt allows).  Antipodal vectors turn about body x."""
    y0, y1, y2 = h[0] + nu[0], h[1] + nu[1], h[2] + nu[2]
    ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    if not (ny > 0.0):
        return
    y0, y1, y2 = y0 / ny, y1 / ny, y2 / ny
    h0, h1, h2 = h[0] / g, h[1] / g, h[2] / g
    # the correction dq (body frame, q <- q (x) dq) must map the new body gravity direction:
    # A(q dq) g_n = dq^-1 h, so dq rotates y onto h
    ax = y1 * h2 - y2 * h1
    ay = y2 * h0 - y0 * h2
    az = y0 * h1 - y1 * h0
    sn = math.sqrt(ax * ax + ay * ay + az * az)
    cs = y0 * h0 + y1 * h1 + y2 * h2
    ang = math.atan2(sn, cs)
    if sn < 1e-12:
        if cs > 0.0:
            return
        ax, ay, az, sn = 1.0, 0.0, 0.0, 1.0
    k = ang / sn
    quat_step(x, X_Q, ax * k, ay * k, az * k)


@njit
def _realign(x, P, n, cfg, which):
    """After ``cfg[C_MAX_REJ]`` consecutive rejections: inflate the attitude (and velocity)
    covariance to its initial value, decorrelated, so that the next observation is taken."""
    for i in range(n):
        for j in range(3):
            P[i, j] = 0.0
            P[j, i] = 0.0
    for i in range(3):
        P[i, i] = cfg[C_P0_ATT]
    if n >= 9 and which == 2:
        for i in range(n):
            for j in range(6, 9):
                P[i, j] = 0.0
                P[j, i] = 0.0
        for i in range(6, 9):
            P[i, i] = cfg[C_P0_VEL]
    x[X_REJ + which] = 0.0
    x[X_NREAL] += 1.0


@njit
def update_sample(x, P, n, cfg, gyro, f_meas, dt_k, air_v, use_grav, rest, turn,
                  y_vec, r_vec, ref_vec, y_vel, r_vel, y_bias, r_bias, y_mag, ws, innov, nis,
                  due, dt_upd):
    """All measurement updates of one sample, in order: zero rate (rest), low-passed gravity,
    turn pseudo-measurement, direct vector observation, GNSS velocity.  The low-passes run at
    every sample; the dense observations (zero rate, gravity, turn) update only when ``due``
    (a covariance step over ``dt_upd`` s just happened), their per-sample variances scaled by
    ``dt / dt_upd`` (the same information per second), the zero rate on the mean gyro since
    the last update.

    * ``air_v`` (3,): body air-relative velocity (used when ``cfg[C_AIR] = 1``): the
      acceleration subtracted from the low-passed specific force is the derivative of the
      low-passed ``R(q_I) V_b`` (``dt_k`` is this sample's interval).
    * ``use_grav``: weight of the gravity observation (0 skips it, 1 nominal; its variance is
      divided by the weight).
    * ``rest``: 1 at rest (zero-rate update ``w_meas = beta``).
    * ``turn``: > 0 in a steady coordinated turn: the bias-corrected rate vector is vertical,
      the gravity direction is ``s (w_meas - beta_hat) / |w|``; the value scales its variance.
    * ``y_vec`` (3,) body, ``r_vec`` variance (isotropic), ``ref_vec`` (3,) NED: a direct vector
      observation ``y = A(q) ref + noise`` (NaN: none).
    * ``y_vel`` (3,) NED velocity (NaN: none), ``r_vel`` (3, 3).
    * ``y_bias`` (3,) an observation of the gyro bias, ``r_bias`` (3,) its variances (NaN:
      none): the gyro minus a rate measured independently (the accelerometer array's).
    * ``y_mag`` (3,) the magnetometer, body axes, any unit (NaN: none): heading only
      (:func:`_update_heading`), after the gravity and turn updates.
    """
    flags = 0
    for i in range(N_INNOV):
        innov[i] = math.nan
    for i in range(N_NIS):
        nis[i] = math.nan
    gate = cfg[C_GATE]
    g = cfg[C_G]
    b_before = ws[12, 9, 0:3]
    for i in range(3):
        b_before[i] = x[X_B + i]
    H = ws[11, 0:3, :n]
    h = ws[12, 0, 0:3]
    nu = ws[12, 1, 0:3]
    Rm = ws[12, 2:5, 0:3]
    scale = cfg[C_DT] / dt_upd if dt_upd > 0.0 and cfg[C_DT] > 0.0 else 1.0
    M = ws[15, 1:4, 0:3]  # the gravity low-pass's lag matrix, once computed this sample
    have_m = False
    # ---- zero-rate update at rest (mean gyro since the last update) ----
    if due and rest > 0.5 and x[X_AN] > 0.5:
        cnt = x[X_AN]
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
            H[i, 3 + i] = 1.0
            nu[i] = x[X_AG + i] / cnt - x[X_B + i]
            for j in range(3):
                Rm[i, j] = cfg[C_REST_R] / cnt if i == j else 0.0
        update3(x, P, n, H, nu, Rm, 0.0, ws, innov, nis, I_REST, 3, True, 3, 6,
                cfg[C_TILT_ONLY] > 0.5)
        flags |= F_REST
    if due:
        for i in range(3):
            x[X_AG + i] = 0.0
        x[X_AN] = 0.0
    # ---- gravity from the accelerometer, low-passed in the quasi-inertial frame ----
    f_ok = math.isfinite(f_meas[0]) and math.isfinite(f_meas[1]) and math.isfinite(f_meas[2])
    if not f_ok:
        flags |= F_ACC_MISSING
    else:
        a = ws[12, 5, 0:3]
        for i in range(3):
            a[i] = f_meas[i] - (0.0 if cfg[C_WIND] > 0.5 else x[X_BA + i])
        RI = ws[1, 6:9, 0:3]
        dcm(x[X_QI : X_QI + 4], RI)
        ai = ws[12, 6, 0:3]
        for i in range(3):
            ai[i] = RI[i, 0] * a[0] + RI[i, 1] * a[1] + RI[i, 2] * a[2]
        _lowpass(x, cfg, ai, X_LP, X_LPY)
        _lag_step(x, cfg, RI, dt_k)
        air = cfg[C_AIR] > 0.5 and math.isfinite(air_v[0]) and math.isfinite(air_v[1]) \
            and math.isfinite(air_v[2])
        if air:
            # air-data acceleration in the quasi-inertial frame: R (dV_b/dt + w x V_b) is the
            # derivative of V_I = R(q_I) V_b, so the low-passed acceleration is the derivative
            # of the low-passed V_I (no differentiated air-data noise, no w x V with raw rates)
            vi = ws[12, 7, 0:3]
            for i in range(3):
                vi[i] = RI[i, 0] * air_v[0] + RI[i, 1] * air_v[1] + RI[i, 2] * air_v[2]
            first = not math.isfinite(x[X_VLP])
            for i in range(3):
                x[X_VLPP + i] = x[X_VLPY + i]
            _lowpass(x, cfg, vi, X_VLP, X_VLPY)
            # the low-pass's step response since the air data started: the share of a
            # constant bias error's d_beta x V that the low-passed derivative holds by now
            b0, b1, b2 = cfg[C_LP_B0], cfg[C_LP_B1], cfg[C_LP_B2]
            a1, a2 = cfg[C_LP_A1], cfg[C_LP_A2]
            if first:
                x[X_SR] = 0.0
                x[X_SR + 1] = 0.0
            ysr = b0 + x[X_SR]
            x[X_SR] = b1 - a1 * ysr + x[X_SR + 1]
            x[X_SR + 1] = b2 - a2 * ysr
            x[X_SRY] = ysr if not first else 0.0
            if first or not (dt_k > 0.0):
                for i in range(3):
                    x[X_VLPP + i] = x[X_VLPY + i]
                    x[X_CLP + 2 * i] = 0.0
                    x[X_CLP + 2 * i + 1] = 0.0
                    x[X_CLPY + i] = 0.0
            else:
                # the correction for bias changes decays as the low-pass forgets the samples
                # that were compensated with the old bias (input 0 from now on)
                zero = ws[12, 10, 0:3]
                zero[0], zero[1], zero[2] = 0.0, 0.0, 0.0
                _lowpass(x, cfg, zero, X_CLP, X_CLPY)
        if due and use_grav > 0.0:
            s = ws[12, 8, 0:3]
            for i in range(3):
                s[i] = x[X_LPY + i]
                if air and dt_k > 0.0:
                    s[i] -= (x[X_VLPY + i] - x[X_VLPP + i]) / dt_k
                    s[i] += x[X_CLPY + i]
            sn = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
            if sn > 0.1 * g:
                _gravity_H(x, n, g, H, h)
                if air:
                    # the compensation used beta_hat in (w - beta_hat) x V: a bias error
                    # dbeta leaves dbeta x V in the observation, y = g_b - [V x] dbeta
                    rho = x[X_SRY]
                    vx, vy, vz = rho * air_v[0], rho * air_v[1], rho * air_v[2]
                    H[0, 3], H[0, 4], H[0, 5] = 0.0, vz, -vy
                    H[1, 3], H[1, 4], H[1, 5] = -vz, 0.0, vx
                    H[2, 3], H[2, 4], H[2, 5] = vy, -vx, 0.0
                if cfg[C_GRAV_LAG] > 0.5:
                    # the low-pass lags by M dbeta: y = g_b + [h x] (dalpha + M dbeta)
                    _lag_matrix(x, RI, M)
                    have_m = True
                    for i in range(3):
                        for j in range(3):
                            H[i, 3 + j] += (H[i, 0] * M[0, j] + H[i, 1] * M[1, j]
                                            + H[i, 2] * M[2, j])
                # gravity in body axes: -R(q_I)^T s, scaled to |g|
                for i in range(3):
                    yb = -(RI[0, i] * s[0] + RI[1, i] * s[1] + RI[2, i] * s[2]) * g / sn
                    nu[i] = yb - h[i]
                # a gross attitude error (more than 60 deg between the observed and the
                # predicted gravity, e.g. a start upside down) is beyond the linearisation:
                # re-level at once (turn the estimate onto the observed gravity)
                c = 1.0 + (nu[0] * h[0] + nu[1] * h[1] + nu[2] * h[2]) / (g * g)
                gross = c < 0.5
                dev = abs(sn - g) - cfg[C_GRAV_TOL]
                if dev < 0.0:
                    dev = 0.0
                r = (cfg[C_GRAV_R] + cfg[C_GRAV_ADAPT] * dev * dev) * scale / use_grav
                for i in range(3):
                    for j in range(3):
                        Rm[i, j] = r if i == j else 0.0
                if gross:
                    _relevel(x, h, nu, g)
                    _realign(x, P, n, cfg, 0)
                    flags |= F_REALIGN | F_GRAV_GATED
                else:
                    _direction_only(nu, h, g)
                    if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_GRAV, 0, True, 0,
                               6 if (air or cfg[C_GRAV_LAG] > 0.5) else 3,
                               cfg[C_TILT_ONLY] > 0.5):
                        flags |= F_GRAV_USED
                        x[X_REJ] = 0.0
                    else:
                        flags |= F_GRAV_GATED
                        x[X_REJ] += 1.0
                        if cfg[C_MAX_REJ] > 0.0 and x[X_REJ] >= cfg[C_MAX_REJ]:
                            _relevel(x, h, nu, g)
                            _realign(x, P, n, cfg, 0)
                            flags |= F_REALIGN
    # ---- steady coordinated turn: the rate vector is vertical ----
    if due and turn > 0.0:
        wx = gyro[0] - x[X_B + 0]
        wy = gyro[1] - x[X_B + 1]
        wz = gyro[2] - x[X_B + 2]
        wn = math.sqrt(wx * wx + wy * wy + wz * wz)
        if math.isfinite(wn) and wn > 0.0:
            _gravity_H(x, n, g, H, h)
            sgn = 1.0 if (wx * h[0] + wy * h[1] + wz * h[2]) >= 0.0 else -1.0
            u = ws[12, 7, 0:3]
            u[0], u[1], u[2] = wx / wn, wy / wn, wz / wn
            for i in range(3):
                nu[i] = sgn * g * u[i] - h[i]
            _direction_only(nu, h, g)
            for i in range(3):
                # d(y)/d(dbeta) = g s (I - u u^T) / |w|  (y = g s (w_meas - beta)/|w|)
                for j in range(3):
                    H[i, 3 + j] = sgn * g * ((1.0 if i == j else 0.0) - u[i] * u[j]) / wn
                    Rm[i, j] = cfg[C_TURN_R] * turn * scale if i == j else 0.0
            if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_TURN, 4, True, 0, 6,
                       cfg[C_TILT_ONLY] > 0.5):
                flags |= F_TURN
    # ---- magnetometer: heading only ----
    if math.isfinite(y_mag[0]) and math.isfinite(y_mag[1]) and math.isfinite(y_mag[2]):
        flags |= _update_heading(x, P, n, cfg, gyro, y_mag, dt_k, due, scale, ws, innov, nis)
    # ---- gyro-bias observation: the gyro minus an independent rate (e.g. the array's) ----
    if math.isfinite(y_bias[0]) and math.isfinite(y_bias[1]) and math.isfinite(y_bias[2]):
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
            H[i, 3 + i] = 1.0
            nu[i] = y_bias[i] - x[X_B + i]
            for j in range(3):
                Rm[i, j] = r_bias[i] if i == j else 0.0
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_BIAS, 5, True, 3, 6):
            flags |= F_BIASOBS_USED
        else:
            flags |= F_BIASOBS_GATED
    # ---- direct vector observation y = A(q) ref ----
    if math.isfinite(y_vec[0]) and math.isfinite(y_vec[1]) and math.isfinite(y_vec[2]):
        used = _update_direct(x, P, n, cfg, y_vec, r_vec, ref_vec, ws, innov, nis)
        if used:
            flags |= F_VEC_USED
            x[X_REJ + 1] = 0.0
        else:
            flags |= F_VEC_GATED
            x[X_REJ + 1] += 1.0
            if cfg[C_MAX_REJ] > 0.0 and x[X_REJ + 1] >= cfg[C_MAX_REJ]:
                _realign(x, P, n, cfg, 1)
                flags |= F_REALIGN
    # ---- air-relative velocity (INS with wind states) ----
    if (n >= 12 and cfg[C_WIND] > 0.5 and math.isfinite(air_v[0]) and math.isfinite(air_v[1])
            and math.isfinite(air_v[2])):
        Rq = ws[1, 9:12, 0:3]
        dcm(x[X_Q : X_Q + 4], Rq)
        u = ws[12, 7, 0:3]
        for i in range(3):
            u[i] = x[X_V + i] - x[X_BA + i]
        for i in range(3):
            h[i] = Rq[0, i] * u[0] + Rq[1, i] * u[1] + Rq[2, i] * u[2]
        _skew_H(H, n, h)
        for i in range(3):
            for j in range(3):
                H[i, 6 + j] = Rq[j, i]
                H[i, 9 + j] = -Rq[j, i]
                Rm[i, j] = cfg[C_AIRV_R] if i == j else 0.0
            nu[i] = air_v[i] - h[i]
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_VEC, 1, True):
            flags |= F_VEC_USED
        else:
            flags |= F_VEC_GATED
    # ---- GNSS velocity ----
    if n >= 9 and math.isfinite(y_vel[0]) and math.isfinite(y_vel[1]) and math.isfinite(y_vel[2]):
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
            H[i, 6 + i] = 1.0
            nu[i] = y_vel[i] - x[X_V + i]
            for j in range(3):
                Rm[i, j] = r_vel[i, j]
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_VEL, 2, True, 6, 9):
            flags |= F_VEL_USED
            x[X_REJ + 2] = 0.0
        else:
            flags |= F_VEL_GATED
            x[X_REJ + 2] += 1.0
            if cfg[C_MAX_REJ] > 0.0 and x[X_REJ + 2] >= cfg[C_MAX_REJ]:
                _realign(x, P, n, cfg, 2)
                flags |= F_REALIGN
    # ---- bias clip ----
    clip = cfg[C_BIAS_CLIP]
    if clip > 0.0:
        for i in range(3):
            if x[X_B + i] > clip:
                x[X_B + i] = clip
                flags |= F_BIAS_CLIPPED
            elif x[X_B + i] < -clip:
                x[X_B + i] = -clip
                flags |= F_BIAS_CLIPPED
    # ---- gravity: the low-passed specific force was rotated with the old bias ----
    if f_ok and cfg[C_GRAV_LAG] > 0.5 and math.isfinite(x[X_LPY]):
        db0 = x[X_B] - b_before[0]
        db1 = x[X_B + 1] - b_before[1]
        db2 = x[X_B + 2] - b_before[2]
        if db0 != 0.0 or db1 != 0.0 or db2 != 0.0:
            # had the new bias been used, the observation would hold M dbeta less: shift the
            # low-pass as by a constant input (it decays as the low-pass forgets)
            RI = ws[1, 6:9, 0:3]
            if not have_m:
                _lag_matrix(x, RI, M)
            u = ws[15, 4, 0:3]
            for i in range(3):
                u[i] = M[i, 0] * db0 + M[i, 1] * db1 + M[i, 2] * db2
            # body-frame change of the observed gravity: -[h x] u with h = A(q) g, i.e.
            # y_b = -R_I^T s changes by -(h x u), so s changes by R_I (h x u)
            _gravity_h(x, cfg[C_G], h)
            c0 = h[1] * u[2] - h[2] * u[1]
            c1 = h[2] * u[0] - h[0] * u[2]
            c2 = h[0] * u[1] - h[1] * u[0]
            b0, b2, a2 = cfg[C_LP_B0], cfg[C_LP_B2], cfg[C_LP_A2]
            for i in range(3):
                c = RI[i, 0] * c0 + RI[i, 1] * c1 + RI[i, 2] * c2
                x[X_LP + 2 * i] += c * (1.0 - b0)
                x[X_LP + 2 * i + 1] += c * (b2 - a2)
                x[X_LPY + i] += c
    # ---- air data: the low-passed acceleration holds samples compensated with the old bias ----
    if f_ok and cfg[C_AIR] > 0.5 and math.isfinite(air_v[0]) and math.isfinite(x[X_CLPY]):
        # had the new bias been used, each past derivative of V_I would differ by
        # R_I (d_beta x V_b): add that to the correction low-pass as a constant it has been
        # fed so far (its steady state), to decay as the filter forgets those samples
        db0 = x[X_B] - b_before[0]
        db1 = x[X_B + 1] - b_before[1]
        db2 = x[X_B + 2] - b_before[2]
        if db0 != 0.0 or db1 != 0.0 or db2 != 0.0:
            RI = ws[1, 6:9, 0:3]
            c = ws[12, 10, 0:3]
            cb0 = db1 * air_v[2] - db2 * air_v[1]
            cb1 = db2 * air_v[0] - db0 * air_v[2]
            cb2 = db0 * air_v[1] - db1 * air_v[0]
            b0, b2, a2 = cfg[C_LP_B0], cfg[C_LP_B2], cfg[C_LP_A2]
            for i in range(3):
                c[i] = RI[i, 0] * cb0 + RI[i, 1] * cb1 + RI[i, 2] * cb2
                x[X_CLP + 2 * i] += c[i] * (1.0 - b0)
                x[X_CLP + 2 * i + 1] += c[i] * (b2 - a2)
                x[X_CLPY + i] += c[i]
    return flags


@njit
def _update_direct(x, P, n, cfg, y, r, ref, ws, innov, nis):
    """Iterated EKF update (thesis Eqs 2.66-2.68, Gauss-Newton on the manifold) for
    ``y = A(q) ref``; ``cfg[C_ITER]`` iterations (1: plain EKF).  Gate on the final NIS."""
    H = ws[11, 0:3, :n]
    nu = ws[12, 1, 0:3]
    Rm = ws[12, 2:5, 0:3]
    h = ws[12, 0, 0:3]
    prior = ws[13, 0, :]  # the update changes only q, beta, v, ba (x[0:13])
    for i in range(X_QI):
        prior[i] = x[i]
    for i in range(3):
        for j in range(3):
            Rm[i, j] = r if i == j else 0.0
    iters = max(1, int(cfg[C_ITER]))
    R = ws[1, 9:12, 0:3]
    d = ws[10, 1, :n]
    P0 = ws[14, :n, :n]
    for i in range(n):
        for j in range(n):
            P0[i, j] = P[i, j]
    ok = False
    for it in range(iters):
        dcm(x[X_Q : X_Q + 4], R)
        for i in range(3):
            h[i] = R[0, i] * ref[0] + R[1, i] * ref[1] + R[2, i] * ref[2]
        _skew_H(H, n, h)
        for i in range(3):
            nu[i] = y[i] - h[i]
        if it > 0:
            _rotvec_between(prior, x, d)
            for i in range(3):
                d[3 + i] = x[X_B + i] - prior[X_B + i]
            for i in range(6, n):
                d[i] = 0.0
            for i in range(3):
                for j in range(n):
                    nu[i] += H[i, j] * d[j]
            for i in range(n):
                for j in range(n):
                    P[i, j] = P0[i, j]
        for i in range(X_QI):
            x[i] = prior[i]
        ok = update3(x, P, n, H, nu, Rm, 0.0, ws, innov, nis, I_VEC, 1, True, 0, 6)
        if not ok:
            break
    gate = cfg[C_GATE]
    if not ok or (gate > 0.0 and not (nis[1] <= gate)):
        for i in range(X_QI):
            x[i] = prior[i]
        for i in range(n):
            for j in range(n):
                P[i, j] = P0[i, j]
        return False
    return True


@njit
def _mag_disturbance(x, cfg, nrm, dip, rate, dt_k):
    """VQF's magnetic disturbance detector (Laidig & Seel 2023, Sec. 2.4): the field's norm and
    dip angle, low-passed, against a reference that follows them while undisturbed; a new,
    stable field becomes the reference after ``C_MAG_NEW_TIME`` s of rotation (the first one
    after ``C_MAG_NEW_FIRST``).  Updates the detector state at ``x[X_MAG:]``; returns True
    while disturbed."""
    m = X_MAG
    if not math.isfinite(x[m]):
        x[m], x[m + 1] = nrm, dip
    else:
        tau = cfg[C_MAG_CUR_TAU]
        c = 1.0 - math.exp(-dt_k / tau) if tau > 0.0 else 1.0
        x[m] += c * (nrm - x[m])
        x[m + 1] += c * (dip - x[m + 1])
    cn, cd = x[m], x[m + 1]
    tau_ref = cfg[C_MAG_REF_TAU]
    kref = 1.0 - math.exp(-dt_k / tau_ref) if tau_ref > 0.0 else 1.0
    th, dip_th = cfg[C_MAG_NORM_TH], cfg[C_MAG_DIP_TH]
    if abs(cn - x[m + 2]) < th * x[m + 2] and abs(cd - x[m + 3]) < dip_th:
        x[m + 7] += dt_k
        if x[m + 7] >= cfg[C_MAG_MIN_UNDIST]:
            x[m + 9] = 0.0
            x[m + 2] += kref * (cn - x[m + 2])
            x[m + 3] += kref * (cd - x[m + 3])
    else:
        x[m + 7] = 0.0
        x[m + 9] = 1.0
    if abs(cn - x[m + 4]) < th * x[m + 4] and abs(cd - x[m + 5]) < dip_th:
        if rate >= cfg[C_MAG_NEW_MIN_GYR]:
            x[m + 6] += dt_k
        x[m + 4] += kref * (cn - x[m + 4])
        x[m + 5] += kref * (cd - x[m + 5])
        if x[m + 9] > 0.5 and (x[m + 6] >= cfg[C_MAG_NEW_TIME] or (
                x[m + 2] == 0.0 and x[m + 6] >= cfg[C_MAG_NEW_FIRST])):
            x[m + 2], x[m + 3] = x[m + 4], x[m + 5]
            x[m + 9] = 0.0
            x[m + 7] = cfg[C_MAG_MIN_UNDIST]
    else:
        x[m + 6] = 0.0
        x[m + 4], x[m + 5] = cn, cd
    return x[m + 9] > 0.5


@njit
def _update_heading(x, P, n, cfg, gyro, mag, dt_k, due, scale, ws, innov, nis):
    """Heading from the magnetometer, VQF-style: the field is brought into the navigation frame
    with the current attitude and only its horizontal direction is used, so that a magnetic
    disturbance can turn the heading but never tilt the estimate.  The observation is the
    heading error ``e3^T R(q) dalpha`` (a rotation about the navigation vertical; its
    correlation with the gyro bias makes the body-z bias observable).  Returns flag bits."""
    R = ws[1, 9:12, 0:3]
    dcm(x[X_Q : X_Q + 4], R)
    me0 = R[0, 0] * mag[0] + R[0, 1] * mag[1] + R[0, 2] * mag[2]
    me1 = R[1, 0] * mag[0] + R[1, 1] * mag[1] + R[1, 2] * mag[2]
    me2 = R[2, 0] * mag[0] + R[2, 1] * mag[1] + R[2, 2] * mag[2]
    nrm = math.sqrt(me0 * me0 + me1 * me1 + me2 * me2)
    if not (nrm > 0.0) or not math.isfinite(nrm):
        return 0
    flags = 0
    disturbed = False
    dtp = dt_k if dt_k > 0.0 else 0.0
    if cfg[C_MAG_REJECT] > 0.5:
        wx = gyro[0] - x[X_B]
        wy = gyro[1] - x[X_B + 1]
        wz = gyro[2] - x[X_B + 2]
        rate = math.sqrt(wx * wx + wy * wy + wz * wz)
        s = me2 / nrm
        s = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
        disturbed = _mag_disturbance(x, cfg, nrm, math.asin(s), rate, dtp)
    r = cfg[C_MAG_R] * scale
    if disturbed:
        flags |= F_MAG_DISTURBED
        if x[X_MAG + 8] <= cfg[C_MAG_MAX_REJ_T]:
            x[X_MAG + 8] += dtp
            return flags
        r *= cfg[C_MAG_REJ_FACTOR] * cfg[C_MAG_REJ_FACTOR]
    else:
        x[X_MAG + 8] = max(x[X_MAG + 8] - cfg[C_MAG_REJ_FACTOR] * dtp, 0.0)
    if not due:
        return flags
    hz = math.hypot(me0, me1)
    if not (hz > 0.05 * nrm):
        return flags  # the field is nearly vertical: no heading in it
    nu = cfg[C_MAG_DECL] - math.atan2(me1, me0)
    nu = math.atan2(math.sin(nu), math.cos(nu))
    # H = e3^T R (the body components of the navigation vertical), on the attitude columns
    H = ws[12, 11, 0:3]
    for i in range(3):
        H[i] = R[2, i]
    U = ws[5, 3, :n]
    for j in range(n):
        U[j] = H[0] * P[0, j] + H[1] * P[1, j] + H[2] * P[2, j]
    S = U[0] * H[0] + U[1] * H[1] + U[2] * H[2] + r
    innov[I_MAG] = nu
    if not (S > 0.0):
        nis[6] = math.nan
        return flags
    v = nu * nu / S
    nis[6] = v
    gate = cfg[C_MAG_GATE]
    if gate > 0.0 and not (v <= gate):
        flags |= F_MAG_GATED
        x[X_MREJ] += 1.0
        if cfg[C_MAX_REJ] > 0.0 and x[X_MREJ] >= cfg[C_MAX_REJ]:
            # re-align the heading on the magnetometer (a turn about the vertical)
            quat_step(x, X_Q, nu * H[0], nu * H[1], nu * H[2])
            x[X_MREJ] = 0.0
            x[X_NREAL] += 1.0
            flags |= F_REALIGN
        return flags
    x[X_MREJ] = 0.0
    # gain K = U / S, its attitude and bias rows kept along the vertical only (the heading
    # never tilts the estimate, nor corrects the bias it cannot see); Joseph form for that
    # gain: P - K U^T - U K^T + K S K^T
    Kg = ws[10, 2, :n]
    for i in range(n):
        Kg[i] = U[i] / S
    for blk in range(2):
        d = H[0] * Kg[3 * blk] + H[1] * Kg[3 * blk + 1] + H[2] * Kg[3 * blk + 2]
        for i in range(3):
            Kg[3 * blk + i] = d * H[i]
    for i in range(n):
        for j in range(i, n):
            w = P[i, j] - Kg[i] * U[j] - U[i] * Kg[j] + Kg[i] * S * Kg[j]
            P[i, j] = w
            P[j, i] = w
    dx = ws[10, 0, :n]
    for i in range(n):
        dx[i] = Kg[i] * nu
    apply_dx(x, dx, n)
    return flags | F_MAG_USED


@njit
def _rotvec_between(xa, xb, out):
    """Rotation vector of ``qa^-1 (x) qb`` (body frame of ``qa``), quaternions at ``X_Q``."""
    a0, a1, a2, a3 = xa[X_Q], xa[X_Q + 1], xa[X_Q + 2], xa[X_Q + 3]
    b0, b1, b2, b3 = xb[X_Q], xb[X_Q + 1], xb[X_Q + 2], xb[X_Q + 3]
    w = a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3
    vx = a0 * b1 - a1 * b0 - a2 * b3 + a3 * b2
    vy = a0 * b2 + a1 * b3 - a2 * b0 - a3 * b1
    vz = a0 * b3 - a1 * b2 + a2 * b1 - a3 * b0
    if w < 0.0:
        w, vx, vy, vz = -w, -vx, -vy, -vz
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    k = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, w) / s
    out[0] = k * vx
    out[1] = k * vy
    out[2] = k * vz


@njit
def healthy(x, P, n):
    """True while the nominal state is finite and the covariance diagonal positive."""
    for i in range(X_NSEEN):
        if i >= X_LP and i < X_LPY:
            continue  # the low-pass state starts as NaN (uninitialised)
        if not math.isfinite(x[i]):
            return False
    for i in range(n):
        if not (P[i, i] > 0.0) or not math.isfinite(P[i, i]):
            return False
    return True


@njit
def step(x, P, n, cfg, gyro, f_meas, dt, air_v, use_grav, rest, turn, y_vec, r_vec,
         ref_vec, y_vel, r_vel, y_bias, r_bias, y_mag, wind_s2, ws, innov, nis):
    """One sample: :func:`propagate` then :func:`update_sample`.  Returns the flag bits."""
    # a covariance step (and the dense updates) when the update interval has elapsed, or at
    # once for an event observation (a GNSS fix, a direct vector, the air-data INS)
    event = (math.isfinite(y_vec[0]) or math.isfinite(y_vel[0]) or math.isfinite(y_bias[0])
             or (cfg[C_WIND] > 0.5 and math.isfinite(air_v[0])))
    dt_upd = x[X_ADT] + (dt if dt > 0.0 else 0.0)
    due = event or dt_upd >= cfg[C_UPD_DT] * (1.0 - 1e-9) or x[X_NSEEN] < 0.5
    fl = propagate(x, P, n, cfg, gyro, f_meas, dt, wind_s2, ws, due)
    fl |= update_sample(x, P, n, cfg, gyro, f_meas, dt, air_v, use_grav, rest, turn,
                        y_vec, r_vec, ref_vec, y_vel, r_vel, y_bias, r_bias, y_mag, ws, innov,
                        nis, due, dt_upd)
    x[X_NSEEN] += 1.0
    if due:
        if not healthy(x, P, n):
            fl |= F_FAILED
    elif not (math.isfinite(x[X_Q]) and math.isfinite(x[X_Q + 1]) and math.isfinite(x[X_Q + 2])
              and math.isfinite(x[X_Q + 3])):
        fl |= F_FAILED
    return fl


def workspace() -> np.ndarray:
    """Scratch space of :func:`step` (allocated once per run or per streaming filter): 18 KB,
    small enough to stay in the L1 cache."""
    return np.zeros((16, 12, 12))


@njit_alloc
def run(x0, P0, n, cfg, time_dt, gyro, f_meas, air_v, use_grav, rest, turn,
        y_vec, r_vec, ref_vec, y_vel, r_vel, y_bias, r_bias, y_mag, wind_s2, diag_only, q_out,
        b_out,
        v_out, ba_out, P_out, innov_out, nis_out, flags_out, ws):
    """Run every batch member over every sample.

    Shapes: ``x0`` (B, NX), ``P0`` (B, n, n), ``time_dt`` (N,) with ``dt[0] = 0``, ``gyro``,
    ``f_meas``, ``air_v``, ``y_vec``, ``y_vel`` (B, N, 3), ``use_grav``, ``rest``,
    ``turn``, ``r_vec``, ``wind_s2`` (B, N), ``ref_vec`` (3,), ``r_vel`` (B, 3, 3),
    ``y_bias``, ``r_bias``, ``y_mag`` (B, N, 3); any per-sample input may have one sample
    (B, 1, ...)
    instead, which then holds for every sample (how an absent source is passed).
    Outputs are filled in place (``innov_out``, ``v_out`` and ``ba_out`` only when they have N
    samples: pass (B, 0, ...) to skip them); a run that fails has NaN outputs from the failing
    sample on.  The final state and covariance are written back into ``x0`` and ``P0`` (NaN
    for a failed run), so that a long log can run chunk by chunk.  Returns ``status`` (B,):
    -1 healthy, else the first failing sample.
    """
    nb, ns = gyro.shape[0], gyro.shape[1]
    keep_innov = innov_out.shape[1] == ns
    keep_v = v_out.shape[1] == ns
    # an input with one sample (N = 1) holds for every sample (an absent source: NaN)
    k_air = 1 if air_v.shape[1] == ns else 0
    k_vec = 1 if y_vec.shape[1] == ns else 0
    k_vel = 1 if y_vel.shape[1] == ns else 0
    k_bias = 1 if y_bias.shape[1] == ns else 0
    k_mag = 1 if y_mag.shape[1] == ns else 0
    k_grav = 1 if use_grav.shape[1] == ns else 0
    k_rest = 1 if rest.shape[1] == ns else 0
    k_turn = 1 if turn.shape[1] == ns else 0
    k_wind = 1 if wind_s2.shape[1] == ns else 0
    status = np.full(nb, -1, dtype=np.int64)
    x = np.empty(NX)
    P = np.empty((n, n))
    innov = np.empty(N_INNOV)
    nis = np.empty(N_NIS)
    g_k = np.empty(3)
    f_k = np.empty(3)
    a_k = np.empty(3)
    yv_k = np.empty(3)
    yl_k = np.empty(3)
    rv_k = np.empty((3, 3))
    yb_k = np.empty(3)
    rb_k = np.empty(3)
    ym_k = np.empty(3)
    p_rows = P_out.shape[2]
    p_cols = P_out.shape[3]
    for b in range(nb):
        for i in range(NX):
            x[i] = x0[b, i]
        for i in range(n):
            for j in range(n):
                P[i, j] = P0[b, i, j]
        failed = False
        for k in range(ns):
            if failed:
                fl = F_FAILED
            else:
                # copy this sample's inputs into scratch vectors (no per-sample array views)
                for i in range(3):
                    g_k[i] = gyro[b, k, i]
                    f_k[i] = f_meas[b, k, i]
                    a_k[i] = air_v[b, k * k_air, i]
                    yv_k[i] = y_vec[b, k * k_vec, i]
                    yl_k[i] = y_vel[b, k * k_vel, i]
                    yb_k[i] = y_bias[b, k * k_bias, i]
                    rb_k[i] = r_bias[b, k * k_bias, i]
                    ym_k[i] = y_mag[b, k * k_mag, i]
                    for j in range(3):
                        rv_k[i, j] = r_vel[b, i, j]
                fl = step(x, P, n, cfg, g_k, f_k, time_dt[k], a_k, use_grav[b, k * k_grav],
                          rest[b, k * k_rest], turn[b, k * k_turn], yv_k, r_vec[b, k * k_vec],
                          ref_vec, yl_k, rv_k, yb_k, rb_k, ym_k, wind_s2[b, k * k_wind], ws, innov,
                          nis)
                if fl & F_FAILED:
                    failed = True
                    status[b] = k
            flags_out[b, k] = fl
            if failed:
                # a failed run reports NaN from its failure on, never a stale state
                for i in range(4):
                    q_out[b, k, i] = math.nan
                for i in range(3):
                    b_out[b, k, i] = math.nan
                    if keep_v:
                        v_out[b, k, i] = math.nan
                        ba_out[b, k, i] = math.nan
                for i in range(p_rows):
                    for j in range(p_cols):
                        P_out[b, k, i, j] = math.nan
                if keep_innov:
                    for i in range(N_INNOV):
                        innov_out[b, k, i] = math.nan
                for i in range(N_NIS):
                    nis_out[b, k, i] = math.nan
                continue
            for i in range(4):
                q_out[b, k, i] = x[X_Q + i]
            for i in range(3):
                b_out[b, k, i] = x[X_B + i]
                if keep_v:
                    v_out[b, k, i] = x[X_V + i]
                    ba_out[b, k, i] = x[X_BA + i]
            if diag_only:
                for i in range(n):
                    P_out[b, k, i, 0] = P[i, i]
            else:
                for i in range(n):
                    for j in range(n):
                        P_out[b, k, i, j] = P[i, j]
            if keep_innov:
                for i in range(N_INNOV):
                    innov_out[b, k, i] = innov[i]
            for i in range(N_NIS):
                nis_out[b, k, i] = nis[i]
        # the final state goes back into x0 / P0: a long log runs chunk by chunk
        for i in range(NX):
            x0[b, i] = math.nan if failed else x[i]
        for i in range(n):
            for j in range(n):
                P0[b, i, j] = math.nan if failed else P[i, j]
    return status
