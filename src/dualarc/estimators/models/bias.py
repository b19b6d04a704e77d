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
    SLOTS,
    X_B,
    update3,
)
from .base import KernelInputs, MeasurementModel, per_sample_std, per_sample_vectors

# ---- what the gyro-bias observation owns of the filter ----
F_BIASOBS_USED = FLAGS.bit("bias", 262144,
                           "gyro-bias observation (gyro minus an independent rate) used")
F_BIASOBS_GATED = FLAGS.bit(
    "bias", 524288,
    "gyro-bias observation rejected by the NIS gate (gyro and rate disagree)")
I_BIAS, NIS_BIAS = SLOTS.declare("bias", 15, 3, 5)
SLOTS.health_source("bias_observation", F_BIASOBS_USED, F_BIASOBS_GATED, NIS_BIAS,
                    white=True)
#: Input columns: the observed bias (an event: NaN where absent) and its variances.
COL_BIAS_Y = COLUMNS.column("bias", "y", 3, event=True)
COL_BIAS_R = COLUMNS.column("bias", "variance", 3, fill=0.0)


@dataclass(frozen=True)
class BiasObservation(MeasurementModel):
    """A direct observation of the gyro bias, ``y = beta + noise`` per sample (rad/s, body;
    ``values`` (B, N, 3) or (N, 3), NaN rows where absent; ``std`` per component, scalar, (3,)
    or (B, N, 3)): the gyro minus a rate measured independently, e.g. by an accelerometer
    array.  A sample whose innovation fails the NIS gate (gyro and the other rate disagree) is
    flagged, which is what fault detection builds on."""

    values: Any
    std: Any
    name: str = "gyro-bias observation"

    claims = ("gyro-bias observation",)

    @property
    def label(self) -> str:  # type: ignore[override]
        return self.name

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        y = per_sample_vectors("BiasObservation.values", self.values, inputs)
        std = np.asarray(self.std, dtype=float)
        if std.ndim == 2:
            std = std[None]
        std = per_sample_std(std, inputs, 3)
        if np.any(~(std > 0.0)):
            raise ValueError("BiasObservation.std must be positive (rad/s)")
        inputs.put(COL_BIAS_Y, y)
        inputs.put(COL_BIAS_R, np.array(std) ** 2)
        inputs.labels.append(self.label)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_bias(x, P, n, cfg, y_bias, r_bias, H, nu, Rm, ws, innov, nis):
    """The gyro-bias observation (the gyro minus an independent rate).  Returns flag bits."""
    flags = 0
    gate = cfg[C_GATE]
    # ---- gyro-bias observation: the gyro minus an independent rate (e.g. the array's) ----
    if math.isfinite(y_bias[0]) and math.isfinite(y_bias[1]) and math.isfinite(y_bias[2]):
        for i in range(3):
            for j in range(n):
                H[i, j] = 0.0
            H[i, 3 + i] = 1.0
            nu[i] = y_bias[i] - x[X_B + i]
            for j in range(3):
                Rm[i, j] = r_bias[i] if i == j else 0.0
        if update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, I_BIAS, NIS_BIAS, True, 3, 6):
            flags |= F_BIASOBS_USED
        else:
            flags |= F_BIASOBS_GATED
    return flags
