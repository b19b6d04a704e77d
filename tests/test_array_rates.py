"""The accelerometer array as a rate sensor (dualarc.estimators.array_rates, design.array_study):
the difference model, exact Jacobians, the sign, missing sensors, the noise model, the filter
beside the independent Cramer-Rao bound, the chosen geometry's Phase III target, the gyro-free
mode, fault detection (delay, isolation, false alarms) and lever-arm errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dualarc.design import array_study as S
from dualarc.estimators import array_rates as AR
from dualarc.estimators.filter import FilterConfig, estimate
from dualarc.estimators.models.bias import F_BIASOBS_GATED
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.array import AccelerometerArray, thesis_array
from dualarc.sensors.errors import get_preset
from dualarc.sensors.simulate import measure
from dualarc.units import DEG

#: The geometry chosen from the study for the Phase III target: sensor triads at the nose and
#: tail (+-4 m), the wing tips (+-4 m; the thesis aircraft spans 9.1 m), the fin top (1.5 m
#: above the tail) and the CG, with the Table 4.32 study A sensors.
CHOSEN = ("airframe", 4.0, "adxrs450-adxl326-a")


@pytest.fixture(scope="module")
def phase3():
    return run_scenario("phase3")


def _repeat(traj, runs):
    return traj.repeat_run(runs)


# ---------------------------------------------------------------------------------------
# the measurement
# ---------------------------------------------------------------------------------------
def test_products_and_jacobian_exact():
    rng = np.random.default_rng(1)
    w = rng.normal(size=(5, 3))
    G = AR.rate_product_jacobians(w)
    h = 1e-6
    for j in range(3):
        d = np.zeros(3)
        d[j] = h
        fd = (AR.rate_products(w + d) - AR.rate_products(w - d)) / (2 * h)
        np.testing.assert_allclose(G[:, :, j], fd, atol=1e-8)
    # quadratic: pi(w + e) = pi(w) + G(w) e + pi(e) exactly
    e = rng.normal(size=(5, 3))
    np.testing.assert_allclose(AR.rate_products(w + e), AR.rate_products(w)
                               + np.einsum("nij,nj->ni", G, e) + AR.rate_products(e),
                               atol=1e-12)


def test_joint_least_squares_equals_gls_of_differences_to_the_centre_triad():
    """With a complete centre triad, eliminating f and wdot from all sensors is the
    generalised least squares of d_i = y_i - u_i . f_c with Cov(d) = s^2 I + s_c^2 U U^T."""
    arr = thesis_array()
    s = 0.038
    Lam, smap, _, _ = AR.product_information(arr, s)
    from dualarc.design.observability import design_matrix

    H = design_matrix(arr)
    arcs = [i for g in ("longitudinal", "transverse") for i in arr.groups[g]]
    tri = list(arr.centre_triad())
    U = arr.axes[arcs]
    B = H[arcs][:, 6:12]
    Rd = s**2 * np.eye(len(arcs)) + s**2 * U @ U.T
    Ri = np.linalg.inv(Rd)
    np.testing.assert_allclose(Lam, B.T @ Ri @ B, rtol=1e-9, atol=1e-9)
    rng = np.random.default_rng(2)
    y = rng.normal(size=arr.M)
    d = y[arcs] - U @ y[tri]
    np.testing.assert_allclose(smap @ y, B.T @ Ri @ d, rtol=1e-9, atol=1e-9)
    # rank 5 on the thesis device: pq and wdot unobservable
    assert np.linalg.matrix_rank(Lam, tol=1e-9 * np.abs(Lam).max()) == 5


def test_noise_free_rates_and_the_sign(phase3):
    log = measure(phase3, "thesis", np.random.default_rng(3))
    ideal = dataclasses.replace(log, array=log.truth["array_ideal"],
                                accel=log.truth["array_ideal"][..., 26:29])
    pe = AR.array_products(ideal)
    assert pe.observable == ("p^2", "q^2", "r^2", "pr", "qr")
    w = log.truth["omega"]
    k = slice(150, 250)  # the pull and roll: rates of 0.2-0.4 rad/s
    ok = np.isfinite(pe.products[0, k])
    np.testing.assert_allclose(pe.products[0, k][ok], AR.rate_products(w[0, k])[ok], atol=1e-9)
    # Gauss-Newton from the gyro converges to the true rate ...
    wr, _ = AR.rates_from_products(pe, log.gyro, iterations=6)
    np.testing.assert_allclose(wr[0, k], w[0, k], atol=1e-6)
    # ... and from minus the gyro to minus the rate: the array cannot tell w from -w
    wm, _ = AR.rates_from_products(pe, -log.gyro, iterations=6)
    np.testing.assert_allclose(wm[0, k], -w[0, k], atol=1e-6)


def test_sign_of_q_against_p_is_lost_without_r():
    """Thesis device, r = 0: (p, q, 0) and (p, -q, 0) read the same (pq unobservable)."""
    arr = thesis_array()
    f = np.array([0.0, 0.0, -9.8])
    y1 = arr.readings(f, np.array([0.3, 0.2, 0.0]), np.zeros(3))
    y2 = arr.readings(f, np.array([0.3, -0.2, 0.0]), np.zeros(3))
    np.testing.assert_allclose(y1, y2, atol=1e-12)
    # a rank-12 geometry sees pq: the two differ
    arr12 = S.study_geometry("arc12", 0.0762)
    assert np.abs(arr12.readings(f, np.array([0.3, 0.2, 0.0]), np.zeros(3))
                  - arr12.readings(f, np.array([0.3, -0.2, 0.0]), np.zeros(3))).max() > 1e-3


def test_saturated_and_missing_sensors_are_left_out(phase3):
    log = measure(phase3, "thesis", np.random.default_rng(4))
    sat = np.zeros(log.array.shape, bool)
    sat[0, 100:200, 3] = True
    arr = np.array(log.array)
    arr[0, 100:200, 3] = 160.0  # clipped at full scale: garbage
    arr[0, 300:310, 7] = np.nan
    bad = dataclasses.replace(log, array=arr, saturated=sat,
                              metadata={**log.metadata, "allow_missing": True})
    pe = AR.array_products(bad)
    assert len(pe.information) == 3
    keep = [i for i in range(29) if i != 3]
    sub = log.geometry.subset(keep)
    Lam, smap, _, _ = AR.product_information(sub, log.metadata["accel_noise_std"])
    np.testing.assert_allclose(pe.lam()[0, 150], Lam, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(pe.score[0, 150], smap @ log.array[0, 150, keep], rtol=1e-9)
    assert np.all(np.isfinite(pe.score[0, 300:310]))


def test_noise_model_and_normalised_bias_observation(phase3):
    """Noise from the log's spec; gyro - w_array - beta / std is N(0, 1) on every axis."""
    log = measure(_repeat(phase3, 10), "thesis", np.random.default_rng(5))
    assert AR.accel_noise_of(log) == pytest.approx(get_preset("thesis").accelerometer.noise_std)
    assert AR.gyro_noise_of(log) == pytest.approx(get_preset("thesis").gyro.noise_std)
    res = AR.array_rates(log)
    z = (res.bias_obs - log.truth["gyro_bias"]) / res.bias_std
    used = res.bias_std < 2.0
    for i in range(3):
        zi = z[..., i][used[..., i]]
        assert zi.size > 3000
        assert abs(np.mean(zi)) < 0.03
        assert 0.95 < np.std(zi) < 1.05


# ---------------------------------------------------------------------------------------
# the filter and the bound
# ---------------------------------------------------------------------------------------
def test_thesis_device_bias_error_matches_the_crb_50_runs(phase3):
    """Phase III (calm), thesis device (29 sensors, r = 3 in, thesis noise), the filter aided
    only by the array's rates, 50 runs, each filter's initial bias drawn from its prior
    (5 deg/s, as the Bayesian bound assumes).  The bound is computed independently (Fisher
    information of the gyro and every accelerometer along the true rates; no filter
    recursion).  It is poor -- about 1-1.7 deg/s (1 sigma) after 10 s against the thesis's
    0.2 deg/s bias -- and the filter attains it: RMSE / CRB within 20 % on each axis (sampling
    error of an RMSE over 50 runs: 10 %)."""
    runs = 50
    log = measure(_repeat(phase3, runs), "thesis", np.random.default_rng(6),
                  air_data_noise=None, gnss_velocity_std=None, reference=False)
    p0 = 5 * DEG
    b0 = log.truth["gyro_bias"][:, 0] + np.random.default_rng(7).normal(size=(runs, 3)) * p0
    est = estimate(log, AR.ArrayRates(),
                   config=FilterConfig(bias_sigma=p0, bias_clip=50 * DEG, gate=None),
                   initial_bias=b0)
    err = est.bias - log.truth["gyro_bias"]
    rmse = np.sqrt(np.mean(err[:, -1] ** 2, axis=0))
    sp = get_preset("thesis")
    b = AR.bias_crb(phase3.omega[0], geometry=thesis_array(),
                    accel_noise=sp.accelerometer.noise_std, gyro_noise=sp.gyro.noise_std,
                    prior_std=p0)
    crb = b.std[-1]
    assert np.all(crb > 0.9 * DEG)  # poor: the honest answer
    ratio = rmse / crb
    assert np.all(np.abs(ratio - 1.0) < 0.2), ratio
    # the filter's own claim agrees with the bound too
    claim = np.sqrt(np.mean(est.std[:, -1, 3:6] ** 2, axis=0))
    assert np.all(np.abs(claim / crb - 1.0) < 0.2)


def test_chosen_geometry_phase3_bias_within_0p02_deg_s_truth_fed_nowhere(phase3):
    """The geometry chosen from the study (:data:`CHOSEN`: airframe triads at 4 m lever arms,
    Table 4.32 study A sensors): x and y gyro bias within 0.02 deg/s (RMS over 30 runs) after
    10 s of Phase III.  Nothing from the truth enters: initial attitude levelled from the
    log, initial bias zero, the filter's default tuning; the truth only scores."""
    fam, L, grade = CHOSEN
    geo = S.study_geometry(fam, L)
    runs = 30
    log = measure(_repeat(phase3, runs), grade, np.random.default_rng(8), array=geo,
                  reference=False)
    est = estimate(log, AR.ArrayRates())
    assert "TRUTH-FED" not in est.label
    err = est.bias[:, -1] - log.truth["gyro_bias"][:, -1]
    rmse = np.sqrt(np.mean(err**2, axis=0)) / DEG
    assert rmse[0] < 0.02 and rmse[1] < 0.02, rmse
    rec = est.metadata["health"]["runs"][0]["bias_observation"]
    assert rec["used"] > 500 and rec["gated_fraction"] < 0.01


def test_lever_arm_error_in_the_believed_geometry_costs_accuracy():
    """The filter believes sensor positions off by 30 mm (1 sigma per component) at a 1 m
    lever arm; the log is the true geometry's: the bias error grows beyond the bound."""
    tr = S.rate_manoeuvre(0.5, 10.0)
    geo = S.study_geometry("arc", 1.0)
    grade = "adxrs450-adxl326-a"
    good = S.filter_monte_carlo(tr, geo, grade, runs=12, rng=np.random.default_rng(9))
    bad = S.filter_monte_carlo(tr, geo, grade, runs=12, rng=np.random.default_rng(9),
                               believed=S.GeometryError(lever_arm_std=0.03))
    assert np.max(bad["final"]) > 1.5 * np.max(good["final"])
    # the believed geometry keeps the centre triad at the CG
    g = S.perturbed_geometry(geo, 0.01, np.random.default_rng(0))
    assert np.allclose(g.positions[list(geo.centre_triad())], 0.0)
    assert not np.allclose(g.positions, geo.positions)


# ---------------------------------------------------------------------------------------
# gyro-free
# ---------------------------------------------------------------------------------------
def test_gyro_free_rates_rank12_and_refusal_on_rank8(phase3):
    geo = S.study_geometry("arc12", 1.0)
    log = measure(_repeat(phase3, 4), "thesis", np.random.default_rng(10), array=geo)
    g = AR.array_rate_estimate(log)
    w = log.truth["omega"]
    err = g.rates - w
    live = np.isfinite(err).all(axis=-1)
    rms = np.sqrt(np.mean(err[live] ** 2, axis=0)) / DEG
    assert np.all(rms < 2.0), rms  # about 1 deg/s from 35 accelerometers, no gyro
    assert np.sum(g.sign_determined) >= 3
    # with the gyro as the sign reference the per-sample rates agree with the truth's sign
    gr = AR.array_rate_estimate(log, reference=log.gyro)
    big = np.linalg.norm(w, axis=-1) > 0.2
    assert np.mean(np.einsum("...i,...i->...", gr.rates, w)[big] > 0) > 0.95
    q = AR.integrate_attitude(g.rates[:, 200:], log.time[200:], log.truth["quaternion"][:, 200])
    assert q.shape == (4, log.time.size - 200, 4)
    with pytest.raises(ValueError, match="rank-12"):
        AR.array_rate_estimate(measure(phase3, "thesis", np.random.default_rng(11)))


# ---------------------------------------------------------------------------------------
# fault detection and isolation
# ---------------------------------------------------------------------------------------
def test_stuck_axis_flagged_within_1s_and_isolated():
    """A stuck gyro axis (output frozen) at a random time during the manoeuvre of Phases
    I-III, calm and severe turbulence, on the thesis device: flagged within 1 s on the right
    axis, every time.  The frozen output does it (0.1 s); the array's innovations alone
    cannot on the thesis device: its rate noise (20-60 deg/s per sample at Phase III rates)
    buries a stuck axis whose true rate moves by 20 deg/s -- this experiment finds them
    within 1 s in under 10 % of the runs (docs/array-rates.md: physically out of reach).  On
    the chosen geometry the innovations alone flag it within 1 s wherever the true rate
    moves by more than 2 deg/s in that second (the rest is undetectable by any rate
    comparison: the stuck value is still right)."""
    r = S.fdi_monte_carlo(thesis_array(), "thesis",
                          S.FdiSettings(runs=20, false_alarm_runs=0, seed=12, kinds=("stuck",)))
    for c in r["cells"]:
        if c["fault"] is None:
            continue
        assert c["with_frozen_check"]["within_1s"] == 1.0
        assert c["with_frozen_check"]["isolated"] == 1.0
        assert max(c["with_frozen_check"]["delay_s"]) <= 0.11
    innov = np.mean([c["innovations"]["within_1s"] for c in r["cells"] if c["fault"]])
    assert innov < 0.1  # the thesis device's innovations: out of reach
    fam, L, grade = CHOSEN
    r = S.fdi_monte_carlo(S.study_geometry(fam, L), grade,
                          S.FdiSettings(runs=20, false_alarm_runs=0, seed=13,
                                        kinds=("stuck-noisy",), scenarios=("phase3",)))
    for c in r["cells"]:
        if c["fault"] is None:
            continue
        moved = np.array(c["rate_moved_within_1s_deg_s"])
        d = np.array(c["innovations"]["delay_s"])
        assert np.mean(d[moved > 2.0] <= 1.0) >= 0.85


def test_jump_and_drift_detected_and_isolated():
    fam, L, grade = CHOSEN
    geo = S.study_geometry(fam, L)
    for kind, mag in (("jump", 2.0 * DEG), ("drift", 1.0 * DEG)):
        r = S.fdi_monte_carlo(geo, grade, S.FdiSettings(
            runs=10, false_alarm_runs=0, seed=14, kinds=(kind,), magnitude=mag,
            scenarios=("phase3",), turbulence=(True,), onset_window=(3.0, 5.0)))
        c = next(c for c in r["cells"] if c["fault"])
        assert c["innovations"]["within_1s" if kind == "jump" else "isolated"] >= 0.8, c


@pytest.mark.slow
def test_false_alarm_rate_below_one_per_hour():
    """Fault-free flight, Phases I-III calm and in severe turbulence at 100 Hz: 1.5 h on the
    thesis device and 1.5 h on the chosen geometry (3 h, 1080 runs of 10 s): no alarm, from
    the innovations or the frozen-output check.  Zero alarms in 3 h puts the rate below
    1 per hour at 95 % confidence (Poisson: 3 / 3 h); the CUSUM threshold is set for at
    most 0.1 per hour by the bound n exp(-h)."""
    fam, L, grade = CHOSEN
    hours, alarms = 0.0, 0
    for geo, g in ((thesis_array(), "thesis"), (S.study_geometry(fam, L), grade)):
        r = S.fdi_monte_carlo(geo, g, S.FdiSettings(runs=0, false_alarm_runs=90, kinds=(),
                                                    seed=15, batch=90))
        hours += r["flight_h"]
        alarms += r["false_alarms"]["with_frozen_check"] + r["false_alarms"]["innovations"]
    assert hours >= 2.99
    assert alarms == 0


def test_bias_observation_gated_when_the_gyro_fails(phase3):
    fam, L, grade = CHOSEN
    log = measure(phase3, grade, np.random.default_rng(16), array=S.study_geometry(fam, L))
    g = S.inject_gyro_fault(log.gyro, log.time, "jump", np.array([1]), np.array([4.0]),
                            3.0 * DEG, np.random.default_rng(0))
    est = estimate(dataclasses.replace(log, gyro=g), AR.ArrayRates())
    gated = (est.flags[0] & F_BIASOBS_GATED) > 0
    assert gated[:400].mean() < 0.01 and gated[400:].mean() > 0.1


# ---------------------------------------------------------------------------------------
# the design study, its figure and the report section
# ---------------------------------------------------------------------------------------
def test_study_bounds_fall_with_baseline_and_never_beat_rest(tmp_path):
    st = S.bias_study(S.BiasStudySettings(
        radii=(0.0762, 1.0), grades=("thesis",), rates=(0.3,), durations=(10.0,),
        families=("arc",), runs=3, mc_radii=(1.0,), mc_grades=("thesis",),
        lever_arm_mm=(0.0,), lever_arm_radii=(1.0,)))
    rows = sorted(st["crb"], key=lambda r: r["radius_m"])
    assert rows[0]["crb_deg_s"][0] > 5 * rows[1]["crb_deg_s"][0]
    assert all(min(r["crb_deg_s"]) > r["rest_deg_s"] for r in rows)
    be = st["breakeven"][0]
    assert 3.0 < be["sqrt2_m"][0] < 30.0  # metres of lever arm at 0.3 rad/s
    paths = S.write_study(st, tmp_path / "out")
    assert {p.name for p in paths} >= {"array_rates.md", "array_rates.json",
                                       "array_rates_crb.csv", "array_rates.png"}
    assert "Break-even" in (tmp_path / "out" / "array_rates.md").read_text()


def test_airframe_geometry_is_rank_12():
    from dualarc.design import observability as O

    geo = S.study_geometry("airframe", 2.0)
    assert isinstance(geo, AccelerometerArray) and geo.M == 18
    assert O.analyse(geo, 0.04).rank == 12
    assert O.analyse(S.study_geometry("arc12", 0.0762), 0.04).rank == 12


def test_design_cli_array_rates(tmp_path, monkeypatch, capsys):
    """``dualarc design --array-rates`` runs the study and writes its files (a tiny grid here:
    the full command takes about a minute)."""
    from dualarc.cli import main

    def tiny(runs=20, seed=0, progress=None):
        return S.bias_study(S.BiasStudySettings(
            radii=(0.0762, 1.0), grades=("thesis",), rates=(0.3,), durations=(10.0,),
            families=("arc",), runs=runs, seed=seed, mc_radii=(1.0,), mc_grades=("thesis",),
            lever_arm_mm=(0.0,), lever_arm_radii=(1.0,), lever_arm_scale_pct=(1.0,)))

    monkeypatch.setattr(S, "quick_study", tiny)
    out = tmp_path / "design"
    assert main(["design", "--array-rates", "--array-rates-runs", "2", "--no-plot",
                 "--out", str(out)]) == 0
    assert (out / "array_rates.md").is_file() and (out / "array_rates_crb.csv").is_file()
    assert "Phase III" in capsys.readouterr().out
    assert main(["design", "--array-rates", "--array-rates-runs", "1", "--out",
                 str(tmp_path / "x")]) == 2


def test_report_section_markdown_and_figure(tmp_path):
    from dualarc.studies.array_section import array_rate_section, section_numbers

    nums = section_numbers(runs=6, fdi_runs=4, grades=("thesis",))
    md, figs = array_rate_section(tmp_path, numbers=nums)
    assert md.startswith("## The array as a rate sensor")
    assert "TRUTH-FED" in md and "honest" in md
    assert all(p.is_file() for p in figs) and figs[0].suffix == ".png"


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: AR.FaultDetector(shifts=(0.01, -0.02)), ValueError, "argument 'shifts'"),
        (lambda: AR.FaultDetector(shifts=()), ValueError, "argument 'shifts'"),
        (lambda: AR.FaultDetector(arming=0.0), ValueError, "argument 'arming'"),
        (lambda: AR.FaultDetector(frozen_time=-0.1), ValueError, "argument 'frozen_time'"),
        (lambda: AR.FaultDetector(bias_lag=-1.0), ValueError, "argument 'bias_lag'"),
        (lambda: S.FdiSettings(runs=-1), ValueError, "argument 'runs' must be an integer >= 0"),
        (lambda: S.FdiSettings(batch=2.5), TypeError, "argument 'batch' must be an integer"),
        (lambda: S.FdiSettings(kinds=("melted",)), ValueError, "argument 'kinds'"),
        (lambda: S.FdiSettings(onset_window=(5.0, 2.0)), ValueError,
         "argument 'onset_window'"),
        (lambda: S.fdi_monte_carlo(thesis_array(), "thesis", {"runs": 2}), TypeError,
         "argument 'settings' must be an FdiSettings"),
        (lambda: AR.detect_gyro_faults(None, {"arming": 8.0}), TypeError,
         "argument 'detector' must be a FaultDetector"),
        (lambda: S.GeometryError(lever_arm_std=-0.01), ValueError, "argument 'lever_arm_std'"),
        (lambda: S.BiasStudySettings(runs=0), ValueError, "argument 'runs'"),
        (lambda: S.BiasStudySettings(radii=(0.3, -1.0)), ValueError, "argument 'radii'"),
        (lambda: S.BiasStudySettings(families=("wing",)), ValueError, "argument 'families'"),
        (lambda: S.bias_study({"runs": 3}), TypeError,
         "argument 'settings' must be a BiasStudySettings"),
    ],
)
def test_study_settings_refuse_bad_values(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_fault_detector_keeps_its_shifts_as_floats():
    d = AR.FaultDetector(shifts=np.array([0.01, 0.02]))
    assert d.shifts == (0.01, 0.02)
    assert AR.FaultDetector().shifts == AR.DEFAULT_SHIFTS
