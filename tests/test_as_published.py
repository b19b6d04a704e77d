"""The thesis hypotheses as switches, the search for the closest configuration per published
table, and ``dualarc study --as-published``."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from dualarc.estimators.thesis_euler_filter import EulerAxesTuning, euler_axes_filter
from dualarc.estimators.thesis_mekf import MekfParameters
from dualarc.studies import published_search as PS
from dualarc.studies.as_published import load_found
from dualarc.studies.feasibility import CaseConfig, StudyConfig, run_case
from dualarc.studies.hypotheses import DEFAULT, ThesisHypotheses, delayed, describe
from dualarc.studies.reference import published_value
from dualarc.units import DEG

THESIS_EST = ("array_rate_based", "array_signal_differencing", "ekf", "complementary_filter",
              "dead_reckoning")


def _rows(cfg: CaseConfig) -> dict[tuple[str, str, str], tuple[float, float]]:
    return {(r["estimator"], r["quantity"], r["statistic"]): (r["value"], r["spread_std"])
            for r in run_case(cfg).rows}


def _value(cfg: CaseConfig, estimator: str, quantity: str, statistic: str = "max_abs"):
    return _rows(cfg)[(estimator, quantity, statistic)][0]


@pytest.fixture(scope="module")
def phase1_default():
    return _rows(CaseConfig(scenario="phase1", runs=2, estimators=THESIS_EST))


def test_default_hypotheses_are_the_corrected_study():
    assert DEFAULT.is_default and DEFAULT.changes() == {}
    assert describe(DEFAULT) == "corrected (defaults)"
    # every switch that reproduces a defect is off
    assert DEFAULT.reference_delay == 0 and not DEFAULT.rate_gyro_printed
    assert DEFAULT.density == "isa" and DEFAULT.ekf_model == "table-2.5"
    assert DEFAULT.dr_truth == "inertial" and DEFAULT.ekf_bias_initial_deg_s == 0.0
    assert StudyConfig().hypotheses == DEFAULT and CaseConfig().hypotheses == DEFAULT
    with pytest.raises(ValueError, match="unknown hypothesis"):
        ThesisHypotheses.from_dict({"reference_delays": 1})
    with pytest.raises(ValueError, match="dr_truth"):
        ThesisHypotheses(dr_truth="gnss")


def test_a_switch_leaves_every_estimator_it_does_not_concern_bit_for_bit(phase1_default):
    # the DR integrator concerns dead reckoning only; cf_tau=1.0 given explicitly is the
    # study's value through the non-default code path
    h = ThesisHypotheses(dr_integrator="euler", cf_tau=1.0)
    rows = _rows(CaseConfig(scenario="phase1", runs=2, estimators=THESIS_EST, hypotheses=h))
    for key, value in phase1_default.items():
        if key[0] != "dead_reckoning":
            assert rows[key] == value, key  # exact: same bits
    assert rows[("dead_reckoning", "position_z_error", "max_abs")] != phase1_default[
        ("dead_reckoning", "position_z_error", "max_abs")]


def test_unit_delay_moves_phase1_pitch_max_to_the_published_value(phase1_default):
    thesis = published_value(study="nominal", phase="I", turbulence=False, estimator="ekf",
                             quantity="pitch_error", statistic="max_abs").value
    ours0 = phase1_default[("ekf", "pitch_error", "max_abs")][0]
    late = _value(CaseConfig(scenario="phase1", runs=2, estimators=("ekf",),
                             hypotheses=ThesisHypotheses(reference_delay=1)),
                  "ekf", "pitch_error")
    assert ours0 < 0.2 * thesis  # the corrected study: far below the published 0.206 deg
    assert abs(math.log(late / thesis)) < math.log(1.2)  # one sample late: within 20 %
    # the signal-differencing array returns exactly the late reference
    sd = _value(CaseConfig(scenario="phase1", runs=2, estimators=("array_signal_differencing",),
                           hypotheses=ThesisHypotheses(reference_delay=1)),
                "array_signal_differencing", "pitch_error")
    assert 0.15 < sd < 0.25  # deg: the largest pitch change in one 0.01 s step


def test_bias_estimate_started_at_0_1_gives_the_thesis_pattern_bias_minus_0_1():
    # Tables 4.10-4.13 print a maximum bias error of exactly (bias - 0.1) deg/s
    for bias in (1.0, 3.0):
        cfg = CaseConfig(scenario="phase1", runs=1, estimators=("ekf",), gyro_bias=bias * DEG,
                         hypotheses=ThesisHypotheses(ekf_bias_initial_deg_s=0.1))
        err = _value(cfg, "ekf", "pitch_rate_bias_error")
        assert err == pytest.approx(bias - 0.1, abs=1e-3)


def test_euler_axes_filter_tracks_a_constant_bias_and_absorbs_coupling():
    rng = np.random.default_rng(0)
    n, dt = 2001, 0.01
    t = np.arange(n) * dt
    q_true = 0.1 * np.sin(t)[None, :]  # rad/s
    theta = np.cumsum(np.concatenate([[0.0], q_true[0, :-1] * dt]))[None, :]
    gyro = np.zeros((1, n, 3))
    gyro[..., 1] = q_true + 0.01  # 0.01 rad/s bias on q
    meas = theta + 1e-4 * rng.standard_normal((1, n))
    params = MekfParameters(sigma_v=1e-3, sigma_u=1e-6, p0_attitude=1.0, p0_bias=1e-2)
    est = euler_axes_filter(t, gyro, np.zeros((1, n)), meas, EulerAxesTuning(params, 1e-4))
    assert est.bias[0, -1, 1] == pytest.approx(0.01, abs=5e-4)
    assert np.abs(est.euler[0, -500:, 1] - theta[0, -500:]).max() < 1e-3
    with pytest.raises(ValueError, match="argument 'sigma_angle' must be a finite positive"):
        EulerAxesTuning(params, 0.0)
    with pytest.raises(TypeError, match="argument 'params' must be a MekfParameters"):
        EulerAxesTuning({"sigma_v": 1e-3}, 1e-4)
    with pytest.raises(TypeError, match="argument 'tuning' must be an EulerAxesTuning"):
        euler_axes_filter(t, gyro, np.zeros((1, n)), meas, params)


def test_printed_rate_gyro_forms_matter_only_once_the_aircraft_rolls():
    def maxima(scenario, printed):
        cfg = CaseConfig(scenario=scenario, runs=1, estimators=("array_rate_based",),
                         hypotheses=ThesisHypotheses(rate_gyro_printed=printed))
        rows = _rows(cfg)
        return [rows[("array_rate_based", q, "max_abs")][0] for q in ("pitch_error",
                                                                       "roll_error")]

    ours1, printed1 = maxima("phase1", False), maxima("phase1", True)
    ours3, printed3 = maxima("phase3", False), maxima("phase3", True)
    # wings level (Phase I): the printed sign of the rate bracket and Eq 4.5's A_z,cg change
    # the angles by a fraction of a degree
    assert all(a != b and abs(a - b) < 0.3 for a, b in zip(ours1, printed1, strict=True))
    # rolled (Phase III): Eq 4.9's atan(tan th / cos ph) adds degrees of pitch error
    assert printed3[0] > ours3[0] + 2.0


def test_air_relative_truth_adds_the_integrated_gust_in_turbulence_only():
    base = CaseConfig(scenario="phase1", runs=1, estimators=("dead_reckoning",))
    h = ThesisHypotheses(dr_truth="air-relative")
    calm = _value(base, "dead_reckoning", "position_x_error")
    calm_air = _value(replace(base, hypotheses=h), "dead_reckoning", "position_x_error")
    turb = replace(base, turbulence=True)
    turb_air = _value(replace(turb, hypotheses=h), "dead_reckoning", "position_x_error")
    # no gust: the same truth, up to the trapezoidal integration of the velocity against the
    # plant's RK4 position (0.03 ft in 4 ft here)
    assert calm_air == pytest.approx(calm, rel=1e-4)
    assert turb_air > 10 * _value(turb, "dead_reckoning", "position_x_error")


def test_delayed_holds_the_first_sample():
    x = np.arange(5.0)[None, :, None]
    assert delayed(x, 0) is x
    np.testing.assert_array_equal(delayed(x, 1)[0, :, 0], [0, 0, 1, 2, 3])


def test_distance_is_the_mean_absolute_log_ratio():
    d, m, n = PS.distance([(1.0, 2.0), (2.0, 1.0), (0.0, 1.0), (1.0, float("nan"))])
    assert (d, m, n) == (pytest.approx(math.log(2)), pytest.approx(2.0), 2)


def test_search_picks_the_known_best_on_a_tiny_grid(monkeypatch):
    monkeypatch.setitem(PS.GRIDS, "ekf", {"reference_delay": (0, 1)})
    res = PS.search_table("4.8", StudyConfig(runs=1))
    assert [m.hypotheses.reference_delay for m in res.ranking] == [1, 0]
    assert res.best.distance < res.default.distance
    assert len(res.envelope) == len(res.best.rows) == 8
    for row in res.best.rows:
        assert row["ratio"] == pytest.approx(row["ours"] / row["thesis"])
        assert row["configuration"] == "reference_delay=1"


def test_the_shipped_configurations_reproduce_their_stored_distance():
    found = load_found()
    assert set(found) == set(PS.searchable_tables())
    doc = json.loads((resources.files("dualarc") / "data/as_published.json").read_text())
    m = PS.evaluate("4.8", found["4.8"]["hypotheses"],
                    StudyConfig(runs=doc["search"]["runs"], seed=doc["search"]["seed"]))
    # the stored search must describe the code: a change of the plant, the sensors or the
    # estimators that moves it calls for `dualarc study as-published-search --save`
    stale = "stale dualarc/data/as_published.json: rerun dualarc study as-published-search --save"
    assert m.max_ratio == pytest.approx(found["4.8"]["max_ratio"], rel=1e-12), stale
    assert m.distance == pytest.approx(found["4.8"]["distance"], rel=1e-12), stale


def test_cli_as_published_quick(tmp_path, capsys):
    from dualarc.cli import main

    out = tmp_path / "r"
    assert main(["study", "--as-published", "--quick", "--tables", "4.8,4.1", "--out",
                 str(out), "-q"]) == 0
    text = (out / "as_published.md").read_text()
    assert "QUICK" in text and "| 4.8 |" in text and "ratio" in text
    rows = (out / "as_published.csv").read_text().splitlines()
    assert rows[0].startswith("table,study,phase") and len(rows) == 1 + 8 + 12
    printed = capsys.readouterr().out
    assert "4.8" in printed and "max factor" in printed
    # a table that misses the factor 1.5 carries the experiment behind it, computed in the run
    doc = json.loads((out / "as_published.json").read_text())
    missed = [t for t in doc["summary"] if not t["within_1_5"]]
    assert missed and all("rows within 1.5 at once" in t["why"] for t in missed)
    assert "why:" in printed and "## Why a table misses the factor 1.5" in text
    env = (out / "as_published_envelope.csv").read_text().splitlines()
    assert env[0].endswith("within_1_5,closest,closest_factor,closest_configuration")


def test_a_sensitivity_cell_runs_the_thesis_sensors_at_its_bias_and_slope():
    base = StudyConfig(runs=1)
    assert PS.study_case("sensitivity:bias=3:slope=0.5", base) == ("thesis", 3.0, 0.5)
    assert PS.study_case("nominal", base) == ("thesis", base.gyro_bias_deg_s,
                                              base.bias_slope_deg_s_hr)
    assert PS.study_case("sensitivity:bias=x", base) is None
    cases = PS.table_cases("4.10", DEFAULT, base)
    # 5 biases x 3 slopes, calm and turbulent, all Phase I, the EKF only
    assert len(cases) == 30 and {c.scenario for c in cases} == {"phase1"}
    assert {round(c.gyro_bias / DEG, 6) for c in cases} == {0.2, 1.0, 3.0, 5.0, 10.0}
    assert {c.turbulence for c in cases} == {False, True}
    assert PS.grid_name("4.10") == PS.grid_name("4.16") == "ekf_sensitivity"
    assert PS.grid_name("4.8") == "ekf"
    assert {"4.10", "4.13", "4.19", "4.25"} <= set(PS.searchable_tables())


def test_the_search_flies_each_case_once_per_flight_and_matches_a_direct_evaluation(
        monkeypatch):
    from dualarc.studies import feasibility

    flown = []
    real_fly = feasibility.fly
    monkeypatch.setattr(feasibility, "fly", lambda cfg, rng: flown.append(cfg) or real_fly(
        cfg, rng))
    base = StudyConfig(runs=1)
    res = PS.search_table("4.10", base, quick=True)
    configs = [m.hypotheses for m in res.ranking]
    flights = {feasibility.flight_hypotheses(h) for h in configs}
    assert len(configs) == 4 and len(flights) == 2
    assert len(flown) == 30 * len(flights)  # not 30 x 4: cases share their flight
    direct = PS.evaluate("4.10", configs[-1], base)  # no cache: case by case
    assert [r["ours"] for r in direct.rows] == [r["ours"] for r in res.ranking[-1].rows]


def _match(name: str, thesis: list[float], ours: list[float]) -> PS.TableMatch:
    rows = [{"study": "nominal", "phase": "I", "turbulence": False, "quantity": f"q{i}",
             "statistic": "max_abs", "thesis": t, "ours": o} for i, (t, o) in
            enumerate(zip(thesis, ours, strict=True))]
    d, m, n = PS.distance(zip(thesis, ours, strict=True))
    return PS.TableMatch("x", ThesisHypotheses(reference_delay=int(name)), rows, d, m, n)


def test_coverage_tells_unreachable_rows_from_rows_that_ask_for_different_configurations():
    thesis = [1.0, 1.0, 1.0]
    a = _match("0", thesis, [1.1, 3.0, 10.0])  # row 0 only
    b = _match("1", thesis, [3.0, 1.2, 10.0])  # row 1 only; row 2 is never reached
    cov = PS.coverage([a, b])
    assert (cov["rows"], cov["unreachable"], cov["joint"]) == (3, 1, 1)
    assert cov["unreachable_rows"] == ["Phase I calm q2 max_abs"]
    text = PS.why_text(cov)
    assert "1 of 3 rows within 1.5 under none of the 2" in text
    assert "at most 1 of 3 rows within 1.5 at once" in text
    both = _match("1", thesis, [1.1, 1.2, 1.4])
    assert PS.why_text(PS.coverage([a, both])).startswith("every row within 1.5 under "
                                                          "reference_delay=1")


def test_saving_a_search_of_some_tables_keeps_the_others_of_the_same_search(tmp_path,
                                                                            monkeypatch):
    from dualarc.studies.as_published import save_found

    monkeypatch.setitem(PS.GRIDS, "ekf", {"reference_delay": (0, 1)})
    path = tmp_path / "found.json"
    one = StudyConfig(runs=1)
    save_found([PS.search_table("4.8", one)], one, path)
    save_found([PS.search_table("4.14", one)], one, path)
    assert set(load_found(path)) == {"4.8", "4.14"}
    assert "why" in load_found(path)["4.8"]
    two = StudyConfig(runs=2)
    save_found([PS.search_table("4.14", two)], two, path)  # another search: only its table
    assert set(load_found(path)) == {"4.14"}


def test_turbulence_ratios_flag_a_pattern_no_configuration_gives():
    def match(thesis, ours):
        rows = [{"study": "nominal", "phase": "I", "turbulence": turb, "quantity": "b",
                 "statistic": "mean_abs", "thesis": t, "ours": o}
                for turb, t, o in zip((False, True), thesis, ours, strict=True)]
        return PS.TableMatch("x", DEFAULT, rows, 0.0, 1.0, 2)

    # the thesis: turbulence makes the error five times smaller; the configurations: 0.9-1.1
    ratios = PS.turbulence_ratios([match((2.4, 0.48), (2.0, 1.8)), match((2.4, 0.48),
                                                                         (1.0, 1.1))])
    assert len(ratios) == 1
    r = ratios[0]
    assert r["thesis_ratio"] == pytest.approx(0.2)
    assert (r["tried_min"], r["tried_max"]) == (pytest.approx(0.9), pytest.approx(1.1))
    assert not r["reached"]  # 0.2 < 0.9 / 1.5
    assert PS.turbulence_ratios([match((2.4, 1.8), (1.0, 1.0))])[0]["reached"]  # 0.75 vs 1


# ------------------------------------------------------------ the out-of-sample confirmation


def _stream_states(root: np.random.SeedSequence, width: int, depth: int) -> set[tuple]:
    """The first words of every SeedSequence a case can spawn from ``root``: ``width``
    children per node, ``depth`` levels (the study spawns plant / sensor, then the error
    sources, then the streams of each)."""
    out, level = set(), [root]
    for _ in range(depth + 1):
        out |= {tuple(ss.generate_state(4)) for ss in level}
        level = [c for ss in level for c in ss.spawn(width)]
    return out


def _all_states(cases: list[CaseConfig]) -> set[tuple]:
    seen: dict[tuple, set[tuple]] = {}
    for c in cases:
        key = (tuple(c.seed_sequence()), c.seed_stream)
        if key not in seen:
            seen[key] = (_stream_states(c.seed_root(), 6, 2)
                         | _stream_states(c.init_seed(), 6, 1))
    return set().union(*seen.values())


def test_the_confirmation_draws_from_seeds_the_search_never_drew():
    """Every seed the as-published confirmation (20 runs) derives, for every published table,
    differs from every seed the search (10 runs, seed 0) derived: the case roots, the plant
    and sensor streams and their children, and the initial-attitude draws.  Without the
    seed stream the confirmation's cases had the search's roots (the run count is not part
    of a case's seed), so its first 10 runs were the search's."""
    from dualarc.studies.as_published import SEARCH_RUNS
    from dualarc.studies.feasibility import CONFIRMATION_STREAM, stream_key

    search = StudyConfig(runs=SEARCH_RUNS, seed=0)
    confirm = replace(search, runs=20, seed_stream=CONFIRMATION_STREAM)
    s_cases = [c for t in PS.searchable_tables() for c in PS.table_cases(t, DEFAULT, search)]
    c_cases = [c for t in PS.searchable_tables() for c in PS.table_cases(t, DEFAULT, confirm)]
    assert {c.seed_stream for c in c_cases} == {CONFIRMATION_STREAM}
    assert not _all_states(s_cases) & _all_states(c_cases)
    assert stream_key(CONFIRMATION_STREAM) >= 2**31  # beyond any spawn index of a study
    # the study's own stream is what it was: the default outputs do not move
    c = s_cases[0]
    assert c.seed_root().entropy == c.seed_sequence() and c.seed_root().spawn_key == ()
    assert c.init_seed().entropy == [*c.seed_sequence(), 1]


def test_a_confirmation_run_shares_no_noise_with_the_search_runs():
    """Flown and sensed, the confirmation's runs of a calm case are none of the search's
    (the search's own stream at more runs repeats its first runs: what the stream avoids)."""
    from dualarc.studies import feasibility as F

    case = CaseConfig(scenario="phase1", runs=2, duration=1.0, estimators=())
    gyro = F._fly_and_sense(case)[1].gyro
    more = F._fly_and_sense(replace(case, runs=4))[1].gyro
    np.testing.assert_array_equal(more[:2], gyro)  # the run count is not in the seed
    fresh = F._fly_and_sense(replace(case, runs=4, seed_stream=F.CONFIRMATION_STREAM))[1].gyro
    for run in fresh:
        assert not any(np.allclose(run, g) for g in gyro)


def test_a_seed_stream_is_a_checked_name():
    with pytest.raises(ValueError, match="argument 'seed_stream' must be a name"):
        CaseConfig(seed_stream="no spaces")
    with pytest.raises(ValueError, match="argument 'seed_stream'"):
        StudyConfig(seed_stream=3)
    # a study on its own stream writes the config it wrote before the field existed
    assert "seed_stream" not in StudyConfig().to_dict()
    assert StudyConfig(seed_stream="confirmation").to_dict()["seed_stream"] == "confirmation"


def test_save_confirmation_stores_per_table_and_keeps_the_search(tmp_path):
    from dualarc.studies.as_published import AsPublishedRun, save_confirmation
    from dualarc.studies.feasibility import CONFIRMATION_STREAM

    shipped = resources.files("dualarc") / "data/as_published.json"
    path = tmp_path / "as_published.json"
    doc = json.loads(shipped.read_text())
    doc.pop("confirmation", None)
    path.write_text(json.dumps(doc))
    rows = [{"thesis": 1.0, "ours": 1.2}, {"thesis": 2.0, "ours": 1.0}]
    match = PS.TableMatch("4.8", DEFAULT, rows, 0.4, 2.0, 2)
    base = StudyConfig(runs=20, seed=0, seed_stream=CONFIRMATION_STREAM)
    save_confirmation(AsPublishedRun(base, [match], {}, 1.0, False), path)
    saved = json.loads(path.read_text())
    assert saved["tables"] == doc["tables"] and saved["search"] == doc["search"]
    assert saved["confirmation"]["seed_stream"] == CONFIRMATION_STREAM
    assert saved["confirmation"]["tables"]["4.8"] == {
        "configuration": "corrected (defaults)", "max_ratio": 2.0, "distance": 0.4,
        "rows_compared": 2, "within_1_5": False}
    found = load_found(path)
    assert found["4.8"]["confirmation"]["runs"] == 20
    assert found["4.8"]["search"] == doc["search"] and "confirmation" not in found["4.14"]
    with pytest.raises(ValueError, match="smoke test"):
        save_confirmation(AsPublishedRun(base, [match], {}, 1.0, True), path)
    with pytest.raises(ValueError, match="seed stream of its own"):
        save_confirmation(AsPublishedRun(replace(base, seed_stream=""), [match], {}, 1.0,
                                         False), path)


def test_the_shipped_confirmation_is_out_of_sample_and_covers_every_search_claim():
    """Every table the stored search brings within 1.5 has an out-of-sample confirmation
    (more runs, a seed stream of its own); the verdict needs both (a table within 1.5 in
    the search only is not reproduced)."""
    from dualarc.studies.summary import confirmed

    found = load_found()
    in_search = [t for t, e in found.items() if e["within_1_5"]]
    assert in_search
    for t in in_search:
        conf = found[t]["confirmation"]
        assert conf["runs"] > found[t]["search"]["runs"] and conf["seed_stream"]
        assert conf["configuration"] == found[t]["configuration"]
        assert confirmed(found[t]) == (conf["max_ratio"] <= PS.TARGET)
