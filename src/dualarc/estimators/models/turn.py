"""The steady coordinated turn: the bias-corrected rate vector is vertical."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._jit import kernel_input, njit
from ...units import DEG
from .. import filter_core as K
from ..filter_core import (
    C_G,
    C_GATE,
    C_TILT_ONLY,
    COLUMNS,
    CONFIG,
    CTX_DUE,
    CTX_SCALE,
    FLAGS,
    SCRATCH,
    SLOTS,
    X_B,
    direction_only,
    gravity_H,
    observation_scratch,
    update3,
)
from .base import KernelInputs, MeasurementModel
from .gravity import C_AIR, COL_WEIGHT
from .signals import (
    butterworth2,
    held_for,
    lowpass,
    lowpass_state,
    lp_load,
    lp_save,
    lp_start,
    norm3,
    running_mean,
    running_mean_state,
)

# ---- what the turn pseudo-measurement owns of the filter ----
(C_TURN_R,  # turn pseudo-measurement variance per sample (m^2/s^4)
 ) = CONFIG.block("turn", "r")
F_TURN = FLAGS.bit("turn", 128, "steady coordinated turn: rate-vector pseudo-measurement")
I_TURN, NIS_TURN = SLOTS.declare("turn", 12, 3, 4)
SLOTS.health_fraction("turn_fraction", F_TURN)
#: Input column: > 0 in a steady coordinated turn (the value scales the variance).
COL_TURN = COLUMNS.column("turn", "weight", 1, fill=0.0)
#: The workspace row of the update: the rate's direction (3,).
(WS_TURN_U,) = SCRATCH.rows("turn", "u")


@dataclass(frozen=True)
class CoordinatedTurn(MeasurementModel):
    """Flight-regime pseudo-measurement: in a steady, level, coordinated turn the body rate
    vector is vertical, so ``+-(w_meas - beta_hat) / |w|`` is the gravity direction (bank from
    the pitch-to-yaw-rate ratio, ``tan(phi) = q / r``, and pitch with it); the accelerometer,
    which reads "level" in such a turn (its specific force stays on body z), is not used
    there.

    Detected from the low-passed (``tau``) gyro ``w`` and specific force ``f``: ``|w| >
    min_rate``; the rate vector steady (changed by less than ``steadiness`` of its size over
    ``tau``); a sustained acceleration (``|f| > g (1 + min_load)``); and the physics of a level
    turn, whose acceleration is horizontal: the specific force along the rate axis is ``g``
    (``| |f . w/|w|| - g | < level_tolerance g``).  The variance per sample is
    ``(g direction_std)^2`` times the white-equivalent factor ``2 tau / dt``.
    """

    min_rate: float = 1.5 * DEG
    min_load: float = 0.02
    level_tolerance: float = 0.03
    steadiness: float = 0.1
    tau: float = 1.0
    direction_std: float = 0.02
    discount_manoeuvres: bool = False
    manoeuvre_tau: float = 3.0
    onset_tau: float = 0.3
    holdoff: float = 10.0
    max_disturbance: float = 0.05

    label = "steady coordinated turn (rate vector vertical)"
    claims = ("turn detection",)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        dt = inputs.dt
        g = inputs.gravity
        lag = max(1, round(self.tau / dt))
        c = inputs.carry
        if "turn" not in c:
            c["turn"] = np.full((inputs.b, TURN_STATE), np.nan)
            c["ring"] = np.zeros((inputs.b, lag, 3))
            for name, width in (("wm", 3), ("fm", 3), ("fd", 3)):
                c[name] = lowpass_state(inputs.b, width)
            c["dist"] = running_mean_state(inputs.b, 1)
            c["held"] = np.zeros(inputs.b, dtype=np.int64)
        turn = np.zeros(inputs.gyro.shape[:2])
        _turn_loop(kernel_input(inputs.gyro), kernel_input(inputs.f), *butterworth2(self.tau, dt),
                   lag, g, self.min_rate, self.min_load, self.level_tolerance,
                   self.steadiness, self.direction_std, turn, c["turn"], c["ring"])
        cond = turn > 0.0
        inputs.put(COL_TURN, turn)
        inputs.cfg[C_TURN_R] = (g * self.direction_std) ** 2 * 2.0 * self.tau / dt
        off = cond
        if self.discount_manoeuvres:
            # aircraft flight regimes: the accelerometer observes gravity only in straight,
            # unaccelerated, smooth flight; while manoeuvring (sustained rotation or load
            # factor off 1 g) or in turbulence, and for `holdoff` s after (the low-pass still
            # holds the manoeuvre's acceleration), the gyro carries the attitude
            # the onset of a manoeuvre on a short low-pass (a roll-in must stop the gravity
            # observation before its centripetal acceleration builds up), turbulence on the
            # longer one
            wm = lowpass(np.asarray(inputs.gyro, dtype=float), self.onset_tau, dt,
                         state=c["wm"])
            f_raw = np.asarray(inputs.f, dtype=float)
            fm = lowpass(f_raw, self.onset_tau, dt, state=c["fm"])
            fd = lowpass(f_raw, self.manoeuvre_tau, dt, state=c["fd"])
            # turbulence: the specific force fluctuating about its low-pass by more than
            # `max_disturbance` g rms (gusts tilt the low-passed specific force too)
            dist = np.sqrt(running_mean(np.sum((f_raw - fd) ** 2, axis=-1, keepdims=True),
                                        self.manoeuvre_tau, dt, state=c["dist"])[..., 0])
            with np.errstate(invalid="ignore"):
                man = ((norm3(wm) > self.min_rate)
                       | (np.abs(norm3(fm) - g) > self.min_load * g)
                       | (dist > self.max_disturbance * g))
            # straight and unaccelerated for the last `holdoff` s (the first `holdoff` s of a
            # log included: the detector's own low-passes need that long to settle)
            off = off | ~held_for(~man, max(1, round(self.holdoff / dt)), c["held"])
        # an accelerometer compensated for the vehicle's acceleration (air data) still
        # observes gravity in a turn; an uncompensated one does not
        weight = inputs.get(COL_WEIGHT)
        if weight is not None and inputs.cfg[C_AIR] < 0.5:
            inputs.put(COL_WEIGHT, np.where(off, 0.0, weight))
        inputs.labels.append(self.label)


#: Length of a run's state in :func:`_turn_loop` (besides its ring buffer): the rate and
#: specific-force low-passes with their held inputs (2 x 9), the variance low-pass (3), the
#: length of the candidate stretch and the samples seen (NaN: not started).
TURN_STATE = 23


@njit
def _turn_loop(gyro, f, b0, b1, b2, a1, a2, lag, g, min_rate, min_load, level_tol,
               steadiness, direction_std, out, state, ring):
    """The detector of :class:`CoordinatedTurn` in one pass per run: low-passes (``tau``) of
    the rate and the specific force (started as :func:`lowpass`), the rate vector ``lag``
    samples ago (a ring buffer), the level-turn conditions held for ``lag`` samples, and the
    variance weight ``1 + var_hp / (|w|^2 direction_std^2)`` of the rate fluctuations about
    the low-passed rate.  ``out`` (B, N): the weight in a detected turn, 0 elsewhere.
    ``state`` (B, 23) and ``ring`` (B, lag, 3) carry the detector between slices of a log
    (NaN in the last slot of ``state``: start on this slice)."""
    nb, n = gyro.shape[0], gyro.shape[1]
    zw = np.zeros((3, 2))
    zf = np.zeros((3, 2))
    uw = np.zeros(3)
    uf = np.zeros(3)
    yw = np.zeros(3)
    yf = np.zeros(3)
    for b in range(nb):
        if math.isnan(state[b, 22]):
            lp_start(gyro, b, zw, uw, b0, b2, a2)
            lp_start(f, b, zf, uf, b0, b2, a2)
            v_u = 0.0
            v_z1 = 0.0
            v_z2 = 0.0
            run = 0
            k0 = 0
        else:
            lp_load(state, b, 0, zw, uw)
            lp_load(state, b, 9, zf, uf)
            v_u = state[b, 18]
            v_z1 = state[b, 19]
            v_z2 = state[b, 20]
            run = int(state[b, 21])
            k0 = int(state[b, 22])
        for kk in range(n):
            k = k0 + kk  # the sample's index in the run
            hp = 0.0
            finite = True
            for c in range(3):
                vw = gyro[b, kk, c]
                vf = f[b, kk, c]
                if math.isfinite(vw):
                    uw[c] = vw
                else:
                    finite = False
                if math.isfinite(vf):
                    uf[c] = vf
                yw[c] = b0 * uw[c] + zw[c, 0]
                zw[c, 0] = b1 * uw[c] - a1 * yw[c] + zw[c, 1]
                zw[c, 1] = b2 * uw[c] - a2 * yw[c]
                yf[c] = b0 * uf[c] + zf[c, 0]
                zf[c, 0] = b1 * uf[c] - a1 * yf[c] + zf[c, 1]
                zf[c, 1] = b2 * uf[c] - a2 * yf[c]
                hp += (uw[c] - yw[c]) * (uw[c] - yw[c])
            # variance of the rate about its low-pass, low-passed the same way
            if k == 0:
                v_u = hp
                v_z1 = hp * (1.0 - b0)
                v_z2 = hp * (b2 - a2)
            else:
                v_u = hp
            var = b0 * v_u + v_z1
            v_z1 = b1 * v_u - a1 * var + v_z2
            v_z2 = b2 * v_u - a2 * var
            slot = k % lag
            if k < lag:
                old0, old1, old2 = ring[b, 0, 0], ring[b, 0, 1], ring[b, 0, 2]
                if k == 0:
                    old0, old1, old2 = yw[0], yw[1], yw[2]
                    for j in range(lag):
                        ring[b, j, 0], ring[b, j, 1], ring[b, j, 2] = yw[0], yw[1], yw[2]
            else:
                old0, old1, old2 = ring[b, slot, 0], ring[b, slot, 1], ring[b, slot, 2]
            ring[b, slot, 0], ring[b, slot, 1], ring[b, slot, 2] = yw[0], yw[1], yw[2]
            wn = math.sqrt(yw[0] * yw[0] + yw[1] * yw[1] + yw[2] * yw[2])
            fn = math.sqrt(yf[0] * yf[0] + yf[1] * yf[1] + yf[2] * yf[2])
            ok = finite and wn > min_rate
            if ok:
                d0, d1, d2 = yw[0] - old0, yw[1] - old1, yw[2] - old2
                steady = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < steadiness * wn
                along = abs(yf[0] * yw[0] + yf[1] * yw[1] + yf[2] * yw[2]) / wn
                ok = (steady and fn > g * (1.0 + min_load)
                      and abs(along - g) < level_tol * g)
            run = run + 1 if ok else 0
            if run >= lag:
                out[b, kk] = 1.0 + var / (wn * wn * direction_std * direction_std)
            else:
                out[b, kk] = 0.0
        lp_save(state, b, 0, zw, uw)
        lp_save(state, b, 9, zf, uf)
        state[b, 18] = v_u
        state[b, 19] = v_z1
        state[b, 20] = v_z2
        state[b, 21] = min(run, lag)
        state[b, 22] = k0 + n


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_turn(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """The steady coordinated turn (``o[COL_TURN]``, its weight): the bias-corrected rate
    vector is vertical.  Returns flag bits."""
    flags = 0
    turn = o[COL_TURN]
    due = ctx[CTX_DUE] > 0.5
    scale = ctx[CTX_SCALE]
    H, h, nu, Rm = observation_scratch(ws)
    gate = cfg[C_GATE]
    g = cfg[C_G]
    # ---- steady coordinated turn: the rate vector is vertical ----
    if due and turn > 0.0:
        wx = gyro[0] - x[X_B + 0]
        wy = gyro[1] - x[X_B + 1]
        wz = gyro[2] - x[X_B + 2]
        wn = math.sqrt(wx * wx + wy * wy + wz * wz)
        if math.isfinite(wn) and wn > 0.0:
            gravity_H(x, n, g, H, h)
            sgn = 1.0 if (wx * h[0] + wy * h[1] + wz * h[2]) >= 0.0 else -1.0
            u = ws[WS_TURN_U][0:3]
            u[0], u[1], u[2] = wx / wn, wy / wn, wz / wn
            for i in range(3):
                nu[i] = sgn * g * u[i] - h[i]
            direction_only(nu, h, g)
            for i in range(3):
                # d(y)/d(dbeta) = g s (I - u u^T) / |w|  (y = g s (w_meas - beta)/|w|)
                for j in range(3):
                    H[i, 3 + j] = sgn * g * ((1.0 if i == j else 0.0) - u[i] * u[j]) / wn
                    Rm[i, j] = cfg[C_TURN_R] * turn * scale if i == j else 0.0
            if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_TURN, NIS_TURN, True, 0, 6,
                       cfg[C_TILT_ONLY] > 0.5):
                flags |= F_TURN
    return flags
