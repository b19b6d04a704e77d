"""The shared core of the compiled filter (:mod:`.filter_kernel`) and of its measurement models
(:mod:`.models`): the packed state, configuration, flag and innovation layouts, the small
allocation-free helpers (rotation matrix, quaternion increments, 3x3 inverse), and the one
generic gated Joseph-form update :func:`update3` that every model hands its observation
(innovation ``nu``, Jacobian ``H``, noise ``Rm``, gate) to.

Error state (body-frame attitude error, right-multiplicative)::

    dx = [dalpha (3, rad, body), dbeta (3, rad/s, gyro bias), dv (3, m/s, NED), dba (3, m/s^2,
          accelerometer bias, body)]

``n`` = 6 (attitude + gyro bias), 9 (+ velocity) or 12 (+ accelerometer bias, or wind).  True
attitude ``q = q_hat (x) [1, dalpha/2]``, ``beta = beta_hat + dbeta``, ``v = v_hat + dv``,
``ba = ba_hat + dba``; true rate ``w = w_meas - beta``, true specific force ``f = f_meas - ba``.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .._jit import drop_stale_caches
from .._jit import njit as _njit

_HERE = Path(__file__).resolve().parent
#: The compiled family whose functions call one another across modules: their numba caches
#: are kept or dropped together (:func:`dualarc._jit.drop_stale_caches`).
KERNEL_SOURCES = [_HERE / "filter_core.py", _HERE / "filter_kernel.py",
                  *sorted((_HERE / "models").glob("*.py"))]
drop_stale_caches("filter-kernels", KERNEL_SOURCES)


def njit(func):
    """``numba.njit`` for the kernel's per-sample functions: numpy's error model (a float
    division by zero gives inf or NaN, which the kernel checks itself, instead of an exception
    check on every division) and no reference counting (``_nrt=False``: these functions never
    allocate; with it, every array argument and every view of the scratch space cost an
    indirect incref/decref call per sample, about 20 ns each, more than the arithmetic)."""
    return _njit(error_model="numpy", _nrt=False, unliteral=True)(func)


def njit_inline(func):
    """:func:`njit` for a measurement model's per-sample update, inlined into the loop at
    numba's IR level (``inline="always"``): called as a separate function from another module
    it costs its arguments (every scratch view) and the optimiser's view across the updates
    (about 30 % of the loop's time, measured on 200,000 samples)."""
    return _njit(error_model="numpy", _nrt=False, inline="always")(func)


def njit_alloc(func):
    """``numba.njit`` for the functions that allocate (the batch loop); without the GIL, so
    that threads run slices of a batch on every core."""
    return _njit(error_model="numpy", nogil=True)(func)


def compose_sample(name: str, context: Callable, begin: Callable, updates: tuple,
                   end: Callable) -> Callable:
    """The compiled function ``name(*SAMPLE_ARGS)`` of one sample's updates: ``ctx =
    context(ws)``, ``flags = begin(*SAMPLE_ARGS, ctx)``, then each of ``updates`` (the models'
    compiled updates, each taking :data:`UPDATE_ARGS`) in order, their flag bits ORed into
    ``flags``, and ``return end(*SAMPLE_ARGS, ctx, flags)``.  ``context``, ``begin`` and
    ``end`` are the caller's (inlined, as the updates).

    Its source is generated, one call per update: numba inlines a call (and so keeps the
    arguments, the scratch views, free) only to a function named in the source; a loop over
    a tuple of compiled functions (``literal_unroll``) does not compile for a tuple of
    distinct functions, and a tuple of first-class functions compiles to calls through
    pointers, three times slower than the inlined calls in a small test of 9 such updates.
    The updates are called from this function itself, not from a function it inlines: each
    level of inlining runs numba's untyped passes over everything below it again (the
    updates in an inlined function of their own made the loop's cold compile 48-50 s of CPU
    time instead of 39 on a 2-core KVM guest).  Not cached on its own (it has no
    file): it is compiled into its callers, whose caches the family's stamp covers
    (:data:`KERNEL_SOURCES`, the registry's module included)."""
    for update in updates:
        py = getattr(update, "py_func", update)
        params = tuple(inspect.signature(py).parameters)
        if params != UPDATE_ARGS:
            raise TypeError(f"compose_sample: a model's update must take {UPDATE_ARGS}; "
                            f"{py.__module__}.{py.__qualname__} takes {params}")
    args, uargs = ", ".join(SAMPLE_ARGS), ", ".join(UPDATE_ARGS)
    src = "\n".join([f"def {name}({args}):",
                     "    ctx = context(ws)",
                     f"    flags = begin({args}, ctx)",
                     *(f"    flags |= update_{i}({uargs})" for i in range(len(updates))),
                     f"    return end({args}, ctx, flags)", ""])
    scope = {"context": context, "begin": begin, "end": end,
             **{f"update_{i}": update for i, update in enumerate(updates)}}
    exec(compile(src, f"<{name}: generated by compose_sample>", "exec"), scope)
    func = scope[name]
    func.__doc__ = (f"One sample's updates: {begin.__name__}, then "
                    f"{', '.join(getattr(u, '__name__', '?') for u in updates)}, then "
                    f"{end.__name__}.")
    return _njit(error_model="numpy", _nrt=False, cache=False)(func)


# ---------------------------------------------------------------------------------------
# layouts: the packed state and configuration vectors are built block by block, each block
# declared by its owner (the core here, each measurement model in its own module); the flags
# and the innovation / NIS slots are the output format, declared by their owners with their
# documented values and checked here
# ---------------------------------------------------------------------------------------
class Layout:
    """Offsets in one packed float vector, given out block by block as owners declare them.

    ``block(owner, "q:4 b:3 nseen")`` returns the offsets of its fields in order (a field
    ``name:k`` takes ``k`` slots, a bare name one) and records their defaults; once the
    compiled loop is built (:mod:`.filter_kernel`) the layout is frozen and :attr:`size` is
    the vector's length."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.size = 0
        self.fields: dict[str, tuple[int, int]] = {}
        self.defaults: dict[int, float] = {}
        self.frozen = False

    def block(self, owner: str, fields: str, defaults: dict[str, float] | None = None
              ) -> tuple[int, ...]:
        if self.frozen:
            raise RuntimeError(f"the {self.what} is frozen (the compiled loop is built): "
                               f"{owner!r} must declare its block when its module is imported")
        out = []
        for item in fields.split():
            name, _, k = item.partition(":")
            key = f"{owner}.{name}"
            if key in self.fields:
                raise ValueError(f"{self.what}: {key} declared twice")
            width = int(k) if k else 1
            self.fields[key] = (self.size, width)
            out.append(self.size)
            self.size += width
        for name, value in (defaults or {}).items():
            self.defaults[self.fields[f"{owner}.{name}"][0]] = float(value)
        return tuple(out)

    def freeze(self) -> int:
        self.frozen = True
        return self.size

    def vector(self) -> np.ndarray:
        """A vector of this layout holding the declared defaults (else 0)."""
        v = np.zeros(self.size)
        for i, value in self.defaults.items():
            v[i] = value
        return v


#: The side of a block of the workspace: the largest error state (n = 12), so that a block
#: holds an n x n matrix and each of its rows an (n,) vector.
WS_WIDTH = 12


class Scratch:
    """The per-run scratch workspace ``ws`` (:func:`.filter_kernel.workspace`): :attr:`size`
    blocks of ``WS_WIDTH x WS_WIDTH`` floats, given out as their users declare them, in the
    module that uses them.  Each declaration returns the index of its span into ``ws``, a
    constant that numba compiles in:

    * ``block(owner, "Phi T")``: whole blocks, an int each: ``ws[Phi]`` is a (WS_WIDTH,
      WS_WIDTH) matrix, C-contiguous (as :func:`update3` wants its ``U``, ``K``, ``KS``),
      ``ws[Phi, :n, :n]`` its n x n corner;
    * ``rows(owner, "R:3 u")``: rows inside a block (a span never crosses blocks; the rows of
      successive declarations fill a block before the next one opens): ``R:3`` three rows,
      the tuple ``(block, slice(row, row + 3))``, ``ws[R]`` a (3, WS_WIDTH) view and
      ``ws[R][:, 0:3]`` a 3 x 3 matrix; a bare ``u`` one row, ``(block, row)``, ``ws[u]`` an
      (WS_WIDTH,) vector, ``ws[u][0:3]`` or ``ws[u][:n]`` the part used.

    A span is its owner's alone unless it is declared ``shared``, with who writes it and who
    reads it: the only spans one part of the kernel hands to another (:attr:`shared`).  Frozen
    with the other layouts once the loop is built; the workspace's size follows from it."""

    def __init__(self) -> None:
        self.what = "scratch workspace"
        self.size = 0
        #: ``"owner.name"`` -> ``(block, first row, rows)``.
        self.fields: dict[str, tuple[int, int, int]] = {}
        #: ``"owner.name"`` -> its index into ``ws`` (the constant its owner holds).
        self.indices: dict[str, int | tuple[int, int | slice]] = {}
        #: ``"owner.name"`` -> who writes and who reads each shared span.
        self.shared: dict[str, str] = {}
        self.frozen = False
        self._open = -1  # the block that rows are given out of, and its next free row
        self._row = WS_WIDTH

    def _declare(self, owner: str, name: str, at: tuple[int, int, int], index: int | tuple,
                 shared: str) -> None:
        if self.frozen:
            raise RuntimeError(f"the {self.what} is frozen (the compiled loop is built): "
                               f"{owner!r} must declare its rows when its module is imported")
        key = f"{owner}.{name}"
        if key in self.fields:
            raise ValueError(f"{self.what}: {key} declared twice")
        self.fields[key], self.indices[key] = at, index
        if shared:
            self.shared[key] = shared

    def block(self, owner: str, names: str, shared: str = "") -> tuple[int, ...]:
        """Whole blocks ``names`` of ``owner``: their indices (``ws[B]``), in order."""
        out = []
        for name in names.split():
            self._declare(owner, name, (self.size, 0, WS_WIDTH), self.size, shared)
            out.append(self.size)
            self.size += 1
        return tuple(out)

    def rows(self, owner: str, fields: str, shared: str = "") -> tuple[tuple, ...]:
        """Spans of rows ``fields`` of ``owner`` (``name:k`` k rows, a bare name one): their
        indices, ``(block, slice(row, row + k))`` or ``(block, row)``, in order."""
        out: list[tuple] = []
        for item in fields.split():
            name, _, k = item.partition(":")
            n_rows = int(k) if k else 1
            if not 1 <= n_rows <= WS_WIDTH:
                raise ValueError(f"{self.what}: {owner}.{name} asks for {n_rows} rows; a span "
                                 f"has 1 to {WS_WIDTH} (a block: Scratch.block)")
            if self._row + n_rows > WS_WIDTH:
                self._open, self._row = self.size, 0
                self.size += 1
            at = (self._open, self._row, n_rows)
            index = (self._open, slice(self._row, self._row + n_rows)) if k else at[:2]
            self._declare(owner, name, at, index, shared)
            out.append(index)
            self._row += n_rows
        return tuple(out)

    def freeze(self) -> int:
        self.frozen = True
        return self.size

    def workspace(self) -> np.ndarray:
        """A zeroed workspace of this layout (once frozen: every span declared)."""
        if not self.frozen:
            raise RuntimeError("the scratch workspace is allocated once its layout is frozen "
                               "(the compiled loop is built: filter_kernel)")
        return np.zeros((self.size, WS_WIDTH, WS_WIDTH))


class FlagTable:
    """The per-sample flag bits: each owner declares its bits with their documented values
    (an output format: ``est.flags``); a bit given twice is an error."""

    def __init__(self) -> None:
        self.names: dict[int, str] = {}
        self.owners: dict[int, str] = {}

    def bit(self, owner: str, value: int, text: str) -> int:
        if value <= 0 or value & (value - 1):
            raise ValueError(f"flag {text!r} of {owner}: {value} is not a single bit")
        if value in self.names:
            raise ValueError(f"flag bit {value} of {owner} ({text!r}) is already "
                             f"{self.owners[value]}'s ({self.names[value]!r})")
        self.names[value] = text
        self.owners[value] = owner
        return value


class SlotTable:
    """The innovation and NIS slots of each observation (an output format: ``est.nis``,
    ``est.innovations``), declared by their owners, checked to fit and not to overlap, and
    the health record's sources (which flag bits and NIS slot tell of each observation)."""

    def __init__(self) -> None:
        self.innov: dict[str, tuple[int, int]] = {}
        self.nis: dict[str, int] = {}
        self.health: dict[str, tuple[int, int, int, bool]] = {}
        self.fractions: dict[str, tuple[int, int]] = {}
        self.events: dict[str, tuple[int, str]] = {}
        self.frozen = False

    def declare(self, owner: str, innov: int, width: int, nis: int) -> tuple[int, int]:
        """Innovation slots ``innov:innov + width`` and NIS slot ``nis`` of ``owner`` (the
        documented positions in ``est.innovations`` and ``est.nis``; a new observation takes
        the next free ones)."""
        if self.frozen:
            raise RuntimeError(f"the innovation slots are frozen: {owner!r} must declare its "
                               "slots when its module is imported")
        if innov < 0 or width < 1 or nis < 0:
            raise ValueError(f"{owner}: innovation {innov}:{innov + width} or NIS slot {nis} "
                             "invalid")
        for other, (i0, w) in self.innov.items():
            if innov < i0 + w and i0 < innov + width:
                raise ValueError(f"{owner}'s innovation slots overlap {other}'s")
        if nis in self.nis.values():
            raise ValueError(f"{owner}'s NIS slot {nis} is taken")
        self.innov[owner], self.nis[owner] = (innov, width), nis
        return innov, nis

    def freeze(self) -> tuple[int, int]:
        """``(N_INNOV, N_NIS)``: the slots every observation declared, checked contiguous."""
        self.frozen = True
        n_innov = max((i + w for i, w in self.innov.values()), default=0)
        n_nis = max(self.nis.values(), default=-1) + 1
        covered = sorted(self.innov.values())
        at = 0
        for i, w in covered:
            if i != at:
                raise ValueError(f"innovation slots {at}:{i} are declared by no observation")
            at = i + w
        if sorted(self.nis.values()) != list(range(n_nis)):
            raise ValueError(f"NIS slots {sorted(self.nis.values())} leave a gap")
        return n_innov, n_nis

    def health_source(self, name: str, used: int, gated: int, nis: int, white: bool) -> None:
        """A source of the health record: its used and gated flag bits, its NIS slot, and
        whether its noise is white (the chi-square band applies to its mean NIS)."""
        self.health[name] = (used, gated, nis, white)

    def health_fraction(self, key: str, bit: int, when: int = 0) -> None:
        """A per-run fraction of the health record: the share of samples with ``bit``,
        recorded when a sample has any of the bits ``when`` (0: always)."""
        self.fractions[key] = (bit, when)

    def health_event(self, key: str, bit: int, reason: str) -> None:
        """A per-run event of the health record: the samples with ``bit`` are counted, the
        times of the first sample and of each episode's start recorded under ``key``, and the
        verdict degraded with ``reason`` (and the time of the first sample)."""
        self.events[key] = (bit, reason)

    def health_sources(self) -> dict[str, tuple[int, int, int, bool]]:
        """The health record's sources in the order of their NIS slots."""
        return dict(sorted(self.health.items(), key=lambda kv: kv[1][2]))


STATE = Layout("packed nominal state")
CONFIG = Layout("configuration vector")
#: The scratch workspace ``ws``: the core's spans declared here and in :mod:`.filter_kernel`,
#: each model's in its own module.
SCRATCH = Scratch()
FLAGS = FlagTable()
#: The observations' innovation and NIS slots (their totals, ``N_INNOV`` and ``N_NIS``, are
#: known once every model has declared its own: :mod:`.filter_kernel`).
SLOTS = SlotTable()

# ---- the core's state: the nominal estimate, the gyro-integrated frame and its low-pass of
# the specific force (which runs whatever the models: a pass-through until Gravity sets its
# coefficients), the previous samples, the covariance step's accumulators ----
(X_Q,  # quaternion body -> NED (4)
 X_B,  # gyro bias (3)
 X_V,  # NED velocity (3)
 X_BA,  # accelerometer bias (3), or the NED wind when cfg[C_WIND] = 1
 X_QI,  # gyro-integrated quaternion (4)
 X_LP,  # low-pass state of the specific force in that frame: 2 per axis (6)
 X_LPY,  # its output (3)
 X_GP,  # previous gyro sample (3)
 X_FP,  # previous specific-force sample (3)
 X_NSEEN,  # samples seen
 X_NREAL,  # re-alignments so far
 X_AW,  # since the last covariance step: sum of (w - beta_hat) dt (3)
 X_AF,  # sum of (f - ba_hat) dt (3)
 X_ADT,  # elapsed time
 X_AG,  # sum of the raw gyro samples (3), for the zero-rate update
 X_AN,  # number of raw gyro samples summed
 X_WM,  # the gyro's recent mean rate (3, rad/s; exponential, over cfg[C_HOLD_TAU])
 X_WV,  # and its recent variance about it (3, (rad/s)^2; 0: not started)
 X_HOLD,  # time the gyro has been held so far (s; 0 while it reads)
 X_HOLDQ,  # attitude variance that holding added since the last covariance step (3, rad^2)
 ) = STATE.block("core", "q:4 b:3 v:3 ba:3 qi:4 lp:6 lpy:3 gp:3 fp:3 nseen nreal aw:3 "
                         "af:3 adt ag:3 an wm:3 wv:3 hold holdq:3")

# ---- the core's configuration ----
(C_SV2,  # gyro angle random walk sigma_v^2 (rad^2/s)
 C_SU2,  # gyro bias random walk sigma_u^2 (rad^2/s^3)
 C_SA2,  # velocity random walk (accelerometer white noise) PSD (m^2/s^3)
 C_SBA2,  # accelerometer bias random walk PSD (m^2/s^5)
 C_G,  # local gravity (m/s^2)
 C_GYRO_MEAN,  # 0 instantaneous, 1 interval mean
 C_LP_B0,  # low-pass coefficients (Butterworth, 2nd order; a pass-through by default)
 C_LP_B1,
 C_LP_B2,
 C_LP_A1,
 C_LP_A2,
 C_GATE,  # chi-square(3) gate (0: off)
 C_REST_R,  # the gyro's white-noise variance per sample ((rad/s)^2; the zero-rate update's)
 C_P0_BIAS,  # cap of the gyro-bias variance ((rad/s)^2)
 C_BIAS_CLIP,  # |beta_hat| clip (rad/s)
 C_MAX_REJ,  # span of consecutive rejections before re-alignment (samples; 0: never)
 C_P0_ATT,  # attitude variance restored at a re-alignment (rad^2)
 C_SF2,  # gyro scale-factor uncertainty squared (per unit rate), attitude process noise
 C_SF_T,  # its correlation time (s)
 C_P0_VEL,  # velocity variance restored at a re-alignment ((m/s)^2)
 C_P0_BA,  # cap of the accelerometer-bias variance ((m/s^2)^2)
 C_WIND,  # 1: states 9:12 are the NED wind (Gauss-Markov), not the accelerometer bias
 C_WIND_TAU,  # correlation time of the wind (s)
 C_DT,  # nominal sample interval (s): the per-sample variances are for it
 C_UPD_DT,  # interval of the covariance steps and dense updates (s; <= dt: every sample)
 C_TILT_ONLY,  # 1: gravity, turn and zero-rate updates never correct the heading (VQF's
 #: decoupling of tilt and heading: their gain's projection on the body vertical removed)
 C_HOLD_A,  # weight of a new gyro sample in the recent mean and variance of the rate
 #: (1 - exp(-dt / held_rate_time); 0: a held rate adds no attitude variance)
 C_RESET,  # 1: the covariance follows the error-state reset of each sample's corrections
 ) = CONFIG.block("core", "sv2 su2 sa2 sba2 g gyro_mean lp_b0 lp_b1 lp_b2 lp_a1 lp_a2 gate "
                          "rest_r p0_bias bias_clip max_rej p0_att sf2 sf_t p0_vel p0_ba wind "
                          "wind_tau dt upd_dt tilt_only hold_a reset",
                 defaults={"lp_b0": 1.0, "reset": 1.0})

# ---- the core's flags (the models declare theirs in their own modules) ----
F_GYRO_HELD = FLAGS.bit("core", 256, "gyro sample missing: last one held")
F_REALIGN = FLAGS.bit("core", 512,
                      "re-alignment after consecutive rejections (covariance inflated)")
F_BIAS_CLIPPED = FLAGS.bit("core", 1024, "gyro bias estimate clipped")
F_ACC_MISSING = FLAGS.bit("core", 2048, "accelerometer sample missing")
F_FAILED = FLAGS.bit("core", 4096, "filter failed (non-finite state or covariance)")
# input faults, set before the loop by dualarc.estimators.filter (the kernel skips the input)
F_GYRO_FROZEN = FLAGS.bit("core", 8192,
                          "gyro frozen (identical samples): the last good rate is held")
F_GYRO_SATURATED = FLAGS.bit("core", 16384, "gyro at its full-scale plateau")
F_ACC_OUTLIER = FLAGS.bit("core", 32768, "accelerometer outlier (spike): sample skipped")
F_ACC_FROZEN = FLAGS.bit("core", 65536, "accelerometer frozen or dead: sample skipped")
F_TIME_GAP = FLAGS.bit("core", 131072, "gap in time (more than 5 sample intervals)")
F_GYRO_SPIKE = FLAGS.bit("core", 8388608,
                         "gyro spike (far from both neighbours): the last good rate is held")
#: Every flag bit's meaning (the core's and the models', once the models are imported).
FLAG_NAMES = FLAGS.names


class ColumnTable:
    """The per-sample inputs of the measurement models: one row ``o`` per sample, each model's
    columns at the offsets it declares (``column(owner, name, width, fill)``), filled by the
    model's ``prepare`` (:meth:`~.models.base.KernelInputs.put`) and read by its compiled
    update.  A column no model fills holds its ``fill`` (NaN: no observation).  Columns that
    vary per sample travel as one dense (B, N, k) array; the others once per run (B, C).  An
    ``event`` column's observation is due at its own samples (a GNSS fix): a finite value
    there triggers a covariance step at once."""

    def __init__(self) -> None:
        self.size = 0
        self.columns: dict[str, tuple[int, int]] = {}
        self.fills: list[float] = []
        self.events: list[int] = []
        self.frozen = False

    def column(self, owner: str, name: str, width: int = 1, fill: float = math.nan,
               event: bool = False) -> int:
        if self.frozen:
            raise RuntimeError(f"the input columns are frozen: {owner!r} must declare its "
                               "columns when its module is imported")
        key = f"{owner}.{name}"
        if key in self.columns:
            raise ValueError(f"input column {key} declared twice")
        at = self.size
        self.columns[key] = (at, width)
        self.fills += [float(fill)] * width
        if event:
            self.events.append(at)
        self.size += width
        return at

    def width(self, at: int) -> int:
        for start, width in self.columns.values():
            if start == at:
                return width
        raise KeyError(f"no input column starts at {at}")

    def freeze(self) -> int:
        self.frozen = True
        return self.size

    def held_row(self) -> np.ndarray:
        """Every column at its fill value."""
        return np.array(self.fills, dtype=float)


COLUMNS = ColumnTable()
#: The core's input column: 1 where the screening found the gyro at its full-scale plateau
#: (the reading is kept, but the true rate may lie beyond it: the filter treats the rate as
#: held for its uncertainty, filter_kernel.hold_rate).
COL_GYRO_SAT = COLUMNS.column("core", "gyro saturated", 1, fill=0.0)

#: The sample's context ``ctx``: the values of one sample that the models' updates share, a
#: row of the workspace (:data:`WS_CTX`).  Every slot starts the sample at 0;
#: :func:`.filter_kernel.begin_sample` fills the core's before the updates run, and a model
#: may declare a slot of its own that it writes for the core steps or the models after it
#: (gravity's lag matrix computed).
CONTEXT = Layout("sample context")
(CTX_DUE,  # 1: a covariance step just happened (the dense observations update)
 CTX_DT,  # this sample's time step dt_k (s)
 CTX_DT_UPD,  # the time that covariance step covered (s)
 CTX_SCALE,  # the dense observations' variance scale, cfg[C_DT] / dt_upd (1 when not due)
 CTX_F_OK,  # 1: the specific-force sample is finite
 CTX_REST,  # 1: the zero-rate update was applied this sample (written by it; the gravity
 #: update, which runs after it, reads it)
 ) = CONTEXT.block("core", "due dt dt_upd scale f_ok rest")
#: The workspace row that holds the sample's context (``ctx = ws[WS_CTX]``; at most
#: ``WS_WIDTH`` slots, checked when the kernel is built).
(WS_CTX,) = SCRATCH.rows("context", "ctx", shared="the sample's context (CONTEXT): "
                         "filter_kernel.begin_sample fills it, every model's update reads it "
                         "and may write its own slot for what runs after it")

#: The arguments of every measurement model's compiled update, in order: the filter (``x``,
#: ``P``, ``n``, ``cfg``), the sample (the gyro and specific-force readings, the input row
#: ``o``), the scratch and outputs (``ws``, ``innov``, ``nis``) and the sample's context
#: ``ctx`` (:data:`CONTEXT`).  An update returns its flag bits.
UPDATE_ARGS = ("x", "P", "n", "cfg", "gyro", "f_meas", "o", "ws", "innov", "nis", "ctx")
#: The arguments of the function of one sample's updates (:func:`compose_sample`,
#: :data:`.filter_kernel.update_sample`): the filter, the sample (with its time step
#: ``dt_k``), the scratch and outputs, whether a covariance step just happened (``due``) and
#: the time it covered (``dt_upd``).
SAMPLE_ARGS = ("x", "P", "n", "cfg", "gyro", "f_meas", "dt_k", "o", "ws", "innov", "nis", "due",
               "dt_upd")



@njit
def dcm(q, R):
    """Body -> NED matrix ``R(q)`` into ``R`` (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R[0, 0] = w * w + x * x - y * y - z * z
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = w * w - x * x + y * y - z * z
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = w * w - x * x - y * y + z * z


@njit
def quat_step(x, i0, ax, ay, az):
    """``q <- q (x) exp([0, a/2])`` for the quaternion at ``x[i0:i0+4]``, renormalised."""
    ang = math.sqrt(ax * ax + ay * ay + az * az)
    half = 0.5 * ang
    k = 0.5 - ang * ang / 48.0 if ang < 1e-4 else math.sin(half) / ang
    pw = math.cos(half)
    quat_mul_inc(x, i0, pw, k * ax, k * ay, k * az)


@njit
def quat_mul_inc(x, i0, pw, px, py, pz):
    """``q <- q (x) [pw, px, py, pz]`` at ``x[i0:i0+4]``, renormalised."""
    w, qx, qy, qz = x[i0], x[i0 + 1], x[i0 + 2], x[i0 + 3]
    nw = w * pw - qx * px - qy * py - qz * pz
    nx = w * px + qx * pw + qy * pz - qz * py
    ny = w * py - qx * pz + qy * pw + qz * px
    nz = w * pz + qx * py - qy * px + qz * pw
    nq = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    x[i0] = nw / nq
    x[i0 + 1] = nx / nq
    x[i0 + 2] = ny / nq
    x[i0 + 3] = nz / nq


# ---- the workspace of the observations and of the generic updates ----
_OBS_SHARED = ("a model's observation (observation_scratch): each model's update writes it and "
               "hands it to update3; the updates run one after another, so they all use the "
               "same rows, and gravity's low-pass shift after the updates computes its h there")
(WS_H,  # the Jacobian H (its rows 0:3, columns :n)
 ) = SCRATCH.block("observation", "H", shared=_OBS_SHARED)
(WS_PRED,  # the predicted h (3,)
 WS_NU,  # the innovation nu (3,)
 WS_RM,  # its noise Rm (3, 3)
 ) = SCRATCH.rows("observation", "h nu Rm:3", shared=_OBS_SHARED)
(WS_K,) = SCRATCH.block("update3", "K",
                        shared="the gain K (n, 3) of the last update3: update3_correction "
                               "reads it (the bias observation's summed corrections)")
(WS_CROSS,) = SCRATCH.block("update3", "M",
                            shared="the cross-covariance M (n, 3) of update3 with cross: the "
                                   "zero-rate update writes it before its update3, and its "
                                   "rotation a in column 3 (update3 reads columns 0:3)")
(WS_U,  # U = H P (its rows 0:3)
 WS_KS,  # K S (n, 3)
 ) = SCRATCH.block("update3", "U KS")
(WS_S,) = SCRATCH.rows("update3", "S:3",
                       shared="the innovation covariance S of the last update3: gravity's "
                              "persistence test reads it after its update")
(WS_SI,  # S^-1 (3, 3)
 WS_DX,  # the correction K nu (n,), of update3 and apply_scalar_gain
 ) = SCRATCH.rows("update3", "Si:3 dx")
(WS_U1,  # U = H P (n,)
 WS_K1,  # the gain (n,)
 ) = SCRATCH.rows("update1", "U Kg")


@njit_inline
def observation_scratch(ws):
    """The scratch of a model's observation, views of the workspace ``ws``: ``H`` (its rows
    0:3, columns :n; a whole block, C-contiguous, as :func:`update3` wants it), the predicted
    ``h`` (3,), the innovation ``nu`` (3,) and the noise ``Rm`` (3, 3)."""
    return ws[WS_H], ws[WS_PRED][0:3], ws[WS_NU][0:3], ws[WS_RM][:, 0:3]


@njit
def inv3(S, Si):
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, i = S[2, 0], S[2, 1], S[2, 2]
    A = e * i - f * h
    B = -(d * i - f * g)
    C = d * h - e * g
    det = a * A + b * B + c * C
    if not (det > 0.0 or det < 0.0) or not math.isfinite(det):
        return False
    Si[0, 0] = A / det
    Si[1, 0] = B / det
    Si[2, 0] = C / det
    Si[0, 1] = -(b * i - c * h) / det
    Si[1, 1] = (a * i - c * g) / det
    Si[2, 1] = -(a * h - b * g) / det
    Si[0, 2] = (b * f - c * e) / det
    Si[1, 2] = -(a * f - c * d) / det
    Si[2, 2] = (a * e - b * d) / det
    return True


@njit
def update3(x, P, n, H, nu, Rm, gate, ws, innov, nis, slot, nis_slot, apply, c0=0, c1=-1,
            tilt_only=False, cross=False):
    """Kalman update with a 3-dimensional innovation ``nu`` and model ``H`` (3, n) whose
    non-zero columns are ``c0:c1`` (``c1 = -1``: all ``n``).

    Joseph form ``P = (I - K H) P (I - K H)^T + K R K^T``, expanded as ``P - K U - U^T K^T +
    K S K^T`` with ``U = H P`` and ``S = H P H^T + R`` (the same sum term by term; it costs
    ``9 n^2 / 2`` instead of ``2 n^3``; it stays symmetric positive semi-definite for any gain).
    ``cross``: the observation's noise is correlated with the state's error, ``M = E[e v^T]``
    (n, 3) in ``ws[WS_CROSS, :n, 0:3]`` (an observation that reads the same sensor samples
    the propagation integrated): then ``U = H P + M^T`` and ``S = H P H^T + R + H M + M^T
    H^T``, the innovation's covariance with the state and its own (Simon, *Optimal State
    Estimation*, 2006, sec. 7.1), and the same expanded form is the exact covariance of
    ``e - K nu`` for any gain.
    Gated when ``gate > 0`` and NIS > gate: nothing changes.  With ``apply`` the correction
    ``dx = K nu`` is applied to the nominal state.  Returns True if used."""
    if c1 < 0:
        c1 = n
    # U, K and KS are whole blocks of the workspace (C-contiguous WS_WIDTH x WS_WIDTH, of
    # which rows or columns :n are used): a view cut to n columns has run-time strides, and
    # the loops below were about 10 % slower on it (measured per update3 call, n = 6)
    U = ws[WS_U]
    for r in range(3):
        for j in range(n):
            v = 0.0
            for k in range(c0, c1):
                v += H[r, k] * P[k, j]
            U[r, j] = v
    S = ws[WS_S][:, 0:3]
    Si = ws[WS_SI][:, 0:3]
    for r in range(3):
        for c in range(3):
            v = Rm[r, c]
            for k in range(c0, c1):
                v += U[r, k] * H[c, k]
            S[r, c] = v
    if cross:
        add_cross_covariance(U, S, H, ws[WS_CROSS, :n, 0:3], n, c0, c1)
    for i in range(3):
        innov[slot + i] = nu[i]
    if not inv3(S, Si):
        nis[nis_slot] = math.nan
        return False
    v = 0.0
    for r in range(3):
        for c in range(3):
            v += nu[r] * Si[r, c] * nu[c]
    nis[nis_slot] = v
    if gate > 0.0 and not (v <= gate):
        return False
    K = ws[WS_K]
    for i in range(n):
        for c in range(3):
            K[i, c] = U[0, i] * Si[0, c] + U[1, i] * Si[1, c] + U[2, i] * Si[2, c]
    if tilt_only:
        remove_heading_gain(K, x)
    KS = ws[WS_KS]
    for i in range(n):
        for c in range(3):
            KS[i, c] = K[i, 0] * S[0, c] + K[i, 1] * S[1, c] + K[i, 2] * S[2, c]
    for i in range(n):
        for j in range(i, n):
            v = (P[i, j] - (K[i, 0] * U[0, j] + K[i, 1] * U[1, j] + K[i, 2] * U[2, j])
                 - (U[0, i] * K[j, 0] + U[1, i] * K[j, 1] + U[2, i] * K[j, 2])
                 + KS[i, 0] * K[j, 0] + KS[i, 1] * K[j, 1] + KS[i, 2] * K[j, 2])
            P[i, j] = v
            P[j, i] = v
    if apply:
        dx = ws[WS_DX][:n]
        for i in range(n):
            dx[i] = K[i, 0] * nu[0] + K[i, 1] * nu[1] + K[i, 2] * nu[2]
        apply_dx(x, dx, n)
    return True


@njit
def add_cross_covariance(U, S, H, M, n, c0, c1):
    """``S += H M + M^T H^T`` and then ``U += M^T``: :func:`update3` with ``cross``."""
    for r in range(3):
        for c in range(3):
            v = 0.0
            for k in range(c0, c1):
                v += H[r, k] * M[k, c] + M[k, r] * H[c, k]
            S[r, c] += v
    for r in range(3):
        for j in range(n):
            U[r, j] += M[j, r]


@njit
def update3_correction(ws, nu, n, dx):
    """The correction ``dx = K nu`` (n,) of the last :func:`update3` made without ``apply``
    (its gain ``K`` is left in ``ws[WS_K, :n, 0:3]``), as :func:`update3` computes it:
    for a model that fuses several observations of additive states before applying the sum of
    their corrections once (:func:`apply_dx`), which makes the result independent of their
    order."""
    K = ws[WS_K, :n, 0:3]
    for i in range(n):
        dx[i] = K[i, 0] * nu[0] + K[i, 1] * nu[1] + K[i, 2] * nu[2]


@njit
def update1(x, P, n, H, nu, r, gate, ws, innov, nis, slot, nis_slot):
    """Kalman update with a scalar innovation ``nu``, model row ``H`` (n,) and variance ``r``
    (the scalar twin of :func:`update3`): Joseph form ``P - K U - U^T K^T + K S K^T`` with
    ``U = H P``, ``S = H P H^T + r``, ``K = U^T / S``; gated when ``gate > 0`` and
    ``nu^2 / S > gate``; the correction ``K nu`` is applied to the nominal state.  Returns
    True if used."""
    U = ws[WS_U1][:n]
    for j in range(n):
        v = 0.0
        for k in range(n):
            v += H[k] * P[k, j]
        U[j] = v
    S = r
    for k in range(n):
        S += U[k] * H[k]
    innov[slot] = nu
    if not (S > 0.0) or not math.isfinite(S):
        nis[nis_slot] = math.nan
        return False
    v = nu * nu / S
    nis[nis_slot] = v
    if gate > 0.0 and not (v <= gate):
        return False
    Kg = ws[WS_K1][:n]
    for i in range(n):
        Kg[i] = U[i] / S
    apply_scalar_gain(x, P, n, Kg, U, S, nu, ws)
    return True


# ---------------------------------------------------------------------------------------
# persistence of an observation's innovations: the test behind the bias adaptation of the
# gravity model and the inconsistent-heading check of the magnetometer
# ---------------------------------------------------------------------------------------
@njit
def persistence_weight(dt_upd, window):
    """Weight ``a`` of a new innovation in the exponential mean of :func:`persistence3`
    over ``window`` s (``1 - exp(-dt_upd / window)``)."""
    return 1.0 - math.exp(-dt_upd / window)


@njit
def persistence3(x, i0, nu, S, a, nis_k, cap, C, Ci):
    """The persistence statistic of a 3-dimensional innovation ``nu`` (covariance ``S``, the
    filter's own; NIS ``nis_k``): ``m = (1 - a) m + a nu`` is the exponential mean of the
    innovations over ``1 / a`` updates and ``C = (1 - a)^2 C + a^2 S`` its covariance, exact
    when the innovations are independent with covariances ``S`` (what a consistent filter's
    are); the statistic ``d = m^T C^-1 m`` is then chi-square with the innovation's degrees
    of freedom at every update, whatever ``S`` did over the window.  A consistent filter's
    innovations average out; a source of error the filter does not model (a bias step the
    bias random walk cannot follow) keeps them on one side and ``d`` grows as the window
    fills.  The state ``x[i0:i0+12]`` (mean, then ``C`` row-major) starts (``x[i0]`` NaN) at
    zero mean and the steady covariance ``a / (2 - a) S``: the past counts as having averaged
    out.  An innovation beyond ``cap`` (the NIS gate) enters at the gate's size, so that no
    single outlier makes a persistent direction.  ``C``, ``Ci``: 3 x 3 scratch.  Returns ``d``
    (0 where ``C`` cannot be inverted)."""
    w = 1.0
    if cap > 0.0 and nis_k > cap:
        w = math.sqrt(cap / nis_k)
    if not math.isfinite(x[i0]):
        c0 = a / (2.0 - a)
        for i in range(3):
            x[i0 + i] = 0.0
            for j in range(3):
                x[i0 + 3 + 3 * i + j] = c0 * S[i, j]
    b = 1.0 - a
    for i in range(3):
        x[i0 + i] = b * x[i0 + i] + a * w * nu[i]
        for j in range(3):
            v = b * b * x[i0 + 3 + 3 * i + j] + a * a * S[i, j]
            x[i0 + 3 + 3 * i + j] = v
            C[i, j] = v
    if not inv3(C, Ci):
        return 0.0
    d = 0.0
    for i in range(3):
        for j in range(3):
            d += x[i0 + i] * Ci[i, j] * x[i0 + j]
    return d


@njit
def persistence1(x, i0, nu, S, a, cap):
    """:func:`persistence3` for a scalar innovation ``nu`` of variance ``S``: the state
    ``x[i0:i0+2]`` (mean, its variance); returns ``m^2 / C`` (chi-square(1))."""
    w = 1.0
    v = nu * nu / S
    if cap > 0.0 and v > cap:
        w = math.sqrt(cap / v)
    if not math.isfinite(x[i0]):
        x[i0] = 0.0
        x[i0 + 1] = a / (2.0 - a) * S
    b = 1.0 - a
    x[i0] = b * x[i0] + a * w * nu
    x[i0 + 1] = b * b * x[i0 + 1] + a * a * S
    if not (x[i0 + 1] > 0.0):
        return 0.0
    return x[i0] * x[i0] / x[i0 + 1]


@njit
def apply_scalar_gain(x, P, n, Kg, U, S, nu, ws):
    """A scalar observation's update with the gain ``Kg`` (n,): Joseph form ``P - K U^T -
    U K^T + K S K^T`` (``U = H P``, ``S`` its innovation variance; right for any gain, so a
    model may restrict its gain first), and the correction ``Kg nu`` applied to the state."""
    for i in range(n):
        for j in range(i, n):
            w = P[i, j] - Kg[i] * U[j] - U[i] * Kg[j] + Kg[i] * S * Kg[j]
            P[i, j] = w
            P[j, i] = w
    dx = ws[WS_DX][:n]
    for i in range(n):
        dx[i] = Kg[i] * nu
    apply_dx(x, dx, n)


@njit
def remove_heading_gain(K, x):
    """Remove from the attitude rows of the gain the correction along the body vertical (the
    third row of ``R(q_hat)``): the observation cannot turn the heading.  The bias rows keep
    theirs: past rotations tell about the bias along today's vertical, and without that a
    tumbling sensor learns its bias far too slowly."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    v0 = 2.0 * (qx * qz - qy * w)
    v1 = 2.0 * (qy * qz + qx * w)
    v2 = w * w - qx * qx - qy * qy + qz * qz
    for c in range(3):
        d = v0 * K[0, c] + v1 * K[1, c] + v2 * K[2, c]
        K[0, c] -= d * v0
        K[1, c] -= d * v1
        K[2, c] -= d * v2


@njit
def reset_covariance(P, n, dx):
    """The covariance of the error after the correction ``dx`` is injected (the error-state
    reset): the nominal attitude turned by ``a = dx[0:3]`` leaves the new error ``G`` times
    the old, ``G = I - [a/2 x]`` on the attitude block (the identity elsewhere), so ``P <- G
    P G^T`` (Sola, *Quaternion kinematics for the error-state Kalman filter*, 2017, sec. 7.2;
    the exact ``exp(-a) (x) exp(e)`` to first order in ``e``)."""
    hx, hy, hz = 0.5 * dx[0], 0.5 * dx[1], 0.5 * dx[2]
    for j in range(n):
        p0, p1, p2 = P[0, j], P[1, j], P[2, j]
        P[0, j] = p0 + hz * p1 - hy * p2
        P[1, j] = p1 - hz * p0 + hx * p2
        P[2, j] = p2 + hy * p0 - hx * p1
    for i in range(n):
        p0, p1, p2 = P[i, 0], P[i, 1], P[i, 2]
        P[i, 0] = p0 + hz * p1 - hy * p2
        P[i, 1] = p1 - hz * p0 + hx * p2
        P[i, 2] = p2 + hy * p0 - hx * p1


@njit
def apply_dx(x, dx, n):
    """Inject the error-state correction into the nominal state (and reset it to zero)."""
    quat_step(x, X_Q, dx[0], dx[1], dx[2])
    for i in range(3):
        x[X_B + i] += dx[3 + i]
        if n >= 9:
            x[X_V + i] += dx[6 + i]
        if n >= 12:
            x[X_BA + i] += dx[9 + i]


@njit
def gravity_h(x, g, h):
    """``h = A(q_hat) [0, 0, g]``, the predicted gravity in body axes (no Jacobian)."""
    w, qx, qy, qz = x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]
    h[0] = g * 2.0 * (qx * qz - qy * w)
    h[1] = g * 2.0 * (qy * qz + qx * w)
    h[2] = g * (w * w - qx * qx - qy * qy + qz * qz)


@njit
def skew_H(H, n, h):
    """``H = [[h x], 0]`` (3, n): the attitude Jacobian of a body vector ``h = A(q) r``."""
    for i in range(3):
        for j in range(n):
            H[i, j] = 0.0
    H[0, 1], H[0, 2] = -h[2], h[1]
    H[1, 0], H[1, 2] = h[2], -h[0]
    H[2, 0], H[2, 1] = -h[1], h[0]


@njit
def gravity_H(x, n, g, H, h):
    """``h = A(q_hat) [0, 0, g]`` and ``H = [[h x], 0]`` for a gravity-vector observation."""
    gravity_h(x, g, h)
    skew_H(H, n, h)


@njit
def lowpass3(x, cfg, a, state, out):
    """Second-order low-pass (transposed direct form II) of the vector ``a`` (3,) in the
    quasi-inertial frame, filter state at ``x[state:state+6]``, output to ``x[out:out+3]``;
    initialised at the steady state of the first sample."""
    b0, b1, b2 = cfg[C_LP_B0], cfg[C_LP_B1], cfg[C_LP_B2]
    a1, a2 = cfg[C_LP_A1], cfg[C_LP_A2]
    for i in range(3):
        s1 = state + 2 * i
        s2 = s1 + 1
        if not math.isfinite(x[s1]):
            # steady state for a constant input a[i]
            x[s1] = a[i] * (1.0 - b0)
            x[s2] = a[i] * (b2 - a2)
        y = b0 * a[i] + x[s1]
        x[s1] = b1 * a[i] - a1 * y + x[s2]
        x[s2] = b2 * a[i] - a2 * y
        x[out + i] = y


@njit
def direction_only(nu, h, g):
    """Remove the innovation component along ``h`` (|h| = g): a direction observation says
    nothing about it (its size is ``g (1 - cos e)`` for an error ``e``: second order, but far
    larger than the noise of a tight observation when ``e`` is large)."""
    c = (nu[0] * h[0] + nu[1] * h[1] + nu[2] * h[2]) / (g * g)
    for i in range(3):
        nu[i] -= c * h[i]


@njit
def relevel(x, h, nu, g):
    """Turn the attitude estimate about the body axis ``h x y`` so that the predicted gravity
    ``h`` points along the observed ``y = h + nu`` (shortest arc; heading kept as far as the
    tilt allows).  Antipodal vectors turn about body x."""
    y0, y1, y2 = h[0] + nu[0], h[1] + nu[1], h[2] + nu[2]
    ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    if not (ny > 0.0):
        return
    y0, y1, y2 = y0 / ny, y1 / ny, y2 / ny
    h0, h1, h2 = h[0] / g, h[1] / g, h[2] / g
    # the correction dq (body frame, q <- q (x) dq) must map the new body gravity direction:
    # A(q dq) g_n = dq^-1 h, so dq rotates y onto h
    ax = y1 * h2 - y2 * h1
    ay = y2 * h0 - y0 * h2
    az = y0 * h1 - y1 * h0
    sn = math.sqrt(ax * ax + ay * ay + az * az)
    cs = y0 * h0 + y1 * h1 + y2 * h2
    ang = math.atan2(sn, cs)
    if sn < 1e-12:
        if cs > 0.0:
            return
        ax, ay, az, sn = 1.0, 0.0, 0.0, 1.0
    k = ang / sn
    quat_step(x, X_Q, ax * k, ay * k, az * k)


@njit
def reset_block(P, n, i0, i1, var):
    """The error states ``i0:i1`` as uncertain as ``var`` each, uncorrelated with everything
    (their rows and columns zeroed, the diagonal set)."""
    for i in range(n):
        for j in range(i0, i1):
            P[i, j] = 0.0
            P[j, i] = 0.0
    for i in range(i0, i1):
        P[i, i] = var


@njit
def rejected(x, cfg, counter):
    """One more rejection in a run of consecutive rejections of an observation:
    ``x[counter]`` holds the sample at which the run started, plus one (0: no run; the model
    sets it to 0 when an observation is used).  True when the run spans ``cfg[C_MAX_REJ]``
    samples (``FilterConfig.max_rejection_time`` over the sample interval; the run then
    starts again): time to re-align.  The span is time, whatever the observation's own rate
    (a 10 Hz GNSS fix rejected for 2 s re-aligns after 2 s, not after 200 fixes)."""
    k = x[X_NSEEN]  # this sample's index (step counts it after the updates)
    if x[counter] < 0.5:
        x[counter] = k + 1.0
    if cfg[C_MAX_REJ] > 0.0 and k + 2.0 - x[counter] >= cfg[C_MAX_REJ]:
        x[counter] = 0.0
        return True
    return False


@njit
def realign(x, P, n, cfg):
    """After consecutive rejections (:func:`rejected`): the attitude covariance back to its
    initial value, decorrelated, so that the next observation is taken; counted.  A model
    re-inflates what else its rejections point at (GNSS: the velocity; gravity: the
    horizontal gyro bias)."""
    reset_block(P, n, 0, 3, cfg[C_P0_ATT])
    x[X_NREAL] += 1.0


@njit
def rotvec_between(xa, xb, out):
    """Rotation vector of ``qa^-1 (x) qb`` (body frame of ``qa``), quaternions at ``X_Q``."""
    a0, a1, a2, a3 = xa[X_Q], xa[X_Q + 1], xa[X_Q + 2], xa[X_Q + 3]
    b0, b1, b2, b3 = xb[X_Q], xb[X_Q + 1], xb[X_Q + 2], xb[X_Q + 3]
    w = a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3
    vx = a0 * b1 - a1 * b0 - a2 * b3 + a3 * b2
    vy = a0 * b2 + a1 * b3 - a2 * b0 - a3 * b1
    vz = a0 * b3 - a1 * b2 + a2 * b1 - a3 * b0
    if w < 0.0:
        w, vx, vy, vz = -w, -vx, -vy, -vz
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    k = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, w) / s
    out[0] = k * vx
    out[1] = k * vy
    out[2] = k * vz
