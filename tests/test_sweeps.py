"""Tests of the sweep engine (dualarc.scale): grid expansion, per-run seeds, the tidy table and
its summary, resume, executors (serial, process pool, Dask LocalCluster), the CLI, and the
batched-versus-one-at-a-time agreement of the plant, the sensors and the MEKF."""

from __future__ import annotations

import argparse
import csv
import math
import os
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from dualarc.scale import (
    BUILTIN_SWEEPS,
    ROW_COLUMNS,
    SUMMARY_COLUMNS,
    DaskExecutor,
    LocalExecutor,
    SerialExecutor,
    Sweep,
    arc_count,
    arc_radius,
    cell_key,
    check_scheduler_address,
    estimator_mode,
    load_sweep,
    read_table,
    run_seed,
    run_sweep,
    sensor_grade,
    summarise,
    summarise_arc_count,
    turbulence_level,
)
from dualarc.sensors.errors import PRESETS
from dualarc.studies.feasibility import CaseConfig, run_case
from dualarc.units import INCH

#: A cheap case: 2 s of Phase I in light turbulence, two MEKF modes (~0.03 s a run).
CHEAP = CaseConfig(scenario="phase1", turbulence=True, turbulence_level="light", duration=2.0,
                   estimators=("mekf_gnss", "mekf_reference"), study="test")


def _spec(runs: int = 3, **kw) -> Sweep:
    kw.setdefault("axes", {"n_per_arc": [5, 9]})
    return Sweep("t", CHEAP, runs=runs, seed=11, **kw)


def _read(path) -> bytes:
    with open(path, "rb") as fh:
        return fh.read()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The reference sweep, serial, uninterrupted."""
    store = tmp_path_factory.mktemp("ref")
    return run_sweep(_spec(), store, executor=SerialExecutor(), block=2)


# --------------------------------------------------------------------------- specification
def test_grid_points_and_blocks():
    s = Sweep("g", CHEAP, axes={"n_per_arc": [5, 7], "radius": [1 * INCH, 2 * INCH, 3 * INCH]},
              runs=5)
    cells = s.cells()
    assert len(cells) == 6 and s.n_cells == 6
    assert [c.params for c in cells[:3]] == [{"n_per_arc": 5, "radius": r * INCH}
                                             for r in (1, 2, 3)]  # first axis slowest
    assert cells[4].config == replace(CHEAP, runs=1, seed=0, n_per_arc=7, radius=2 * INCH)
    assert len({c.key for c in cells}) == 6
    assert cells[4].key == cell_key(replace(CHEAP, n_per_arc=7, radius=2 * INCH, runs=9, seed=3))
    blocks = s.blocks(2)
    assert [(b.start, b.stop) for b in blocks[:3]] == [(0, 2), (2, 4), (4, 5)]
    assert len(blocks) == 18
    # points x grid; numpy scalars normalised; no axes or points: the base alone
    p = Sweep("p", CHEAP, points=[{"turbulence": False}, {"turbulence_level": "severe"}],
              axes={"n_per_arc": np.array([5, 7])})
    assert [c.params for c in p.cells()] == [
        {"turbulence": False, "n_per_arc": 5}, {"turbulence": False, "n_per_arc": 7},
        {"turbulence_level": "severe", "n_per_arc": 5},
        {"turbulence_level": "severe", "n_per_arc": 7}]
    assert type(p.cells()[0].config.n_per_arc) is int
    assert len(Sweep("one", CHEAP).cells()) == 1
    # round trip through the manifest form
    assert Sweep.from_dict(s.to_dict()) == s and Sweep.from_dict(p.to_dict()) == p
    assert Sweep.from_dict(s.to_dict()).fingerprint() == s.fingerprint()


def test_builtin_sweeps():
    from dualarc.scale.cli import SWEEP_NAMES_HELP

    assert set(BUILTIN_SWEEPS) == {"arc_count", "arc_radius", "sensor_grade",
                                   "turbulence_level", "estimator_mode", "array_rate_sensor"}
    assert list(SWEEP_NAMES_HELP) == list(BUILTIN_SWEEPS)
    a = arc_count()
    assert [c.params["n_per_arc"] for c in a.cells()] == list(range(3, 26, 2)) and a.runs == 20
    assert {"mekf_reference", "mekf_gnss", "ekf"} <= set(a.base.estimators)
    r = arc_radius(runs=5)
    assert_allclose([c.config.radius / INCH for c in r.cells()], [1, 2, 3, 4, 6, 8, 12])
    assert r.runs == 5
    assert [c.config.sensors for c in sensor_grade().cells()] == list(PRESETS)
    t = turbulence_level()
    assert [(c.config.turbulence, c.config.turbulence_level if c.config.turbulence else "-")
            for c in t.cells()] == [(False, "-"), (True, "light"), (True, "moderate"),
                                    (True, "severe")]
    e = estimator_mode()
    assert e.n_cells == 6 and "ekf" in e.base.estimators and "mekf_none" in e.base.estimators
    for f in BUILTIN_SWEEPS.values():
        q = f(quick=True)
        assert q.runs == 2 and q.n_cells <= 4
        assert f(quick=True, runs=3).runs == 3


def test_run_seeds_stable_and_independent_of_order():
    key = "0123456789abcdef"
    # pinned: changing the derivation would silently change every published sweep
    assert run_seed(0, key, 0) == 6394359053631079315
    assert run_seed(7, key, 3) == 8673480405715789797
    seeds = {run_seed(s, k, r) for s in (0, 1) for k in (key, "fedcba9876543210")
             for r in range(5)}
    assert len(seeds) == 20 and all(0 <= x < 2**63 for x in seeds)
    a = Sweep("o", CHEAP, axes={"n_per_arc": [5, 9]}, seed=3)
    b = Sweep("o", CHEAP, axes={"n_per_arc": [9, 5]}, seed=3)
    ka = {c.params["n_per_arc"]: c.key for c in a.cells()}
    kb = {c.params["n_per_arc"]: c.key for c in b.cells()}
    assert ka == kb  # a cell's key (hence its seeds) does not depend on its position


def test_tidy_rows_one_per_run_and_metric(reference):
    res = reference
    assert res.complete and res.blocks_total == 4 and res.blocks_computed == 4
    rows = list(res.rows())
    with open(res.results_csv, newline="") as fh:
        assert next(csv.reader(fh)) == [n for n, _ in ROW_COLUMNS]
    keys = [(r["cell"], r["run"], r["estimator"], r["quantity"], r["statistic"]) for r in rows]
    assert len(keys) == len(set(keys))  # one row per run and metric
    cells = res.spec.cells()
    per_run = {(r["cell"], r["run"]) for r in rows}
    assert per_run == {(c.key, i) for c in cells for i in range(3)}
    # every row is the run's own number: rerun one run directly
    cell = cells[1]
    seed = run_seed(11, cell.key, 2)
    direct = run_case(replace(cell.config, runs=1, seed=seed)).rows
    mine = [r for r in rows if r["cell"] == cell.key and r["run"] == 2]
    assert len(mine) == len(direct)
    for d, m in zip(direct, mine, strict=True):
        assert (m["estimator"], m["quantity"], m["statistic"]) == (
            d["estimator"], d["quantity"], d["statistic"])
        assert m["seed"] == seed and m["n_per_arc"] == 9 and m["turbulence_level"] == "light"
        assert m["value"] == d["value"] or (math.isnan(m["value"]) and math.isnan(d["value"]))
    t = read_table(res.results_csv)
    assert t["value"].dtype == float and t["run"].dtype == int and len(t["cell"]) == len(rows)
    assert load_sweep(res.store) == res.spec


def test_summary_confidence_intervals(reference):
    rows = list(reference.rows())
    summ = reference.summary
    assert [list(s) for s in summ[:1]] == [[n for n, _ in SUMMARY_COLUMNS]]
    s = next(r for r in summ if r["estimator"] == "mekf_gnss" and r["quantity"] == "pitch_error"
             and r["statistic"] == "rmse" and r["n_per_arc"] == 5)
    v = np.array([r["value"] for r in rows if r["cell"] == s["cell"]
                  and r["estimator"] == "mekf_gnss" and r["quantity"] == "pitch_error"
                  and r["statistic"] == "rmse"])
    n = v.size
    half = stats.t.ppf(0.975, n - 1) * v.std(ddof=1) / np.sqrt(n)
    assert s["n"] == n == 3 and s["n_nonfinite"] == 0
    assert s["mean"] == pytest.approx(v.mean(), rel=1e-12)
    assert s["std"] == pytest.approx(v.std(ddof=1), rel=1e-12)
    assert s["ci95_low"] == pytest.approx(v.mean() - half, rel=1e-12)
    assert s["ci95_high"] == pytest.approx(v.mean() + half, rel=1e-12)
    assert (s["min"], s["max"]) == (v.min(), v.max())
    on_disk = read_table(reference.summary_csv)
    assert len(on_disk["mean"]) == len(summ)
    # non-finite values are counted apart; n = 1 has no interval
    base = {n: rows[0][n] for n, _ in ROW_COLUMNS}
    synth = [{**base, "value": x} for x in (1.0, 2.0, float("nan"), 4.0)]
    (one,) = summarise(synth)
    assert one["n"] == 3 and one["n_nonfinite"] == 1 and one["mean"] == pytest.approx(7 / 3)
    (single,) = summarise(synth[:1])
    assert single["n"] == 1 and math.isnan(single["ci95_low"]) and math.isnan(single["std"])


def test_resume_skips_finished_blocks(tmp_path, reference):
    spec = _spec()
    part = run_sweep(spec, tmp_path, executor=SerialExecutor(), block=2, max_blocks=1)
    assert not part.complete and part.results_csv is None and part.blocks_computed == 1
    (first,) = (tmp_path / "blocks").glob(f"{part.computed_ids[0]}.*")  # .parquet or .csv
    stamp = os.stat(first).st_mtime_ns

    class Interrupted(Exception):
        pass

    class Flaky(SerialExecutor):
        """Runs one task, then dies (an interrupted job)."""

        calls = 0

        def imap_unordered(self, fn, tasks):
            for task in tasks:
                Flaky.calls += 1
                if Flaky.calls > 1:
                    raise Interrupted("killed")
                yield fn(task)

    with pytest.raises(Interrupted):
        run_sweep(spec, tmp_path, executor=Flaky())
    assert len([p for p in (tmp_path / "blocks").iterdir() if not p.name.startswith(".")]) == 2
    assert not list((tmp_path / "blocks").glob(".*tmp*"))

    seen: list[str] = []

    class Counting(SerialExecutor):
        def imap_unordered(self, fn, tasks):
            for task in tasks:
                seen.append(task.block_id)
                yield fn(task)

    done = run_sweep(spec, tmp_path, executor=Counting())  # block size from the manifest
    assert done.complete and done.blocks_skipped == 2 and done.blocks_computed == 2
    assert part.computed_ids[0] not in seen and len(seen) == 2
    assert os.stat(first).st_mtime_ns == stamp  # not rewritten
    assert _read(done.results_csv) == _read(reference.results_csv)
    assert _read(done.summary_csv) == _read(reference.summary_csv)
    again = run_sweep(spec, tmp_path, executor=Counting())
    assert again.blocks_computed == 0 and len(seen) == 2
    # another sweep in the same folder is refused
    with pytest.raises(ValueError, match="different sweep"):
        run_sweep(_spec(runs=4), tmp_path, executor=SerialExecutor())
    with pytest.raises(ValueError, match="block=2"):
        run_sweep(spec, tmp_path, executor=SerialExecutor(), block=3)


def test_block_size_does_not_change_results(tmp_path, reference):
    res = run_sweep(_spec(), tmp_path, executor=SerialExecutor(), block=1)
    assert res.blocks_total == 6
    assert _read(res.results_csv) == _read(reference.results_csv)


def test_process_pool_and_dask_give_identical_rows(tmp_path, reference):
    with LocalExecutor(workers=2) as ex:
        loc = run_sweep(_spec(), tmp_path / "local", executor=ex, block=2)
    assert _read(loc.results_csv) == _read(reference.results_csv)
    assert _read(loc.summary_csv) == _read(reference.summary_csv)
    pytest.importorskip("distributed")
    with DaskExecutor(n_workers=1, threads_per_worker=2, processes=False) as ex:
        assert ex.workers == 2
        dk = run_sweep(_spec(), tmp_path / "dask", executor=ex, block=2)
    assert _read(dk.results_csv) == _read(reference.results_csv)
    assert _read(dk.summary_csv) == _read(reference.summary_csv)


def test_parquet_output(tmp_path, reference):
    pq = pytest.importorskip("pyarrow.parquet")
    res = run_sweep(_spec(), tmp_path, executor=SerialExecutor(), block=2, format="parquet")
    t = pq.read_table(res.results_parquet)
    csv_t = read_table(reference.results_csv)
    assert t.num_rows == len(csv_t["value"]) and t.column_names == [n for n, _ in ROW_COLUMNS]
    assert_allclose(np.asarray(t.column("value"), dtype=float), csv_t["value"], rtol=0,
                    atol=0, equal_nan=True)
    assert pq.read_table(res.summary_parquet).num_rows == len(reference.summary)


def test_histories_only_when_asked(tmp_path):
    spec = Sweep("h", replace(CHEAP, estimators=("mekf_gnss",)), runs=1)
    res = run_sweep(spec, tmp_path / "h", executor=SerialExecutor(), histories=True)
    (f,) = (tmp_path / "h" / "histories").rglob("*.npz")
    with np.load(f) as d:
        assert {"traj.euler", "mekf_gnss.euler", "log_array"} <= set(d.files)
    assert res.complete
    res2 = run_sweep(spec, tmp_path / "m", executor=SerialExecutor())
    assert not (tmp_path / "m" / "histories").exists() and res2.complete
    with pytest.raises(ValueError, match="histories"):
        run_sweep(spec, tmp_path / "h", executor=SerialExecutor())


# --------------------------------------------------------------------------- trend table
def test_arc_count_summary_recovers_a_power_law():
    rows = []
    base = {n: None for n, _ in SUMMARY_COLUMNS}
    for n_arc in (3, 5, 9, 25):
        m = 2 * n_arc + 3
        for est, val in (("noise_limited", 0.1 * m**-0.5), ("identity", 1e-15)):
            for q in ("pitch_error", "roll_error"):
                rows.append({**base, "estimator": est, "truth_fed": False, "quantity": q,
                             "statistic": "rmse", "n_per_arc": n_arc, "radius_m": 3 * INCH,
                             "n": 10, "mean": val, "std": 0.0, "ci95_low": val,
                             "ci95_high": val})
    table = summarise_arc_count(rows)
    fit = {(f["estimator"], f["quantity"]): f for f in table.fits}
    assert fit["noise_limited", "pitch_error"]["exponent"] == pytest.approx(-0.5, abs=1e-12)
    assert math.isnan(fit["identity", "roll_error"]["exponent"])
    assert "identity" in fit["identity", "roll_error"]["note"]
    assert [r["accelerometers"] for r in table.rows[:4]] == [9, 13, 21, 53]
    assert "noise_limited" in table.format()


# --------------------------------------------------------------------------- bad input
def test_bad_input():
    with pytest.raises(ValueError, match="unknown sweep parameter 'n_arcs'"):
        Sweep("x", CHEAP, axes={"n_arcs": [3]})
    with pytest.raises(ValueError, match="axis 'radius' is empty"):
        Sweep("x", CHEAP, axes={"radius": []})
    with pytest.raises(ValueError, match="cannot be swept"):
        Sweep("x", CHEAP, axes={"runs": [1, 2]})
    with pytest.raises(ValueError, match="n_per_arc"):
        Sweep("x", CHEAP, axes={"n_per_arc": [5, 4]})  # validated before anything runs
    with pytest.raises(ValueError, match="both a point and the axes"):
        Sweep("x", CHEAP, axes={"n_per_arc": [5]}, points=[{"n_per_arc": 7}])
    with pytest.raises(ValueError, match="same configuration"):
        Sweep("x", CHEAP, points=[{"n_per_arc": 13}, {}])
    with pytest.raises(ValueError, match="repeats"):
        Sweep("x", CHEAP, axes={"n_per_arc": [5, 5]})
    with pytest.raises(ValueError, match="points' is empty"):
        Sweep("x", CHEAP, points=[])
    with pytest.raises(ValueError, match="runs"):
        Sweep("x", CHEAP, runs=0)
    with pytest.raises(ValueError, match="format"):
        run_sweep(Sweep("x", CHEAP, runs=1), "/nonexistent/never", format="xlsx")
    for bad in ("localhost:8786", "tcp://host", "tcp://host:0", "tcp://host:99999",
                "http://host:8786", "tcp:/host:1", "", None, 8786):
        with pytest.raises(ValueError, match="scheduler address"):
            check_scheduler_address(bad)
    for good in ("tcp://10.0.0.5:8786", "tcp://node-1.cluster:8786", "tls://[::1]:8786"):
        assert check_scheduler_address(good) == good
    with pytest.raises(ValueError, match="scheduler address"):
        DaskExecutor("10.0.0.5:8786")
    with pytest.raises(ValueError, match="workers"):
        LocalExecutor(workers=0)


# --------------------------------------------------------------------------- CLI
def _parser():
    from dualarc.scale.cli import add_sweep_parser

    p = argparse.ArgumentParser(prog="dualarc")
    add_sweep_parser(p.add_subparsers(dest="command"))
    return p


def _check_truth_fed_marks(out: str, folder) -> None:
    """Every console row of an estimator whose summary rows are truth-fed carries
    [TRUTH-FED], and no other row does."""
    from dualarc.scale.store import read_table
    from dualarc.scale.summary import TRUTH_FED_MARK, is_truth_fed

    t = read_table(folder / "summary.csv")
    rows = [dict(zip(t, v, strict=True)) for v in zip(*t.values(), strict=True)]
    fed = {r["estimator"] for r in rows if is_truth_fed(r)}
    honest = {r["estimator"] for r in rows if not is_truth_fed(r)}
    assert fed and honest and not fed & honest
    seen = set()
    for line in out.splitlines():
        words = line.split()
        for est in fed | honest:
            if est in words:
                seen.add(est)
                assert (TRUTH_FED_MARK in line) == (est in fed), line
    assert fed & seen and honest & seen
    assert "[TRUTH-FED]: the estimator is fed the true" in out


def test_trend_table_marks_truth_fed_rows():
    from dualarc.scale.store import SUMMARY_COLUMNS
    from dualarc.scale.summary import summarise_arc_count

    base = {n: None for n, _ in SUMMARY_COLUMNS}
    rows = []
    for n_arc in (5, 9, 13):
        for est, fed, label in (("honest", False, "MEKF: INS"),
                                ("fed_flag", True, "x"),
                                ("fed_label", "False", "TRUTH-FED array attitude")):
            for q in ("pitch_error", "roll_error"):
                rows.append({**base, "estimator": est, "truth_fed": fed, "label": label,
                             "quantity": q, "statistic": "rmse", "n_per_arc": n_arc,
                             "radius_m": 3 * INCH, "n": 10, "mean": 0.1 / n_arc, "std": 0.0,
                             "ci95_low": 0.1, "ci95_high": 0.1})
    text = summarise_arc_count(rows).format()
    for line in text.splitlines():
        if "honest" in line:
            assert "[TRUTH-FED]" not in line, line
        if "fed_flag" in line or "fed_label" in line:
            assert "[TRUTH-FED]" in line, line
    assert "[TRUTH-FED]: the estimator is fed the true" in text


def test_cli_sweep(tmp_path, capsys):
    from dualarc.scale.cli import cmd_sweep

    p = _parser()
    argv = ["sweep", "turbulence_level", "--quick", "--out", str(tmp_path), "--workers", "1",
            "--no-progress", "--runs", "2"]
    assert cmd_sweep(p.parse_args(argv)) == 0
    out = capsys.readouterr().out
    assert "sweep turbulence_level: 3 cell(s) x 2 run(s)" in out and "mekf_gnss" in out
    _check_truth_fed_marks(out, tmp_path)
    assert (tmp_path / "results.csv").exists() and (tmp_path / "summary.csv").exists()
    assert cmd_sweep(p.parse_args(argv)) == 0
    assert "0 block(s) computed, 3 resumed" in capsys.readouterr().out
    assert cmd_sweep(p.parse_args([*argv[:-2], "--runs", "3"])) == 1  # a different sweep
    assert "different sweep" in capsys.readouterr().err
    bad = ["sweep", "arc_count", "--out", str(tmp_path / "b")]
    assert cmd_sweep(p.parse_args([*bad, "--scheduler", "localhost:8786"])) == 2
    assert "PROTOCOL://HOST:PORT" in capsys.readouterr().err
    assert cmd_sweep(p.parse_args([*bad, "--runs", "0"])) == 2
    assert cmd_sweep(p.parse_args([*bad, "--workers", "0"])) == 2
    with pytest.raises(SystemExit):
        p.parse_args(["sweep", "no_such_sweep"])


def test_cli_arc_count_quick(tmp_path, capsys):
    from dualarc.scale.cli import cmd_sweep

    args = _parser().parse_args(["sweep", "arc_count", "--quick", "--out", str(tmp_path),
                                 "--workers", "2", "--no-progress", "--format", "parquet"])
    assert cmd_sweep(args) == 0
    out = capsys.readouterr().out
    assert "power-law fits" in out and "mekf_reference" in out
    _check_truth_fed_marks(out, tmp_path)
    assert (tmp_path / "results.parquet").exists() or "pyarrow" in out


# --------------------------------------------------------------------------- batched == single
def test_plant_batch_equals_single_runs_on_identical_gusts():
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.plant.simulate import simulate, trim
    from dualarc.plant.turbulence import GustRecord

    sc = get_scenario("phase3").with_options(duration=3.0)
    gusts = run_scenario(sc, turbulence="severe", rng=np.random.default_rng(3), batch=3)
    rec = GustRecord(time=gusts.time, velocity=gusts.gust_velocity, rates=gusts.gust_rates,
                     sigma=(0, 0, 0), scale_length=(0, 0, 0))
    tr = trim(condition=sc.condition)
    kw = {"dt": sc.dt, "inputs": sc.inputs, "law": sc.law, "condition": sc.condition,
          "initial": tr}
    batch = simulate(sc.duration, gusts=rec, **kw)
    assert batch.n_runs == 3
    for b in range(3):
        one = GustRecord(time=rec.time, velocity=rec.velocity[b : b + 1],
                         rates=rec.rates[b : b + 1], sigma=(0, 0, 0), scale_length=(0, 0, 0))
        single = simulate(sc.duration, gusts=one, **kw)
        for name in ("quaternion", "omega", "specific_force", "velocity_body", "position_ned",
                     "acceleration_body", "airspeed", "alpha"):
            assert_allclose(getattr(single, name)[0], getattr(batch, name)[b], rtol=0,
                            atol=1e-12, err_msg=name)


@pytest.fixture(scope="module")
def three_runs():
    from dualarc.plant.scenarios import run_scenario

    return run_scenario("phase3", turbulence="moderate", rng=np.random.default_rng(8), batch=3)


def test_sensors_batch_equals_single_runs(three_runs):
    from dualarc.sensors.errors import AccelerometerModel, GyroModel, SensorSpec
    from dualarc.sensors.simulate import measure

    # the deterministic sensor model (everything but the draws), run by run
    clean = SensorSpec("clean", AccelerometerModel(noise_std=0.0), GyroModel(noise_std=0.0))
    kw = {"air_data_noise": (0.0, 0.0), "gnss_velocity_std": 0.0}
    batch = measure(three_runs, clean, np.random.default_rng(1), **kw)
    for b in range(3):
        one = measure(three_runs.run(b), clean, np.random.default_rng(1), **kw)
        for name in ("gyro", "accel", "array", "airspeed", "alpha", "beta", "gnss_velocity"):
            assert_allclose(getattr(one, name)[0], getattr(batch, name)[b], rtol=0, atol=1e-12,
                            equal_nan=True, err_msg=name)
    # the draws: run b of a batch gets the same noise whatever the batch size
    noisy = measure(three_runs, "thesis", np.random.default_rng(2))
    for b in range(3):
        sub = replace(three_runs, **{f: getattr(three_runs, f)[: b + 1] for f in (
            "position_ned", "velocity_ned", "velocity_body", "quaternion", "euler", "omega",
            "omega_dot", "specific_force", "acceleration_body", "airspeed", "alpha", "beta",
            "alpha_dot", "gust_velocity", "gust_rates", "controls", "commands")})
        part = measure(sub, "thesis", np.random.default_rng(2))
        for name in ("gyro", "array", "gnss_velocity"):
            assert_allclose(getattr(part, name)[b], getattr(noisy, name)[b], rtol=0, atol=1e-12,
                            equal_nan=True, err_msg=name)
    one = measure(three_runs.run(0), "thesis", np.random.default_rng(2))
    assert_allclose(one.array[0], noisy.array[0], rtol=0, atol=1e-12)


def test_filter_batch_equals_single_runs(three_runs):
    """The study's honest rows (the one filter in each aiding mode): a batch of runs gives each
    run's numbers alone."""
    from dualarc.estimators.filter import estimate, models_for
    from dualarc.sensors.simulate import measure

    log = measure(three_runs, "thesis", np.random.default_rng(4))
    for mode in (("gravity", "reference"), ("gnss", "none"), ("gravity", "none")):
        batch = estimate(log, *models_for(log, *mode))
        for b in range(3):
            one = estimate(log.run(b), *models_for(log.run(b), *mode))
            assert_allclose(one.quaternion[0], batch.quaternion[b], rtol=0, atol=1e-12)
            assert_allclose(one.bias[0], batch.bias[b], rtol=0, atol=1e-12)
            assert_allclose(one.std[0], batch.std[b], rtol=0, atol=1e-12)


def test_cli_plant_option_reaches_the_sweep(monkeypatch, tmp_path):
    """``dualarc sweep NAME --plant jsbsim`` flies every cell on JSBSim's f16."""
    import argparse

    from dualarc.scale import cli as scli

    seen = {}

    def fake_run_sweep(spec, out, **kw):
        seen["plant"] = spec.base.plant
        raise KeyboardInterrupt  # stop before any flying; the CLI reports it as resumable

    monkeypatch.setattr("dualarc.scale.sweep.run_sweep", fake_run_sweep)
    p = argparse.ArgumentParser()
    scli.add_sweep_parser(p.add_subparsers(dest="command"))
    args = p.parse_args(["sweep", "arc_radius", "--quick", "--plant", "jsbsim", "--workers", "1",
                         "--out", str(tmp_path / "s"), "--no-progress"])
    assert scli.cmd_sweep(args) == 130
    assert seen["plant"] == "jsbsim"


def test_array_rate_sensor_sweep_cells_and_what_the_array_adds():
    """The sweep of the array as a rate sensor (issue 14): radius 3 in to 4 m by grade, calm
    Phase III, the filter with and without the array; on a 4 m baseline the array's rates
    must lower the bias error the filter reaches from its default models alone."""
    from dualarc.scale.builtins import array_rate_sensor
    from dualarc.studies.feasibility import run_case

    s = array_rate_sensor()
    cells = [(c.config.radius, c.config.sensors) for c in s.cells()]
    assert len(cells) == 12 and {r for r, _ in cells} >= {3 * INCH, 4.0}
    assert all(not c.config.turbulence for c in s.cells())
    assert set(s.base.estimators) == {"filter_auto", "filter_array_rates"}
    big = next(c.config for c in s.cells() if c.config.radius == 4.0
               and c.config.sensors == "adxrs450-adxl326-a")
    res = run_case(replace(big, runs=3))
    err = {(r["estimator"], r["quantity"]): r["value"] for r in res.rows
           if r["statistic"] == "mean_abs" and r["quantity"].endswith("rate_bias_error")}
    for q in ("roll_rate_bias_error", "pitch_rate_bias_error"):
        assert err[("filter_array_rates", q)] < 0.6 * err[("filter_auto", q)], (q, err)
