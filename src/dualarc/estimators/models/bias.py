"""A direct observation of the gyro bias (the gyro minus an independent rate)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import filter_core as K
from ..filter_core import (
    C_GATE,
    COLUMNS,
    FLAGS,
    SCRATCH,
    SLOTS,
    X_B,
    apply_dx,
    observation_scratch,
    update3,
    update3_correction,
)
from .base import KernelInputs, MeasurementModel, per_sample_std, per_sample_vectors

# ---- what the gyro-bias observation owns of the filter: two instances, each with its own
# flags, innovation and NIS slots and input columns (the second for a second independent rate
# in the same run: two references with their own noise, or one per set of axes) ----
#: Gyro-bias observations one run fuses (each a column set of its own).
MAX_BIAS_OBSERVATIONS = 2
F_BIASOBS_USED = FLAGS.bit("bias", 262144,
                           "gyro-bias observation (gyro minus an independent rate) used")
F_BIASOBS_GATED = FLAGS.bit(
    "bias", 524288,
    "gyro-bias observation rejected by the NIS gate (gyro and rate disagree)")
F_BIASOBS2_USED = FLAGS.bit("bias", 1073741824, "second gyro-bias observation used")
F_BIASOBS2_GATED = FLAGS.bit(
    "bias", 2147483648,
    "second gyro-bias observation rejected by the NIS gate (gyro and rate disagree)")
I_BIAS, NIS_BIAS = SLOTS.declare("bias", 15, 3, 5)
I_BIAS2, NIS_BIAS2 = SLOTS.declare("bias #2", 23, 3, 9)
SLOTS.health_source("bias_observation", F_BIASOBS_USED, F_BIASOBS_GATED, NIS_BIAS,
                    white=True)
SLOTS.health_source("bias_observation #2", F_BIASOBS2_USED, F_BIASOBS2_GATED, NIS_BIAS2,
                    white=True)
#: Input columns of each instance: the observed bias (an event: NaN where absent) and its
#: variances.
COL_BIAS_Y = COLUMNS.column("bias", "y", 3, event=True)
COL_BIAS_R = COLUMNS.column("bias", "variance", 3, fill=0.0)
COL_BIAS2_Y = COLUMNS.column("bias #2", "y", 3, event=True)
COL_BIAS2_R = COLUMNS.column("bias #2", "variance", 3, fill=0.0)
#: Per instance: (columns y, variance).
BIAS_COLUMNS = ((COL_BIAS_Y, COL_BIAS_R), (COL_BIAS2_Y, COL_BIAS2_R))
#: The workspace rows of the update.
(WS_BIAS_DX,  # the sum of the instances' corrections (n,)
 WS_BIAS_D,  # one instance's correction (n,)
 ) = SCRATCH.rows("bias", "dx d")


@dataclass(frozen=True)
class BiasObservation(MeasurementModel):
    """A direct observation of the gyro bias, ``y = beta + noise`` per sample (rad/s, body;
    ``values`` (B, N, 3) or (N, 3), NaN rows where absent; ``std`` per component, scalar, (3,)
    or (B, N, 3)): the gyro minus a rate measured independently, e.g. by an accelerometer
    array.  A sample whose innovation fails the NIS gate (gyro and the other rate disagree) is
    flagged, which is what fault detection builds on.  Two of them in one run are both fused
    (:data:`MAX_BIAS_OBSERVATIONS`), each with its own noise, gate decision, flag bits and NIS
    slot, the first given first."""

    values: Any
    std: Any
    name: str = "gyro-bias observation"

    claims = ("gyro-bias observation",)
    max_instances = MAX_BIAS_OBSERVATIONS

    @property
    def label(self) -> str:  # type: ignore[override]
        return self.name

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        col_y, col_r = BIAS_COLUMNS[inputs.instance("bias", MAX_BIAS_OBSERVATIONS)]
        y = per_sample_vectors("BiasObservation.values", self.values, inputs)
        std = np.asarray(self.std, dtype=float)
        if std.ndim == 2:
            std = std[None]
        std = per_sample_std(std, inputs, 3)
        if np.any(~(std > 0.0)):
            raise ValueError("BiasObservation.std must be positive (rad/s)")
        inputs.put(col_y, y)
        inputs.put(col_r, np.array(std) ** 2)
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_bias(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """Each gyro-bias observation (the gyro minus an independent rate) of the input row
    ``o``, the first instance, then the second, each gated on its own NIS.  The observation
    is linear in the additive bias, so the corrections are summed in the error state (the
    second instance's innovation taken against the bias the first one corrected) and applied
    once: the sequential Kalman update, which equals the two fused at once whatever their
    order (applied one by one, the two attitude increments would not commute).  Returns flag
    bits."""
    flags = 0
    if not (math.isfinite(o[COL_BIAS_Y]) or math.isfinite(o[COL_BIAS2_Y])):
        return flags  # neither observes (most samples of most runs)
    H, _, nu, Rm = observation_scratch(ws)
    gate = cfg[C_GATE]
    dx = ws[WS_BIAS_DX][:n]  # the sum of the corrections
    d = ws[WS_BIAS_D][:n]
    used = False
    for k in range(MAX_BIAS_OBSERVATIONS):
        if k == 0:
            cy, cr, i_slot, nis_slot = COL_BIAS_Y, COL_BIAS_R, I_BIAS, NIS_BIAS
            f_used, f_gated = F_BIASOBS_USED, F_BIASOBS_GATED
        else:
            cy, cr, i_slot, nis_slot = COL_BIAS2_Y, COL_BIAS2_R, I_BIAS2, NIS_BIAS2
            f_used, f_gated = F_BIASOBS2_USED, F_BIASOBS2_GATED
        if not (math.isfinite(o[cy]) and math.isfinite(o[cy + 1])
                and math.isfinite(o[cy + 2])):
            continue
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
            H[i, 3 + i] = 1.0
            nu[i] = o[cy + i] - (x[X_B + i] + dx[3 + i]) if used else o[cy + i] - x[X_B + i]
            for j in range(3):
                Rm[i, j] = o[cr + i] if i == j else 0.0
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, i_slot, nis_slot, False, 3, 6):
            flags |= f_used
            if used:
                update3_correction(ws, nu, n, d)
                for i in range(n):
                    dx[i] += d[i]
            else:
                update3_correction(ws, nu, n, dx)
            used = True
        else:
            flags |= f_gated
    if used:
        apply_dx(x, dx, n)
    return flags
