"""GNSS velocity through INS error states (loosely coupled)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...validation import positive
from .base import KernelInputs, MeasurementModel, any_finite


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
        inputs.y_vel = inputs.part(np.asarray(gv, dtype=float))
        inputs.r_vel = np.broadcast_to(np.eye(3) * s * s, (inputs.b, 3, 3)).copy()
        inputs.n_states = max(inputs.n_states, 12 if self.accel_bias else 9)
        inputs.labels.append(self.label)
