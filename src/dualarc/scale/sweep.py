r"""Monte Carlo sweeps over study configurations, resumable, on any executor.

The parts: :mod:`~dualarc.scale.grid` (the definition: cells, blocks, seeds),
:mod:`~dualarc.scale.store` (the folder: manifest, block files, final tables),
:mod:`~dualarc.scale.summary` (summaries and trend tables), :mod:`~dualarc.scale.builtins`
(the built-in sweeps) and this module (running the blocks).  Every public name is importable
from here and from :mod:`dualarc.scale`.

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

Storage (the store is a folder, :mod:`dualarc.scale.store`)
-----------------------------------------------------------
``manifest.json``
    The sweep's specification, its fingerprint, the block size, the list of cells and
    blocks, and for every finished block its file, row count, size and SHA-256.  Re-running
    into the same folder resumes (every finished block verified, a damaged one recomputed);
    a different specification is refused; so is a folder with files but no manifest, unless
    ``force=True``.
``blocks/<cell>-<first>-<stop>.parquet`` (``.csv`` without ``pyarrow``)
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

A fresh install's first sweep compiles the numba kernels in this process before the first
block, a progress line per kernel (:mod:`~dualarc.scale.warm`); the workers load them from the
cache, and a block whose worker compiles anyway says so (``BlockResult.compiled``).

Memory stays bounded: a worker holds one run's time histories at a time and returns only its
metric rows; at most ``window`` blocks are in flight; the final tables and the summary are
built by streaming the block files (the summary keeps one accumulator per cell and metric).

Units: configuration values are SI (``radius`` in m, ``gyro_bias`` in rad/s ...); the table
keeps the study's columns (``gyro_bias_deg_s``, ``bias_slope_deg_s_hr``, metric ``unit``) and
adds ``radius_m``, ``duration_s``, ``cf_tau_s``.
"""

from __future__ import annotations

import dataclasses
import io
import json
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._jit import watch_compiles
from ..studies.feasibility import CaseConfig, run_case
from .builtins import (
    ARRAY_ESTIMATORS,
    BUILTIN_SWEEPS,
    DEFAULT_RUNS,
    THESIS_PIPELINE,
    arc_count,
    arc_radius,
    estimator_mode,
    sensor_grade,
    turbulence_level,
)
from .executors import Executor, LocalExecutor
from .grid import SWEEPABLE, Block, Cell, Sweep, cell_key, run_seed
from .schema import ROW_COLUMNS, ROW_NAMES, SUMMARY_COLUMNS, read_rows, read_table
from .store import (
    DEFAULT_BLOCK,
    MANIFEST_FORMAT,
    Store,
    load_sweep,
    require_pyarrow,
)
from .summary import (
    TrendTable,
    summarise,
    summarise_arc_count,
    summarise_arc_radius,
    summarise_trend,
)
from .warm import compiled_note, remote_note, warm_sweep

__all__ = [
    "ARRAY_ESTIMATORS",
    "BUILTIN_SWEEPS",
    "DEFAULT_BLOCK",
    "DEFAULT_RUNS",
    "MANIFEST_FORMAT",
    "ROW_COLUMNS",
    "SUMMARY_COLUMNS",
    "SWEEPABLE",
    "THESIS_PIPELINE",
    "Block",
    "BlockResult",
    "BlockTask",
    "Cell",
    "Sweep",
    "SweepResult",
    "TrendTable",
    "arc_count",
    "arc_radius",
    "cell_key",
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

_ROW_NAMES = ROW_NAMES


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
    #: kernels numba compiled while the block ran (``module:function`` -> s): none when the
    #: sweep's warm-up (:mod:`dualarc.scale.warm`) compiled them first
    compiled: dict[str, float] = field(default_factory=dict)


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
    Every kernel numba compiles meanwhile is timed (``BlockResult.compiled``).
    """
    t0 = time.perf_counter()
    compiled: dict[str, float] = {}

    def timed(name: str, seconds: float, _callees: list[str]) -> None:
        compiled[name] = compiled.get(name, 0.0) + seconds

    with watch_compiles(lambda _name: None, timed):
        rows, hist, notes = _run_runs(task)
    return BlockResult(task.block_id, rows, hist, time.perf_counter() - t0, notes, compiled)


def _run_runs(task: BlockTask) -> tuple[list[tuple], dict[int, bytes], list[str]]:
    """The rows, histories and notes of the runs of one block (:func:`run_block`)."""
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
    return rows, hist, notes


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
        for t in read_rows(self.results_csv, ROW_COLUMNS):
            yield dict(zip(_ROW_NAMES, t, strict=True))

    def table(self) -> dict[str, np.ndarray]:
        """The tidy table as ``{column: array}`` (loads it all: mind large sweeps)."""
        if self.results_csv is None:
            raise RuntimeError("the sweep is not complete: no results table yet (resume it)")
        return read_table(self.results_csv)



def _warm(spec: Sweep, ex: Executor, progress: Any, say: Callable[[str], None]) -> None:
    """Before the first block: compile here the kernels numba has not cached, a progress
    line per kernel (:func:`dualarc.scale.warm.warm_sweep`), when the executor's workers
    share this machine's cache; else say that they compile their own."""
    if getattr(ex, "same_cache", True):
        warm_sweep(spec, progress)
    else:
        say(f"{spec.name}: {remote_note(spec, ex.describe())}")


def _check_sweep_arguments(spec: Any, format: Any, max_blocks: Any) -> None:
    """Refuse a ``spec`` that is not a :class:`Sweep`, an unknown table ``format`` (or
    Parquet without ``pyarrow``) and a ``max_blocks`` that is not a non-negative integer."""
    if not isinstance(spec, Sweep):
        raise TypeError(f"argument 'spec' must be a Sweep; got {spec!r}")
    if format not in ("csv", "parquet"):
        raise ValueError(f"argument 'format' must be 'csv' or 'parquet'; got {format!r}")
    if format == "parquet":
        require_pyarrow()
    if max_blocks is not None and (isinstance(max_blocks, bool)
                                   or not isinstance(max_blocks, int) or max_blocks < 0):
        raise ValueError(
            f"argument 'max_blocks' must be a non-negative integer; got {max_blocks!r}")


def _blocks_to_run(spec: Sweep, st: Store, blocks: list, root: Path, max_blocks: int | None,
                   say: Callable[[str], None]) -> tuple[list, int]:
    """The blocks not yet done and verified in the store (at most ``max_blocks``), and how
    many are; the store's notes said and its manifest flushed."""
    todo = [b for b in blocks if not st.verify(b)]
    for note in st.notes:
        say(f"{spec.name}: {note}")
    st.flush(force=True)
    skipped = len(blocks) - len(todo)
    if max_blocks is not None:
        todo = todo[:max_blocks]
    if skipped:
        say(f"{spec.name}: {skipped} of {len(blocks)} block(s) already done in {root}")
    return todo, skipped


def _run_blocks(spec: Sweep, st: Store, todo: list, skipped: int, total: int,
                executor: Executor | None, histories: bool,
                progress: Callable[[str], None] | None) -> list[str]:
    """Run the blocks ``todo`` on ``executor`` (default: a :class:`LocalExecutor`, closed at
    the end), each written to the store as it arrives (its notes onto the store's), the
    manifest flushed at the end even when interrupted; before the first, the kernels
    compiled here (:func:`_warm`).  Returns the ids computed."""
    say = progress or (lambda _msg: None)
    by_id = {b.id: b for b in todo}
    tasks = (BlockTask(spec.name, b.id, b.cell.key, b.cell.config, b.start, b.stop, spec.seed,
                       histories) for b in todo)
    own = executor is None
    ex = LocalExecutor() if own else executor
    computed: list[str] = []
    try:
        if todo:
            say(f"{spec.name}: {len(todo)} block(s) to run on {ex.describe()}")
            _warm(spec, ex, progress, say)
        for res in ex.imap_unordered(run_block, tasks):
            b = by_id[res.block_id]
            for run, data in res.histories.items():
                st.write_history(b.cell.key, run, data)
            st.write_block(b.id, res.rows)
            computed.append(b.id)
            st.notes.extend(f"cell {b.cell.key}: {n}" for n in res.notes)
            if res.compiled:
                note = (f"block {b.id}: its worker compiled kernels itself, with no "
                        f"progress line: {compiled_note(res.compiled)}")
                st.notes.append(note)
                say(f"{spec.name}: {note}")
            say(f"[{skipped + len(computed)}/{total}] {b.cell.describe()} runs "
                f"{b.start}-{b.stop - 1}: {res.wall_s:.1f} s")
    finally:
        try:
            st.flush(force=True)  # the finished blocks' records survive an interruption
        finally:
            if own:
                ex.close()
    return computed


def _sweep_result(spec: Sweep, root: Path, st: Store, blocks: list, computed: list[str],
                  skipped: int, format: str, t0: float) -> SweepResult:
    """The :class:`SweepResult`, with the final tables written when every block is done."""
    complete = skipped + len(computed) == len(blocks)
    result = SweepResult(spec, root, complete, len(blocks), len(computed), skipped,
                         time.perf_counter() - t0, notes=st.notes, computed_ids=computed)
    if complete:
        (result.results_csv, result.results_parquet, result.summary_csv,
         result.summary_parquet, result.summary) = st.finalise(blocks, format)
        result.wall_s = time.perf_counter() - t0
    return result


def run_sweep(spec: Sweep, store: str | Path, *, executor: Executor | None = None,
              progress: Callable[[str], None] | None = None, block: int | None = None,
              histories: bool = False, format: str = "csv", max_blocks: int | None = None,
              force: bool = False, block_format: str | None = None) -> SweepResult:
    """Run (or resume) a sweep into the folder ``store`` and return where its tables are.

    Parameters
    ----------
    spec:
        The :class:`Sweep`.
    store:
        Output folder.  If it holds a manifest of the same sweep, finished blocks are
        verified (checksum, row count) and kept, and only the missing or damaged ones run
        (resume); a different sweep there, or a damaged manifest, is refused.  A folder that
        holds files but no manifest is refused unless ``force``.
    executor:
        :class:`~dualarc.scale.executors.SerialExecutor`,
        :class:`~dualarc.scale.executors.LocalExecutor` or
        :class:`~dualarc.scale.executors.DaskExecutor`.  Default: a ``LocalExecutor`` with
        one process per core, closed at the end (an executor passed in is left open).
    progress:
        Called with one-line messages (``[done/total] cell ... runs a-b: s``).  Before the
        first block, the kernels numba has not cached are compiled in this process, a line
        per kernel (:mod:`dualarc.scale.warm`; a :class:`~dualarc.progress.Progress` shows
        each with its time left), so that the workers load them.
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
    force:
        Write into a non-empty folder that is not a sweep (only the store's own files are
        written; nothing else is deleted).
    block_format:
        ``"parquet"`` or ``"csv"`` block files for a new store (default: Parquet when
        ``pyarrow`` is installed); a resumed store keeps its own.
    """
    _check_sweep_arguments(spec, format, max_blocks)
    t0 = time.perf_counter()
    root = Path(store)
    st = Store.open(spec, root, block=block, histories=histories, force=force,
                    block_format=block_format)
    blocks = spec.blocks(st.block)
    say = progress or (lambda _msg: None)
    todo, skipped = _blocks_to_run(spec, st, blocks, root, max_blocks, say)
    computed = _run_blocks(spec, st, todo, skipped, len(blocks), executor, histories,
                           progress)
    return _sweep_result(spec, root, st, blocks, computed, skipped, format, t0)
