"""The shared core of the compiled filter (:mod:`.filter_kernel`) and of its measurement models
(:mod:`.models`): the packed state, configuration, flag and innovation layouts, the small
allocation-free helpers (rotation matrix, quaternion increments, 3x3 inverse), and the one
generic gated Joseph-form update :func:`update3` that every model hands its observation
(innovation ``nu``, Jacobian ``H``, noise ``Rm``, gate) to.

Error state (body-frame attitude error, right-multiplicative)::

    dx = [dalpha (3, rad, body), dbeta (3, rad/s, gyro bias), dv (3, m/s, NED), dba (3, m/s^2,
          accelerometer bias, body)]

``n`` = 6 (attitude + gyro bias), 9 (+ velocity) or 12 (+ accelerometer bias, or wind).  True
attitude ``q = q_hat (x) [1, dalpha/2]``, ``beta = beta_hat + dbeta``, ``v = v_hat + dv``,
``ba = ba_hat + dba``; true rate ``w = w_meas - beta``, true specific force ``f = f_meas - ba``.
"""

from __future__ import annotations

import math
from pathlib import Path

from .._jit import drop_stale_caches
from .._jit import njit as _njit

_HERE = Path(__file__).resolve().parent
#: The compiled family whose functions call one another across modules: their numba caches
#: are kept or dropped together (:func:`dualarc._jit.drop_stale_caches`).
KERNEL_SOURCES = [_HERE / "filter_core.py", _HERE / "filter_kernel.py",
                  _HERE / "mekf_kernel.py", *sorted((_HERE / "models").glob("*.py"))]
drop_stale_caches("filter-kernels", KERNEL_SOURCES)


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
#: major), and its filter states (18): :func:`lag_step`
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
    quat_mul_inc(x, i0, pw, k * ax, k * ay, k * az)


@njit
def quat_mul_inc(x, i0, pw, px, py, pz):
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
def inv3(S, Si):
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
    if not inv3(S, Si):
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
        remove_heading_gain(K, x)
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
def remove_heading_gain(K, x):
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
def gravity_h(x, g, h):
    """``h = A(q_hat) [0, 0, g]``, the predicted gravity in body axes (no Jacobian)."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    h[0] = g * 2.0 * (qx * qz - qy * w)
    h[1] = g * 2.0 * (qy * qz + qx * w)
    h[2] = g * (w * w - qx * qx - qy * qy + qz * qz)


@njit
def skew_H(H, n, h):
    """``H = [[h x], 0]`` (3, n): the attitude Jacobian of a body vector ``h = A(q) r``."""
    for i in range(3):
        for j in range(n):
            H[i, j] = 0.0
    H[0, 1], H[0, 2] = -h[2], h[1]
    H[1, 0], H[1, 2] = h[2], -h[0]
    H[2, 0], H[2, 1] = -h[1], h[0]


@njit
def gravity_H(x, n, g, H, h):
    """``h = A(q_hat) [0, 0, g]`` and ``H = [[h x], 0]`` for a gravity-vector observation."""
    gravity_h(x, g, h)
    skew_H(H, n, h)


@njit
def lowpass3(x, cfg, a, state, out):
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
def direction_only(nu, h, g):
    """Remove the innovation component along ``h`` (|h| = g): a direction observation says
    nothing about it (its size is ``g (1 - cos e)`` for an error ``e``: second order, but far
    larger than the noise of a tight observation when ``e`` is large)."""
    c = (nu[0] * h[0] + nu[1] * h[1] + nu[2] * h[2]) / (g * g)
    for i in range(3):
        nu[i] -= c * h[i]


@njit
def relevel(x, h, nu, g):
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
def realign(x, P, n, cfg, which):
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
def rotvec_between(xa, xb, out):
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
