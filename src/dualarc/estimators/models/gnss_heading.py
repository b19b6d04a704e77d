"""Heading from a GNSS compass (two antennas): the worked example of a measurement model.

A model is one module.  It declares what it owns of the filter (its configuration fields,
input columns, flags, innovation and NIS slots, its health-record source) when the module
is imported, fills its columns in :meth:`GnssHeading.prepare`, and supplies its compiled
observation: :func:`heading_observation` (the predicted heading and its Jacobian, which
``tests/test_models.py`` checks against finite differences) and :func:`update_gnss_heading`,
which hands them to the core's generic gated Joseph update
(:func:`~dualarc.estimators.filter_core.update1`).  Its update takes the arguments every
model's does (:data:`~dualarc.estimators.filter_core.UPDATE_ARGS`); registering it with the
filter is one entry in :data:`dualarc.estimators.models.UPDATES` (the kernel's
:data:`~dualarc.estimators.filter_kernel.update_sample` runs every registered update in order).

The observation: a dual-antenna receiver measures the heading of its baseline, mounted along
body x: ``psi = atan2(R[1, 0], R[0, 0])`` (3-2-1 yaw), per fix, with its standard deviation.
With the right-multiplicative attitude error ``q = q_hat (x) [1, dalpha / 2]``, ``R = R_hat
(I + [dalpha x])``, so ``dpsi = H dalpha`` with ``H`` derived in :func:`heading_observation`.
Unlike the magnetometer, the heading is measured directly and the plain EKF gain is used (its
correlations may correct the tilt and the bias too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import filter_core as K
from ..filter_core import (
    C_GATE,
    COLUMNS,
    CONFIG,
    FLAGS,
    SCRATCH,
    SLOTS,
    X_Q,
    dcm,
    update1,
)
from .base import KernelInputs, MeasurementModel, per_sample_std, scalar_gate

# ---- what the GNSS heading owns of the filter ----
(C_HDG_GATE,  # chi-square(1) gate of the heading innovation (0: off)
 ) = CONFIG.block("gnss heading", "gate")
#: Input columns: the measured heading (rad, NED; an event: NaN between fixes) and its variance.
COL_HDG = COLUMNS.column("gnss heading", "heading", 1, event=True)
COL_HDG_R = COLUMNS.column("gnss heading", "variance", 1, fill=0.0)
F_HDG_USED = FLAGS.bit("gnss heading", 16777216, "GNSS heading used")
F_HDG_GATED = FLAGS.bit("gnss heading", 33554432, "GNSS heading rejected by the NIS gate")
I_HDG, NIS_HDG = SLOTS.declare("gnss heading", 19, 1, 7)
SLOTS.health_source("gnss_heading", F_HDG_USED, F_HDG_GATED, NIS_HDG, white=True)
#: The workspace rows of the update.
(WS_HDG_H,  # the observation's row H (n,)
 WS_HDG_R,  # body -> NED (3, 3)
 ) = SCRATCH.rows("gnss heading", "H R:3")


@dataclass(frozen=True)
class GnssHeading(MeasurementModel):
    """Heading of a GNSS compass baseline along body x: ``values`` (B, N) or (N,) rad in NED
    (NaN where no fix), ``std`` (rad; scalar or per sample)."""

    values: Any
    std: Any

    label = "GNSS heading (dual antenna)"
    claims = ("GNSS heading",)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        try:
            y = np.broadcast_to(np.asarray(self.values, dtype=float),
                                (inputs.b_log, inputs.n_log))
        except ValueError:
            raise ValueError(f"GnssHeading.values must have shape (N,) or (B, N) = "
                             f"{(inputs.b_log, inputs.n_log)}; got {np.shape(self.values)}"
                             ) from None
        y = inputs.part(y)
        std = per_sample_std(np.asarray(self.std, dtype=float), inputs)
        if np.any(~(std > 0.0)):
            raise ValueError("GnssHeading.std must be positive (rad)")
        inputs.put(COL_HDG, y)
        inputs.put(COL_HDG_R, np.array(std) ** 2)
        inputs.cfg[C_HDG_GATE] = scalar_gate(float(inputs.cfg[C_GATE]))
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit
def heading_observation(x, n, R, H):
    """The predicted heading ``psi = atan2(R10, R00)`` of body x and its Jacobian ``H`` (n,)
    on the attitude error: with ``R = R_hat (I + [dalpha x])`` the first column of ``R``
    changes by ``R_hat (dalpha x e1) = R_hat [0, dalpha_z, -dalpha_y]``, so ``dR00 = R01
    dalpha_z - R02 dalpha_y``, ``dR10 = R11 dalpha_z - R12 dalpha_y`` and ``dpsi = (R00 dR10
    - R10 dR00) / (R00^2 + R10^2)``.  ``R`` (3, 3) is scratch."""
    dcm(x[X_Q : X_Q + 4], R)
    c = R[0, 0] * R[0, 0] + R[1, 0] * R[1, 0]
    for j in range(n):
        H[j] = 0.0
    if not (c > 1e-12):
        return math.nan  # body x vertical: no heading
    H[1] = (R[1, 0] * R[0, 2] - R[0, 0] * R[1, 2]) / c
    H[2] = (R[0, 0] * R[1, 1] - R[1, 0] * R[0, 1]) / c
    return math.atan2(R[1, 0], R[0, 0])


@K.njit_inline
def update_gnss_heading(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """The GNSS heading fix ``o[COL_HDG]`` (rad) with its variance ``o[COL_HDG_R]``.  Returns
    flag bits."""
    y = o[COL_HDG]
    if not math.isfinite(y):
        return 0
    r = o[COL_HDG_R]
    H = ws[WS_HDG_H][:n]
    psi = heading_observation(x, n, ws[WS_HDG_R][:, 0:3], H)
    if not math.isfinite(psi):
        return 0
    nu = y - psi
    nu = math.atan2(math.sin(nu), math.cos(nu))
    if update1(x, P, n, H, nu, r, cfg[C_HDG_GATE], ws, innov, nis, I_HDG, NIS_HDG):
        return F_HDG_USED
    return F_HDG_GATED
