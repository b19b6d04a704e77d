"""Compiled core of the 6-DOF plant: equations of motion, control law and RK4 loop.

Plain scalar code that :func:`dualarc._jit.njit` compiles with numba when available.  The public
interface is :mod:`dualarc.plant.simulate`; this module is the engine room.

State vector ``x`` (13): NED position (m), body velocity ``u, v, w`` (m/s, inertial velocity in
body axes), quaternion ``q0, qx, qy, qz`` (body to NED), body rates ``p, q, r`` (rad/s).

Control vector ``c`` (5): elevator, aileron, rudder, flap (rad) and thrust (N).

Gust vector ``g`` (6): body-axis gust velocity ``u_g, v_g, w_g`` (m/s) and gust rates
``p_g, q_g, r_g`` (rad/s).  Air-relative velocity is ``V - V_g`` and aerodynamic rates are
``omega - omega_g``.

Equations (thesis Eqs 2.7-2.10 in vector form, E.1-E.3, E.15-E.22):

* ``pos_dot = R(q) V_b``
* ``V_b_dot = (F_aero + F_thrust) / m + A(q) [0, 0, g] - omega x V_b``
* ``q_dot = 1/2 q (x) [0, omega]`` (Eq 2.50-2.51)
* ``omega_dot = I^-1 (M - omega x I omega)`` with the full inertia tensor of Eq 2.3.

Aerodynamic forces: lift ``q S C_L`` along ``(sin a, 0, -cos a)``, drag ``q S C_D`` opposite the
air-relative velocity, side force ``q S C_Y`` along body y.  Eq E.15 prints the coefficient
vector ``{C_L, C_D, C_Y}`` as if it were already in body axes; the rotation from wind to body
axes used here is the consistent form (thesis-deviations.md).

The alpha-dot terms (``C_L_alphadot``, ``C_m_alphadot``): the force is affine in ``alpha_dot``
and ``alpha_dot = (u_a w_a_dot - w_a u_a_dot) / (u_a^2 + w_a^2)`` is affine in the force, so
the implicit equation is solved exactly in closed form at every evaluation (no algebraic loop,
no iteration, no lag): with ``V_dot = V_dot0 + k alpha_dot``, ::

    alpha_dot = (u_a (w_dot0 - w_g_dot) - w_a (u_dot0 - u_g_dot))
                / (u_a^2 + w_a^2 - (u_a k_z - w_a k_x))
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

# indices of the aerodynamic vector (field order of AerodynamicCoefficients)
(
    CL0, CLA, CLAD, CLQ, CLDE, CLDF,
    CD0, CDA, CDAD, CDQ, CDDE, CDDF,
    CY0, CYB, CYP, CYR, CYDA, CYDR,
    CLL0, CLLB, CLLP, CLLR, CLLDA, CLLDR,
    CM0, CMA, CMQ, CMAD, CMDE, CMDF,
    CN0, CNB, CNP, CNR, CNDA, CNDR,
) = range(36)

# indices of the physical-parameter vector
P_MASS, P_S, P_B, P_C, P_G, P_RHO, P_DENSITY_ISA, P_AERO_ON = range(8)
N_PHYS = 8

# auxiliary outputs
(
    A_FX, A_FY, A_FZ,  # specific force at the CG, body axes, m/s^2
    A_PD, A_QD, A_RD,  # body angular acceleration, rad/s^2
    A_ALPHA, A_BETA, A_VT, A_ALPHADOT, A_QBAR,
    A_AX, A_AY, A_AZ,  # inertial acceleration of the CG in body axes, m/s^2
) = range(14)
N_AUX = 14

# control-law gains
(
    K_Q_P, K_Q_I,  # pitch-rate loop on the elevator
    K_P_P, K_P_I,  # roll-rate loop on the aileron
    K_BETA, K_R,  # sideslip suppression and yaw damper on the rudder
    K_V_P, K_V_I,  # airspeed loop on thrust
    K_PHI,  # bank-angle feedback into the roll-rate command (rad/s per rad)
    K_H, K_HDOT,  # altitude and vertical-speed feedback into the pitch-rate command
) = range(11)
N_GAINS = 11

# command channels
C_Q, C_P, C_V, C_PHI = range(4)
N_CMD = 4
# which loops are active (flags packed in a float array).  The altitude loop needs the pitch
# loop and a gain vector of N_GAINS entries; older 9-gain vectors or 5-flag loop vectors leave
# it off, so their results are unchanged.
L_PITCH, L_ROLL, L_YAW, L_SPEED, L_BANK, L_ALT = range(6)
N_LOOPS = 6

_T0 = 288.15
_LAPSE = 0.0065
_RGAS = 287.05287
_RHO0 = 1.225


@njit
def isa_density(h, g):
    """ISA troposphere density (kg/m^3) at geopotential altitude ``h`` (m)."""
    if h > 11000.0:
        t11 = _T0 - _LAPSE * 11000.0
        rho11 = _RHO0 * (t11 / _T0) ** (g / (_LAPSE * _RGAS) - 1.0)
        return rho11 * math.exp(-g * (h - 11000.0) / (_RGAS * t11))
    t = _T0 - _LAPSE * h
    return _RHO0 * (t / _T0) ** (g / (_LAPSE * _RGAS) - 1.0)


@njit
def derivative(x, c, gust, gdot, phys, aero, inertia, inertia_inv, xdot, aux):
    """Write ``dx/dt`` into ``xdot`` and the auxiliary outputs into ``aux``."""
    u = x[3]
    v = x[4]
    w = x[5]
    q0 = x[6]
    qx = x[7]
    qy = x[8]
    qz = x[9]
    p = x[10]
    q = x[11]
    r = x[12]
    m = phys[P_MASS]
    grav = phys[P_G]

    # body -> NED rotation R(q)
    r00 = q0 * q0 + qx * qx - qy * qy - qz * qz
    r01 = 2.0 * (qx * qy - qz * q0)
    r02 = 2.0 * (qx * qz + qy * q0)
    r10 = 2.0 * (qx * qy + qz * q0)
    r11 = q0 * q0 - qx * qx + qy * qy - qz * qz
    r12 = 2.0 * (qy * qz - qx * q0)
    r20 = 2.0 * (qx * qz - qy * q0)
    r21 = 2.0 * (qy * qz + qx * q0)
    r22 = q0 * q0 - qx * qx - qy * qy + qz * qz
    xdot[0] = r00 * u + r01 * v + r02 * w
    xdot[1] = r10 * u + r11 * v + r12 * w
    xdot[2] = r20 * u + r21 * v + r22 * w

    # gravity in body axes: A(q) [0, 0, g] = g * third row of R^T... = g * (r20, r21, r22)
    gbx = grav * r20
    gby = grav * r21
    gbz = grav * r22

    # air-relative quantities
    ua = u - gust[0]
    va = v - gust[1]
    wa = w - gust[2]
    pa = p - gust[3]
    qa = q - gust[4]
    ra = r - gust[5]
    vt = math.sqrt(ua * ua + va * va + wa * wa)
    if vt > 1e-9:
        alpha = math.atan2(wa, ua)
        beta = math.asin(max(-1.0, min(1.0, va / vt)))
    else:
        alpha = 0.0
        beta = 0.0

    de = c[0]
    da = c[1]
    dr = c[2]
    df = c[3]
    thrust = c[4]

    fx = thrust
    fy = 0.0
    fz = 0.0
    kx = 0.0
    kz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    cm_ad = 0.0
    qbar = 0.0
    if phys[P_AERO_ON] > 0.5 and vt > 1e-9:
        if phys[P_DENSITY_ISA] > 0.5:
            rho = isa_density(-x[2], grav)
        else:
            rho = phys[P_RHO]
        qbar = 0.5 * rho * vt * vt
        s_ref = phys[P_S]
        b_ref = phys[P_B]
        c_ref = phys[P_C]
        lon = c_ref / (2.0 * vt)
        lat = b_ref / (2.0 * vt)
        cl = aero[CL0] + aero[CLA] * alpha + lon * aero[CLQ] * qa + aero[CLDE] * de
        cl += aero[CLDF] * df
        cd = aero[CD0] + aero[CDA] * alpha + lon * aero[CDQ] * qa + aero[CDDE] * de
        cd += aero[CDDF] * df
        cy = aero[CY0] + aero[CYB] * beta + lat * (aero[CYP] * pa + aero[CYR] * ra)
        cy += aero[CYDA] * da + aero[CYDR] * dr
        cll = aero[CLL0] + aero[CLLB] * beta + lat * (aero[CLLP] * pa + aero[CLLR] * ra)
        cll += aero[CLLDA] * da + aero[CLLDR] * dr
        cm = aero[CM0] + aero[CMA] * alpha + lon * aero[CMQ] * qa + aero[CMDE] * de
        cm += aero[CMDF] * df
        cn = aero[CN0] + aero[CNB] * beta + lat * (aero[CNP] * pa + aero[CNR] * ra)
        cn += aero[CNDA] * da + aero[CNDR] * dr
        sa = math.sin(alpha)
        ca = math.cos(alpha)
        qs = qbar * s_ref
        # unit vector of the air-relative velocity
        vx = ua / vt
        vy = va / vt
        vz = wa / vt
        fx += qs * (cl * sa - cd * vx)
        fy += qs * (cy - cd * vy)
        fz += qs * (-cl * ca - cd * vz)
        # sensitivity of the force to alpha_dot, divided by mass
        kad = qs * lon / m
        kx = kad * (aero[CLAD] * sa - aero[CDAD] * vx)
        kz = kad * (-aero[CLAD] * ca - aero[CDAD] * vz)
        mx = qs * b_ref * cll
        my = qs * c_ref * cm
        mz = qs * b_ref * cn
        cm_ad = qs * c_ref * lon * aero[CMAD]

    # translational acceleration without the alpha-dot terms
    ud0 = fx / m + gbx - (q * w - r * v)
    vd = fy / m + gby - (r * u - p * w)
    wd0 = fz / m + gbz - (p * v - q * u)
    den = ua * ua + wa * wa
    alpha_dot = 0.0
    if den > 1e-12:
        num = ua * (wd0 - gdot[2]) - wa * (ud0 - gdot[0])
        alpha_dot = num / (den - (ua * kz - wa * kx))
    ud = ud0 + kx * alpha_dot
    wd = wd0 + kz * alpha_dot
    my += cm_ad * alpha_dot
    xdot[3] = ud
    xdot[4] = vd
    xdot[5] = wd

    # quaternion kinematics, q_dot = 1/2 q (x) [0, omega]
    xdot[6] = 0.5 * (-qx * p - qy * q - qz * r)
    xdot[7] = 0.5 * (q0 * p + qy * r - qz * q)
    xdot[8] = 0.5 * (q0 * q - qx * r + qz * p)
    xdot[9] = 0.5 * (q0 * r + qx * q - qy * p)

    # rotational dynamics with the full inertia tensor
    hx = inertia[0, 0] * p + inertia[0, 1] * q + inertia[0, 2] * r
    hy = inertia[1, 0] * p + inertia[1, 1] * q + inertia[1, 2] * r
    hz = inertia[2, 0] * p + inertia[2, 1] * q + inertia[2, 2] * r
    tx = mx - (q * hz - r * hy)
    ty = my - (r * hx - p * hz)
    tz = mz - (p * hy - q * hx)
    pd = inertia_inv[0, 0] * tx + inertia_inv[0, 1] * ty + inertia_inv[0, 2] * tz
    qd = inertia_inv[1, 0] * tx + inertia_inv[1, 1] * ty + inertia_inv[1, 2] * tz
    rd = inertia_inv[2, 0] * tx + inertia_inv[2, 1] * ty + inertia_inv[2, 2] * tz
    xdot[10] = pd
    xdot[11] = qd
    xdot[12] = rd

    aux[A_FX] = fx / m + kx * alpha_dot
    aux[A_FY] = fy / m
    aux[A_FZ] = fz / m + kz * alpha_dot
    aux[A_PD] = pd
    aux[A_QD] = qd
    aux[A_RD] = rd
    aux[A_ALPHA] = alpha
    aux[A_BETA] = beta
    aux[A_VT] = vt
    aux[A_ALPHADOT] = alpha_dot
    aux[A_QBAR] = qbar
    aux[A_AX] = aux[A_FX] + gbx
    aux[A_AY] = aux[A_FY] + gby
    aux[A_AZ] = aux[A_FZ] + gbz


@njit
def _roll_rate_command(x, cmd, gains, loops):
    """Roll-rate command, with bank-angle feedback ``k_phi (phi_cmd - phi)`` when enabled."""
    p_cmd = cmd[C_P]
    if loops[L_BANK] > 0.5:
        q0 = x[6]
        qx = x[7]
        qy = x[8]
        qz = x[9]
        phi = math.atan2(2.0 * (q0 * qx + qy * qz), q0 * q0 - qx * qx - qy * qy + qz * qz)
        p_cmd += gains[K_PHI] * (cmd[C_PHI] - phi)
    return p_cmd


@njit
def _pitch_rate_command(x, cmd, gains, loops, h_ref):
    """Pitch-rate command, with altitude-hold terms ``k_h (h_ref - h) - k_hdot h_dot`` when the
    altitude loop is enabled (``h_ref``: the altitude at the start of the run, m)."""
    q_cmd = cmd[C_Q]
    if loops.shape[0] > L_ALT and gains.shape[0] > K_HDOT and loops[L_ALT] > 0.5:
        q0 = x[6]
        qx = x[7]
        qy = x[8]
        qz = x[9]
        # vertical speed (up) = -(R(q) V_b)_z
        h_dot = -(2.0 * (qx * qz - qy * q0) * x[3] + 2.0 * (qy * qz + qx * q0) * x[4]
                  + (q0 * q0 - qx * qx - qy * qy + qz * qz) * x[5])
        q_cmd += gains[K_H] * (h_ref + x[2]) - gains[K_HDOT] * h_dot
    return q_cmd


@njit
def control_law(x, aux, cmd, ff, gains, loops, integ, lo, hi, c, h_ref=0.0):
    """Inner loops on top of feed-forward surface positions; clipped to the position limits.

    ``cmd`` = [pitch-rate command, roll-rate command, airspeed command, bank command];
    ``integ`` = integrator states [pitch, roll, airspeed] (updated by the caller);
    ``h_ref`` = the altitude the altitude loop holds (m).
    """
    for j in range(5):
        c[j] = ff[j]
    if loops[L_PITCH] > 0.5:
        q_cmd = _pitch_rate_command(x, cmd, gains, loops, h_ref)
        c[0] += gains[K_Q_P] * (x[11] - q_cmd) + gains[K_Q_I] * integ[0]
    if loops[L_ROLL] > 0.5:
        p_cmd = _roll_rate_command(x, cmd, gains, loops)
        c[1] += gains[K_P_P] * (x[10] - p_cmd) + gains[K_P_I] * integ[1]
    if loops[L_YAW] > 0.5:
        c[2] += -gains[K_BETA] * aux[A_BETA] + gains[K_R] * x[12]
    if loops[L_SPEED] > 0.5:
        c[4] += -gains[K_V_P] * (aux[A_VT] - cmd[C_V]) - gains[K_V_I] * integ[2]
    for j in range(5):
        if c[j] < lo[j]:
            c[j] = lo[j]
        elif c[j] > hi[j]:
            c[j] = hi[j]


@njit
def _integrator_update(x, aux, cmd, gains, loops, integ, dt, h_ref):
    if loops[L_PITCH] > 0.5:
        integ[0] += (x[11] - _pitch_rate_command(x, cmd, gains, loops, h_ref)) * dt
    if loops[L_ROLL] > 0.5:
        integ[1] += (x[10] - _roll_rate_command(x, cmd, gains, loops)) * dt
    if loops[L_SPEED] > 0.5:
        integ[2] += (aux[A_VT] - cmd[C_V]) * dt


@njit
def simulate_batch(x0, n_steps, dt, gusts, cmds, ffs, gains, loops, phys, aero, inertia,
                   inertia_inv, lo, hi, states, controls, auxs):
    """Fixed-step RK4 over ``n_steps`` for every run of the batch.

    Shapes: ``x0`` (B, 13); ``gusts`` (B, N+1, 6) sampled on the time grid and linearly
    interpolated inside a step; ``cmds`` (B, N+1, 4); ``ffs`` (B, N+1, 5); ``gains`` (B, 11);
    ``loops`` (B, 6); the altitude loop holds the altitude of ``x0``.  Outputs are written into
    ``states`` (B, N+1, 13), ``controls`` (B, N+1, 5) and ``auxs`` (B, N+1, 14).  Controls
    are computed from the state at the start of each step and held over it (a digital
    flight-control computer at the step rate).
    Returns the number of the first non-finite step per run (or -1 if none).
    """
    nb = x0.shape[0]
    status = np.full(nb, -1, dtype=np.int64)
    x = np.empty(13)
    xs = np.empty(13)
    k1 = np.empty(13)
    k2 = np.empty(13)
    k3 = np.empty(13)
    k4 = np.empty(13)
    aux = np.empty(N_AUX)
    aux_s = np.empty(N_AUX)
    c = np.empty(5)
    g0 = np.empty(6)
    gm = np.empty(6)
    g1 = np.empty(6)
    gd = np.empty(3)
    integ = np.zeros(3)
    for b in range(nb):
        for i in range(13):
            x[i] = x0[b, i]
        integ[:] = 0.0
        h_ref = -x0[b, 2]
        for k in range(n_steps + 1):
            kk = k if k < n_steps else n_steps - 1
            for i in range(6):
                g0[i] = gusts[b, kk, i]
                g1[i] = gusts[b, kk + 1, i]
                gm[i] = 0.5 * (g0[i] + g1[i])
            for i in range(3):
                gd[i] = (g1[i] - g0[i]) / dt
            if k == n_steps:
                for i in range(6):
                    g0[i] = g1[i]
            # air data for the control law at the sample
            c[:] = 0.0
            for j in range(5):
                c[j] = ffs[b, k, j]
            derivative(x, c, g0, gd, phys, aero, inertia, inertia_inv, k1, aux)
            control_law(x, aux, cmds[b, k], ffs[b, k], gains[b], loops[b], integ, lo, hi, c,
                        h_ref)
            derivative(x, c, g0, gd, phys, aero, inertia, inertia_inv, k1, aux)
            for i in range(13):
                states[b, k, i] = x[i]
            for j in range(5):
                controls[b, k, j] = c[j]
            for i in range(N_AUX):
                auxs[b, k, i] = aux[i]
            finite = True
            for i in range(13):
                if not math.isfinite(x[i]):
                    finite = False
            if not finite:
                status[b] = k
                for kr in range(k, n_steps + 1):
                    for i in range(13):
                        states[b, kr, i] = math.nan
                    for i in range(N_AUX):
                        auxs[b, kr, i] = math.nan
                break
            if k == n_steps:
                break
            _integrator_update(x, aux, cmds[b, k], gains[b], loops[b], integ, dt, h_ref)
            h = 0.5 * dt
            for i in range(13):
                xs[i] = x[i] + h * k1[i]
            derivative(xs, c, gm, gd, phys, aero, inertia, inertia_inv, k2, aux_s)
            for i in range(13):
                xs[i] = x[i] + h * k2[i]
            derivative(xs, c, gm, gd, phys, aero, inertia, inertia_inv, k3, aux_s)
            for i in range(13):
                xs[i] = x[i] + dt * k3[i]
            derivative(xs, c, g1, gd, phys, aero, inertia, inertia_inv, k4, aux_s)
            for i in range(13):
                x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            nq = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
            for i in range(6, 10):
                x[i] = x[i] / nq
    return status
