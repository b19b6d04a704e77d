"""The compiled loop of :mod:`dualarc.estimators.filter`: one error-state Kalman filter, many
measurement models, no allocation per sample.

The layouts (packed state, configuration vector, flags, innovation slots) and the generic
gated Joseph update live in :mod:`.filter_core`; each measurement model's compiled observation
(its ``h(x)``, Jacobian, noise and gate handed to :func:`~.filter_core.update3`) lives in the
model's own module under :mod:`.models`.  This module propagates (closed-form ``Phi`` and
``Q_k``; the gyro sample convention ``cfg[C_GYRO_MEAN]``: 0 = instantaneous samples,
trapezoidal mean over each step; 1 = interval means), runs the registered models' updates in
their order between the core's steps before and after them (:data:`update_sample`, composed
from :data:`.models.UPDATES`), and loops over samples and runs (:func:`run`); the streaming
filter calls :func:`step`, the same code, so batch and streaming agree to the last bit.

The packed nominal state also carries what the measurement models need between samples: the
gyro-integrated quaternion ``q_I`` and the second-order low-pass state of the accelerometer in
that quasi-inertial frame (VQF's idea, Laidig & Seel 2023: in a frame that only the gyro
rotates, back-and-forth motion averages out while gravity stays put), the previous gyro and
specific-force samples, and the counters of the recovery logic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel_input
from .filter_core import (
    C_BIAS_CLIP,
    C_DT,
    C_G,
    C_GYRO_MEAN,
    C_HOLD_A,
    C_P0_BA,
    C_P0_BIAS,
    C_RESET,
    C_REST_R,
    C_SA2,
    C_SBA2,
    C_SF2,
    C_SF_T,
    C_SU2,
    C_SV2,
    C_UPD_DT,
    C_WIND,
    C_WIND_TAU,
    COL_GYRO_SAT,
    COLUMNS,
    CONFIG,
    CONTEXT,
    CTX_DT,
    CTX_DT_UPD,
    CTX_DUE,
    CTX_F_OK,
    CTX_SCALE,
    F_ACC_MISSING,
    F_BIAS_CLIPPED,
    F_FAILED,
    F_GYRO_HELD,
    F_REALIGN,
    SCRATCH,
    SLOTS,
    STATE,
    WS_CTX,
    WS_WIDTH,
    X_ADT,
    X_AF,
    X_AG,
    X_AN,
    X_AW,
    X_B,
    X_BA,
    X_FP,
    X_GP,
    X_HOLD,
    X_HOLDQ,
    X_LP,
    X_LPY,
    X_NSEEN,
    X_Q,
    X_QI,
    X_V,
    X_WM,
    X_WV,
    compose_sample,
    dcm,
    njit,
    njit_alloc,
    njit_inline,
    quat_mul_inc,
    reset_covariance,
)
from .models import UPDATES
from .models.air_velocity import COL_WIND_S2
from .models.gravity import (
    shift_air_lowpass_for_bias_change,
    shift_lowpass_for_bias_change,
)

# ---- the workspace of the propagation and of the core's steps around the updates ----
(WS_PHI,  # the transition Phi (n, n)
 WS_TRANS,  # transition's scratch (6, 3)
 WS_PT,  # Phi P (n, n)
 ) = SCRATCH.block("propagation", "Phi transition T")
(WS_W,  # the mean bias-corrected rate of the step (3,)
 WS_FB,  # and specific force (3,)
 WS_R0,  # body -> NED at the step's start (3, 3)
 WS_R1,  # and at its end (3, 3)
 WS_M1,  # the 6-state product's F A + G B^T (3, 3)
 WS_M2,  # and F B + G C (3, 3)
 ) = SCRATCH.rows("propagation", "w fb R0:3 R1:3 M1:3 M2:3")
(WS_B_BEFORE,  # the gyro bias before the updates (3,)
 WS_Q_BEFORE,  # the attitude before the updates (4,)
 WS_ROT,  # the rotation the updates turned the attitude by (3,)
 ) = SCRATCH.rows("sample", "b_before q_before rotation")

#: The layouts are complete once every model module has declared its blocks (the imports
#: above) and the core its scratch: freeze them, so that a block declared later fails loudly.
NX = STATE.freeze()
N_CFG = CONFIG.freeze()
N_COLUMNS = COLUMNS.freeze()
N_INNOV, N_NIS = SLOTS.freeze()
N_CTX = CONTEXT.freeze()
N_WS = SCRATCH.freeze()
if N_CTX > WS_WIDTH:
    raise RuntimeError(f"the sample context has {N_CTX} slots; its workspace row "
                       f"(filter_core.WS_CTX) holds {WS_WIDTH}")
#: The columns whose finite value is an event observation (a covariance step at once).
EVENT_COLUMNS = np.array(COLUMNS.events, dtype=np.int64)


@njit
def add_process_noise(P, n, cfg, w, dt, wind_s2, ew):
    """``P <- P + Q_k``, the discrete process noise over ``dt`` (exact for ``w = 0``): gyro
    angle random walk ``cfg[C_SV2]`` and bias random walk ``cfg[C_SU2]`` (with their
    attitude-bias cross term), the gyro scale-factor noise at the rate ``w``, the velocity
    random walk ``cfg[C_SA2]`` (n >= 9) and the accelerometer-bias walk, or the wind's
    Gauss-Markov noise (``wind_s2``, ``ew`` its decay over ``dt``; n = 12).  A bias variance
    at or above its turn-on value (``cfg[C_P0_BIAS]``, ``cfg[C_P0_BA]``) does not grow.  The
    filter's covariance step (:func:`propagate_cov`) and the design tools' posterior bound
    (:mod:`dualarc.design.pcrb`) add it."""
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
    M1 = ws[WS_M1][:, 0:3]
    M2 = ws[WS_M2][:, 0:3]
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


@njit
def propagate(x, P, n, cfg, gyro, f_meas, dt, wind_s2, ws, due, saturated=False):
    """Propagate the nominal state from the previous sample to this one, and, when ``due``,
    the covariance over the time since its last step (the mean rate and specific force of
    that interval in the closed-form ``Phi``; with one sample per step this is exact as
    before).  The error state evolves slowly: at 100 Hz its linearisation is as good as at
    the sensor rate, and the nominal attitude is still integrated at every sample.

    ``gyro`` and ``f_meas`` are this sample's readings (NaN: held / skipped); ``wind_s2`` the
    wind variance ((m/s)^2, wind mode).  ``ws`` is the workspace (:func:`workspace`).
    ``saturated``: the gyro reads its full-scale plateau (the reading is used; its
    uncertainty is that of a held rate, :func:`hold_rate`).
    Returns flag bits (``F_GYRO_HELD``)."""
    flags = 0
    gyro_ok = math.isfinite(gyro[0]) and math.isfinite(gyro[1]) and math.isfinite(gyro[2])
    f_ok = math.isfinite(f_meas[0]) and math.isfinite(f_meas[1]) and math.isfinite(f_meas[2])
    if not gyro_ok:
        flags |= F_GYRO_HELD
    mean = cfg[C_GYRO_MEAN] > 0.5
    w = ws[WS_W][0:3]
    fb = ws[WS_FB][0:3]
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
    hold_rate(x, cfg, gyro, gyro_ok and not saturated, dt)
    if not (dt > 0.0):
        return flags
    wind = cfg[C_WIND] > 0.5
    for i in range(3):
        w[i] -= x[X_B + i]
        if not wind:
            fb[i] -= x[X_BA + i]
    R0 = ws[WS_R0][:, 0:3]
    if n >= 9:
        dcm(x[X_Q : X_Q + 4], R0)
    # one rotation increment for the estimate and the gyro-integrated frame; its half-angle
    # sine and cosine also give the closed-form Phi below
    wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    th = wn * dt
    sh = math.sin(0.5 * th)
    ch = math.cos(0.5 * th)
    k = 0.5 * dt - th * th * dt / 48.0 if th < 1e-4 else sh / wn
    quat_mul_inc(x, X_Q, ch, k * w[0], k * w[1], k * w[2])
    quat_mul_inc(x, X_QI, ch, k * w[0], k * w[1], k * w[2])
    if n >= 9:
        R1 = ws[WS_R1][:, 0:3]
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


@njit_inline
def transition(w, fb, R0, dt, n, cfg, Phi, S):
    """The error-state transition ``Phi`` (its n x n corner) over ``dt``, in closed form (a
    series for small ``|w| dt``), at the mean bias-corrected rate ``w`` (3,) and specific
    force ``fb`` (3, body axes) of the interval, ``R0`` (3, 3) body to NED at its start
    (n >= 9):

    * attitude: ``exp(-[w x] dt)`` and its integral against the bias error;
    * velocity (n >= 9): ``-R0 [fb x] dt`` on the attitude, ``R0 [fb x] dt^2 / 2`` on the
      bias, ``-R0 dt`` on the accelerometer bias (n = 12, ``cfg[C_WIND]`` = 0);
    * the wind (n = 12, ``cfg[C_WIND]`` = 1): first-order Gauss-Markov, correlation time
      ``cfg[C_WIND_TAU]``;
    * the rest the identity.

    For n = 6 the bias rows 3:6 (``[0, I]``) are not written (the 6-state covariance step
    never reads them, and it is the hot path): give ``Phi`` those rows already, e.g. start
    it at the identity.  ``S``: scratch, at least (6, 3).  Returns the wind's decay ``ew``
    over ``dt`` (1 without wind).  The filter's covariance step (:func:`propagate_cov`) and
    the design tools' posterior bound (:mod:`dualarc.design.pcrb`) both build ``Phi`` here
    (inlined into the loop at numba's IR level, as the measurement models' updates)."""
    wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    th = wn * dt
    sh = math.sin(0.5 * th)
    ch = math.cos(0.5 * th)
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
    W = S[0:3, 0:3]
    W[0, 0], W[0, 1], W[0, 2] = 0.0, -w[2], w[1]
    W[1, 0], W[1, 1], W[1, 2] = w[2], 0.0, -w[0]
    W[2, 0], W[2, 1], W[2, 2] = -w[1], w[0], 0.0
    for i in range(3):
        for j in range(3):
            w2 = W[i, 0] * W[0, j] + W[i, 1] * W[1, j] + W[i, 2] * W[2, j]
            eye = 1.0 if i == j else 0.0
            Phi[i, j] = eye - W[i, j] * c1 + w2 * c2
            Phi[i, 3 + j] = W[i, j] * c2 - eye * dt - w2 * c3
    if n == 6:
        return 1.0
    for i in range(3, n):
        for j in range(n):
            Phi[i, j] = 0.0
        Phi[i, i] = 1.0
    for i in range(3):
        for j in range(6, n):
            Phi[i, j] = 0.0
    wind = cfg[C_WIND] > 0.5
    if n >= 9:
        # dv_dot = -R [f x] dalpha - R dba ; Phi_vb from integrating -[w] ... (first order)
        F = S[3:6, 0:3]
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
    ew = 1.0
    if n >= 12 and wind:
        # wind: first-order Gauss-Markov, correlation time cfg[C_WIND_TAU]
        ew = math.exp(-dt / cfg[C_WIND_TAU])
        for i in range(3):
            Phi[9 + i, 9 + i] = ew
    return ew


@njit
def hold_rate(x, cfg, gyro, gyro_ok, dt):
    """The uncertainty of a held gyro rate.  While the gyro reads, its recent mean and
    variance per axis (exponential, weight ``cfg[C_HOLD_A]`` per sample: over the filter's
    ``held_rate_time``) follow it; while it is held (missing, frozen or a spike: the last
    good rate stands in), the true rate differs from the held one by about that spread, a
    constant error ``e`` over the hold whose attitude error ``e t`` has the variance
    ``var(w) t^2``: each held sample adds ``var(w) ((t + dt)^2 - t^2)`` to the attitude
    variance (accumulated in ``x[X_HOLDQ]`` for the next covariance step), ``t`` the time
    held so far.  A saturated reading (``gyro_ok`` False for a finite ``gyro``) counts as
    held: the true rate lies beyond the full scale by an unknown amount.  The angle random
    walk alone (``sigma_v^2 t``) would have the attitude as certain after a second without
    gyro as with it.  (The gravity model skips its observation while the gyro is held and
    starts its low-pass again after a long hold: ``models.gravity.hold_watch``.)"""
    ha = cfg[C_HOLD_A]
    if not (ha > 0.0):
        return
    if gyro_ok:
        x[X_HOLD] = 0.0
        if not (x[X_WV] > 0.0):
            # the first reading: the spread starts at the gyro's white noise
            for i in range(3):
                x[X_WM + i] = gyro[i]
                x[X_WV + i] = cfg[C_REST_R]
        else:
            for i in range(3):
                d = gyro[i] - x[X_WM + i]
                x[X_WM + i] += ha * d
                x[X_WV + i] = (1.0 - ha) * (x[X_WV + i] + ha * d * d)
    elif dt > 0.0:
        t0 = x[X_HOLD]
        t1 = t0 + dt
        for i in range(3):
            x[X_HOLDQ + i] += x[X_WV + i] * (t1 * t1 - t0 * t0)
        x[X_HOLD] = t1


@njit
def _add_hold(x, P):
    """Add the attitude variance of the held gyro rate (:func:`hold_rate`) since the last
    covariance step."""
    for i in range(3):
        P[i, i] += x[X_HOLDQ + i]
        x[X_HOLDQ + i] = 0.0


@njit
def propagate_cov(x, P, n, cfg, wind_s2, ws):
    """``P <- Phi P Phi^T + Q`` over the interval accumulated since the last call (mean
    bias-corrected rate and specific force), then reset the accumulators.  ``Phi`` is
    :func:`transition`'s, ``Q`` :func:`add_process_noise`'s; the product uses the structure
    of ``Phi``."""
    dt = x[X_ADT]
    if not (dt > 0.0):
        return
    wind = cfg[C_WIND] > 0.5
    w = ws[WS_W][0:3]
    fb = ws[WS_FB][0:3]
    for i in range(3):
        w[i] = x[X_AW + i] / dt
        fb[i] = x[X_AF + i] / dt
        x[X_AW + i] = 0.0
        x[X_AF + i] = 0.0
    x[X_ADT] = 0.0
    R0 = ws[WS_R0][:, 0:3]
    if n >= 9:
        dcm(x[X_Q : X_Q + 4], R0)
    Phi = ws[WS_PHI]  # its n x n corner (a whole block: C-contiguous, as update3's scratch)
    ew = transition(w, fb, R0, dt, n, cfg, Phi, ws[WS_TRANS])
    if n == 6:
        _propagate6(P, Phi, ws)
        add_process_noise(P, n, cfg, w, dt, wind_s2, ew)
        _add_hold(x, P)
        return
    if n >= 12 and wind:
        for i in range(3):
            x[X_BA + i] *= ew  # the nominal wind decays with the covariance step
    # ---- P <- Phi P Phi^T + Q, with the structure of Phi: rows 0:3 touch columns 0:6, rows
    # 3:6 are the identity, rows 6:9 touch 0:6, themselves and 9:12, rows 9:12 are diagonal
    T = ws[WS_PT]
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
    add_process_noise(P, n, cfg, w, dt, wind_s2, ew)
    _add_hold(x, P)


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
def step(x, P, n, cfg, gyro, f_meas, dt, o, ws, innov, nis):
    """One sample: :func:`propagate` then :data:`update_sample`; ``o`` is the sample's row of
    input columns (:data:`~.filter_core.COLUMNS`).  Returns the flag bits."""
    # a covariance step (and the dense updates) when the update interval has elapsed, or at
    # once for an event observation (a GNSS fix, a direct vector, the air-data INS)
    event = False
    for c in EVENT_COLUMNS:
        if math.isfinite(o[c]):
            event = True
    dt_upd = x[X_ADT] + (dt if dt > 0.0 else 0.0)
    due = event or dt_upd >= cfg[C_UPD_DT] * (1.0 - 1e-9) or x[X_NSEEN] < 0.5
    fl = propagate(x, P, n, cfg, gyro, f_meas, dt, o[COL_WIND_S2], ws, due,
                   o[COL_GYRO_SAT] > 0.5)
    fl |= update_sample(x, P, n, cfg, gyro, f_meas, dt, o, ws, innov, nis, due, dt_upd)
    x[X_NSEEN] += 1.0
    if due:
        if not healthy(x, P, n):
            fl |= F_FAILED
    elif not (math.isfinite(x[X_Q]) and math.isfinite(x[X_Q + 1]) and math.isfinite(x[X_Q + 2])
              and math.isfinite(x[X_Q + 3])):
        fl |= F_FAILED
    return fl


def workspace() -> np.ndarray:
    """Scratch space of :func:`step` (allocated once per run or per streaming filter): the
    spans every part of the kernel declared (:data:`~.filter_core.SCRATCH`, ``N_WS`` blocks of
    ``WS_WIDTH x WS_WIDTH``), small enough to stay in the L1 cache."""
    return SCRATCH.workspace()


def run_batch(x0, P0, n, cfg, time_dt, gyro, f_meas, dense, dense_at, held, *rest):
    """:func:`run` with its read-only inputs (``time_dt``, ``gyro``, ``f_meas``, ``dense``,
    ``dense_at``, ``held``) passed as :func:`~dualarc._jit.kernel_input`: one compiled
    specialisation whatever the caller holds (the study's read-only logs, one run's slice, a
    copy).  Every caller of the loop goes through here."""
    return run(x0, P0, n, cfg, kernel_input(time_dt), kernel_input(gyro), kernel_input(f_meas),
               kernel_input(dense), kernel_input(dense_at, np.int64), kernel_input(held),
               *rest)


@njit_alloc
def run(x0, P0, n, cfg, time_dt, gyro, f_meas, dense, dense_at, held, diag_only, q_out, b_out,
        v_out, ba_out, P_out, innov_out, nis_out, flags_out, ws):
    """Run every batch member over every sample.

    Shapes: ``x0`` (B, NX), ``P0`` (B, n, n), ``time_dt`` (N,) with ``dt[0] = 0``, ``gyro``,
    ``f_meas`` (B, N, 3); the models' input columns (:data:`~.filter_core.COLUMNS`) as
    ``held`` (B, C): every column's value for the whole run (its fill where no model gave
    it), and ``dense`` (B, N, k): the columns given per sample, at the row offsets
    ``dense_at`` (k,).
    Outputs are filled in place (``innov_out``, ``v_out`` and ``ba_out`` only when they have N
    samples: pass (B, 0, ...) to skip them); a run that fails has NaN outputs from the failing
    sample on.  The final state and covariance are written back into ``x0`` and ``P0`` (NaN
    for a failed run), so that a long log can run chunk by chunk.  Returns ``status`` (B,):
    -1 healthy, else the first failing sample.
    """
    nb, ns = gyro.shape[0], gyro.shape[1]
    keep_innov = innov_out.shape[1] == ns
    keep_v = v_out.shape[1] == ns
    n_dense = dense_at.shape[0]
    status = np.full(nb, -1, dtype=np.int64)
    x = np.empty(NX)
    P = np.empty((n, n))
    innov = np.empty(N_INNOV)
    nis = np.empty(N_NIS)
    g_k = np.empty(3)
    f_k = np.empty(3)
    o = np.empty(held.shape[1])
    p_rows = P_out.shape[2]
    p_cols = P_out.shape[3]
    for b in range(nb):
        for i in range(held.shape[1]):
            o[i] = held[b, i]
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
                for j in range(n_dense):
                    o[dense_at[j]] = dense[b, k, j]
                fl = step(x, P, n, cfg, g_k, f_k, time_dt[k], o, ws, innov, nis)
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


@njit
def reset_for_rotation(x, P, n, q_before, a):
    """:func:`~.filter_core.reset_covariance` for the rotation ``a`` (3, scratch) that this
    sample's corrections turned the nominal attitude by, from ``q_before`` to ``x[X_Q]``
    (``a = 2 vec(q_before^-1 (x) q)``, first order: the corrections are small)."""
    w0, x0, y0, z0 = q_before[0], q_before[1], q_before[2], q_before[3]
    w1, x1, y1, z1 = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    s = 2.0 if w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1 >= 0.0 else -2.0
    a[0] = s * (w0 * x1 - x0 * w1 - y0 * z1 + z0 * y1)
    a[1] = s * (w0 * y1 + x0 * z1 - y0 * w1 - z0 * x1)
    a[2] = s * (w0 * z1 - x0 * y1 + y0 * x1 - z0 * w1)
    if a[0] != 0.0 or a[1] != 0.0 or a[2] != 0.0:
        reset_covariance(P, n, a)


@njit_inline
def sample_context(ws):
    """The sample's context row ``ctx`` (:data:`~.filter_core.CONTEXT`), ``ws[WS_CTX]``."""
    return ws[WS_CTX]


@njit_inline
def begin_sample(x, P, n, cfg, gyro, f_meas, dt_k, o, ws, innov, nis, due, dt_upd, ctx):
    """Before the models' updates (:data:`update_sample`): the innovations and NIS to NaN, the
    bias and attitude kept for the steps after the updates, the context filled (every slot 0,
    then the core's).  Returns flag bits (``F_ACC_MISSING``)."""
    flags = 0
    for i in range(N_INNOV):
        innov[i] = math.nan
    for i in range(N_NIS):
        nis[i] = math.nan
    b_before = ws[WS_B_BEFORE][0:3]
    q_before = ws[WS_Q_BEFORE][0:4]
    for i in range(3):
        b_before[i] = x[X_B + i]
    for i in range(4):
        q_before[i] = x[X_Q + i]
    for i in range(N_CTX):
        ctx[i] = 0.0
    ctx[CTX_DUE] = 1.0 if due else 0.0
    ctx[CTX_DT] = dt_k
    ctx[CTX_DT_UPD] = dt_upd
    # the dense observations' variance scale, read only where they update (due): no division
    # on the other samples
    ctx[CTX_SCALE] = cfg[C_DT] / dt_upd if due and dt_upd > 0.0 and cfg[C_DT] > 0.0 else 1.0
    if math.isfinite(f_meas[0]) and math.isfinite(f_meas[1]) and math.isfinite(f_meas[2]):
        ctx[CTX_F_OK] = 1.0
    else:
        flags |= F_ACC_MISSING
    return flags


@njit_inline
def end_sample(x, P, n, cfg, gyro, f_meas, dt_k, o, ws, innov, nis, due, dt_upd, ctx, flags):
    """After the models' updates (:data:`update_sample`), the core's steps: the zero-rate
    update's gyro sums start again, the bias clip, the error-state reset, the low-passes'
    shift for the bias change.  Returns the sample's flag bits (``flags``, the updates', and
    the core's)."""
    b_before = ws[WS_B_BEFORE][0:3]
    q_before = ws[WS_Q_BEFORE][0:4]
    # ---- the zero-rate update's gyro sums start again at each update (it alone reads them) ----
    if due:
        for i in range(3):
            x[X_AG + i] = 0.0
        x[X_AN] = 0.0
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
    # ---- the error-state reset: the covariance follows the corrections' rotation ----
    # (not after a re-alignment: a jump, not a small correction of the error state)
    if cfg[C_RESET] > 0.5 and not (flags & F_REALIGN):
        reset_for_rotation(x, P, n, q_before, ws[WS_ROT][0:3])
    # ---- the low-passes hold samples rotated or compensated with the old bias ----
    shift_lowpass_for_bias_change(x, cfg, b_before, ws, ctx)
    shift_air_lowpass_for_bias_change(x, cfg, o, b_before, ctx)
    return flags


#: All measurement updates of one sample, ``update_sample(x, P, n, cfg, gyro, f_meas, dt_k, o,
#: ws, innov, nis, due, dt_upd)``: :func:`begin_sample`, every registered model's compiled
#: update in the registry's order (:data:`.models.UPDATES`: zero rate, low-passed gravity, turn
#: pseudo-measurement, magnetometer heading, gyro-bias observation, direct vector, air-data
#: velocity, GNSS velocity, GNSS heading), then :func:`end_sample` (composed by
#: :func:`~.filter_core.compose_sample`).  ``o`` is the sample's row of input columns, each
#: model's at the offsets it declares; the sample's shared values go to the updates in the
#: context row ``ctx``.  The low-passes run at every sample; the dense observations (zero rate,
#: gravity, turn) update only when ``due`` (a covariance step over ``dt_upd`` s just
#: happened), their per-sample variances scaled by ``dt / dt_upd`` (the same information per
#: second), the zero rate on the mean gyro since the last update.  Returns flag bits.
update_sample = compose_sample("update_sample", sample_context, begin_sample, UPDATES,
                               end_sample)
