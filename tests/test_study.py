"""The feasibility study: thesis tables, labels, reproducibility, configuration, the command."""

from __future__ import annotations

import csv
import json
from html.parser import HTMLParser

import numpy as np
import pytest

import golden_cases as G
from dualarc.cli import main
from dualarc.studies.feasibility import CaseConfig, StudyConfig, run_case
from dualarc.studies.reference import published, published_value
from dualarc.studies.study import load_config, run_nominal

SMALL = StudyConfig(runs=2, scenarios=("phase1", "phase3"))


@pytest.fixture(scope="module")
def small_run():
    return run_nominal(SMALL)


def _table(run, table_id):
    return next(t for t in run.tables if t.table == table_id)


def test_published_values_are_shipped_with_the_package():
    vals = published()
    # 204 rows of the nominal, alternative-noise, complementary-filter and dead-reckoning
    # tables, and 1584 transcribed from Tables 4.10-4.13, 4.16-4.19, 4.22-4.25, 4.34-4.36
    assert len(vals) == 204 + 1584
    v = published_value(study="nominal", phase="I", turbulence=False,
                        estimator="array_signal_differencing", quantity="pitch_error",
                        statistic="max_abs")
    assert v is not None and v.value == pytest.approx(2.8422e-14) and v.table == "4.3"


def test_truth_fed_pipeline_reproduces_tables_4_3_and_4_4_at_round_off(small_run):
    """Fed the true attitude, signal differencing returns it up to floating-point round-off:
    every computed error is above zero (the attitude went through the algebra, not copied) and
    below 64 ulp of a 1 rad angle, 64 * 2.2e-16 rad = 8.1e-13 deg (measured: 2.5e-14 deg max,
    about 2 ulp; the thesis printed 5.8e-15 .. 3.9e-14)."""
    round_off_deg = 64 * np.finfo(float).eps * 180.0 / np.pi
    for tid in ("4.3", "4.4"):
        rows = [r for r in _table(small_run, tid).rows if np.isfinite(r["ours"])]
        assert len(rows) == 8, tid  # 2 phases x 2 turbulence x max/mean
        for r in rows:
            assert 0.0 < r["ours"] <= round_off_deg, r
            assert r["run_max"] <= round_off_deg, r
            assert np.isfinite(r["thesis"]), r  # paired with its published row
            assert r["truth_fed"] and r["label"].startswith("TRUTH-FED")


def test_every_thesis_table_has_published_and_computed_values(small_run):
    ids = {t.table for t in small_run.tables}
    expected = ("4.1", "4.2", "4.3", "4.4", "4.8", "4.9", "4.20", "4.21", "4.28", "4.29",
                "4.37-4.42", "4.43")
    for tid in (*expected, "estimators"):
        assert tid in ids, tid
    for t in small_run.tables:
        if t.table not in expected:
            continue  # e.g. Phase II tables: Phase II is not in this small configuration
        computed = [r for r in t.rows if np.isfinite(r["ours"])]
        published_rows = [r for r in t.rows if np.isfinite(r["thesis"])]
        assert computed and published_rows, t.table


def test_labels_separate_truth_fed_from_honest_estimators(small_run):
    rows = small_run.rows
    by_est = {}
    for r in rows:
        by_est.setdefault(r["estimator"], set()).add((r["truth_fed"], r["label"]))
    for est in ("array_rate_based", "array_signal_differencing", "ekf", "complementary_filter",
                "dead_reckoning", "mekf_reference"):
        assert all(tf for tf, _ in by_est[est]), est
        assert all("TRUTH-FED" in lab for _, lab in by_est[est]), est
    for est in ("array_sd_closed_loop", "ekf_closed_loop", "mekf_none", "mekf_air_data",
                "mekf_gnss", "dead_reckoning_gnss"):
        assert not any(tf for tf, _ in by_est[est]), est
        assert not any("TRUTH" in lab for _, lab in by_est[est]), est


def test_closed_loop_pipeline_is_far_worse_than_the_truth_fed_one(small_run):
    def val(est, stat="max_abs"):
        return max(r["value"] for r in small_run.rows if r["estimator"] == est
                   and r["quantity"] == "pitch_error" and r["statistic"] == stat)

    assert val("array_signal_differencing") < 1e-12
    assert val("array_sd_closed_loop") > 1.0
    # the honest filters start from an alignment error drawn from P0 = (1 deg)^2 per axis
    assert val("mekf_reference", "mean_abs") < 0.2
    assert val("array_sd_closed_loop", "mean_abs") > 10 * val("mekf_reference", "mean_abs")


def test_same_seed_same_numbers_and_different_seed_differs():
    cfg = CaseConfig(scenario="phase2", turbulence=True, runs=2, seed=5,
                     estimators=("ekf", "mekf_gnss"))
    a = run_case(cfg).rows
    b = run_case(cfg).rows
    c = run_case(CaseConfig(**{**cfg.__dict__, "seed": 6})).rows
    assert [r["value"] for r in a] == [r["value"] for r in b]
    assert [r["value"] for r in a] != [r["value"] for r in c]


def test_toml_config_overrides_and_rejects_unknown_keys(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text('[study]\nruns = 3\nseed = 11\nscenarios = ["phase2"]\n')
    cfg = load_config(p)
    assert (cfg.runs, cfg.seed, cfg.scenarios) == (3, 11, ("phase2",))
    p.write_text("[study]\nrunz = 3\n")
    with pytest.raises(ValueError, match="runz"):
        load_config(p)
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "missing.toml")


def test_bad_case_configuration():
    with pytest.raises(ValueError, match="scenario"):
        CaseConfig(scenario="phase9")
    with pytest.raises(ValueError, match="runs"):
        CaseConfig(runs=0)
    with pytest.raises(ValueError, match="n_per_arc"):
        CaseConfig(n_per_arc=4)
    with pytest.raises(ValueError, match="sensors"):
        CaseConfig(sensors="unobtainium")


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.hrefs = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.srcs.append(a.get("src", ""))
        if tag == "a" and a.get("href"):
            self.hrefs.append(a["href"])


def test_study_quick_end_to_end(tmp_path, capsys):
    """``dualarc study --quick``: every table and figure file exists, the HTML parses, and its
    links and images resolve."""
    out = tmp_path / "report"
    assert main(["study", "--quick", "--out", str(out), "--no-progress"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 5 and "QUICK" in lines[0]  # the five lines of the result
    assert "finding:" in lines[1] and "identity map" in lines[1]
    assert "truth-fed:" in lines[2] and "Table 4.21" in lines[2]
    assert "best honest:" in lines[3] and lines[4].endswith(str(out / "index.html"))
    index = out / "index.html"
    assert index.exists() and (out / "report.md").exists() and (out / "config.json").exists()
    tables = sorted((out / "tables").glob("*.csv"))
    assert len(tables) >= 14
    # the study's numbers kept to the last bit (issue 19; tests/golden_cases.py)
    problems = G.compare("study_quick", G.study_record(out), {})
    assert not problems, "\n".join(problems)
    with tables[0].open() as fh:
        assert next(csv.reader(fh))
    figures = sorted((out / "figures").glob("*.png"))
    assert figures
    for fig in figures:
        assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    parser = _Links()
    parser.feed(index.read_text())
    assert parser.srcs
    for src in parser.srcs:
        assert src.startswith("data:image/png;base64,") or (out / src).exists()
    for href in parser.hrefs:
        if not href.startswith(("http", "#", "mailto:")):
            assert (out / href).exists(), href
    cfg = json.loads((out / "config.json").read_text())
    assert "environment" in json.dumps(cfg) or "dualarc" in json.dumps(cfg)
    text = index.read_text()
    assert "TRUTH-FED" in text and "reference attitude" in text


def test_report_is_written_with_the_same_numbers_for_the_same_seed(tmp_path):
    from dualarc.report.render import write_report

    cfg = StudyConfig(runs=1, seed=4, scenarios=("phase2",), turbulence=(True,))
    texts = []
    for d in ("a", "b"):
        write_report(run_nominal(cfg), tmp_path / d)
        texts.append((tmp_path / d / "tables" / "metrics.csv").read_text())
    assert texts[0] == texts[1]
    assert "mekf_gnss" in texts[0]


def test_study_subcommand_errors(tmp_path, capsys):
    assert main(["study", "--runs", "0", "--out", str(tmp_path)]) == 2
    assert "--runs" in capsys.readouterr().err
    assert main(["study", "--config", str(tmp_path / "nope.toml"), "--out", str(tmp_path)]) == 1
    assert "config" in capsys.readouterr().err


# ------------------------------------------------------------------ parallel study


def test_parallel_cases_give_exactly_the_serial_rows():
    from dualarc.scale.executors import LocalExecutor
    from dualarc.studies.feasibility import run_cases

    cases = [CaseConfig(scenario="phase1", turbulence=True, runs=3, peers=("gyro-only",
                                                                           "madgwick"),
                        keep_data=True),
             CaseConfig(scenario="phase3", turbulence=False, runs=3, duration=4.0)]
    serial = run_cases(cases)
    with LocalExecutor(2) as ex:
        parallel = run_cases(cases, executor=ex)
    for a, b in zip(serial, parallel, strict=True):
        assert a.rows == b.rows
        assert a.labels == b.labels and set(a.data) == set(b.data)
    np.testing.assert_array_equal(serial[0].data["mekf_gnss"]["euler"],
                                  parallel[0].data["mekf_gnss"]["euler"])


def test_on_a_cold_cache_the_peers_run_on_a_worker_while_the_filter_compiles(monkeypatch):
    """A fresh install's first study: the peers' tasks start on a worker once the plant's
    kernels are compiled, the filter's compile goes on here, and the rows are those of the
    serial run (the cold cache is simulated: every kernel reported uncached)."""
    import dualarc.kernels as kernels
    from dualarc.scale.executors import LocalExecutor
    from dualarc.studies import feasibility

    cases = [CaseConfig(scenario="phase1", turbulence=True, runs=2, duration=3.0,
                        peers=("gyro-only", "madgwick", "mahony"))]
    serial = feasibility.run_cases(cases)
    monkeypatch.setattr(kernels, "cold_kernels", lambda names: list(names))
    calls, early = [], []
    warm_up, finish = feasibility.warm_up, feasibility._EarlyTasks.finish

    def recorded_warm_up(estimators=feasibility._WARM_ESTIMATORS):
        calls.append(estimators)
        warm_up(estimators)

    def recorded_finish(self):
        early.extend(finish(self))
        return list(early)

    monkeypatch.setattr(feasibility, "warm_up", recorded_warm_up)
    monkeypatch.setattr(feasibility._EarlyTasks, "finish", recorded_finish)
    with LocalExecutor(2) as ex:
        parallel = feasibility.run_cases(cases, executor=ex)
    assert calls == [(), feasibility._WARM_ESTIMATORS]  # the plant's kernels, then all
    peers = [k for k, t in enumerate(feasibility.plan_tasks(cases)) if t.kind == "peers"]
    assert early and {k for k, _ in early} <= set(peers)
    assert parallel[0].rows == serial[0].rows
    assert parallel[0].labels == serial[0].labels


def test_early_tasks_stop_sending_when_finished_and_reraise_a_tasks_error():
    import threading

    from dualarc.scale.executors import SerialExecutor
    from dualarc.studies import feasibility

    sent = threading.Event()

    class Failing(SerialExecutor):
        def imap_unordered(self, fn, tasks):
            sent.set()
            raise RuntimeError("worker lost")

    cases = [CaseConfig(scenario="phase1", runs=1, duration=1.0, peers=("madgwick",))]
    items = [(k, t) for k, t in enumerate(feasibility.plan_tasks(cases)) if t.kind == "peers"]
    idle = feasibility._EarlyTasks(SerialExecutor(), items)
    assert idle.finish() == []  # finished before release: nothing was sent
    failing = feasibility._EarlyTasks(Failing(), items)
    failing.release()
    assert sent.wait(10.0)
    with pytest.raises(RuntimeError, match="worker lost"):
        failing.finish()


def test_a_case_split_by_runs_joins_into_the_whole_case():
    from dataclasses import replace

    from dualarc.studies.feasibility import merge_parts, plan_tasks, run_part

    cfg = CaseConfig(scenario="phase2", runs=3, duration=2.0,
                     estimators=("ekf_closed_loop", "array_rate_based"), peers=("gyro-only",))
    whole = run_case(cfg)
    parts = [run_part(cfg, (0, 1)), run_part(cfg, (1, 3))]
    assert merge_parts(cfg, parts).rows == whole.rows
    with pytest.raises(ValueError, match="pool every run"):
        run_part(replace(cfg, estimators=("mekf_gnss",)), (0, 1))
    # the plan covers every estimator and run of every case exactly once
    big = CaseConfig(runs=20, peers=("gyro-only", "ahrs-ekf", "madgwick"))
    tasks = plan_tasks([big, cfg])
    for i, c in enumerate((big, cfg)):
        seen = {}
        for t in (t for t in tasks if t.case == i):
            a, b = t.runs or (0, c.runs)
            for name in (*t.config.estimators, *(f"peer_{p}" for p in t.config.peers)):
                seen.setdefault(name, []).extend(range(a, b))
        want = (*c.estimators, *(f"peer_{p}" for p in c.peers))
        assert set(seen) == set(want)
        assert all(sorted(v) == list(range(c.runs)) for v in seen.values())
    assert any(t.runs is not None for t in tasks)  # the slow ones are split


def test_the_filter_runs_as_an_honest_estimator(small_run):
    rows = [r for r in small_run.rows if r["estimator"] == "filter_auto"]
    assert rows and not any(r["truth_fed"] for r in rows)
    assert all(r["label"].startswith("filter: ") and "TRUTH" not in r["label"] for r in rows)
    att = [r for r in rows if r["quantity"] == "pitch_error" and r["statistic"] == "mean_abs"]
    assert all(r["value"] < 2.0 for r in att)  # GNSS-aided: about a degree or better


def test_headline_quotes_the_thesis_and_the_best_honest_estimator(small_run):
    from dualarc.studies.summary import headline, honest_summary

    h = headline(small_run)
    assert "identity map" in h["finding"]
    assert h["case"] == {"phase": "III", "turbulence": True} and h["thesis"]["table"] == "4.21"
    assert h["thesis"]["pitch_mean_deg"] == pytest.approx(0.05023)
    honest = honest_summary(small_run.rows)
    assert h["best_honest"]["estimator"] == honest[0]["estimator"]
    assert not any(e["estimator"] in ("ekf", "mekf_reference") for e in honest)


def test_a_cold_kernel_cache_warms_the_study_up_in_this_process(monkeypatch):
    import io

    from dualarc.progress import Progress
    from dualarc.studies import feasibility as F

    monkeypatch.setattr("dualarc.kernels.cold_kernels", lambda names: list(names)[:2])
    calls = []
    monkeypatch.setattr(F, "warm_up", lambda: calls.append("warm"))
    stream = io.StringIO()
    F.warm_kernels(None, progress=Progress(stream=stream))
    assert calls == ["warm"]
    assert "compiling 2 numba kernel(s), first run only" in stream.getvalue()
    monkeypatch.setattr("dualarc.kernels.cold_kernels", lambda names: [])
    assert F.warm_kernels(None, progress=Progress(stream=stream)) == 0.0
    assert calls == ["warm"]


def test_toml_config_bad_file_and_value_named(tmp_path):
    """A config that is not TOML, or holds a value out of range, fails naming the file."""
    p = tmp_path / "study.toml"
    p.write_text("[study\nruns = 3\n")
    with pytest.raises(ValueError, match=r"study\.toml: not valid TOML"):
        load_config(p)
    p.write_text("[study]\nruns = -2\n")
    with pytest.raises(ValueError, match=r"study\.toml: field 'runs'"):
        load_config(p)
