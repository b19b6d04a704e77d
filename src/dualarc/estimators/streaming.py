"""The streaming filter: :func:`dualarc.estimate` one sample (or one chunk) at a time.

::

    import dualarc as da

    f = da.Filter(rate_hz=100.0, frame="FLU")
    for gyr, acc, mag in stream:              # (3,) arrays: rad/s, m/s^2, any unit
        f.update(gyr, acc, mag)
        q, b, s = f.quaternion, f.bias, f.std
    f.finish()                                 # the end of the recording
    record = f.health()

Built on the chunked machinery of :func:`.filter.estimate_to_disk`: each call to
:meth:`StreamingFilter.update` or :meth:`StreamingFilter.update_batch` is a chunk, prepared
by the models with their causal states carried across chunks (``KernelInputs.carry``) and run
through the compiled loop (:func:`.filter_kernel.run`) with the filter state carried (the
loop writes its final state back).  The numbers are those of :func:`.filter.estimate` on the
whole recording (``tests/test_streaming.py``: to 1e-12, sample by sample and in uneven
chunks) under three rules:

* **The screening's look-ahead: a latency of** :attr:`StreamingFilter.lag` **samples**
  (``round(FROZEN_TIME / dt)``, at least 3: 0.2 s).  The input screening of the batch
  estimate looks at both neighbours of a sample (a spike is far from both; a step is near
  one) and decides a frozen or dead stretch once it has lasted 0.2 s, marking it from its
  start.  A sample is therefore processed once ``lag`` newer samples have arrived, and
  :attr:`~StreamingFilter.quaternion` is the estimate at :attr:`~StreamingFilter.time`, that
  many samples behind the newest; :meth:`~StreamingFilter.finish` processes the rest as the
  end of the recording.
* **The start is buffered** until the initial levelling has its window: the median specific
  force over the 0.1 s (at least 3 samples) from the first valid one, as in the batch
  estimate, and every gyro and accelerometer channel has had a finite value (where the
  models' low-passes start).  Until then the filter holds no estimate (``started`` is False,
  the quaternion NaN).
* **Statistics of the whole log are not available**, so they are given or refused: the
  sample interval is ``1 / rate_hz`` (the batch estimate takes the median interval; the
  sample times are ``k / rate_hz``, as ``SensorLog.from_arrays(rate_hz=...)`` sets them);
  the gyro's full-scale plateau of the saturation screening is ``clip_level`` (rad/s; 0, the
  default: not screened; the batch estimate finds it in the log,
  :func:`.filter.clip_level`); and only the models whose inputs are causal and come from
  the IMU alone are supported: :data:`SUPPORTED_MODELS` (:class:`Gravity`,
  :class:`ZeroRate`, :class:`CoordinatedTurn`, :class:`Magnetometer` on the field given to
  ``update``: the defaults of a 6- or 9-axis log); the magnetometer's delay against the
  gyro, which the batch estimate fits over the log's first minute (``Magnetometer.delay``,
  ``"auto"``), is taken as 0: the field is read as it comes, so a 9-axis stream equals the
  batch estimate with ``Magnetometer(delay=0.0)``.  Others are refused with the reason: air
  data (the models use the whole log's median airspeed or mean air-data velocity), GNSS (its
  initial heading and velocity are the first fix's, wherever it lies in the log), direct
  vectors and reference accelerations (whole-log arrays).

With ``models=None`` the models are :func:`.filter.default_models` of a lone IMU, with
:class:`Magnetometer` when the first chunk (the start buffer) holds a field sample; a field
that first arrives later is refused (pass ``models`` with a :class:`Magnetometer`, and give
the field from the first sample).

Cost: the chunk's preparation is Python (the models' ``prepare``), so one ``update`` costs
tens of microseconds; ``update_batch`` amortises it (``benchmarks/bench_streaming.py``).
Memory: the flags of every processed sample (8 bytes each) for :meth:`health`, and the
``lag`` newest raw samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import frames as F
from ..provenance import TRUTH_FED
from ..validation import choice
from . import filter_core as L
from . import filter_kernel as K
from .attitude_estimate import AttitudeEstimate
from .considered import add_tilt_variance, tilt_variance
from .filter import (
    DEFAULT_ACCEL_NOISE,
    FROZEN_TIME,
    MIN_SAMPLES,
    FilterConfig,
    aircraft_suggestion,
    can_start,
    checked_config,
    config_vector,
    default_models,
    gravity_of,
    health_record,
    initial_conditions,
    kernel_columns,
    level_window,
    put_faults,
    screen_block,
)
from .models import (
    CoordinatedTurn,
    Gravity,
    KernelInputs,
    Magnetometer,
    MeasurementModel,
    ZeroRate,
    check_claims,
)

__all__ = ["SUPPORTED_MODELS", "StreamingFilter"]

#: The models the streaming filter runs: their inputs are the IMU's own (gyro, specific force,
#: the magnetometer given to ``update``) and their state is causal, carried across chunks.
SUPPORTED_MODELS: tuple[type[MeasurementModel], ...] = (Gravity, ZeroRate, CoordinatedTurn,
                                                       Magnetometer)


@dataclass
class _Chunk:
    """What the models read from a "log" for one chunk: the metadata and the field."""

    metadata: dict[str, Any]
    magnetometer: np.ndarray | None = None


def _check_models(models: Any) -> tuple[MeasurementModel, ...] | None:
    if models is None:
        return None
    if isinstance(models, MeasurementModel):
        models = (models,)
    models = tuple(models)
    if not models:
        return None
    names = ", ".join(t.__name__ for t in SUPPORTED_MODELS)
    for m in models:
        if type(m) not in SUPPORTED_MODELS:
            raise ValueError(
                f"argument 'models': the streaming filter supports {names} (their inputs are "
                "the IMU's own and their state is causal); got "
                f"{type(m).__name__ if isinstance(m, MeasurementModel) else repr(m)}, which "
                "needs statistics or samples of the whole log (air data: the median airspeed "
                "or mean air-data velocity; GNSS: the first fix; direct vectors: whole-log "
                "arrays): estimate the recording with da.estimate instead")
        if isinstance(m, Magnetometer) and m.values is not None:
            raise ValueError("argument 'models': Magnetometer(values=...) holds a whole log's "
                             "field; the streaming filter takes the field per sample (the "
                             "'mag' of update / update_batch): pass Magnetometer() without "
                             "values")
        if isinstance(m, Magnetometer) and m.delay != "auto" and m.delay != 0.0:
            raise ValueError("argument 'models': Magnetometer(delay=...) reads each field "
                             "sample that much later, which a stream has not yet seen; the "
                             "streaming filter takes the field as it comes (delay 'auto' or "
                             f"0); got delay={m.delay!r}")
    check_claims(models)
    return models


def _vectors(name: str, value: Any, rows: int | None) -> np.ndarray:
    """``value`` as (n, 3) float (``rows`` None: one (3,) sample, returned as (1, 3))."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"argument '{name}' must be numbers; got {type(value).__name__}"
                        ) from None
    if rows is None:
        if v.shape != (3,):
            raise ValueError(f"argument '{name}' must be one sample of shape (3,); got shape "
                             f"{v.shape}")
        return v[None]
    if v.ndim != 2 or v.shape[1] != 3 or (rows >= 0 and v.shape[0] != rows):
        want = "(N, 3)" if rows < 0 else f"({rows}, 3) (as many rows as 'gyr')"
        raise ValueError(f"argument '{name}' must have shape {want}; got shape {v.shape}")
    return v


def _checked_rate(rate_hz: Any) -> float:
    """``rate_hz`` as a float: a finite positive sample rate (not a bool)."""
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        rate = math.nan
    if isinstance(rate_hz, bool) or not (math.isfinite(rate) and rate > 0.0):
        raise ValueError(f"argument 'rate_hz' must be a positive sample rate in Hz; got "
                         f"{rate_hz!r}")
    return rate


def _checked_clip(clip_level: Any) -> float:
    """``clip_level`` as a float: the gyro's finite, non-negative full-scale plateau."""
    try:
        clip = float(clip_level)
    except (TypeError, ValueError):
        clip = math.nan
    if not (math.isfinite(clip) and clip >= 0.0):
        raise ValueError("argument 'clip_level' must be the gyro's full-scale plateau in "
                         f"rad/s (0: none) ; got {clip_level!r}")
    return clip


class StreamingFilter:
    """:func:`dualarc.estimate` sample by sample: ``update(gyr, acc, mag=None)`` with (3,)
    arrays (rad/s, m/s^2 specific force, the field in any unit), or ``update_batch`` with
    (N, 3) chunks; the current ``quaternion``, ``bias`` (rad/s), ``std`` (the error-state
    standard deviations), ``covariance`` and :meth:`health` at any time.  The rules that keep
    it identical to the batch estimate (a latency of :attr:`lag` samples, a buffered start,
    the interval ``1 / rate_hz``, the lone-IMU models): the module's docstring.

    ``rate_hz``: the sample rate (Hz).  ``frame``: the sensor axes as in
    :func:`dualarc.estimate` (``"FRD"``, ``"FLU"``, ``"RFU"`` or ``R_sensor_to_body``);
    ``quaternion`` rotates them into ``output_frame`` (``"NED"``, ``"ENU"``), components in
    ``quaternion_order``; ``bias``, ``std`` and ``covariance`` are body FRD.  ``models``:
    see :data:`SUPPORTED_MODELS` (default: a lone IMU's).  ``config``:
    :class:`~dualarc.estimators.filter.FilterConfig`.  ``clip_level``: the gyro's full-scale
    plateau (rad/s) for the saturation screening (0: none).  ``initial`` (4,) body -> NED
    and ``initial_bias`` (3,) rad/s as in :func:`~dualarc.estimators.filter.estimate`.
    ``metadata``: the log's metadata (``gyro_noise_std``, ``accel_noise_std``,
    ``gravity_m_s2``, ``gyro_sample``, ``vehicle``, ``spec_parameters``, ...).
    """

    def __init__(self, rate_hz: float, *, frame: Any = "FRD", models: Any = None,
                 config: FilterConfig | None = None, output_frame: str = "NED",
                 quaternion_order: str = "wxyz", clip_level: float = 0.0,
                 initial: Any = None, initial_bias: Any = None, **metadata: Any) -> None:
        rate = _checked_rate(rate_hz)
        clip = _checked_clip(clip_level)
        self.rate_hz = rate
        self.dt = 1.0 / rate
        self._R = F.sensor_to_body(frame)
        self._rotate = not F.is_identity(self._R)
        self.frame = frame
        self.output_frame = choice("output_frame", output_frame, tuple(F.NAV_FRAMES))
        self.quaternion_order = choice("quaternion_order", quaternion_order,
                                       F.QUATERNION_ORDERS)
        self.metadata = dict(metadata)
        self._hdr = _Chunk(self.metadata)
        self.config = checked_config(config, self._hdr)
        self.gravity = gravity_of(self._hdr, self.config)
        self.clip_level = clip
        self.lag = max(3, round(FROZEN_TIME / self.dt))
        self._k_level = max(3, round(0.1 / self.dt))
        self._f_std = float(self.metadata.get("accel_noise_std") or DEFAULT_ACCEL_NOISE)
        self._cfg0 = config_vector(self._hdr, self.config, self.dt, self.gravity)
        self.models = _check_models(models)
        self._initial, self._initial_bias = initial, initial_bias
        self._init_buffers()
        self._init_filter()

    def _init_buffers(self) -> None:
        """The buffer of raw samples (body FRD), empty."""
        # raw samples (body FRD) from absolute index self._base on
        self._cap = 256
        self._g = np.empty((self._cap, 3))
        self._a = np.empty((self._cap, 3))
        self._m = np.full((self._cap, 3), np.nan)
        self._base = 0
        self._count = 0  # rows held
        self._has_mag = False
        self._received = 0
        self._done = 0
        self._finished = False

    def _init_filter(self) -> None:
        """The filter's state before its first sample, and what it will report."""
        self._x: np.ndarray | None = None
        self._P: np.ndarray | None = None
        self._carries: list[dict[str, Any]] = []
        self._n = 6
        self._ws = K.workspace()
        self._flags = np.zeros(1024, dtype=np.int64)
        self._nis_sum: dict[tuple[int, int], tuple[float, int]] = {}
        self._status = -1
        self._q = np.full(4, np.nan)
        self._b = np.full(3, np.nan)
        self._std = np.full(6, np.nan)
        self._considered = 0.0
        self.heading_from: str | None = None
        self.labels: list[str] = []
        self.notes: list[str] = []
        self.warnings: list[str] = []
        self.truth_fed = False

    # ------------------------------------------------------------------ input
    def update(self, gyr: Any, acc: Any, mag: Any = None) -> int | None:
        """One sample: ``gyr`` (3,) rad/s, ``acc`` (3,) m/s^2 (specific force), ``mag`` (3,)
        or None (no field sample), in the sensor axes ``frame``; NaN marks a missing value.
        Returns the flag bits of the sample processed by this call (``lag`` samples back),
        or None when none was (the start buffer)."""
        g = _vectors("gyr", gyr, None)
        a = _vectors("acc", acc, None)
        m = None if mag is None else _vectors("mag", mag, None)
        fl = self._append(g, a, m)
        return int(fl[-1]) if fl.size else None

    def update_batch(self, gyr: Any, acc: Any, mag: Any = None) -> np.ndarray:
        """``N`` samples at once (one chunk): ``gyr`` (N, 3) rad/s, ``acc`` (N, 3) m/s^2,
        ``mag`` (N, 3) or None.  Returns the flag bits (M,) of the samples this call
        processed (the ``lag`` newest wait for the next call or :meth:`finish`)."""
        g = _vectors("gyr", gyr, -1)
        a = _vectors("acc", acc, g.shape[0])
        m = None if mag is None else _vectors("mag", mag, g.shape[0])
        return self._append(g, a, m)

    def finish(self) -> np.ndarray:
        """The end of the recording: process the samples still waiting for their look-ahead
        (screened as the last samples of a log are).  Returns their flag bits; later
        updates are refused."""
        if self._finished:
            return np.zeros(0, dtype=np.int64)
        self._finished = True
        return self._process(final=True)

    def _append(self, g: np.ndarray, a: np.ndarray, m: np.ndarray | None) -> np.ndarray:
        if self._finished:
            raise RuntimeError("StreamingFilter: finish() has ended the recording; start a "
                               "new filter for new samples")
        if self._rotate:
            g, a = g @ self._R.T, a @ self._R.T
            if m is not None:
                m = m @ self._R.T
        k = g.shape[0]
        keep = max(0, self._done - self.lag) if self._x is not None else 0
        drop = keep - self._base
        if drop > 0:  # forget what neither the screening nor the start needs
            n = self._count - drop
            for buf in (self._g, self._a, self._m):
                buf[:n] = buf[drop : self._count]
            self._base, self._count = keep, n
        if self._count + k > self._cap:
            self._cap = max(2 * self._cap, self._count + k)
            for name in ("_g", "_a", "_m"):
                old = getattr(self, name)
                new = np.full((self._cap, 3), np.nan)
                new[: self._count] = old[: self._count]
                setattr(self, name, new)
        s = slice(self._count, self._count + k)
        self._g[s], self._a[s] = g, a
        if m is None:
            self._m[s] = np.nan
        else:
            self._m[s] = m
            self._has_mag = True
        self._count += k
        self._received += k
        return self._process(final=False)

    # ------------------------------------------------------------------ chunks
    def _inputs(self, models: tuple[MeasurementModel, ...], s0: int, s1: int,
                carries: list[dict[str, Any]]) -> KernelInputs:
        """The models' inputs of samples ``s0:s1`` (what :func:`.filter.estimate_to_disk`
        prepares for a chunk): screened with ``lag`` samples of context each side."""
        w0, w1 = max(0, s0 - self.lag), min(self._received, s1 + self.lag)
        r0, r1 = w0 - self._base, w1 - self._base
        gyro, f, faults = screen_block(self._g[None, r0:r1], self._a[None, r0:r1], self.lag,
                                       self.clip_level)
        lo, hi = s0 - w0, s1 - w0
        inputs = KernelInputs(b=1, n_samples=s1 - s0, dt=self.dt, gravity=self.gravity,
                              gyro=gyro[:, lo:hi], f=f[:, lo:hi], cfg=self._cfg0.copy(),
                              f_std=self._f_std)
        put_faults(inputs, np.ascontiguousarray(faults[:, lo:hi]))
        mag = self._m[None, r0 + lo : r0 + hi] if self._has_mag else None
        chunk = _Chunk(self.metadata, mag)
        for j, model in enumerate(models):
            inputs.carry = carries[j]
            model.prepare(chunk, inputs)
        inputs.carry = {}
        inputs.notes.append("specific force from 3 accelerometer(s)")
        return inputs

    def _start(self, s1: int, final: bool) -> KernelInputs | None:
        """The first chunk's inputs once the levelling window and every channel are there
        (the state and covariance set from them), else None (keep buffering)."""
        if s1 < MIN_SAMPLES:
            return None
        models = self.models
        if models is None:
            models = default_models(_Chunk(self.metadata, self._m[None, :s1]
                                           if self._has_mag else None))
        if any(isinstance(m, Magnetometer) for m in models) and not (
                self._has_mag and np.any(np.all(np.isfinite(self._m[:s1]), axis=-1)
                                         & (np.abs(self._m[:s1]).sum(axis=-1) > 0.0))):
            raise ValueError("argument 'mag': the models hold a Magnetometer but the start "
                             f"buffer (the first {s1} samples) has no finite, non-zero field "
                             "sample; give the field from the first sample, or leave "
                             "Magnetometer out")
        carries: list[dict[str, Any]] = [{} for _ in models]
        inputs = self._inputs(models, 0, s1, carries)
        k = min(self._k_level, s1) if final else self._k_level
        level = level_window(inputs.f, k)
        first = int(level[1][0])
        if not final and self._initial is None and (first < 0 or first + k > s1):
            return None
        if not final and not can_start(inputs):
            return None
        x0, P0, self.heading_from = initial_conditions(
            _Chunk(self.metadata), inputs, self.config, models, self._initial,
            self._initial_bias, level=level if self._initial is None else None)
        self.models = models
        self._considered = tilt_variance(models, self.config.accel_bias_sigma, self.gravity)
        self._carries = carries
        self._x = np.ascontiguousarray(x0)
        self._P = np.ascontiguousarray(P0)
        self._n = inputs.n_states
        self.labels = list(inputs.labels)
        self.truth_fed = inputs.truth_fed
        self.notes = list(inputs.notes)
        self.warnings = list(inputs.warnings)
        return inputs

    def _process(self, final: bool) -> np.ndarray:
        s0 = self._done
        s1 = self._received if final else self._received - self.lag
        if s1 <= s0:
            return np.zeros(0, dtype=np.int64)
        if self._x is None:
            inputs = self._start(s1, final)
            if inputs is None:
                return np.zeros(0, dtype=np.int64)
        else:
            if self._has_mag and not any(isinstance(m, Magnetometer) for m in self.models):
                self._refuse_late_field(s0, s1)
            inputs = self._inputs(self.models, s0, s1, self._carries)
        if inputs.n_states != self._n:
            raise RuntimeError("the models changed the number of states between chunks")
        return self._run(inputs, s0, s1)

    def _refuse_late_field(self, s0: int, s1: int) -> None:
        r0, r1 = s0 - self._base, s1 - self._base
        if np.any(np.all(np.isfinite(self._m[r0:r1]), axis=-1)):
            raise ValueError("argument 'mag': a magnetometer field arrived after the start, "
                             "but the filter started without a Magnetometer model (none in "
                             "the start buffer); pass models=(..., Magnetometer()) and give "
                             "the field from the first sample")

    def _run(self, inputs: KernelInputs, s0: int, s1: int) -> np.ndarray:
        m, n = s1 - s0, self._n
        assert self._x is not None and self._P is not None
        t = np.arange(max(0, s0 - 1), s1, dtype=float) / self.rate_hz
        dt = np.diff(t)
        if s0 == 0:
            dt = np.concatenate([[0.0], dt])
        columns = kernel_columns(inputs)
        q_out, b_out = np.empty((1, m, 4)), np.empty((1, m, 3))
        v_out = np.empty((1, m if n >= 9 else 0, 3))
        ba_out = np.empty_like(v_out)
        P_out, nis = np.empty((1, m, n, 1)), np.empty((1, m, K.N_NIS))
        fl = np.zeros((1, m), dtype=np.int64)
        st = K.run_batch(self._x, self._P, n, inputs.cfg, dt, inputs.gyro, inputs.f,
                         *columns.runs(slice(None)), True, q_out,
                   b_out, v_out, ba_out, P_out, np.empty((1, 0, K.N_INNOV)), nis, fl,
                   self._ws)
        if self._status < 0 and st[0] >= 0:
            self._status = int(st[0]) + s0
        fl |= inputs.faults
        if s1 > self._flags.size:
            grown = np.zeros(max(2 * self._flags.size, s1), dtype=np.int64)
            grown[: self._done] = self._flags[: self._done]
            self._flags = grown
        self._flags[s0:s1] = fl[0]
        for _, (used, _g, slot, _w) in L.SLOTS.health_sources().items():
            v = nis[0, :, slot]
            sel = np.isfinite(v) & ((fl[0] & used) > 0)
            s_, c_ = self._nis_sum.get((0, slot), (0.0, 0))
            self._nis_sum[(0, slot)] = (s_ + float(v[sel].sum()), c_ + int(sel.sum()))
        self._q = q_out[0, -1].copy()
        self._b = b_out[0, -1].copy()
        var = P_out[0, -1]
        add_tilt_variance(q_out[0, -1], var, self._considered)
        self._std = np.sqrt(np.maximum(var[:, 0], 0.0))
        self._done = s1
        return fl[0].copy()

    # ------------------------------------------------------------------ outputs
    @property
    def started(self) -> bool:
        """Whether the start buffer has been levelled (an estimate exists)."""
        return self._x is not None

    @property
    def samples(self) -> int:
        """Samples processed (the estimate is at the last of them)."""
        return self._done

    @property
    def received(self) -> int:
        """Samples given so far."""
        return self._received

    @property
    def time(self) -> float | None:
        """Time (s, ``k / rate_hz`` from the first sample) of the estimate; None before the
        start."""
        return None if self._done == 0 else (self._done - 1) / self.rate_hz

    @property
    def body_quaternion(self) -> np.ndarray:
        """The filter's attitude, body FRD -> NED, scalar first (4,) (NaN before the start)."""
        return self._q.copy()

    @property
    def quaternion(self) -> np.ndarray:
        """The attitude (4,) rotating ``frame`` sensor vectors into ``output_frame``,
        components in ``quaternion_order`` (the defaults: :attr:`body_quaternion`)."""
        return F.quaternion_to_frames(self._q, self.frame, self.output_frame,
                                      self.quaternion_order)

    @property
    def bias(self) -> np.ndarray:
        """The gyro-bias estimate (3,) rad/s, body FRD."""
        return self._b.copy()

    @property
    def std(self) -> np.ndarray:
        """The error-state standard deviations (n,): attitude (rad), gyro bias (rad/s); the
        attitude's with the considered accelerometer bias (:mod:`.considered`), as
        :func:`.filter.estimate` reports them."""
        return self._std.copy()

    @property
    def covariance(self) -> np.ndarray:
        """The error-state covariance (n, n) (NaN before the start), with the considered
        accelerometer bias as :attr:`std`."""
        if self._P is None:
            return np.full((self._n, self._n), np.nan)
        P = self._P[0].copy()
        add_tilt_variance(self._q, P, self._considered)
        return P

    @property
    def flags(self) -> np.ndarray:
        """The flag bits (M,) of every processed sample (:data:`.filter_core.FLAGS`)."""
        return self._flags[: self._done].copy()

    def health(self) -> dict[str, Any]:
        """The health record of the samples processed so far
        (:func:`~dualarc.estimators.filter.health_record`, as the batch estimate's)."""
        n = self._done
        flags = self._flags[None, :n]
        proxy = AttitudeEstimate(
            time=np.arange(n, dtype=float) / self.rate_hz, quaternion=np.empty((1, 0, 4)),
            euler=np.empty((1, 0, 3)), bias=np.empty((1, 0, 3)), velocity=None,
            covariance=None, std=np.empty((1, 0, self._n)), innovations=None,
            nis=np.empty((1, 0, K.N_NIS)), flags=flags,
            status=np.array([self._status], dtype=np.int64), label=self.label, metadata={})
        warnings = list(self.warnings)
        if self.models:
            warnings += aircraft_suggestion(self.models, flags, self.dt)
        return health_record(proxy, self.dt, nis_sums=self._nis_sum, warnings=warnings)

    @property
    def label(self) -> str:
        text = " + ".join(self.labels)
        return f"filter: {TRUTH_FED} {text}" if self.truth_fed else f"filter: {text}"
