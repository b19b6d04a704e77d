"""A direct observation of the gyro bias (the gyro minus an independent rate)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import KernelInputs, MeasurementModel, per_sample_std, per_sample_vectors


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
        inputs.y_bias = y
        inputs.r_bias = np.array(std) ** 2
        inputs.labels.append(self.label)
