"""The air-data INS: the air-relative velocity observes the velocity minus the wind states."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...units import DEG
from .. import filter_core as K
from ..filter_core import (
    C_GATE,
    C_WIND,
    COLUMNS,
    CONFIG,
    SCRATCH,
    X_BA,
    X_Q,
    X_V,
    dcm,
    observation_scratch,
    skew_H,
    update3,
)
from .base import KernelInputs, MeasurementModel
from .gravity import filled_air_velocity
from .signals import lowpass, lowpass_state, running_mean, running_mean_state
from .vector import F_VEC_GATED, F_VEC_USED, I_VEC, NIS_VEC

# ---- what the air-data INS owns of the filter (it reports through the direct vector's
# flags and slots: the two cannot run together, ``claims``) ----
(C_AIRV_R,  # variance of each air-relative velocity component ((m/s)^2)
 ) = CONFIG.block("air velocity", "r")
#: Input columns: the air-relative velocity in body axes (an event: NaN where absent) and the
#: wind variance per component ((m/s)^2, its process noise).
COL_AIRV = COLUMNS.column("air velocity", "velocity", 3, event=True)
COL_WIND_S2 = COLUMNS.column("air velocity", "wind variance", 1, fill=0.0)
#: The workspace rows of the update.
(WS_AIRV_R,  # body -> NED (3, 3)
 WS_AIRV_U,  # the air-relative velocity in NED, v - w (3,)
 ) = SCRATCH.rows("air velocity", "R:3 u")


@dataclass(frozen=True)
class AirDataVelocity(MeasurementModel):
    """INS aided by the air-relative velocity, with wind states: the specific force drives an
    NED velocity, the air data (true airspeed, angle of attack, sideslip) measure that velocity
    minus the wind in body axes, ``V_b = A(q) (v - w)``; the wind (turbulence) is a first-order
    Gauss-Markov process with correlation time ``L / V`` (``scale_length``, MIL-F-8785C:
    2500 ft above 2000 ft) and variance from the measured turbulence: the rms of the
    high-passed air-relative velocity over ``turbulence_tau`` s, at least ``min_wind_std``.
    Tilt is observable because a tilt error makes the velocity drift while the wind stays
    bounded; this is the loosely coupled INS of :class:`GnssVelocity` with gusts as the
    measurement's coloured error.  ``std``: air-data velocity noise per component (default
    from the log's ``metadata['air_data_noise']``, else 0.5 m/s)."""

    scale_length: float = 762.0
    turbulence_tau: float = 2.0
    min_wind_std: float = 0.3
    std: float | None = None

    label = "INS with air-data velocity and wind states"
    # it reports through the direct vector observation's flags and NIS slot
    claims = ("air-relative velocity", "error states 9:12", "direct vector observation")
    reads_accelerometer = True  # the INS integrates it; states 9:12 are the wind

    def available(self, log: Any) -> bool:
        return all(getattr(log, k, None) is not None for k in ("airspeed", "alpha", "beta"))

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        if not self.available(log):
            raise ValueError("AirDataVelocity needs log.airspeed, log.alpha and log.beta")
        dt = inputs.dt
        c = inputs.carry
        if "speed" not in c:  # statistics of the whole log, then the causal filters' states
            c["speed"] = float(np.nanmedian(np.asarray(log.airspeed, dtype=float)))
            c["air_lp"] = lowpass_state(inputs.b, 3)
            c["air_var"] = running_mean_state(inputs.b, 1)
        speed = c["speed"]
        raw, vb = filled_air_velocity(log, inputs)
        inputs.put(COL_AIRV, np.where(np.isfinite(raw), vb, np.nan))
        inputs.cfg[K.C_WIND] = 1.0
        inputs.cfg[K.C_WIND_TAU] = max(self.scale_length / max(speed, 1.0), 10 * dt)
        hp = vb - lowpass(vb, self.turbulence_tau, dt, state=c["air_lp"])
        var = running_mean(np.sum(hp**2, axis=-1, keepdims=True) / 3.0, self.turbulence_tau,
                           dt, state=c["air_var"])[..., 0]
        # the high-pass keeps the part of the gust spectrum above 1 / turbulence_tau; the
        # total variance of a process with correlation time L / V is larger by about that ratio
        ratio = max(inputs.cfg[K.C_WIND_TAU] / self.turbulence_tau, 1.0)
        inputs.put(COL_WIND_S2, np.maximum(var * ratio, self.min_wind_std**2))
        s = self.std
        if s is None:
            air = dict(log.metadata or {}).get("air_data_noise") or {}
            sv = float(air.get("airspeed_std_m_s", 0.5)) if isinstance(air, dict) else 0.5
            sa = float(air.get("angle_std_rad", 0.2 * DEG)) if isinstance(air, dict) else 0.0
            s = math.hypot(sv, speed * sa)
        inputs.cfg[C_AIRV_R] = s * s
        inputs.n_states = max(inputs.n_states, 12)
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_air_velocity(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """The air-relative velocity ``o[COL_AIRV]`` observes ``A(q) (v - w)`` (INS with wind
    states).  Returns flag bits."""
    flags = 0
    air_v = o[COL_AIRV : COL_AIRV + 3]
    H, h, nu, Rm = observation_scratch(ws)
    gate = cfg[C_GATE]
    # ---- air-relative velocity (INS with wind states) ----
    if (n >= 12 and cfg[C_WIND] > 0.5 and math.isfinite(air_v[0]) and math.isfinite(air_v[1])
            and math.isfinite(air_v[2])):
        Rq = ws[WS_AIRV_R][:, 0:3]
        dcm(x[X_Q : X_Q + 4], Rq)
        u = ws[WS_AIRV_U][0:3]
        for i in range(3):
            u[i] = x[X_V + i] - x[X_BA + i]
        for i in range(3):
            h[i] = Rq[0, i] * u[0] + Rq[1, i] * u[1] + Rq[2, i] * u[2]
        skew_H(H, n, h)
        for i in range(3):
            for j in range(3):
                H[i, 6 + j] = Rq[j, i]
                H[i, 9 + j] = -Rq[j, i]
                Rm[i, j] = cfg[C_AIRV_R] if i == j else 0.0
            nu[i] = air_v[i] - h[i]
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_VEC, NIS_VEC, True):
            flags |= F_VEC_USED
        else:
            flags |= F_VEC_GATED
    return flags
