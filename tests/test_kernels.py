"""A first run that never looks hung: a progress line per compiling kernel, with an estimate
from measured compile times, and one compiled specialisation per kernel and job."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from importlib import import_module

import numpy as np
import pytest

from dualarc import _jit, kernels
from dualarc.progress import Progress

needs_numba = pytest.mark.skipif(not _jit.HAVE_NUMBA,
                                 reason="numba is not installed (extra 'fast'): nothing compiles")


def test_a_phase_past_its_estimate_says_so_never_about_0_s_left():
    stream = io.StringIO()
    ph = Progress(stream=stream).phase("compiling filter kernel 1/1", estimate_s=44.0)
    ph.t0 -= 10.0
    assert "about 34 s left" in ph.line()
    ph.t0 -= 33.8  # 0.2 s before the estimate: not "about 0 s left"
    assert "under 1 s left" in ph.line() and "0 s left" not in ph.line()
    ph.t0 -= 60.0
    assert ph.left() is None
    assert "longer than its 44 s estimate" in ph.line() and "left" not in ph.line()
    ph.stop()


def test_a_phase_shows_itself_only_once_started():
    from dualarc.progress import Phase

    stream = io.StringIO()
    p = Progress(stream=stream)
    ph = Phase(p, "reading", 3, detail="log.csv")
    assert stream.getvalue() == "" and p.suspend() == []
    assert ph.start(announce=True) is ph
    assert "reading" in stream.getvalue() and "log.csv" in stream.getvalue()
    assert p.suspend() == [ph]
    ph.stop()


def test_a_held_phase_is_silent_and_its_estimate_moves_on_by_the_time_held():
    stream = io.StringIO()
    p = Progress(stream=stream)
    outer = p.phase("estimating", estimate_s=2.0)
    held = p.suspend()
    assert held == [outer]
    outer.t0 -= 30.0  # 30 s of compiling while held
    outer._held_at -= 30.0
    outer._show(force=True)
    assert stream.getvalue() == ""
    p.resume(held)
    assert outer.estimate_s == pytest.approx(32.0, abs=0.5)
    assert "longer than" not in outer.line()
    outer.finish()


def _monitor(monkeypatch, tmp_path, cold, stored=None):
    stored = stored or {}
    monkeypatch.setattr(kernels, "stored_time", lambda name: stored.get(name))
    monkeypatch.setattr(kernels, "_store", lambda name: tmp_path / kernels.STORE_NAME)
    stream = io.StringIO()
    return kernels.CompileMonitor(Progress(stream=stream), cold), stream


def test_the_compile_lines_count_the_kernels_and_estimate_each(monkeypatch, tmp_path):
    plant, run = "dualarc.plant.kernel:simulate_batch", "dualarc.estimators.filter_kernel:run"
    mon, stream = _monitor(monkeypatch, tmp_path, [plant, run])
    mon.announce()
    mon.start(plant)
    mon.end(plant, 2 * kernels.KERNELS[plant].default_s, [])
    # this machine compiled the plant twice as slowly as the development machine: the
    # filter's estimate grows, weighted toward 1 while only 2.2 s of defaults are measured
    d = kernels.KERNELS[plant].default_s
    speed = (2 * d + kernels._SPEED_PRIOR_S) / (d + kernels._SPEED_PRIOR_S)
    assert 1.0 < speed < 2.0 and mon.speed() == pytest.approx(speed)
    assert mon.estimate(run) == pytest.approx(speed * kernels.KERNELS[run].default_s)
    mon.start(run)
    mon._phase.t0 -= 1.5
    mon.end(run, 1.5, [])
    text = stream.getvalue()
    assert "compiling 2 numba kernel(s), first run only" in text
    assert "development machine" in text
    assert "compiling plant simulation loop 1/2 (first run only)" in text
    assert "1 more after it, about 48 s" in text  # the filter's default, before any was done
    assert "compiling filter kernel 2/2 (first run only)" in text and "the last" in text
    assert "about 0 s left" not in text
    # every compile's time is stored for the next run's estimate
    saved = kernels._read(tmp_path / kernels.STORE_NAME)
    assert saved == {plant: pytest.approx(4.4), run: pytest.approx(1.5)}


def test_a_stored_time_is_the_estimate_and_a_callee_compiled_inside_counts(monkeypatch,
                                                                            tmp_path):
    deriv, sim = "dualarc.plant.kernel:derivative", "dualarc.plant.kernel:simulate_batch"
    mon, stream = _monitor(monkeypatch, tmp_path, [deriv, sim], stored={sim: 7.0})
    assert mon.estimate(sim) == 7.0
    mon.announce()
    assert "(1 of 2)" in stream.getvalue()
    mon.start(sim)
    mon.end(sim, 7.2, [deriv])  # derivative compiled while simulate_batch was typed
    assert mon.done == {deriv, sim} and mon.left_after(sim) == (0, 0.0)
    mon.start("dualarc.some.module:unlisted")  # a kernel no job lists: counted when it starts
    assert "unlisted 3/3" in stream.getvalue()
    mon.abandon()


def test_every_job_names_registered_kernels_that_exist():
    for job, names in kernels.JOBS.items():
        for name in names:
            assert name in kernels.KERNELS, f"{job}: {name} has no entry in KERNELS"
    for k in kernels.KERNELS.values():
        assert callable(getattr(import_module(k.module), k.function)), k.name
        assert k.default_s > 0


def test_kernel_input_is_one_type_whatever_the_caller_holds():
    a = np.arange(12.0).reshape(3, 4)
    ro = a.copy()
    ro.flags.writeable = False
    for x in (a, ro, a.T, a[:, :2], a.astype(np.float32)):
        v = _jit.kernel_input(x)
        assert v.flags.c_contiguous and not v.flags.writeable and v.dtype == float
        np.testing.assert_array_equal(v, x)
    assert a.flags.writeable  # the caller's array is left as it was
    assert np.shares_memory(_jit.kernel_input(a), a)  # no copy where none is needed


@needs_numba
def test_the_study_warm_up_compiles_every_signature_the_study_runs():
    """After the warm-up (1 run of 1 s), a study of several runs compiles nothing new: every
    kernel keeps the specialisations the warm-up gave it (a first run's compile lines cover
    the whole job)."""
    from dualarc.studies.feasibility import StudyConfig, run_cases, warm_up

    warm_up()
    dispatchers = {name: getattr(import_module(k.module), k.function)
                   for name, k in kernels.KERNELS.items()
                   if name in kernels.JOBS["study"]}
    before = {name: set(d.signatures) for name, d in dispatchers.items()}
    cfg = StudyConfig(runs=3, duration=1.0, scenarios=("phase1", "phase3"),
                      peers=("gyro-only",))
    run_cases(cfg.cases())
    after = {name: set(d.signatures) for name, d in dispatchers.items()}
    assert after == before


@needs_numba
def test_a_cold_cache_shows_a_line_per_kernel_and_a_warm_one_none(tmp_path):
    """The smallest job that compiles (``dualarc simulate``, the plant's two kernels) in a
    fresh numba cache folder: a line per kernel with its count; the second run loads them
    and prints no compile line."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}

    def run(out: str) -> str:
        proc = subprocess.run([sys.executable, "-m", "dualarc", "simulate", "--duration", "1",
                               "--turbulence", "none", "--out", str(tmp_path / out)],
                              capture_output=True, text=True, env=env, check=True)
        return proc.stderr

    first = run("first")
    assert "compiling 2 numba kernel(s), first run only" in first
    assert "compiling plant dynamics 1/2 (first run only)" in first
    assert "compiling plant simulation loop 2/2 (first run only)" in first
    assert "about 0 s left" not in first
    stores = list((tmp_path / "numba").rglob(kernels.STORE_NAME))
    assert len(stores) == 1
    assert set(kernels._read(stores[0])) == set(kernels.JOBS["simulate"])
    second = run("second")
    assert "compiling" not in second
