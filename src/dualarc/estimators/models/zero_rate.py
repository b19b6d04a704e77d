"""The zero-rate update at rest, with VQF's rest detector."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._jit import njit
from ...units import DEG, G0
from .. import filter_core as K
from ..filter_core import (
    C_REST_R,
    C_TILT_ONLY,
    COLUMNS,
    FLAGS,
    SLOTS,
    X_AG,
    X_AN,
    X_B,
    update3,
)
from .base import KernelInputs, MeasurementModel
from .signals import butterworth2, lp_load, lp_save, lp_start

# ---- what the zero-rate update owns of the filter ----
F_REST = FLAGS.bit("zero rate", 64, "at rest: zero-rate update")
I_REST, NIS_REST = SLOTS.declare("zero rate", 9, 3, 3)
SLOTS.health_fraction("rest_fraction", F_REST)
#: Input column: 1 at rest.
COL_REST = COLUMNS.column("zero rate", "at rest", 1, fill=0.0)


def rest_detection(gyro, accel, dt: float, *, gyro_threshold: float = 2.0 * DEG,
                   accel_threshold: float = 0.5, min_duration: float = 1.5,
                   tau: float = 0.5, max_rate: float = 2.0 * DEG,
                   gravity: float = G0, load_tolerance: float = 0.02,
                   steady_rate: float = 0.5 * DEG,
                   state: np.ndarray | None = None) -> np.ndarray:
    """Rest mask (B, N) as VQF detects rest (Laidig & Seel 2023): the gyro and accelerometer
    each stay within ``gyro_threshold`` (rad/s) and ``accel_threshold`` (m/s^2) of their own
    low-pass (``tau`` s) and the low-passed rate within ``max_rate``, for ``min_duration`` s;
    and (added here) the low-passed specific force within ``load_tolerance`` of ``gravity``:
    a slow steady turn (a vehicle turning at under 2 deg/s) is steady too, but its
    centripetal acceleration shows in the load factor, and taking it for rest would put the
    turn rate into the gyro bias; and (added here too) the low-passed rate steady, within a
    range of ``steady_rate`` over the stretch: at rest it reads the bias, while a motion passing
    through zero rate (the turning point of an oscillation, slower than ``max_rate`` there for
    seconds) sweeps it by its angular acceleration times the stretch, and taking that for rest
    would put the passing rate into the gyro bias.

    ``state``: (B, :data:`REST_STATE`) float array from :func:`rest_state`, updated in place:
    the detector's low-passes and its counter, so that a log detected slice by slice with
    the same ``state`` gives the mask of one call on the whole log."""
    g = np.ascontiguousarray(gyro, dtype=float)
    a = np.ascontiguousarray(accel, dtype=float)
    if state is None:
        state = rest_state(g.shape[0])
    elif state.shape != (g.shape[0], REST_STATE):
        raise ValueError(f"argument 'state' must have shape ({g.shape[0]}, {REST_STATE}); got "
                         f"{state.shape}")
    out = np.zeros(g.shape[:2], dtype=np.bool_)
    _rest_loop(g, a, *butterworth2(tau, dt), gyro_threshold**2, accel_threshold**2, max_rate,
               max(1, round(min_duration / dt)), gravity, load_tolerance * gravity,
               steady_rate, out, state)
    return out


#: Length of a run's state in :func:`rest_detection`: the gyro and specific-force low-passes
#: (2 x 3 x 2), their held inputs (2 x 3), the length of the candidate stretch (NaN: not
#: started) and the low-passed rate's range over it (3 minima, 3 maxima).
REST_STATE = 25


def rest_state(b: int) -> np.ndarray:
    """A fresh state for :func:`rest_detection` (``b`` runs): not started."""
    return np.full((b, REST_STATE), np.nan)


@njit
def _rest_loop(g, a, b0, b1, b2, a1, a2, thg2, tha2, max_rate, need, grav, load_tol,
               steady, out, state):
    """One pass per run: the two low-passes of :func:`lowpass` (same start), the deviations,
    and the length of the current candidate stretch; ``state`` (B, 19) carries them between
    slices (NaN in its last slot: start on this slice)."""
    nb, n = g.shape[0], g.shape[1]
    zg = np.zeros((3, 2))
    za = np.zeros((3, 2))
    ug = np.zeros(3)
    ua = np.zeros(3)
    lo = np.zeros(3)
    hi = np.zeros(3)
    for b in range(nb):
        if math.isnan(state[b, 18]):
            lp_start(g, b, zg, ug, b0, b2, a2)
            lp_start(a, b, za, ua, b0, b2, a2)
            run = 0
        else:
            lp_load(state, b, 0, zg, ug)
            lp_load(state, b, 9, za, ua)
            run = int(state[b, 18])
        for c in range(3):
            lo[c] = state[b, 19 + c]
            hi[c] = state[b, 22 + c]
        for k in range(n):
            finite = True
            dg = 0.0
            da = 0.0
            big = 0.0
            fa2 = 0.0
            for c in range(3):
                vg = g[b, k, c]
                va = a[b, k, c]
                if math.isfinite(vg):
                    ug[c] = vg
                else:
                    finite = False
                if math.isfinite(va):
                    ua[c] = va
                else:
                    finite = False
                yg = b0 * ug[c] + zg[c, 0]
                zg[c, 0] = b1 * ug[c] - a1 * yg + zg[c, 1]
                zg[c, 1] = b2 * ug[c] - a2 * yg
                ya = b0 * ua[c] + za[c, 0]
                za[c, 0] = b1 * ua[c] - a1 * ya + za[c, 1]
                za[c, 1] = b2 * ua[c] - a2 * ya
                dg += (vg - yg) * (vg - yg)
                da += (va - ya) * (va - ya)
                fa2 += ya * ya
                if abs(yg) > big:
                    big = abs(yg)
                # the low-passed rate's range over the candidate stretch
                if run == 0 or not (yg >= lo[c]):
                    lo[c] = yg if run == 0 or not math.isfinite(lo[c]) else min(lo[c], yg)
                if run == 0 or not (yg <= hi[c]):
                    hi[c] = yg if run == 0 or not math.isfinite(hi[c]) else max(hi[c], yg)
                if hi[c] - lo[c] > steady:
                    steady_now = False
                    lo[c] = yg
                    hi[c] = yg
                else:
                    steady_now = True
                if c == 0:
                    steady_all = steady_now
                else:
                    steady_all = steady_all and steady_now
            if (finite and dg < thg2 and da < tha2 and big <= max_rate
                    and abs(math.sqrt(fa2) - grav) < load_tol and steady_all):
                run += 1
            else:
                run = 0
            out[b, k] = run >= need
        lp_save(state, b, 0, zg, ug)
        lp_save(state, b, 9, za, ua)
        state[b, 18] = min(run, need)
        for c in range(3):
            state[b, 19 + c] = lo[c]
            state[b, 22 + c] = hi[c]


@dataclass(frozen=True)
class ZeroRate(MeasurementModel):
    """At rest the gyro reads its bias: ``w_meas = beta + noise`` (variance the gyro's white
    noise per sample).  Rest is detected as VQF does (:func:`rest_detection`), from the raw
    gyro and accelerometer: thresholds in rad/s and m/s^2, ``min_duration`` s, plus a load
    factor within ``load_tolerance`` of 1 g and a steady low-passed rate (within
    ``steady_rate`` over the stretch: not the turning point of a motion)."""

    gyro_threshold: float = 2.0 * DEG
    accel_threshold: float = 0.5
    min_duration: float = 1.5
    tau: float = 0.5
    load_tolerance: float = 0.02
    steady_rate: float = 0.5 * DEG

    label = "zero rate at rest"
    claims = ("rest detection",)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        rest = rest_detection(inputs.gyro, inputs.f, inputs.dt,
                              gyro_threshold=self.gyro_threshold,
                              accel_threshold=self.accel_threshold,
                              min_duration=self.min_duration, tau=self.tau,
                              gravity=inputs.gravity, load_tolerance=self.load_tolerance,
                              steady_rate=self.steady_rate,
                              state=inputs.carry.setdefault("rest", rest_state(inputs.b)))
        inputs.put(COL_REST, rest.astype(float))
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_zero_rate(x, P, n, cfg, rest, due, H, nu, Rm, ws, innov, nis):
    """The zero-rate update at rest: the mean gyro since the last update reads the bias.
    Returns flag bits."""
    flags = 0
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
        update3(x, P, n, H, nu, Rm, 0.0, ws, innov, nis, I_REST, NIS_REST, True, 3, 6,
                cfg[C_TILT_ONLY] > 0.5)
        flags |= F_REST
    return flags
