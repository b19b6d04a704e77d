"""GNSS velocity through INS error states (loosely coupled)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...validation import positive
from .. import filter_core as K
from ..filter_core import (
    C_GATE,
    C_P0_VEL,
    COLUMNS,
    F_REALIGN,
    FLAGS,
    SLOTS,
    STATE,
    X_V,
    observation_scratch,
    realign,
    rejected,
    reset_block,
    update3,
)
from .base import KernelInputs, MeasurementModel, any_finite

# ---- what GNSS velocity owns of the filter ----
F_VEL_USED = FLAGS.bit("gnss", 16, "GNSS velocity used")
F_VEL_GATED = FLAGS.bit("gnss", 32, "GNSS velocity rejected by the NIS gate")
I_VEL, NIS_VEL = SLOTS.declare("gnss", 6, 3, 2)
SLOTS.health_source("gnss_velocity", F_VEL_USED, F_VEL_GATED, NIS_VEL, white=True)
(X_VEL_REJ,  # consecutive rejections of the velocity fixes
 ) = STATE.block("gnss", "rej")
#: Input columns: the NED velocity fix (an event: NaN between fixes) and its covariance
#: (3 x 3, row major, per run).
COL_VEL_Y = COLUMNS.column("gnss", "velocity", 3, event=True)
COL_VEL_R = COLUMNS.column("gnss", "covariance", 9, fill=0.0)


@dataclass(frozen=True)
class GnssVelocity(MeasurementModel):
    """GNSS NED velocity through INS error states (loosely coupled): the specific force drives
    the velocity, the fixes correct it; attitude and heading become observable through the
    accelerations.  ``std`` (m/s per component; default the log's
    ``metadata['gnss_velocity_std']``, else 0.1); ``accel_bias``: carry accelerometer-bias
    states (n = 12)."""

    std: float | None = None
    accel_bias: bool = True

    label = "INS with GNSS velocity aiding"
    reads_accelerometer = True

    @property
    def estimates_accel_bias(self) -> bool:  # type: ignore[override]
        return self.accel_bias

    @property
    def claims(self) -> tuple[str, ...]:  # type: ignore[override]
        return ("GNSS velocity", "error states 9:12") if self.accel_bias else ("GNSS velocity",)

    def available(self, log: Any) -> bool:
        gv = getattr(log, "gnss_velocity", None)
        return gv is not None and any_finite(gv)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        gv = getattr(log, "gnss_velocity", None)
        if gv is None:
            raise ValueError("GnssVelocity needs log.gnss_velocity; the log has none")
        s = self.std
        if s is None:
            s = float(dict(log.metadata or {}).get("gnss_velocity_std") or 0.1)
        positive("GnssVelocity.std", s, unit="m/s")
        inputs.put(COL_VEL_Y, inputs.part(np.asarray(gv, dtype=float)))
        inputs.put(COL_VEL_R, np.broadcast_to(np.eye(3) * s * s, (inputs.b, 3, 3)), per_run=True)
        inputs.n_states = max(inputs.n_states, 12 if self.accel_bias else 9)
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_gnss_velocity(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """GNSS NED velocity ``o[COL_VEL_Y]`` (its covariance ``o[COL_VEL_R]``, 9 row major), with
    re-alignment after consecutive rejections.  Returns flag bits."""
    flags = 0
    y_vel = o[COL_VEL_Y : COL_VEL_Y + 3]
    r_vel = o[COL_VEL_R : COL_VEL_R + 9]
    H, _, nu, Rm = observation_scratch(ws)
    gate = cfg[C_GATE]
    # ---- GNSS velocity ----
    if n >= 9 and math.isfinite(y_vel[0]) and math.isfinite(y_vel[1]) and math.isfinite(y_vel[2]):
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
            H[i, 6 + i] = 1.0
            nu[i] = y_vel[i] - x[X_V + i]
            for j in range(3):
                Rm[i, j] = r_vel[3 * i + j]
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_VEL, NIS_VEL, True, 6, 9):
            flags |= F_VEL_USED
            x[X_VEL_REJ] = 0.0
        else:
            flags |= F_VEL_GATED
            if rejected(x, cfg, X_VEL_REJ):
                # the fixes rejected for seconds on end: the velocity is off, and the attitude
                realign(x, P, n, cfg)
                reset_block(P, n, 6, 9, cfg[C_P0_VEL])
                flags |= F_REALIGN
    return flags
