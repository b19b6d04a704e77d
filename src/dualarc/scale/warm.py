"""A sweep's first run on a fresh install that never looks hung: its kernels compiled here,
before the workers start, with a progress line per kernel.

numba compiles a kernel on its first call and caches it on disk (:mod:`dualarc._jit`).  A
worker process that compiles shows nothing: on a fresh cache a sweep's first blocks would sit
silent for the minute the filter kernel takes to compile.  :func:`warm_sweep` therefore runs,
in the sweep's own process and inside :func:`dualarc.kernels.compile_progress` (one line per
kernel, with its estimate), a 1 s one-run case of every distinct configuration the sweep's
cells fly (:func:`warm_cases`): the workers then load every kernel from numba's cache (a
forked pool even inherits them compiled).  When every kernel the sweep needs is cached it
does nothing.

Which kernels (:func:`sweep_kernels`): the plant's alone for a sweep whose estimators are
all array algorithms (:data:`PLANT_ONLY_ESTIMATORS`: numpy, no compiled kernel); otherwise
the study's (:data:`dualarc.kernels.JOBS` ``["study"]``), every one of which the study's
warm-up (:func:`dualarc.studies.feasibility.warm_up`, run first) compiles, so the count the
first line announces is the count that compiles.

A worker that compiles anyway (a type signature the warm-up did not give a kernel, or a Dask
cluster's workers, whose caches are their own) is not silent after the fact:
:func:`dualarc.scale.sweep.run_block` times every compile in the block
(``BlockResult.compiled``) and the sweep prints a line naming the kernels and their seconds.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import replace
from typing import Any

from ..kernels import JOBS, KERNELS, cold_kernels, compile_progress
from ..progress import format_duration
from ..studies.feasibility import CaseConfig, run_part, warm_up
from .grid import Sweep

__all__ = ["PLANT_ONLY_ESTIMATORS", "WARM_DURATION_S", "compiled_note", "remote_note",
           "sweep_kernels", "warm_cases", "warm_sweep"]

#: The study's estimators that run no compiled kernel of their own (numpy array algorithms):
#: a sweep of these alone compiles only the plant.
PLANT_ONLY_ESTIMATORS = frozenset({"array_rate_based", "array_signal_differencing",
                                   "array_sd_closed_loop", "complementary_filter"})
#: The flight time of a warm-up case (s): long enough to call every kernel a cell calls.
WARM_DURATION_S = 1.0
_DEFAULT = CaseConfig()


def _needs_filter(spec: Sweep) -> bool:
    return any(set(c.config.estimators) - PLANT_ONLY_ESTIMATORS or c.config.peers
               for c in spec.cells())


def sweep_kernels(spec: Sweep) -> tuple[str, ...]:
    """The kernels (``module:function``) the sweep's warm-up compiles on a fresh cache: the
    study's when any cell runs an estimator or peer outside :data:`PLANT_ONLY_ESTIMATORS`,
    else the plant's when any cell flies the built-in plant, else none."""
    if _needs_filter(spec):
        return JOBS["study"]
    if any(c.config.plant == "builtin" for c in spec.cells()):
        return JOBS["simulate"]
    return ()


def warm_cases(spec: Sweep) -> list[CaseConfig]:
    """One short one-run case per distinct configuration of the sweep's cells, in cell
    order: every field kept but those that change no kernel's argument types (the seed, the
    duration, the geometry's sizes, the bias values, the complementary filter's time
    constant); ``n_per_arc`` becomes 3 or 5 (below 5 the thesis pipeline is skipped)."""
    out: list[CaseConfig] = []
    for cell in spec.cells():
        c = cell.config
        w = replace(c, runs=1, seed=0, duration=WARM_DURATION_S, keep_data=False,
                    n_per_arc=3 if c.n_per_arc < 5 else 5, radius=_DEFAULT.radius,
                    gyro_bias=_DEFAULT.gyro_bias, bias_slope=_DEFAULT.bias_slope,
                    cf_tau=_DEFAULT.cf_tau, study="warm-up", seed_stream="")
        if w not in out:
            out.append(w)
    return out


def warm_sweep(spec: Sweep, progress: Any = None) -> float:
    """Compile, in this process, the kernels the sweep needs that numba has not cached (see
    the module docstring), with a progress line per kernel (``progress``: a
    :class:`~dualarc.progress.Progress`, a ``callable(message)`` or ``None``).  Returns the
    seconds it took: 0 when every kernel was cached (nothing is run then)."""
    names = sweep_kernels(spec)
    if not cold_kernels(names):
        return 0.0
    t0 = time.perf_counter()
    with compile_progress(progress, names), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # as in the blocks (run_block)
        if names == JOBS["study"]:
            warm_up()
        for case in warm_cases(spec):
            try:
                run_part(case)
            except Exception as exc:
                raise RuntimeError(
                    f"sweep {spec.name!r}: the kernels' warm-up case ({case.scenario}, "
                    f"estimators {', '.join(case.estimators)}) failed: "
                    f"{type(exc).__name__}: {exc}") from exc
    return time.perf_counter() - t0


def compiled_note(compiled: dict[str, float]) -> str:
    """``the filter kernel (48.2 s), input screening (1.1 s)``: what a worker compiled."""
    return ", ".join(f"{KERNELS[n].label if n in KERNELS else n} ({s:.1f} s)"
                     for n, s in compiled.items())


def remote_note(spec: Sweep, where: str) -> str:
    """What a sweep says before running on workers with caches of their own (a Dask cluster
    elsewhere): nothing is compiled here, their first blocks compile silently."""
    total = sum(KERNELS[n].default_s for n in sweep_kernels(spec))
    return (f"the workers of {where} compile the numba kernels their own cache lacks on "
            f"their first block, with no progress line (these kernels took "
            f"{format_duration(total)} together on the 2-core development machine); every "
            "block whose worker compiled says so")
