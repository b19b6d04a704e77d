"""What every measurement model shares: :class:`KernelInputs` (what the models fill in for
the compiled loop), the :class:`MeasurementModel` base with its ``claims``, and the helpers
that turn a user's per-sample values into the inputs' slice."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...sensors.blocks import BlockArray
from ..filter_core import COLUMNS


@dataclass
class KernelInputs:
    """What the models prepare for :func:`.filter_kernel.run` (batch first): the screened
    gyro and specific force, the configuration vector, and each model's input columns
    (:meth:`put`; the columns are declared by the models in their own modules,
    :data:`.filter_core.COLUMNS`)."""

    b: int
    n_samples: int
    dt: float
    gravity: float
    gyro: np.ndarray
    f: np.ndarray
    cfg: np.ndarray
    n_states: int = 6
    #: column offset -> values: (B, N, width) per sample, or (B, width) per run
    columns: dict[int, np.ndarray] = field(default_factory=dict)
    per_run: set[int] = field(default_factory=set)
    labels: list[str] = field(default_factory=list)
    truth_fed: bool = False
    f_std: float = 0.038
    faults: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)
    #: What the user must see (the health record's ``warnings``, printed by the CLI): a
    #: likely frame or sign error, ...
    warnings: list[str] = field(default_factory=list)
    #: A slice of a longer log (:func:`.filter.estimate_to_disk`): the first sample of these
    #: inputs in the log's runs, which runs, and the log's (B, N); ``None``: the whole log.
    start: int = 0
    runs: slice = field(default_factory=lambda: slice(None))
    log_shape: tuple[int, int] | None = None
    #: The preparing model's state carried from the previous slice (its low-passes, detector
    #: counters, hold-offs, statistics of the whole log): empty on the first slice.
    carry: dict[str, Any] = field(default_factory=dict)
    #: Instances of each kind of observation given out so far (:meth:`instance`).
    instances: dict[str, int] = field(default_factory=dict)

    def instance(self, kind: str, limit: int) -> int:
        """The next instance (0, 1, ...) of an observation of ``kind`` that has ``limit``
        column sets (the models prepare in their order: a slice of a long log gives each the
        same instance)."""
        k = self.instances.get(kind, 0)
        if k >= limit:
            raise ValueError(f"more than {limit} observations of kind {kind!r} in one run: "
                             f"the filter has {limit} column set(s) for it")
        self.instances[kind] = k + 1
        return k

    @property
    def b_log(self) -> int:
        """Runs of the whole log."""
        return self.b if self.log_shape is None else self.log_shape[0]

    @property
    def n_log(self) -> int:
        """Samples per run of the whole log."""
        return self.n_samples if self.log_shape is None else self.log_shape[1]

    def part(self, x: np.ndarray) -> np.ndarray:
        """These inputs' slice of a per-sample array of the whole log (B, N, ...) (a view)."""
        if self.log_shape is None:
            return x
        return x[self.runs, self.start : self.start + self.n_samples]

    def put(self, column: int, values: Any, per_run: bool = False) -> None:
        """Fill the input column starting at ``column`` (its declared width ``w``): per
        sample (B, N, w), or (B, N) for one wide; with ``per_run`` once per run, (B, w) or
        (w,) for every run."""
        w = COLUMNS.width(column)
        v = np.asarray(values, dtype=float)
        if per_run:
            v = v.reshape(v.shape[0], w) if v.ndim > 1 else v.reshape(1, w)
            v = np.ascontiguousarray(np.broadcast_to(v, (self.b, w)))
            self.per_run.add(column)
        else:
            if v.ndim == 2 and w == 1:
                v = v[..., None]
            if v.shape != (self.b, self.n_samples, w):
                raise ValueError(f"input column at {column} must have shape "
                                 f"{(self.b, self.n_samples, w)}; got {v.shape}")
            self.per_run.discard(column)
        self.columns[column] = v

    def get(self, column: int) -> np.ndarray | None:
        """The values put in ``column`` (per sample (B, N, w), or per run (B, w)), or None;
        one wide per-sample columns as (B, N)."""
        v = self.columns.get(column)
        if v is not None and column not in self.per_run and v.shape[-1] == 1:
            return v[..., 0]
        return v

    def zeros(self, *trailing: int) -> np.ndarray:
        return np.zeros((self.b, self.n_samples, *trailing))

    def nan(self, *trailing: int) -> np.ndarray:
        return np.full((self.b, self.n_samples, *trailing), np.nan)


class MeasurementModel:
    """Base of the measurement models: ``prepare(log, inputs)`` fills :class:`KernelInputs`;
    ``label`` says what the model observes (``TRUTH-FED`` first when the truth feeds it).

    ``inputs`` may be a slice of the log (``inputs.start``, ``inputs.runs``,
    ``inputs.part(x)``): a model then fills the slice only and keeps whatever its causal
    filters need for the next slice in ``inputs.carry``, so that a log prepared slice by
    slice gives the arrays of one call on the whole log."""

    label = "measurement"
    truth_fed = False
    #: What of the filter this model fills, one owner each (:func:`check_claims`): the
    #: kernel carries one channel per kind of observation, so two models that fill the same
    #: one would overwrite each other.
    claims: tuple[str, ...] = ()
    #: How many models may hold each of these claims in one run (a model kind with that
    #: many column sets: the direct vector and the gyro-bias observation have two each).
    max_instances: int = 1
    #: Whether this model takes the tilt from the accelerometer (an unestimated bias of it
    #: then tilts the estimate by ``b/g``: :mod:`..considered`), and whether it estimates
    #: that bias (then nothing is considered).
    reads_accelerometer: bool = False
    estimates_accel_bias: bool = False

    def prepare(self, log: Any, inputs: KernelInputs) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def available(self, log: Any) -> bool:
        """Whether ``log`` holds what this model needs."""
        return True

    def initial_state(self, x0: np.ndarray) -> None:
        """Set this model's block of the packed initial state ``x0`` (B, NX) (it starts as
        zeros; a model with detector state that must start otherwise says so here)."""


def check_claims(models: tuple[MeasurementModel, ...]) -> None:
    """Refuse models that are not :class:`MeasurementModel` instances, and more models
    filling one part of the filter (:attr:`MeasurementModel.claims`) than it has column sets
    for (:attr:`MeasurementModel.max_instances`, the least of the claimants'), which would
    silently overwrite each other: a third ``VectorObservation`` (two direct vectors per run,
    each its own columns, slots and flags), a third ``BiasObservation`` or ``ArrayRates``
    (two gyro-bias observations per run, likewise), ``AirDataVelocity`` with any direct
    vector (it reports through the first one's slots), ``AirData`` and ``AirDataVelocity``
    (one air-relative velocity, two meanings), ``GnssVelocity`` with accelerometer-bias states and
    ``AirDataVelocity`` (error states 9:12 are one or the other)."""
    owners: dict[str, list[MeasurementModel]] = {}
    for model in models:
        if not isinstance(model, MeasurementModel):
            raise TypeError("measurement models must be MeasurementModel instances (see "
                            f"dualarc.estimators.models); got {model!r}")
        for what in model.claims:
            held = owners.setdefault(what, [])
            limit = min(m.max_instances for m in (*held, model))
            if len(held) >= limit:
                other = held[-1]
                raise ValueError(
                    f"models {type(other).__name__} and {type(model).__name__} both fill the "
                    f"filter's {what}; one run fuses {limit} of it (combine them into one "
                    f"model, or estimate twice); got {other!r} and {model!r}")
            held.append(model)


#: Samples per block of the passes over a whole log (a log's statistics in bounded memory).
BLOCK = 1 << 18


def per_sample_vectors(name: str, values: Any, inputs: KernelInputs,
                        whole: bool = False) -> np.ndarray:
    """``values`` as (B, N, 3): given as (B, N, 3) or, for a single run, (N, 3), for the whole
    log; returns ``inputs``' slice of it (``whole``: all of it).  Values already of the
    slice's shape (a model handing its slice on to another) are taken as they are; a log's
    field read block by block (:class:`~dualarc.sensors.blocks.BlockArray`) stays one (its
    slices are read when taken)."""
    y = values if isinstance(values, BlockArray) else np.asarray(values, dtype=float)
    if y.ndim == 2:
        y = y[None]
    if inputs.log_shape is not None and y.shape == (inputs.b, inputs.n_samples, 3):
        return y
    if y.shape != (inputs.b_log, inputs.n_log, 3):
        raise ValueError(f"{name} must have shape ({inputs.b_log}, {inputs.n_log}, 3) or "
                         f"({inputs.n_log}, 3); got {np.shape(values)}")
    return y if whole else inputs.part(y)


def any_finite(x: np.ndarray) -> bool:
    """Whether ``x`` (B, N, ...) holds a finite value (scanned in blocks)."""
    return any(bool(np.any(np.isfinite(x[:, s0 : s0 + BLOCK])))
               for s0 in range(0, x.shape[1], BLOCK))


def any_field(y: np.ndarray) -> bool:
    """Whether ``y`` (B, N, 3) holds a finite, non-zero row (scanned in blocks)."""
    for s0 in range(0, y.shape[1], BLOCK):
        c = y[:, s0 : s0 + BLOCK]
        if np.any(np.all(np.isfinite(c), axis=-1) & (np.abs(c).sum(axis=-1) > 0.0)):
            return True
    return False


def per_sample_std(std: np.ndarray, inputs: KernelInputs, *trailing: int) -> np.ndarray:
    """A noise std that broadcasts to the whole log (B, N, *trailing), as ``inputs``' slice
    (a view)."""
    if inputs.log_shape is not None and np.ndim(std) >= 2 \
            and np.shape(std)[:2] == (inputs.b, inputs.n_samples):
        return np.broadcast_to(std, (inputs.b, inputs.n_samples, *trailing))
    return inputs.part(np.broadcast_to(std, (inputs.b_log, inputs.n_log, *trailing)))


@functools.lru_cache(maxsize=64)
def scalar_gate(gate3: float) -> float:
    """The chi-square(1) gate of a scalar innovation with the probability of the filter's
    chi-square(3) gate ``gate3`` (``cfg[C_GATE]``; 0: off).  Cached: a long log's chunks and
    the streaming filter's updates ask for the same one each time."""
    if not gate3 > 0.0:
        return 0.0
    from ..chi2 import chi2

    return float(chi2.ppf(chi2.cdf(gate3, 3), 1))


@functools.lru_cache(maxsize=64)
def persistence_threshold(false_alarm: float, dof: int) -> float:
    """The chi-square(``dof``) quantile that a consistent filter's persistence statistic
    (:func:`~dualarc.estimators.filter_core.persistence3`) exceeds with probability
    ``false_alarm`` at a given update.  Cached, as :func:`scalar_gate`."""
    from ..chi2 import chi2

    return float(chi2.isf(false_alarm, dof))
