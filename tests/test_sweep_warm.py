"""A sweep's first run on a fresh numba cache never looks hung: the kernels its cells need are
compiled in the sweep's own process, a progress line per kernel, before any block runs; the
workers then compile nothing, and a worker that does compile says so."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import replace
from importlib import import_module

import pytest

from dualarc import _jit, kernels
from dualarc.progress import format_duration
from dualarc.scale import BUILTIN_SWEEPS, SerialExecutor, Sweep, run_sweep
from dualarc.scale.sweep import BlockTask, run_block
from dualarc.scale.warm import (
    PLANT_ONLY_ESTIMATORS,
    remote_note,
    sweep_kernels,
    warm_cases,
    warm_sweep,
)
from dualarc.studies.feasibility import CaseConfig, run_part, warm_up

needs_numba = pytest.mark.skipif(not _jit.HAVE_NUMBA,
                                 reason="numba is not installed (extra 'fast'): nothing compiles")

#: The cheapest sweep that compiles: array algorithms only (numpy: the plant's two kernels),
#: 1 s of flight, two cells of one run.
TINY = textwrap.dedent("""
    import sys
    from dualarc.progress import Progress
    from dualarc.scale import LocalExecutor, Sweep, run_sweep
    from dualarc.studies.feasibility import CaseConfig

    spec = Sweep("tiny", CaseConfig(scenario="phase3", duration=1.0,
                                    estimators=("array_signal_differencing",)),
                 axes={"n_per_arc": [5, 7]}, runs=1)
    with LocalExecutor(2) as ex:
        res = run_sweep(spec, sys.argv[1], executor=ex, progress=Progress())
    print("complete", res.complete, "notes", len(res.notes))
""")


def _cell_lines(stderr: str) -> list[int]:
    return [i for i, line in enumerate(stderr.splitlines()) if "] n_per_arc=" in line]


@needs_numba
def test_a_cold_cache_sweep_shows_each_kernel_compiling_before_any_cell_result(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}

    def run(out: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-c", TINY, str(tmp_path / out)],
                              capture_output=True, text=True, env=env, check=True)

    first = run("first")
    lines = first.stderr.splitlines()
    compile_lines = [i for i, line in enumerate(lines) if "(first run only)" in line]
    cells = _cell_lines(first.stderr)
    assert "compiling 2 numba kernel(s), first run only" in first.stderr
    assert any("compiling plant dynamics 1/2 (first run only)" in line for line in lines)
    assert any("compiling plant simulation loop 2/2 (first run only)" in line
               for line in lines)
    assert len(cells) == 2 and compile_lines and max(compile_lines) < min(cells)
    # the workers loaded what this process compiled: no block reports a compile of its own
    assert "compiled kernels itself" not in first.stderr
    assert "complete True notes 0" in first.stdout
    stores = list((tmp_path / "numba").rglob(kernels.STORE_NAME))
    assert len(stores) == 1 and set(kernels._read(stores[0])) == set(kernels.JOBS["simulate"])
    second = run("second")
    assert "compiling" not in second.stderr and len(_cell_lines(second.stderr)) == 2


@needs_numba
def test_a_block_that_compiles_in_its_worker_times_each_kernel(tmp_path):
    """Without the warm-up (a worker with a cold cache of its own), run_block reports the
    kernels it compiled and their seconds."""
    code = textwrap.dedent("""
        from dualarc.scale.sweep import BlockTask, Sweep, run_block
        from dualarc.studies.feasibility import CaseConfig
        cell = Sweep("t", CaseConfig(scenario="phase3", duration=1.0,
                                     estimators=("array_signal_differencing",)),
                     runs=1).cells()[0]
        res = run_block(BlockTask("t", "b", cell.key, cell.config, 0, 1, 0))
        print(sorted(res.compiled), min(res.compiled.values()) > 0)
    """)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True).stdout
    assert out.strip() == f"{sorted(kernels.JOBS['simulate'])} True"


class _CompilingWorkers(SerialExecutor):
    """Serial, but every block reports a filter-kernel compile (a worker with its own
    cache), and its workers do not share this process's cache."""

    same_cache = False

    def imap_unordered(self, fn, tasks):
        for res in super().imap_unordered(fn, tasks):
            res.compiled = {"dualarc.estimators.filter_kernel:run": 51.3}
            yield res


def test_a_worker_compile_is_reported_and_a_remote_cluster_is_not_warmed_here(tmp_path):
    spec = Sweep("w", CaseConfig(scenario="phase3", duration=1.0,
                                 estimators=("array_signal_differencing",)),
                 axes={"n_per_arc": [5, 7]}, runs=1)
    said: list[str] = []
    res = run_sweep(spec, tmp_path / "s", executor=_CompilingWorkers(), progress=said.append)
    assert res.complete
    warned = [m for m in said if "compile the numba kernels their own cache lacks" in m]
    assert len(warned) == 1 and said.index(warned[0]) < min(
        i for i, m in enumerate(said) if m.startswith("[1/2]"))
    compiled = [m for m in said if "its worker compiled kernels itself, with no progress "
                "line: filter kernel (51.3 s)" in m]
    assert len(compiled) == 2
    assert sum("filter kernel (51.3 s)" in n for n in res.notes) == 2
    plant_s = sum(kernels.KERNELS[n].default_s for n in kernels.JOBS["simulate"])
    assert f"took {format_duration(plant_s)} together" in remote_note(spec, "x")


def test_the_kernels_a_sweep_warms_follow_its_estimators():
    base = CaseConfig(scenario="phase3", duration=1.0)
    arrays = Sweep("a", replace(base, estimators=tuple(sorted(PLANT_ONLY_ESTIMATORS))),
                   axes={"n_per_arc": [5, 7]}, runs=1)
    assert sweep_kernels(arrays) == kernels.JOBS["simulate"]
    assert sweep_kernels(replace(arrays, base=replace(arrays.base, plant="jsbsim"))) == ()
    with_peer = Sweep("p", replace(base, estimators=("array_signal_differencing",),
                                   peers=("gyro-only",)), runs=1)
    assert sweep_kernels(with_peer) == kernels.JOBS["study"]
    for name, make in BUILTIN_SWEEPS.items():
        assert sweep_kernels(make()) == kernels.JOBS["study"], name


def test_the_warm_cases_are_one_short_run_per_distinct_kernel_configuration():
    count = BUILTIN_SWEEPS["arc_count"]()  # n = 3 (no thesis pipeline) and n >= 5: two kinds
    cases = warm_cases(count)
    assert [c.n_per_arc for c in cases] == [3, 5]
    assert all(c.runs == 1 and c.duration == 1.0 and not c.keep_data for c in cases)
    assert len(warm_cases(BUILTIN_SWEEPS["arc_radius"]())) == 1  # radius changes no type
    mode = BUILTIN_SWEEPS["estimator_mode"]()
    assert len(warm_cases(mode)) == mode.n_cells == 6  # phases x turbulence: kept apart
    grade = BUILTIN_SWEEPS["sensor_grade"]()
    assert sorted(c.sensors for c in warm_cases(grade)) == sorted(
        c.config.sensors for c in grade.cells())


def test_a_cached_sweep_warms_nothing(monkeypatch):
    monkeypatch.setattr("dualarc.scale.warm.cold_kernels", lambda names: [])
    monkeypatch.setattr("dualarc.scale.warm.run_part", pytest.fail)
    assert warm_sweep(BUILTIN_SWEEPS["arc_count"](quick=True), print) == 0.0


@needs_numba
@pytest.mark.slow
def test_after_the_warm_up_the_built_in_sweeps_blocks_compile_nothing():
    """Every quick built-in sweep: its warm-up cases (after the study's, as warm_sweep runs
    them), then the first run of every cell: no kernel gains a signature and no block
    reports a compile (a first run's compile lines cover the whole sweep)."""
    specs = [make(quick=True) for make in BUILTIN_SWEEPS.values()]
    warm_up()
    for spec in specs:
        for case in warm_cases(spec):
            run_part(case)
    dispatchers = {n: getattr(import_module(k.module), k.function)
                   for n, k in kernels.KERNELS.items() if n in kernels.JOBS["study"]}
    before = {n: set(d.signatures) for n, d in dispatchers.items()}
    for spec in specs:
        for cell in spec.cells():
            res = run_block(BlockTask(spec.name, "b", cell.key, cell.config, 0, 1, spec.seed))
            assert res.compiled == {}, (spec.name, cell.describe())
    assert {n: set(d.signatures) for n, d in dispatchers.items()} == before
