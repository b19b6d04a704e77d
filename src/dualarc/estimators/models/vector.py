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
from .. import filter_core as K
from ..filter_core import (
    C_GATE,
    COLUMNS,
    CONFIG,
    F_REALIGN,
    FLAGS,
    SCRATCH,
    SLOTS,
    STATE,
    WS_H,
    WS_NU,
    WS_PRED,
    WS_RM,
    X_B,
    X_Q,
    X_QI,
    dcm,
    realign,
    rejected,
    rotvec_between,
    skew_H,
    update3,
)
from .base import KernelInputs, MeasurementModel, per_sample_std, per_sample_vectors

# ---- what the direct vector observation owns of the filter: two instances, each with its
# own configuration, state, flags, innovation and NIS slots and input columns (the second for
# a second reference vector in the same run: gravity and the magnetic field, say) ----
#: Direct vector observations one run fuses (each a column set of its own).
MAX_VECTORS = 2
(C_ITER,  # iterations of the first direct-vector update (>= 1)
 C_ITER2,  # of the second
 ) = CONFIG.block("vector", "iter iter2", defaults={"iter": 1.0, "iter2": 1.0})
F_VEC_USED = FLAGS.bit("vector", 4, "direct vector observation used")
F_VEC_GATED = FLAGS.bit("vector", 8, "direct vector observation rejected by the NIS gate")
F_VEC2_USED = FLAGS.bit("vector", 268435456, "second direct vector observation used")
F_VEC2_GATED = FLAGS.bit("vector", 536870912,
                         "second direct vector observation rejected by the NIS gate")
I_VEC, NIS_VEC = SLOTS.declare("vector", 3, 3, 1)
I_VEC2, NIS_VEC2 = SLOTS.declare("vector #2", 20, 3, 8)
SLOTS.health_source("vector", F_VEC_USED, F_VEC_GATED, NIS_VEC, white=True)
SLOTS.health_source("vector #2", F_VEC2_USED, F_VEC2_GATED, NIS_VEC2, white=True)
(X_VEC_REJ,  # consecutive rejections of the first direct vector
 X_VEC2_REJ,  # of the second
 ) = STATE.block("vector", "rej rej2")
#: Input columns of each instance: the body vector (an event: NaN where absent), its variance
#: per component, and the reference vector in NED (per run).
COL_VEC_Y = COLUMNS.column("vector", "y", 3, event=True)
COL_VEC_R = COLUMNS.column("vector", "variance", 1, fill=0.0)
COL_VEC_REF = COLUMNS.column("vector", "reference", 3)
COL_VEC2_Y = COLUMNS.column("vector #2", "y", 3, event=True)
COL_VEC2_R = COLUMNS.column("vector #2", "variance", 1, fill=0.0)
COL_VEC2_REF = COLUMNS.column("vector #2", "reference", 3)
#: Per instance: (columns y, variance, reference; iterations slot).
VECTOR_COLUMNS = ((COL_VEC_Y, COL_VEC_R, COL_VEC_REF, C_ITER),
                  (COL_VEC2_Y, COL_VEC2_R, COL_VEC2_REF, C_ITER2))
#: The workspace rows of the iterated update (its observation goes to update3 in the core's
#: shared rows, :func:`~.filter_core.observation_scratch`); the nominal state it changes,
#: ``x[0:X_QI]``, is wider than a row: it takes ``VEC_PRIOR_ROWS``.
VEC_PRIOR_ROWS = -(-X_QI // K.WS_WIDTH)
(WS_VEC_PRIOR,  # the nominal state before the update, x[0:X_QI] (VEC_PRIOR_ROWS rows)
 WS_VEC_R,  # body -> NED (3, 3)
 WS_VEC_D,  # the iterate's error against the prior (n,)
 ) = SCRATCH.rows("vector", f"prior:{VEC_PRIOR_ROWS} R:3 d")
(WS_VEC_P0,  # the covariance before the update (n, n)
 ) = SCRATCH.block("vector", "P0")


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
    max_instances = MAX_VECTORS

    @property
    def label(self) -> str:  # type: ignore[override]
        return (f"{TRUTH_FED} " if self.is_truth else "") + self.name

    @property
    def truth_fed(self) -> bool:  # type: ignore[override]
        return self.is_truth

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        col_y, col_r, col_ref, c_iter = VECTOR_COLUMNS[inputs.instance("vector", MAX_VECTORS)]
        y = per_sample_vectors("VectorObservation.values", self.values, inputs)
        std = per_sample_std(np.asarray(self.std, dtype=float), inputs)
        inputs.put(col_y, y)
        inputs.put(col_r, np.array(std) ** 2)
        if self.reference is not None:
            ref = as_array("VectorObservation.reference", self.reference,
                                      trailing=(3,), ndim=1)
        else:
            ref = np.array([0.0, 0.0, inputs.gravity])
        inputs.put(col_ref, ref, per_run=True)
        inputs.cfg[c_iter] = max(1, int(self.iterations))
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
    reads_accelerometer = True  # a - f: the bias is in f
    max_instances = MAX_VECTORS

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
    max_instances = MAX_VECTORS

    @property
    def label(self) -> str:  # type: ignore[override]
        return f"{TRUTH_FED} thesis pipeline ({self.method}, reference = true attitude)"

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        from ..thesis_array import thesis_observation

        if "y" not in inputs.carry:  # the whole log's, once (not bounded in memory)
            inputs.carry["y"] = thesis_observation(log, self.method, inputs.gravity)[0]
        y = inputs.carry["y"]
        VectorObservation(y, self.std, name=self.label.replace(f"{TRUTH_FED} ", ""),
                          is_truth=True).prepare(log, inputs)


# ---------------------------------------------------------------------------------------
# compiled observation (called by dualarc.estimators.filter_kernel.update_sample)
# ---------------------------------------------------------------------------------------
@K.njit_inline
def update_direct(x, P, n, cfg, y, r, ref, ws, innov, nis, c_iter, i_slot, nis_slot):
    """Iterated EKF update (thesis Eqs 2.66-2.68, Gauss-Newton on the manifold) for
    ``y = A(q) ref``; ``cfg[c_iter]`` iterations (1: plain EKF), its innovation and NIS at
    ``i_slot``, ``nis_slot``.  Gate on the final NIS."""
    H = ws[WS_H]  # a whole block, C-contiguous: update3's one specialisation
    nu = ws[WS_NU][0:3]
    Rm = ws[WS_RM][:, 0:3]
    h = ws[WS_PRED][0:3]
    # the update changes only q, beta, v, ba (x[0:X_QI]), kept row after row (a reshape to
    # one vector would bring its shape check and an exception path into the loop)
    prior = ws[WS_VEC_PRIOR]
    for i in range(X_QI):
        prior[i // K.WS_WIDTH, i % K.WS_WIDTH] = x[i]
    for i in range(3):
        for j in range(3):
            Rm[i, j] = r if i == j else 0.0
    iters = max(1, int(cfg[c_iter]))
    R = ws[WS_VEC_R][:, 0:3]
    d = ws[WS_VEC_D][:n]
    P0 = ws[WS_VEC_P0, :n, :n]
    for i in range(n):
        for j in range(n):
            P0[i, j] = P[i, j]
    ok = False
    for it in range(iters):
        dcm(x[X_Q : X_Q + 4], R)
        for i in range(3):
            h[i] = R[0, i] * ref[0] + R[1, i] * ref[1] + R[2, i] * ref[2]
        skew_H(H, n, h)
        for i in range(3):
            nu[i] = y[i] - h[i]
        if it > 0:
            rotvec_between(prior[0], x, d)  # q and beta are in its first row
            for i in range(3):
                d[3 + i] = x[X_B + i] - prior[0, X_B + i]
            for i in range(6, n):
                d[i] = 0.0
            for i in range(3):
                for j in range(n):
                    nu[i] += H[i, j] * d[j]
            for i in range(n):
                for j in range(n):
                    P[i, j] = P0[i, j]
        for i in range(X_QI):
            x[i] = prior[i // K.WS_WIDTH, i % K.WS_WIDTH]
        ok = update3(x, P, n, H, nu, Rm, 0.0, ws, innov, nis, i_slot, nis_slot, True, 0, 6)
        if not ok:
            break
    gate = cfg[C_GATE]
    if not ok or (gate > 0.0 and not (nis[nis_slot] <= gate)):
        for i in range(X_QI):
            x[i] = prior[i // K.WS_WIDTH, i % K.WS_WIDTH]
        for i in range(n):
            for j in range(n):
                P[i, j] = P0[i, j]
        return False
    return True


@K.njit_inline
def update_vector(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
    """Each direct vector observation ``y = A(q) ref`` of the input row ``o`` (the first
    instance, then the second), with re-alignment after consecutive rejections.  Returns flag
    bits."""
    flags = 0
    for k in range(MAX_VECTORS):
        if k == 0:
            cy, cr, cref, c_iter = COL_VEC_Y, COL_VEC_R, COL_VEC_REF, C_ITER
            i_slot, nis_slot, x_rej = I_VEC, NIS_VEC, X_VEC_REJ
            f_used, f_gated = F_VEC_USED, F_VEC_GATED
        else:
            cy, cr, cref, c_iter = COL_VEC2_Y, COL_VEC2_R, COL_VEC2_REF, C_ITER2
            i_slot, nis_slot, x_rej = I_VEC2, NIS_VEC2, X_VEC2_REJ
            f_used, f_gated = F_VEC2_USED, F_VEC2_GATED
        if not (math.isfinite(o[cy]) and math.isfinite(o[cy + 1])
                and math.isfinite(o[cy + 2])):
            continue
        used = update_direct(x, P, n, cfg, o[cy : cy + 3], o[cr], o[cref : cref + 3], ws,
                             innov, nis, c_iter, i_slot, nis_slot)
        if used:
            flags |= f_used
            x[x_rej] = 0.0
        else:
            flags |= f_gated
            if rejected(x, cfg, x_rej):
                realign(x, P, n, cfg)
                flags |= F_REALIGN
    return flags
