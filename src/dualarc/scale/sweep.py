r"""Monte Carlo sweeps over study configurations, resumable, on any executor.

A :class:`Sweep` is a base :class:`~dualarc.studies.feasibility.CaseConfig`, the parameters
to vary (``axes``: a full grid; ``points``: an explicit list; both: every point times the
grid), a number of seeded ``runs`` per cell and a ``seed``.  :func:`run_sweep` flies every run
of every cell through :func:`~dualarc.studies.feasibility.run_case` and writes one tidy table,
**one row per run and metric**, with a summary (mean, standard deviation, n and the 95 %
confidence interval of the mean, Student t) per cell and metric.

Seeding
-------
Every run is its own one-run case (``runs=1``) whose seed is drawn from
``SeedSequence(entropy=sweep seed, spawn_key=(cell key words..., run index))``
(:func:`run_seed`), the cell key being a hash of the cell's full configuration.  A run's
numbers therefore depend only on (sweep seed, cell configuration, run index): not on the
order of the cells, on how runs are grouped into blocks, on the number of workers or on the
executor.  (A batched case cannot give that: the turbulence generator's draws depend on the
batch size.)  Cells are statistically independent; estimators are compared *within* a cell,
where every run feeds all the cell's estimators the same truth and sensor logs.

Storage (the store is a folder)
-------------------------------
``manifest.json``
    The sweep's specification, its fingerprint, the block size and the list of cells and
    blocks.  Re-running into the same folder resumes; a different specification is refused.
``blocks/<cell>-<first>-<stop>.csv``
    The rows of one finished block: runs ``first .. stop-1`` of one cell (a block is the whole
    cell unless the cell has more runs than the block size).  Written to a temporary file
    and renamed, so a block file is either complete or absent; an interrupted sweep loses at
    most the blocks that were running.
``results.csv`` (and ``results.parquet`` with ``format="parquet"``, needs ``pyarrow``)
    Every block concatenated in a fixed order (cells as listed, runs ascending): the same
    bytes whatever the executor.
``summary.csv`` (and ``summary.parquet``)
    One row per cell, estimator, quantity and statistic.
``histories/<cell>/run-<index>.npz``
    Only with ``histories=True``: the figure data of each run (truth, sensor log, estimates).

Memory stays bounded: a worker holds one run's time histories at a time and returns only its
metric rows; at most ``window`` blocks are in flight; the final tables and the summary are
built by streaming the block files (the summary keeps one accumulator per cell and metric).

Units: configuration values are SI (``radius`` in m, ``gyro_bias`` in rad/s ...); the table
keeps the study's columns (``gyro_bias_deg_s``, ``bias_slope_deg_s_hr``, metric ``unit``) and
adds ``radius_m``, ``duration_s``, ``cf_tau_s``.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..sensors.errors import PRESETS
from ..studies.feasibility import CaseConfig, run_case
from ..units import INCH
from .executors import Executor, LocalExecutor

__all__ = [
    "BUILTIN_SWEEPS",
    "ROW_COLUMNS",
    "SUMMARY_COLUMNS",
    "SWEEPABLE",
    "Block",
    "Cell",
    "Sweep",
    "SweepResult",
    "TrendTable",
    "arc_count",
    "arc_radius",
    "estimator_mode",
    "load_sweep",
    "read_table",
    "run_block",
    "run_seed",
    "run_sweep",
    "sensor_grade",
    "summarise",
    "summarise_arc_count",
    "summarise_arc_radius",
    "summarise_trend",
    "turbulence_level",
]

#: Format tag of the manifest.
MANIFEST_FORMAT = "dualarc-sweep/1"
#: Default number of runs per block (the unit of work and of storage).
DEFAULT_BLOCK = 20

_FIELD_DEFAULTS = {f.name: f.default for f in fields(CaseConfig)}
#: CaseConfig fields a sweep may vary (``runs`` and ``seed`` belong to the sweep itself;
#: ``keep_data`` is the ``histories`` option).
SWEEPABLE: tuple[str, ...] = tuple(n for n in _FIELD_DEFAULTS
                                   if n not in ("runs", "seed", "keep_data"))

#: Columns of the tidy table (one row per run and metric) and their types.
ROW_COLUMNS: tuple[tuple[str, type], ...] = (
    ("sweep", str), ("cell", str), ("run", int), ("seed", int), ("study", str),
    ("scenario", str), ("phase", str), ("turbulence", bool), ("turbulence_level", str),
    ("sensors", str), ("gyro_bias_deg_s", float), ("bias_slope_deg_s_hr", float),
    ("n_per_arc", int), ("radius_m", float), ("duration_s", float), ("cf_tau_s", float),
    ("plant", str), ("estimator", str), ("truth_fed", bool), ("quantity", str),
    ("statistic", str), ("unit", str), ("value", float), ("label", str),
)
_ROW_NAMES = tuple(n for n, _ in ROW_COLUMNS)
_GROUP_FIELDS = tuple(n for n in _ROW_NAMES if n not in ("run", "seed", "value", "label"))
#: Columns of the summary (one row per cell, estimator, quantity and statistic).
SUMMARY_COLUMNS: tuple[tuple[str, type], ...] = (
    *((n, t) for n, t in ROW_COLUMNS if n in _GROUP_FIELDS),
    ("n", int), ("n_nonfinite", int), ("mean", float), ("std", float), ("sem", float),
    ("ci95_low", float), ("ci95_high", float), ("min", float), ("max", float), ("label", str),
)


# --------------------------------------------------------------------------- specification
def _normalise(name: str, value: Any) -> Any:
    """A parameter value in the canonical Python type of its CaseConfig field."""
    if name not in _FIELD_DEFAULTS:
        raise ValueError(
            f"unknown sweep parameter {name!r}; sweepable CaseConfig fields: "
            f"{', '.join(SWEEPABLE)}"
        )
    if name not in SWEEPABLE:
        raise ValueError(
            f"parameter {name!r} cannot be swept: 'runs' and 'seed' are the sweep's own "
            "(Sweep.runs, Sweep.seed) and 'keep_data' is the 'histories' option"
        )
    kind = type(_FIELD_DEFAULTS[name])
    if kind is tuple:
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise ValueError(f"parameter {name!r} takes a list of names; got {value!r}")
        return tuple(str(v) for v in value)
    if kind is bool and isinstance(value, np.bool_):
        return bool(value)
    if kind is int and isinstance(value, np.integer):
        return int(value)
    if kind is float and isinstance(value, (int, float, np.integer, np.floating)) \
            and not isinstance(value, (bool, np.bool_)):
        return float(value)
    return value


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _config_dict(cfg: CaseConfig) -> dict[str, Any]:
    d = asdict(cfg)
    for k in ("estimators", "peers"):
        d[k] = list(d[k])
    return d


def _config_from_dict(d: Mapping[str, Any]) -> CaseConfig:
    kw = {k: _normalise(k, v) if k in SWEEPABLE else v for k, v in d.items()}
    return CaseConfig(**kw)


def cell_key(cfg: CaseConfig) -> str:
    """Stable 16-hex-digit key of a cell: a hash of its configuration (runs, seed and
    keep_data excluded)."""
    d = _config_dict(replace(cfg, runs=1, seed=0, keep_data=False))
    return hashlib.sha256(_canonical(d).encode()).hexdigest()[:16]


def run_seed(sweep_seed: int, key: str, run: int) -> int:
    """The seed of run ``run`` of the cell with key ``key``: 63 bits from
    ``SeedSequence(entropy=sweep_seed, spawn_key=(key as two 32-bit words, run))``."""
    words = tuple(int(key[i : i + 8], 16) for i in range(0, len(key), 8))
    ss = np.random.SeedSequence(entropy=int(sweep_seed), spawn_key=(*words, int(run)))
    return int(ss.generate_state(1, np.uint64)[0]) >> 1


@dataclass(frozen=True)
class Cell:
    """One configuration of a sweep: its position, key, the swept values and the full config
    (``runs=1``, ``seed=0``: each run gets its own seed)."""

    index: int
    key: str
    params: dict[str, Any]
    config: CaseConfig

    def describe(self) -> str:
        if not self.params:
            return "base configuration"
        parts = []
        for k, v in self.params.items():
            if isinstance(v, tuple):
                v = "+".join(v)
            elif isinstance(v, float):
                v = f"{v:.6g}"
            parts.append(f"{k}={v}")
        return " ".join(parts)


@dataclass(frozen=True)
class Block:
    """Runs ``start .. stop-1`` of one cell: the unit of work and of storage."""

    cell: Cell
    start: int
    stop: int

    @property
    def id(self) -> str:
        return f"{self.cell.key}-{self.start:06d}-{self.stop:06d}"


@dataclass(frozen=True)
class Sweep:
    """A sweep: base configuration x (grid of ``axes`` and/or list of ``points``) x runs.

    Attributes
    ----------
    name:
        Recorded in every row (``sweep`` column).
    base:
        The :class:`CaseConfig` every cell starts from (its ``runs``, ``seed`` and
        ``keep_data`` are ignored).
    axes:
        ``{parameter: [values]}``: every combination (full grid, first axis slowest).
        Parameters are :data:`SWEEPABLE` ``CaseConfig`` field names, values in SI.
    points:
        ``[{parameter: value, ...}, ...]``: explicit cells (a point may set several
        parameters; unset ones keep the base value).  With ``axes`` too, every point is
        combined with every grid cell.  Neither: one cell, the base (plain Monte Carlo).
    runs:
        Seeded runs per cell.
    seed:
        Sweep seed (non-negative integer).
    description:
        Free text (not part of the fingerprint).
    """

    name: str
    base: CaseConfig = field(default_factory=CaseConfig)
    axes: Mapping[str, Sequence[Any]] | None = None
    points: Sequence[Mapping[str, Any]] | None = None
    runs: int = 10
    seed: int = 0
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"argument 'name' must be a non-empty string; got {self.name!r}")
        if not isinstance(self.base, CaseConfig):
            raise TypeError(f"argument 'base' must be a CaseConfig; got {self.base!r}")
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise ValueError(f"argument 'runs' must be a positive integer; got {self.runs!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"argument 'seed' must be a non-negative integer; got {self.seed!r}")
        axes: dict[str, tuple[Any, ...]] = {}
        if self.axes is not None:
            if not isinstance(self.axes, Mapping):
                raise TypeError(f"argument 'axes' must be a mapping; got {self.axes!r}")
            for name, values in self.axes.items():
                if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                    raise ValueError(f"axis {name!r} must be a list of values; got {values!r}")
                vals = tuple(_normalise(name, v) for v in values)
                if not vals:
                    raise ValueError(f"axis {name!r} is empty; give at least one value")
                if len(set(map(repr, vals))) != len(vals):
                    raise ValueError(f"axis {name!r} repeats a value: {list(vals)!r}")
                axes[name] = vals
        points: list[dict[str, Any]] | None = None
        if self.points is not None:
            if isinstance(self.points, Mapping) or not isinstance(self.points, Sequence):
                raise TypeError(
                    f"argument 'points' must be a list of mappings; got {self.points!r}")
            if not self.points:
                raise ValueError("argument 'points' is empty; give at least one point or None")
            points = []
            for p in self.points:
                if not isinstance(p, Mapping):
                    raise TypeError(f"each point must be a mapping; got {p!r}")
                pn = {k: _normalise(k, v) for k, v in p.items()}
                overlap = sorted(set(pn) & set(axes))
                if overlap:
                    raise ValueError(f"parameter(s) {overlap} appear in both a point and the axes")
                points.append(pn)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "points", points)
        self.cells()  # validates every cell's configuration now, before anything runs

    def cells(self) -> list[Cell]:
        """Every cell of the sweep, in order (points slowest, then the axes in order)."""
        names = list(self.axes)
        grid = [dict(zip(names, combo, strict=True))
                for combo in itertools.product(*self.axes.values())] or [{}]
        pts = self.points or [{}]
        out, seen = [], {}
        base = replace(self.base, runs=1, seed=0, keep_data=False)
        for p in pts:
            for g in grid:
                params = {**p, **g}
                try:
                    cfg = replace(base, **params)
                except (ValueError, TypeError) as exc:
                    raise ValueError(f"sweep {self.name!r}, cell {params}: {exc}") from exc
                key = cell_key(cfg)
                if key in seen:
                    raise ValueError(
                        f"sweep {self.name!r}: cells {seen[key]} and {params} have the same "
                        "configuration"
                    )
                seen[key] = params
                out.append(Cell(len(out), key, params, cfg))
        return out

    def blocks(self, block: int) -> list[Block]:
        """The blocks of every cell: runs in chunks of at most ``block``."""
        return [Block(c, a, min(a + block, self.runs)) for c in self.cells()
                for a in range(0, self.runs, block)]

    @property
    def n_cells(self) -> int:
        return len(self.cells())

    def to_dict(self) -> dict[str, Any]:
        def jsonable(v: Any) -> Any:
            return list(v) if isinstance(v, tuple) else v

        return {
            "name": self.name,
            "base": _config_dict(self.base),
            "axes": {k: [jsonable(v) for v in vs] for k, vs in self.axes.items()},
            "points": None if self.points is None else [
                {k: jsonable(v) for k, v in p.items()} for p in self.points],
            "runs": self.runs,
            "seed": self.seed,
            "description": self.description,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Sweep:
        return cls(name=d["name"], base=_config_from_dict(d["base"]), axes=d.get("axes") or None,
                   points=d.get("points"), runs=int(d["runs"]), seed=int(d["seed"]),
                   description=d.get("description", ""))

    def fingerprint(self) -> str:
        d = self.to_dict()
        d.pop("description")
        d["base"] = _config_dict(replace(self.base, runs=1, seed=0, keep_data=False))
        return hashlib.sha256(_canonical(d).encode()).hexdigest()


# --------------------------------------------------------------------------- the work
@dataclass(frozen=True)
class BlockTask:
    """What a worker needs to run one block (picklable, small)."""

    sweep: str
    block_id: str
    key: str
    config: CaseConfig
    start: int
    stop: int
    seed: int
    histories: bool = False


@dataclass
class BlockResult:
    block_id: str
    rows: list[tuple]
    histories: dict[int, bytes]
    wall_s: float
    notes: list[str]


def _flatten(prefix: str, obj: Any, out: dict[str, np.ndarray]) -> None:
    """Figure data (nested dicts, tuples, dataclasses, arrays) as flat npz entries."""
    if obj is None:
        return
    if isinstance(obj, np.ndarray):
        out[prefix] = obj
    elif isinstance(obj, (bool, int, float, str, np.number, np.bool_)):
        out[prefix] = np.asarray(obj)
    elif isinstance(obj, Mapping):
        if prefix.endswith("metadata"):
            out[prefix] = np.asarray(json.dumps(obj, default=str))
            return
        for k, v in obj.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(obj, (list, tuple)):
        if obj and (all(isinstance(v, (int, float)) for v in obj)
                    or all(isinstance(v, str) for v in obj)):
            out[prefix] = np.asarray(obj)
        else:
            for i, v in enumerate(obj):
                _flatten(f"{prefix}.{i}", v, out)
    elif dataclasses.is_dataclass(obj):
        for f in fields(obj):
            _flatten(f"{prefix}.{f.name}", getattr(obj, f.name), out)
    elif hasattr(obj, "__dict__"):
        for k, v in vars(obj).items():
            _flatten(f"{prefix}.{k}", v, out)


def _row_tuple(task: BlockTask, run: int, seed: int, cfg: CaseConfig, r: Mapping[str, Any]):
    extra = {
        "sweep": task.sweep, "cell": task.key, "run": run, "seed": seed,
        "turbulence_level": cfg.turbulence_level if cfg.turbulence else "none",
        "n_per_arc": cfg.n_per_arc, "radius_m": cfg.radius, "duration_s": cfg.duration,
        "cf_tau_s": cfg.cf_tau, "plant": cfg.plant,
    }
    return tuple(extra[n] if n in extra else r[n] for n in _ROW_NAMES)


def run_block(task: BlockTask) -> BlockResult:
    """Run the runs of one block, each as its own one-run case; return its metric rows.

    Module-level (picklable by reference) so that process pools and Dask workers can run it.
    Runtime warnings of the numerics (e.g. empty slices when an estimator returns NaN) are
    silenced: non-finite metrics show in the table and in the summary's ``n_nonfinite``.
    """
    t0 = time.perf_counter()
    rows: list[tuple] = []
    hist: dict[int, bytes] = {}
    notes: list[str] = []
    for run in range(task.start, task.stop):
        seed = run_seed(task.seed, task.key, run)
        cfg = replace(task.config, runs=1, seed=seed, keep_data=task.histories)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = run_case(cfg)
        except Exception as exc:
            raise RuntimeError(
                f"sweep {task.sweep!r} cell {task.key} run {run} (seed {seed}) failed: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        rows.extend(_row_tuple(task, run, seed, cfg, r) for r in res.rows)
        notes.extend(f"run {run}: {n}" for n in res.notes)
        if task.histories:
            flat: dict[str, np.ndarray] = {}
            _flatten("", res.data, flat)
            buf = io.BytesIO()
            np.savez_compressed(buf, **flat)
            hist[run] = buf.getvalue()
    return BlockResult(task.block_id, rows, hist, time.perf_counter() - t0, notes)


# --------------------------------------------------------------------------- files
def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _csv_bytes(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> bytes:
    buf = io.StringIO(newline="")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue().encode()


def _parse(kind: type, text: str) -> Any:
    if kind is float:
        return float(text)
    if kind is int:
        return int(text)
    if kind is bool:
        if text not in ("True", "False"):
            raise ValueError(f"not a boolean: {text!r}")
        return text == "True"
    return text


def _read_rows(path: Path, columns: Sequence[tuple[str, type]]) -> Iterator[tuple]:
    with open(path, newline="") as fh:
        r = csv.reader(fh)
        header = next(r, None)
        names = [n for n, _ in columns]
        if header != names:
            raise ValueError(f"{path}: unexpected columns {header}; expected {names}")
        kinds = [k for _, k in columns]
        for line in r:
            yield tuple(_parse(k, t) for k, t in zip(kinds, line, strict=True))


def read_table(path: str | Path) -> dict[str, np.ndarray]:
    """A results or summary CSV as ``{column: numpy array}`` (no pandas needed)."""
    path = Path(path)
    with open(path, newline="") as fh:
        header = next(csv.reader(fh), None)
    if header == list(_ROW_NAMES):
        columns = ROW_COLUMNS
    elif header == [n for n, _ in SUMMARY_COLUMNS]:
        columns = SUMMARY_COLUMNS
    else:
        raise ValueError(f"{path} is not a dualarc sweep results or summary table")
    rows = list(_read_rows(path, columns))
    out = {}
    for i, (name, kind) in enumerate(columns):
        vals = [r[i] for r in rows]
        out[name] = np.array(vals, dtype=kind if kind is not str else object)
    return out


def _arrow_schema(columns: Sequence[tuple[str, type]]):
    import pyarrow as pa

    types = {str: pa.string(), int: pa.int64(), float: pa.float64(), bool: pa.bool_()}
    return pa.schema([(n, types[k]) for n, k in columns])


def _arrow_table(rows: Sequence[tuple], schema):
    import pyarrow as pa

    cols = list(zip(*rows, strict=True)) if rows else [[] for _ in schema.names]
    return pa.Table.from_arrays([pa.array(list(c), type=f.type) for c, f in zip(cols, schema,
                                                                              strict=True)],
                                schema=schema)


def _require_pyarrow() -> None:
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "format='parquet' needs pyarrow: pip install pyarrow (or the dualarc extra "
            "'dask'); CSV output needs nothing"
        ) from exc


# --------------------------------------------------------------------------- summary
class _Acc:
    __slots__ = ("label", "m2", "max", "mean", "min", "n", "nonfinite", "static")

    def __init__(self, static: tuple, label: str) -> None:
        self.static, self.label = static, label
        self.n, self.nonfinite = 0, 0
        self.mean = self.m2 = 0.0
        self.min, self.max = math.inf, -math.inf

    def add(self, x: float) -> None:
        if not math.isfinite(x):
            self.nonfinite += 1
            return
        self.n += 1
        d = x - self.mean
        self.mean += d / self.n
        self.m2 += d * (x - self.mean)
        self.min = min(self.min, x)
        self.max = max(self.max, x)

    def row(self) -> tuple:
        from scipy.stats import t as student_t

        n = self.n
        nan = float("nan")
        mean = self.mean if n else nan
        std = math.sqrt(self.m2 / (n - 1)) if n > 1 else nan
        sem = std / math.sqrt(n) if n > 1 else nan
        half = float(student_t.ppf(0.975, n - 1)) * sem if n > 1 else nan
        return (*self.static, n, self.nonfinite, mean, std, sem, mean - half, mean + half,
                self.min if n else nan, self.max if n else nan, self.label)


def summarise(rows: Iterable[Sequence[Any] | Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per cell and metric: n, mean, std (n-1), sem, the 95 % confidence interval of the mean
    (Student t with n-1 degrees of freedom), min, max; non-finite values are counted in
    ``n_nonfinite`` and left out.  ``rows``: tidy rows (tuples in :data:`ROW_COLUMNS` order or
    dicts); streamed, one accumulator per group."""
    idx = {n: i for i, n in enumerate(_ROW_NAMES)}
    gi = [idx[n] for n in _GROUP_FIELDS]
    accs: dict[tuple, _Acc] = {}
    for r in rows:
        t = tuple(r[n] for n in _ROW_NAMES) if isinstance(r, Mapping) else tuple(r)
        static = tuple(t[i] for i in gi)
        acc = accs.get(static)
        if acc is None:
            acc = accs[static] = _Acc(static, t[idx["label"]])
        acc.add(float(t[idx["value"]]))
    names = [n for n, _ in SUMMARY_COLUMNS]
    return [dict(zip(names, a.row(), strict=True)) for a in accs.values()]


# --------------------------------------------------------------------------- results
@dataclass
class SweepResult:
    """What :func:`run_sweep` did and where the tables are (no pandas needed: read them with
    :func:`read_table`, :meth:`rows`, or any CSV/Parquet reader)."""

    spec: Sweep
    store: Path
    complete: bool
    blocks_total: int
    blocks_computed: int
    blocks_skipped: int
    wall_s: float
    results_csv: Path | None = None
    results_parquet: Path | None = None
    summary_csv: Path | None = None
    summary_parquet: Path | None = None
    summary: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    computed_ids: list[str] = field(default_factory=list)

    def rows(self) -> Iterator[dict[str, Any]]:
        """Stream the tidy rows (one per run and metric) from ``results.csv``."""
        if self.results_csv is None:
            raise RuntimeError("the sweep is not complete: no results table yet (resume it)")
        for t in _read_rows(self.results_csv, ROW_COLUMNS):
            yield dict(zip(_ROW_NAMES, t, strict=True))

    def table(self) -> dict[str, np.ndarray]:
        """The tidy table as ``{column: array}`` (loads it all: mind large sweeps)."""
        if self.results_csv is None:
            raise RuntimeError("the sweep is not complete: no results table yet (resume it)")
        return read_table(self.results_csv)


def load_sweep(store: str | Path) -> Sweep:
    """The specification saved in a store's ``manifest.json`` (to resume it)."""
    path = Path(store) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"no sweep manifest in {Path(store)}")
    return Sweep.from_dict(json.loads(path.read_text())["spec"])


def _open_store(spec: Sweep, store: Path, block: int | None, histories: bool
                ) -> tuple[int, list[str]]:
    """Create or check the manifest; returns the block size and notes."""
    store.mkdir(parents=True, exist_ok=True)
    (store / "blocks").mkdir(exist_ok=True)
    for tmp in itertools.chain(store.glob(".*.tmp-*"), (store / "blocks").glob(".*.tmp-*")):
        tmp.unlink(missing_ok=True)
    man_path = store / "manifest.json"
    notes: list[str] = []
    if man_path.exists():
        try:
            man = json.loads(man_path.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f"{man_path} is not valid JSON ({exc}); use another folder") from exc
        if man.get("format") != MANIFEST_FORMAT:
            raise ValueError(f"{man_path} is not a dualarc sweep manifest; use another folder")
        if man.get("fingerprint") != spec.fingerprint():
            old = man.get("spec", {})
            diff = sorted(k for k in set(old) | set(spec.to_dict())
                          if k != "description" and old.get(k) != spec.to_dict().get(k))
            raise ValueError(
                f"{store} holds a different sweep ({old.get('name')!r}; differs in "
                f"{', '.join(diff) or 'configuration'}): resume it with the same settings, or "
                "choose another output folder"
            )
        if block is not None and block != man["block"]:
            raise ValueError(f"{store} was started with block={man['block']}; got block={block}")
        if bool(man.get("histories")) != bool(histories):
            raise ValueError(
                f"{store} was started with histories={bool(man.get('histories'))}; resume it "
                "with the same setting"
            )
        if man.get("dualarc") != __version__:
            notes.append(f"resumed a sweep started with dualarc {man.get('dualarc')} "
                         f"(now {__version__})")
        return int(man["block"]), notes
    size = block if block is not None else min(spec.runs, DEFAULT_BLOCK)
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ValueError(f"argument 'block' must be a positive integer; got {block!r}")
    blocks = spec.blocks(size)
    man = {
        "format": MANIFEST_FORMAT, "dualarc": __version__,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "fingerprint": spec.fingerprint(), "spec": spec.to_dict(), "block": size,
        "histories": bool(histories),
        "cells": [{"index": c.index, "key": c.key,
                   "params": {k: list(v) if isinstance(v, tuple) else v
                              for k, v in c.params.items()}} for c in spec.cells()],
        "blocks": [b.id for b in blocks],
        "columns": list(_ROW_NAMES),
    }
    _atomic_write_bytes(man_path, json.dumps(man, indent=1).encode())
    return size, notes


def _block_path(store: Path, block_id: str) -> Path:
    return store / "blocks" / f"{block_id}.csv"


def _block_done(path: Path) -> bool:
    if not path.exists():
        return False
    with open(path, newline="") as fh:
        return next(csv.reader(fh), None) == list(_ROW_NAMES)


def _finalise(spec: Sweep, store: Path, blocks: list[Block], fmt: str):
    """Concatenate the blocks in canonical order (streamed) and write the summary."""
    summary_names = [n for n, _ in SUMMARY_COLUMNS]
    pq_writer = None
    res_pq = sum_pq = None
    if fmt == "parquet":
        import pyarrow.parquet as pq

        schema = _arrow_schema(ROW_COLUMNS)
        res_pq = store / "results.parquet"
        tmp_pq = res_pq.with_name(f".{res_pq.name}.tmp-{os.getpid()}")
        pq_writer = pq.ParquetWriter(tmp_pq, schema)

    def stream() -> Iterator[tuple]:
        for b in blocks:
            rows = list(_read_rows(_block_path(store, b.id), ROW_COLUMNS))
            if pq_writer is not None and rows:
                pq_writer.write_table(_arrow_table(rows, schema))
            yield from rows

    res_csv = store / "results.csv"
    tmp = res_csv.with_name(f".{res_csv.name}.tmp-{os.getpid()}")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(_ROW_NAMES)
        # the summary accumulators are fed as the rows stream past (one block held at a time)
        summary = summarise(_Tee(stream(), w))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, res_csv)
    if pq_writer is not None:
        pq_writer.close()
        os.replace(tmp_pq, res_pq)
    sum_csv = store / "summary.csv"
    _atomic_write_bytes(sum_csv, _csv_bytes(summary_names,
                                            ([r[n] for n in summary_names] for r in summary)))
    if fmt == "parquet":
        import pyarrow.parquet as pq

        sschema = _arrow_schema(SUMMARY_COLUMNS)
        sum_pq = store / "summary.parquet"
        tmp_s = sum_pq.with_name(f".{sum_pq.name}.tmp-{os.getpid()}")
        pq.write_table(_arrow_table([tuple(r[n] for n in summary_names) for r in summary],
                                    sschema), tmp_s)
        os.replace(tmp_s, sum_pq)
    return res_csv, res_pq, sum_csv, sum_pq, summary


class _Tee:
    """Iterate rows while writing each to a csv writer."""

    def __init__(self, it: Iterator[tuple], writer: Any) -> None:
        self.it, self.w = it, writer

    def __iter__(self) -> Iterator[tuple]:
        for t in self.it:
            self.w.writerow(t)
            yield t


def run_sweep(
    spec: Sweep,
    store: str | Path,
    *,
    executor: Executor | None = None,
    progress: Callable[[str], None] | None = None,
    block: int | None = None,
    histories: bool = False,
    format: str = "csv",
    max_blocks: int | None = None,
) -> SweepResult:
    """Run (or resume) a sweep into the folder ``store`` and return where its tables are.

    Parameters
    ----------
    spec:
        The :class:`Sweep`.
    store:
        Output folder.  If it holds a manifest of the same sweep, finished blocks are kept
        and only the missing ones run (resume); a different sweep there is refused.
    executor:
        :class:`~dualarc.scale.executors.SerialExecutor`,
        :class:`~dualarc.scale.executors.LocalExecutor` or
        :class:`~dualarc.scale.executors.DaskExecutor`.  Default: a ``LocalExecutor`` with
        one process per core, closed at the end (an executor passed in is left open).
    progress:
        Called with one-line messages (``[done/total] cell ... runs a-b: s``).
    block:
        Runs per block (default ``min(runs, 20)``; fixed by the manifest on resume).
    histories:
        Also save every run's time histories (``histories/<cell>/run-<i>.npz``).  Off by
        default: only metrics leave the workers.
    format:
        ``"csv"`` (default; ``results.csv``, ``summary.csv``) or ``"parquet"`` (also
        ``results.parquet``, ``summary.parquet``; needs ``pyarrow``).
    max_blocks:
        Compute at most this many new blocks, then stop without the final tables (a time-
        limited job; call again to continue).  ``None``: everything.
    """
    if not isinstance(spec, Sweep):
        raise TypeError(f"argument 'spec' must be a Sweep; got {spec!r}")
    if format not in ("csv", "parquet"):
        raise ValueError(f"argument 'format' must be 'csv' or 'parquet'; got {format!r}")
    if format == "parquet":
        _require_pyarrow()
    if max_blocks is not None and (isinstance(max_blocks, bool)
                                   or not isinstance(max_blocks, int) or max_blocks < 0):
        raise ValueError(
            f"argument 'max_blocks' must be a non-negative integer; got {max_blocks!r}")
    t0 = time.perf_counter()
    store = Path(store)
    size, notes = _open_store(spec, store, block, histories)
    blocks = spec.blocks(size)
    todo = [b for b in blocks if not _block_done(_block_path(store, b.id))]
    skipped = len(blocks) - len(todo)
    if max_blocks is not None:
        todo = todo[:max_blocks]
    say = progress or (lambda _msg: None)
    if skipped:
        say(f"{spec.name}: {skipped} of {len(blocks)} block(s) already done in {store}")
    by_id = {b.id: b for b in todo}
    tasks = (BlockTask(spec.name, b.id, b.cell.key, b.cell.config, b.start, b.stop, spec.seed,
                       histories) for b in todo)
    own = executor is None
    ex = LocalExecutor() if own else executor
    computed: list[str] = []
    try:
        if todo:
            say(f"{spec.name}: {len(todo)} block(s) to run on {ex.describe()}")
        for res in ex.imap_unordered(run_block, tasks):
            b = by_id[res.block_id]
            if res.histories:
                hdir = store / "histories" / b.cell.key
                hdir.mkdir(parents=True, exist_ok=True)
                for run, data in res.histories.items():
                    _atomic_write_bytes(hdir / f"run-{run:06d}.npz", data)
            _atomic_write_bytes(_block_path(store, b.id), _csv_bytes(_ROW_NAMES, res.rows))
            computed.append(b.id)
            notes.extend(f"cell {b.cell.key}: {n}" for n in res.notes)
            say(f"[{skipped + len(computed)}/{len(blocks)}] {b.cell.describe()} runs "
                f"{b.start}-{b.stop - 1}: {res.wall_s:.1f} s")
    finally:
        if own:
            ex.close()
    complete = skipped + len(computed) == len(blocks)
    result = SweepResult(spec, store, complete, len(blocks), len(computed), skipped,
                         time.perf_counter() - t0, notes=notes, computed_ids=computed)
    if complete:
        (result.results_csv, result.results_parquet, result.summary_csv,
         result.summary_parquet, result.summary) = _finalise(spec, store, blocks, format)
        result.wall_s = time.perf_counter() - t0
    return result


# --------------------------------------------------------------------------- built-ins
#: The estimators whose input is the least-squares specific force from every accelerometer
#: (centre triad and both arcs): the honest MEKF modes.
ARRAY_ESTIMATORS = ("mekf_none", "mekf_air_data", "mekf_gnss", "mekf_reference")
#: The thesis's array attitude and its pipeline (identity: independent of the sensors).
THESIS_PIPELINE = ("array_signal_differencing", "ekf")


#: Runs per cell of the built-in sweeps (``quick``: 2).
DEFAULT_RUNS = 20


def _runs(runs: int | None, quick: bool) -> int:
    return runs if runs is not None else (2 if quick else DEFAULT_RUNS)


def _base(name: str, base: CaseConfig | None, **kw: Any) -> CaseConfig:
    defaults = {"scenario": "phase3", "turbulence": True, "turbulence_level": "severe",
                "study": name}
    defaults.update(kw)
    return replace(base or CaseConfig(), **defaults)


def arc_count(runs: int | None = None, seed: int = 0, *, quick: bool = False,
              base: CaseConfig | None = None) -> Sweep:
    """Accelerometers per arc, ``n_per_arc`` = 3, 5, ..., 25 (M = 2 n + 3 sensors), Phase III
    in severe turbulence.  Estimators: the MEKF modes (least-squares specific force from all
    M sensors) and the thesis pipeline (signal-differencing array, an identity: it returns its
    reference attitude whatever the readings, so the number of sensors cannot change it)."""
    values = (3, 13, 25) if quick else tuple(range(3, 26, 2))
    return Sweep("arc_count", _base("arc_count", base,
                                    estimators=THESIS_PIPELINE + ARRAY_ESTIMATORS),
                 axes={"n_per_arc": values}, runs=_runs(runs, quick), seed=seed,
                 description="accelerometers per arc, 3-25 (thesis: 13)")


def arc_radius(runs: int | None = None, seed: int = 0, *, quick: bool = False,
               base: CaseConfig | None = None) -> Sweep:
    """Arc radius 1, 2, 3, 4, 6, 8, 12 in (thesis: 3 in), Phase III in severe turbulence,
    the estimators of :func:`arc_count`."""
    inches = (1.0, 3.0, 12.0) if quick else (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0)
    return Sweep("arc_radius", _base("arc_radius", base,
                                     estimators=THESIS_PIPELINE + ARRAY_ESTIMATORS),
                 axes={"radius": [v * INCH for v in inches]}, runs=_runs(runs, quick),
                 seed=seed, description="arc radius 1-12 in (thesis: 3 in)")


def sensor_grade(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                 base: CaseConfig | None = None) -> Sweep:
    """Every sensor preset of :data:`~dualarc.sensors.errors.PRESETS` (noise, saturation; the
    gyro bias and slope stay the case's), Phase III in severe turbulence, the thesis pipeline
    and the MEKF modes."""
    names = tuple(PRESETS)[:2] if quick else tuple(PRESETS)
    return Sweep("sensor_grade", _base("sensor_grade", base,
                                       estimators=("ekf", *ARRAY_ESTIMATORS)),
                 axes={"sensors": names}, runs=_runs(runs, quick), seed=seed,
                 description="sensor presets")


def turbulence_level(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                     base: CaseConfig | None = None) -> Sweep:
    """Calm air and MIL-F-8785C light, moderate, severe turbulence, Phase III, the thesis
    pipeline and the MEKF modes."""
    levels = ("light", "severe") if quick else ("light", "moderate", "severe")
    pts = [{"turbulence": False}] + [{"turbulence": True, "turbulence_level": lv}
                                     for lv in levels]
    return Sweep("turbulence_level", _base("turbulence_level", base,
                                           estimators=("ekf", *ARRAY_ESTIMATORS)),
                 points=pts, runs=_runs(runs, quick), seed=seed,
                 description="calm, light, moderate, severe turbulence")


def estimator_mode(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                   base: CaseConfig | None = None) -> Sweep:
    """The thesis pipeline (truth-fed and closed-loop) and the four MEKF modes, on Phases
    I-III with and without turbulence.  The modes are compared within each cell: every run
    feeds them the same truth and sensor logs (paired comparison); the ``estimator`` column is
    the mode."""
    modes = ("ekf", "ekf_closed_loop", *ARRAY_ESTIMATORS)
    return Sweep("estimator_mode", _base("estimator_mode", base, estimators=modes),
                 axes={"scenario": ("phase3",) if quick else ("phase1", "phase2", "phase3"),
                       "turbulence": (True,) if quick else (False, True)},
                 runs=_runs(runs, quick), seed=seed,
                 description="estimator modes on Phases I-III, calm and severe turbulence")


#: Built-in sweeps by name: ``f(runs=None, seed=0, *, quick=False, base=None) -> Sweep``
#: (``runs`` default 20, or 2 with ``quick``; ``quick`` also trims the cells; ``base``
#: replaces the default base configuration: Phase III, severe turbulence).
BUILTIN_SWEEPS: dict[str, Callable[..., Sweep]] = {
    "arc_count": arc_count,
    "arc_radius": arc_radius,
    "sensor_grade": sensor_grade,
    "turbulence_level": turbulence_level,
    "estimator_mode": estimator_mode,
}


# --------------------------------------------------------------------------- trend tables
@dataclass
class TrendTable:
    """Error against a swept geometry parameter, per estimator, with power-law fits.

    ``rows``: one per estimator and parameter value (means and 95 % intervals of the per-run
    RMS errors, deg); ``fits``: per estimator and quantity, the exponent ``k`` of
    ``error ~ x^k`` (least squares on log-log cell means) with its 95 % interval.
    """

    param: str
    x_name: str
    fit_x: str
    rows: list[dict[str, Any]]
    fits: list[dict[str, Any]]

    def format(self) -> str:
        """A plain-text table: mean of the per-run RMS errors +/- the 95 % half-interval (deg;
        radius in inches), then the fits."""
        lines = []
        head = (f"{'estimator':26s} {self.x_name:>9s} {'M':>3s} {'pitch rmse (deg)':>22s} "
                f"{'roll rmse (deg)':>22s} {'n':>4s}")
        lines += [head, "-" * len(head)]
        for r in self.rows:
            def cell(q: str, r: Mapping[str, Any] = r) -> str:
                m, hi = r[f"{q}_mean"], r[f"{q}_ci95_high"]
                if not math.isfinite(m):
                    return f"{'nan':>22s}"
                half = f"{hi - m:.2g}" if math.isfinite(hi) else "?"
                return f"{m:.4g} +/- {half}".rjust(22)
            lines.append(f"{r['estimator']:26s} {r[self.x_name]:9.4g} {r['accelerometers']:3d} "
                         f"{cell('pitch_error')} {cell('roll_error')} {r['n']:4d}")
        lines += ["", f"power-law fits: error ~ {self.fit_x}^k, k with its 95 % interval"]
        for f in self.fits:
            k = f["exponent"]
            txt = (f"k = {k:+.3f} [{f['exponent_ci95_low']:+.3f}, {f['exponent_ci95_high']:+.3f}]"
                   f" ({f['points']} points)" if math.isfinite(k) else f["note"])
            lines.append(f"  {f['estimator']:26s} {f['quantity']:12s} {txt}")
        return "\n".join(lines)


def _summary_rows(results: Any) -> list[dict[str, Any]]:
    if isinstance(results, SweepResult):
        if not results.summary:
            raise ValueError("the sweep is not complete: no summary yet (resume it)")
        return results.summary
    if isinstance(results, (str, Path)):
        p = Path(results)
        if p.is_dir():
            p = p / "summary.csv"
        t = read_table(p)
        if "mean" not in t:
            raise ValueError(f"{p} is not a sweep summary table")
        names = list(t)
        return [dict(zip(names, vals, strict=True)) for vals in zip(*t.values(), strict=True)]
    rows = list(results)
    if rows and "value" in rows[0] and "mean" not in rows[0]:
        return summarise(rows)
    return rows


def summarise_trend(results: Any, param: str = "n_per_arc", *, statistic: str = "rmse",
                    estimators: Sequence[str] | None = None,
                    fit_range: tuple[float, float] | None = None) -> TrendTable:
    """Pitch and roll RMS error (per-run ``statistic``, deg) against ``param``
    (``"n_per_arc"`` or ``"radius_m"``; shown in inches as ``radius_in``), per estimator.

    ``results``: a :class:`SweepResult`, a store folder or summary CSV, or tidy/summary rows.
    The power-law exponent ``k`` of ``error ~ x^k`` is fitted (least squares in log-log) to
    the cell means that are finite and above 1e-9 deg (the thesis's signal-differencing array
    sits at round-off and gets no fit), ``x`` being the number of accelerometers
    ``M = 2 n_per_arc + 3`` or the radius; ``fit_range=(lo, hi)`` keeps the cells with
    ``lo <= n_per_arc`` (or radius in inches) ``<= hi``.
    """
    from scipy import stats

    if param not in ("n_per_arc", "radius_m"):
        raise ValueError(f"argument 'param' must be 'n_per_arc' or 'radius_m'; got {param!r}")
    summ = [r for r in _summary_rows(results) if r["statistic"] == statistic
            and r["quantity"] in ("pitch_error", "roll_error")]
    if not summ:
        raise ValueError(f"no pitch/roll '{statistic}' rows in the results")
    x_name = "radius_in" if param == "radius_m" else "n_per_arc"
    order = list(dict.fromkeys(r["estimator"] for r in summ))
    if estimators is not None:
        order = [e for e in order if e in estimators]
    rows, fits = [], []
    for est in order:
        mine = [r for r in summ if r["estimator"] == est]
        xs = sorted({float(r[param]) for r in mine})
        for x in xs:
            at = {r["quantity"]: r for r in mine if float(r[param]) == x}
            n_arc = int(next(iter(at.values()))["n_per_arc"])
            row = {"estimator": est, "truth_fed": bool(next(iter(at.values()))["truth_fed"]),
                   x_name: float(x / INCH) if param == "radius_m" else int(x),
                   "accelerometers": 2 * n_arc + 3}
            for q in ("pitch_error", "roll_error"):
                s = at.get(q)
                for k in ("mean", "ci95_low", "ci95_high", "std"):
                    row[f"{q}_{k}"] = float(s[k]) if s is not None else float("nan")
            row["n"] = int(min(int(s["n"]) for s in at.values()))
            rows.append(row)
        for q in ("pitch_error", "roll_error"):
            pts = [(r["accelerometers"] if param == "n_per_arc" else r[x_name],
                    r[f"{q}_mean"]) for r in rows if r["estimator"] == est
                   and (fit_range is None or fit_range[0] <= r[x_name] <= fit_range[1])]
            good = [(x, y) for x, y in pts if math.isfinite(y) and y > 1e-9]
            fit = {"estimator": est, "quantity": q, "points": len(good),
                   "exponent": float("nan"), "exponent_ci95_low": float("nan"),
                   "exponent_ci95_high": float("nan"), "note": ""}
            if len(good) >= 3:
                lx = np.log([g[0] for g in good])
                ly = np.log([g[1] for g in good])
                lr = stats.linregress(lx, ly)
                half = float(stats.t.ppf(0.975, len(good) - 2)) * lr.stderr
                fit.update(exponent=float(lr.slope), exponent_ci95_low=float(lr.slope - half),
                           exponent_ci95_high=float(lr.slope + half))
            else:
                fit["note"] = ("no fit: errors at round-off (identity)" if len(pts) >= 3
                               else "no fit: fewer than 3 points")
            fits.append(fit)
    fit_x = "M" if param == "n_per_arc" else "radius"
    return TrendTable(param, x_name, fit_x, rows, fits)


def summarise_arc_count(results: Any, **kw: Any) -> TrendTable:
    """The arc-count table: attitude error against accelerometers per arc (and the total
    M = 2 n + 3), per estimator, with the fitted exponent of ``error ~ M^k``.

    The fits leave out ``n_per_arc = 3`` by default (``fit_range=(5, inf)``; pass
    ``fit_range=None`` for every cell): with 3 sensors per arc the thesis's signal-
    differencing algorithm has no solution (NaN attitude), so its pipeline falls back to the
    gyro alone there, another regime; the rows still show that cell.  Averaging M equal
    sensors gives k = -1/2 on the specific force; a Kalman filter blending that measurement
    with a gyro gives about -1/4 on the attitude (steady state ~ (q r)^(1/4)).
    """
    kw.setdefault("fit_range", (5, math.inf))
    return summarise_trend(results, "n_per_arc", **kw)


def summarise_arc_radius(results: Any, **kw: Any) -> TrendTable:
    """The arc-radius table: attitude error against arc radius (in), per estimator."""
    return summarise_trend(results, "radius_m", **kw)

