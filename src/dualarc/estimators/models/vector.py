"""Direct observations of a body vector: a given vector, gravity from a given (or the true)
acceleration, and the thesis's array attitude fed the true attitude."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...provenance import TRUTH_FED
from ...units import G0
from ...validation import as_array
from .. import filter_kernel as K
from .base import KernelInputs, MeasurementModel, per_sample_std, per_sample_vectors


@dataclass(frozen=True)
class VectorObservation(MeasurementModel):
    """A body-frame vector observation ``y = A(q) reference + noise`` given per sample
    (``values`` (B, N, 3) or (N, 3), NaN rows where absent; ``std`` per component, scalar or
    (B, N)).  ``iterations`` > 1 relinearises the update (iterated EKF, thesis Eqs 2.66-2.68),
    worth it when the observation is tighter than the prior."""

    values: Any
    std: Any
    reference: tuple[float, float, float] | None = None
    iterations: int = 1
    name: str = "vector observation"
    is_truth: bool = False

    claims = ("direct vector observation",)

    @property
    def label(self) -> str:  # type: ignore[override]
        return (f"{TRUTH_FED} " if self.is_truth else "") + self.name

    @property
    def truth_fed(self) -> bool:  # type: ignore[override]
        return self.is_truth

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        y = per_sample_vectors("VectorObservation.values", self.values, inputs)
        std = per_sample_std(np.asarray(self.std, dtype=float), inputs)
        inputs.y_vec = y
        inputs.r_vec = np.array(std) ** 2
        if self.reference is not None:
            inputs.ref_vec = as_array("VectorObservation.reference", self.reference,
                                      trailing=(3,), ndim=1)
        else:
            inputs.ref_vec = np.array([0.0, 0.0, inputs.gravity])
        inputs.cfg[K.C_ITER] = max(1, int(self.iterations))
        inputs.labels.append(self.label)
        inputs.truth_fed |= self.is_truth


@dataclass(frozen=True)
class ReferenceAcceleration(MeasurementModel):
    """Gravity from ``a - f`` with a known inertial acceleration ``a`` (body, m/s^2): the bound
    of what perfect acceleration knowledge allows.  ``acceleration=None`` takes the simulation
    truth ``log.truth['acceleration_body']`` (label ``TRUTH-FED``).  ``std``: the observation
    noise (default the least-squares specific-force noise of the log's accelerometers)."""

    acceleration: Any = None
    std: float | None = None
    iterations: int = 3

    claims = ("direct vector observation",)

    @property
    def truth_fed(self) -> bool:  # type: ignore[override]
        return self.acceleration is None

    @property
    def label(self) -> str:  # type: ignore[override]
        return ((f"{TRUTH_FED} " if self.truth_fed else "")
                + "gravity from a - f with " + ("the true inertial acceleration"
                                                if self.truth_fed else "a given acceleration"))

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        a = self.acceleration
        if a is None:
            truth = getattr(log, "truth", {}) or {}
            if "acceleration_body" not in truth:
                raise ValueError("ReferenceAcceleration() without an acceleration needs "
                                 "log.truth['acceleration_body'] (a simulated log)")
            a = truth["acceleration_body"]
        a = np.asarray(a, dtype=float)
        if a.ndim == 2:
            a = a[None]
        if a.shape[:2] == (inputs.b_log, inputs.n_log):
            a = inputs.part(a)
        std = inputs.f_std if self.std is None else self.std
        VectorObservation(a - inputs.f, std, iterations=self.iterations,
                          name=self.label.replace(f"{TRUTH_FED} ", ""),
                          is_truth=self.truth_fed).prepare(log, inputs)


@dataclass(frozen=True)
class ThesisPipeline(MeasurementModel):
    """The thesis's pipeline (Table 2.5 with one reference vector): the array algorithm's
    pitch and roll, fed the **true** attitude as the thesis did, turned into the gravity
    direction ``g [-sin th, sin ph cos th, cos ph cos th]``.  Always ``TRUTH-FED``: the array
    attitude is an identity map of its reference (``docs/estimators.md``)."""

    method: str = "signal-differencing"
    std: float = math.sqrt(0.000015) * G0

    truth_fed = True
    claims = ("direct vector observation",)

    @property
    def label(self) -> str:  # type: ignore[override]
        return f"{TRUTH_FED} thesis pipeline ({self.method}, reference = true attitude)"

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        from ..mekf import thesis_observation

        if "y" not in inputs.carry:  # the whole log's, once (not bounded in memory)
            inputs.carry["y"] = thesis_observation(log, self.method, inputs.gravity)[0]
        y = inputs.carry["y"]
        VectorObservation(y, self.std, name=self.label.replace(f"{TRUTH_FED} ", ""),
                          is_truth=True).prepare(log, inputs)
