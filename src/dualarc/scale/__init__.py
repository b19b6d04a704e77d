"""Scale: Monte Carlo sweeps over study configurations, resumable, on one machine or a Dask
cluster (see ``docs/scale.md``).

>>> from dualarc.scale import Sweep, run_sweep, SerialExecutor
>>> from dualarc.studies.feasibility import CaseConfig
>>> spec = Sweep("demo", CaseConfig(scenario="phase3", turbulence=True,
...                                 estimators=("mekf_gnss",)),
...              axes={"n_per_arc": [5, 13]}, runs=4, seed=1)     # doctest: +SKIP
>>> res = run_sweep(spec, "sweeps/demo", executor=SerialExecutor())  # doctest: +SKIP
>>> res.summary_csv                                                 # doctest: +SKIP

The names below are imported on first use (PEP 562), so that registering the ``sweep``
command in :mod:`dualarc.cli` does not load the numerical stack.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .executors import (
        DaskExecutor,
        Executor,
        LocalExecutor,
        SerialExecutor,
        check_scheduler_address,
        make_executor,
    )
    from .sweep import (
        BUILTIN_SWEEPS,
        ROW_COLUMNS,
        SUMMARY_COLUMNS,
        SWEEPABLE,
        Block,
        Cell,
        Sweep,
        SweepResult,
        TrendTable,
        arc_count,
        arc_radius,
        cell_key,
        estimator_mode,
        load_sweep,
        read_table,
        run_block,
        run_seed,
        run_sweep,
        sensor_grade,
        summarise,
        summarise_arc_count,
        summarise_arc_radius,
        summarise_trend,
        turbulence_level,
    )

_EXECUTORS = ("DaskExecutor", "Executor", "LocalExecutor", "SerialExecutor",
              "check_scheduler_address", "make_executor")

__all__ = [
    "BUILTIN_SWEEPS",
    "ROW_COLUMNS",
    "SUMMARY_COLUMNS",
    "SWEEPABLE",
    "Block",
    "Cell",
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "SerialExecutor",
    "Sweep",
    "SweepResult",
    "TrendTable",
    "arc_count",
    "arc_radius",
    "cell_key",
    "check_scheduler_address",
    "estimator_mode",
    "load_sweep",
    "make_executor",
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


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = import_module(".executors" if name in _EXECUTORS else ".sweep", __name__)
    value = getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
