"""Input faults the screening must name and the filter must survive or own up to (issue 20's
fault table, "Health that tells the truth"): gyro spikes, clipping, frozen and missing
stretches, bias steps and ramps, a sign or frame error, a magnetic disturbance that keeps the
field's norm and dip; each on a synthetic log whose truth is known (``tests/fault_cases.py``),
and over the whole suite the claim that a verdict "ok" means the attitude within its sigma."""

from __future__ import annotations

import numpy as np
import pytest

import fault_cases
from dualarc.attitude import (
    euler_to_quat,
    quat_conjugate,
    quat_rotate,
    quat_to_dcm,
    quat_to_euler,
)
from dualarc.estimators import filter_core as L
from dualarc.estimators.filter import FilterConfig, clip_level, default_models, estimate
from dualarc.sensors.log import SensorLog
from dualarc.units import DEG, G0

RATE = 100.0


_oscillation = fault_cases.oscillation


def _roll_error_deg(est, roll):
    return np.degrees(np.abs(quat_to_euler(est.quaternion)[0, :, 0] - roll))


def test_gyro_spikes_are_screened_held_over_and_named():
    """20 single-sample 5 rad/s spikes: each flagged (and nothing else), the last good rate
    held over it, the roll as good as without them, the verdict degraded naming the spikes
    (before: 5.0 deg of roll error with verdict 'ok')."""
    t, gyro, f, roll, meta = _oscillation()
    clean = estimate(SensorLog.from_arrays(gyro, f, time=t, metadata=meta))
    rng = np.random.default_rng(11)
    at = np.sort(rng.choice(np.arange(100, t.size - 100), 20, replace=False))
    g = gyro.copy()
    g[at] += 5.0 * rng.choice([-1.0, 1.0], (20, 3)) / np.sqrt(3.0)
    est = estimate(SensorLog.from_arrays(g, f, time=t, metadata=meta))
    spikes = np.flatnonzero(est.flags[0] & L.F_GYRO_SPIKE)
    np.testing.assert_array_equal(spikes, at)
    assert not (clean.flags[0] & L.F_GYRO_SPIKE).any()
    assert _roll_error_deg(est, roll).max() < _roll_error_deg(clean, roll).max() + 0.1
    run = est.metadata["health"]["runs"][0]
    assert run["verdict"] == "degraded"
    assert any(r.startswith("gyro spike") for r in run["reasons"]), run["reasons"]


def test_a_gyro_clipped_at_20_deg_s_is_named_saturated():
    """A +-40 deg roll every 10 s peaks at 25 deg/s; a gyro whose full scale is 20 deg/s clips
    it: the plateau is found below 1 rad/s (before: 36 deg of error, reason not named)."""
    t, gyro, f, _, meta = _oscillation(amplitude=40.0 * DEG, period=10.0)
    clipped = np.clip(gyro, -20.0 * DEG, 20.0 * DEG)
    assert clip_level(lambda: (clipped,)) == pytest.approx(20.0 * DEG)
    est = estimate(SensorLog.from_arrays(clipped, f, time=t, metadata=meta))
    sat = (est.flags[0] & L.F_GYRO_SATURATED) > 0
    at_limit = np.any(np.abs(clipped) >= 20.0 * DEG, axis=-1)
    assert sat.sum() >= 0.9 * at_limit.sum() > 0
    run = est.metadata["health"]["runs"][0]
    assert run["verdict"] == "degraded"
    assert any("full-scale" in r for r in run["reasons"]), run["reasons"]


@pytest.mark.parametrize("quantum", [0.0, 1e-3, 0.01])
def test_a_smooth_peak_is_not_a_plateau(quantum):
    """The same motion unclipped, in floats or quantised to 1 or 10 mrad/s (a smooth signal
    passes its maximum once, or sits a few quantisation steps there): no saturation."""
    t, gyro, f, _, meta = _oscillation(amplitude=40.0 * DEG, period=10.0)
    g = np.round(gyro / quantum) * quantum if quantum else gyro
    assert clip_level(lambda: (g,)) == 0.0
    est = estimate(SensorLog.from_arrays(g, f, time=t, metadata=meta))
    assert not (est.flags[0] & L.F_GYRO_SATURATED).any()


def test_an_accelerometer_reading_plus_g_on_z_is_named_a_likely_frame_or_sign_error():
    """The accelerometer's sign flipped (the load-factor convention), or FLU axes: +g on z at
    rest.  The health record warns naming both causes; with the log's own reference attitude
    the 180 deg disagreement degrades the verdict (before: 147-180 deg error, 'ok')."""
    t, gyro, f, roll, meta = _oscillation()
    q_true = euler_to_quat(roll, np.zeros_like(t), np.zeros_like(t))
    good = estimate(SensorLog.from_arrays(gyro, f, time=t, metadata=meta,
                                          reference_quaternion=q_true))
    assert good.metadata["health"]["verdict"] == "ok"
    assert "warnings" not in good.metadata["health"]
    flipped = estimate(SensorLog.from_arrays(gyro, -f, time=t, metadata=meta))
    (w,) = flipped.metadata["health"]["warnings"]
    assert "+g" in w or "+9.8" in w
    assert "upside down" in w and "z-up" in w and "sign" in w
    flu = np.array([1.0, -1.0, -1.0])  # FLU axes: y and z negated, the reference still FRD
    est = estimate(SensorLog.from_arrays(gyro * flu, f * flu, time=t, metadata=meta,
                                         reference_quaternion=q_true))
    health = est.metadata["health"]
    assert health["verdict"] == "degraded"
    (d,) = [x for x in health["warnings"] if "disagrees with the log's own reference" in x]
    assert int(d.split(" by ")[1].split(" deg")[0]) > 90 and "frame or sign error" in d


def test_an_aircraft_log_is_recognised_or_the_user_is_told():
    """A log with air data is an aircraft's; a generic lone-IMU log that turns like one (the
    built-in 60 deg turn, its vehicle metadata, air data and GNSS removed) gets a warning
    naming --vehicle aircraft, which then silences it; a PX4 log says which MAV_TYPE decided
    its vehicle."""
    import dataclasses

    from dualarc.estimators.filter import models_for, vehicle_of
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(5)
    log = measure(run_scenario("turn60", turbulence=None, rng=rng), "thesis", rng)
    meta = {k: v for k, v in log.metadata.items() if k != "vehicle"}
    assert vehicle_of(dataclasses.replace(log, metadata=meta)) == "aircraft"  # air data
    lone = dataclasses.replace(log, metadata=meta, airspeed=None, alpha=None, beta=None,
                               gnss_velocity=None)
    assert vehicle_of(lone) == "generic"
    est = estimate(lone)
    (w,) = [x for x in est.metadata["health"]["warnings"] if "coordinated turns" in x]
    assert "--vehicle aircraft" in w
    told = estimate(lone, *models_for(lone, vehicle="aircraft"))
    assert not any("coordinated turns" in x
                   for x in told.metadata["health"].get("warnings", []))


def test_px4_vehicle_from_mav_type():
    from golden_cases import PX4, data_dir

    path = data_dir() / PX4
    if not path.exists():
        pytest.skip(f"real data not found: {path} (set DUALARC_SHARED_DATA to the folder that "
                    "holds broad/ and px4/)")
    from dualarc.readers import read_px4

    meta = read_px4(path).metadata
    assert meta["vehicle"] == "generic" and meta["vehicle_from"] == "PX4 parameter MAV_TYPE = 2"


def test_a_gyro_bias_step_at_rest_is_relearnt():
    """A still sensor whose x gyro bias steps by 5 deg/s at t = 30 s: the gravity
    innovations stay on one side beyond their covariance, and 2.1 s after the step the
    persistence test (``Gravity.persistence_window``) makes the attitude and the horizontal
    bias as uncertain as at turn-on (the vertical part, which gravity cannot see, is left
    alone), so the bias is relearnt: the tilt is within 1 deg 30 s after the step and the
    vertical bias unchanged; the run degraded naming it.  Before the persistence test the
    gravity rejections ended in a re-alignment 8 s after the step (tilt 25.6 deg at most,
    9.5 deg now; before the re-alignment released the bias: 16 re-alignments and 18 deg
    of tilt 30 s after)."""
    rng = np.random.default_rng(0)
    n = 12000
    g = 0.002 * rng.standard_normal((n, 3))
    a = np.array([0.0, 0.0, -G0]) + 0.03 * rng.standard_normal((n, 3))
    g[3000:, 0] += 5.0 * DEG
    est = estimate(SensorLog.from_arrays(g, a, rate_hz=RATE, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03}))
    e = quat_to_euler(est.quaternion)[0]
    tilt = np.degrees(np.hypot(e[:, 0], e[:, 1]))
    assert tilt[6000:].max() < 1.0
    assert abs(np.degrees(est.bias[0, -1, 0]) - 5.0) < 0.1
    assert abs(np.degrees(est.bias[0, -1, 2])) < 0.1
    run = est.metadata["health"]["runs"][0]
    assert run["verdict"] == "degraded" and run["realignments"] == 0
    assert 30.0 < run["persistent_gravity_innovation"]["first_at_s"] < 33.0
    assert any(r.startswith("gravity innovations persistent") for r in run["reasons"])


@pytest.mark.parametrize("moving", [False, True])
def test_an_accelerometer_bias_step_is_flagged_and_named_among_the_causes(moving):
    """An x accelerometer bias stepping by 0.5 m/s^2 at t = 30 s, on a still sensor and on
    the roll oscillation: no observation of a lone IMU tells it from a tilt, so the filter
    follows it, but the gravity innovations stay on one side until the persistence test
    fires (1.8 / 2.3 s after the step when written) and the health reason names an
    accelerometer-bias step among its causes (before: a gyro-bias jump or a tilt error only)."""
    if moving:
        t, gyro, f, _, meta = _oscillation()
        f = f.copy()
        f[np.searchsorted(t, 30.0):, 0] += 0.5
        log = SensorLog.from_arrays(gyro, f, time=t, metadata=meta)
    else:
        rng = np.random.default_rng(0)
        g = 0.002 * rng.standard_normal((12000, 3))
        a = np.array([0.0, 0.0, -G0]) + 0.03 * rng.standard_normal((12000, 3))
        a[3000:, 0] += 0.5
        log = SensorLog.from_arrays(g, a, rate_hz=RATE, metadata={
            "gyro_noise_std": 0.002, "accel_noise_std": 0.03})
    run = estimate(log).metadata["health"]["runs"][0]
    assert run["verdict"] == "degraded"
    assert 30.0 < run["persistent_gravity_innovation"]["first_at_s"] < 34.0
    assert any(r.startswith("gravity innovations persistent") and "accelerometer-bias step"
               in r for r in run["reasons"]), run["reasons"]


def test_no_rest_at_the_turning_points_of_an_oscillation():
    """A clean 600 s roll oscillation (+-20 deg, 30 s period) with a 0.2 deg/s x bias: near
    each turning point the rate stays under the rest detector's 2 deg/s for seconds, but it
    sweeps through zero; the detector requires the low-passed rate steady (within 0.5 deg/s
    over the stretch), so no rest is detected and the default models do as well as gravity
    alone (before: rest on 22 % of the samples, roll 5.2 deg max, x bias 0.89 deg/s, 'ok').
    Measured: roll error 0.11 deg max after 10 s (docs/reliability.md, claimed by
    ``benchmarks/doc_claims_tests.py``; 0.208 before the exact low-pass shift of issue 20)."""
    from dualarc.estimators.models import Gravity

    t, gyro, f, roll, meta = _oscillation(seconds=600.0, bias=(0.2 * DEG, 0.0, 0.0))
    log = SensorLog.from_arrays(gyro, f, time=t, metadata=meta)
    est, alone = estimate(log), estimate(log, Gravity())
    assert est.metadata["health"]["runs"][0]["rest_fraction"] == 0.0
    err, err_alone = _roll_error_deg(est, roll)[1000:], _roll_error_deg(alone, roll)[1000:]
    assert err.max() <= err_alone.max() + 0.05
    assert err[-6000:].max() < 0.1
    assert abs(np.degrees(est.bias[0, -1, 0]) - 0.2) < 0.02


# ---------------------------------------------------------------------------------------
# the whole suite: a verdict "ok" means the attitude within its stated sigma
# ---------------------------------------------------------------------------------------
#: The claim's bound, in the filter's own tilt sigma.  For a consistent filter the tilt
#: error is a 2-dimensional Gaussian: beyond 3 times its larger standard deviation it lies
#: with probability at most exp(-9/2) = 1.1 % at a sample, and the error is correlated over
#: the gravity low-pass (seconds), so a run holds a few tens of independent samples; the
#: clean runs here stay under 1.2 sigma after SETTLE (their tilt NEES averages 0.3 in motion
#: and 0.1 at rest against 2: the gravity variance's allowance for the gyro's random walk is
#: an upper bound), while an unmodelled fault reaches tens to thousands of sigma: 3 separates
#: them with margin on both sides (the figures: docs/reliability.md, claimed).
K_SIGMA = 3.0
#: The claim is checked after the gravity low-pass has forgotten its start (2 tau, 6 s): it
#: starts at the median specific force of the first 0.1 s, which the initial attitude is
#: also taken from, so at first the observation and the estimate share one error that the
#: filter counts twice (measured when it was chosen, a start in motion: 0.19 deg, 3.0 sigma
#: on the clean oscillation, 0.65 deg, 8.8 sigma, for the tumble that turns at 17 deg/s;
#: now 0.50 and 1.3 sigma: docs/reliability.md).
SETTLE = 6.0


@pytest.fixture(scope="module")
def suite_runs():
    """Every case of the suite with the default models and its errors against the truth."""
    out = {}
    for case in fault_cases.suite():
        models = case.models(case.log) if case.models else ()
        est = estimate(case.log, *models, covariance="full")
        out[case.name] = (case, est, fault_cases.errors(est, case.q_true))
    return out


def _after_settle(est) -> np.ndarray:
    return est.time >= est.time[0] + SETTLE


def _named(est) -> list[str]:
    """What the health record says is wrong: every run's reasons and the warnings that
    degrade the verdict (the disagreement with the log's own reference)."""
    h = est.metadata["health"]
    return [*(r for run in h["runs"] for r in run["reasons"]),
            *(w for w in h.get("warnings", []) if "disagrees with the log's own reference" in w)]


@pytest.mark.slow
def test_a_verdict_ok_means_the_tilt_within_its_sigma(suite_runs):
    """Wherever the verdict is "ok" the tilt error stays within ``K_SIGMA`` of the filter's
    own tilt sigma (the larger std of its north-east attitude covariance) after ``SETTLE``;
    the clean runs are "ok", and so is the accelerometer of the other sign, whose readings
    are exactly those of a sensor upside down (the truth its data support; the warning names
    the likely sign error)."""
    oks = []
    for name, (case, est, e) in suite_runs.items():
        if case.expect == "recovered":
            assert est.metadata["health"]["verdict"] == "ok", (name, _named(est))
        if est.metadata["health"]["verdict"] != "ok":
            continue
        oks.append(name)
        k = _after_settle(est)
        worst = float(np.max(e["tilt"][k] / e["tilt_sigma"][k]))
        assert worst <= K_SIGMA, (f"{name}: verdict ok, tilt {np.degrees(e['tilt'][k]).max():.2f}"
                                  f" deg, {worst:.1f} sigma")
    assert {"clean_motion", "clean_rest", "accel_flipped"} <= set(oks)


#: The fault cases of the suite that the filter must flag, with a word each reason must hold.
FLAGGED = {
    "gyro_spikes": "gyro spike", "gyro_clipped": "full-scale",
    "flu_with_reference": "frame or sign error", "bias_step_5_rest": "persistent",
    "bias_step_motion": "persistent", "bias_step_rest": "persistent",
    "bias_ramp_motion": "persistent", "bias_ramp_rest": "persistent",
    "gyro_nan_block": "gyro missing for", "gyro_stuck": "gyro frozen",
    "mag_turned": "magnetometer heading inconsistent",
    "mag_turned_ramp": "magnetometer heading inconsistent",
}


@pytest.mark.slow
def test_every_fault_is_recovered_or_flagged(suite_runs):
    """Every fault case either stays within its sigma (recovered) or is degraded with its
    reason named; the ones the table expects flagged name the fault.  Before issue 20's
    health work the 2 deg/s bias step (in motion 5.9 deg, at rest 5.6 deg), the 0 -> 3 deg/s
    ramp at rest (1.0 deg, 17 sigma), the 1 s gyro gap (7.2 deg, 55 sigma) and the magnetic
    field turned by 20 deg (heading 17.3 deg) were all "ok"."""
    for name, (case, est, e) in suite_runs.items():
        if case.expect == "recovered":
            continue
        k = _after_settle(est)
        worst = float(np.max(e["tilt"][k] / e["tilt_sigma"][k]))
        if case.heading:
            worst = max(worst, float(np.max(e["heading"][k] / e["heading_sigma"][k])))
        reasons = _named(est)
        flagged = est.metadata["health"]["verdict"] == "degraded" and bool(reasons)
        assert flagged or worst <= K_SIGMA, (name, worst, reasons)
        if name in FLAGGED:
            assert flagged and any(FLAGGED[name] in r for r in reasons), (name, reasons)


@pytest.mark.slow
def test_a_held_gyro_grows_the_attitude_sigma_and_gravity_relevels_after_it(suite_runs):
    """A 1 s gyro gap at a turning point of a +-40 deg roll every 10 s (the held rate 0 while
    the sensor speeds up): the attitude sigma grows over the gap with the gyro's recent
    spread (``FilterConfig.held_rate_time``), so the error stays within it (2.0 sigma at
    most; before 7.2 deg at 55 sigma with verdict "ok"), and the verdict names the gap.  A
    gyro frozen for 3 s at a turning point (52 deg of error at its end): gravity, skipped
    while the gyro is held, starts its low-pass again after it and re-levels at once
    (0.47 deg 5 s after the freeze; before 42.8 deg, after one re-alignment)."""
    for name, after in (("gyro_nan_block", 0.5), ("gyro_stuck", 1.0)):
        case, est, e = suite_runs[name]
        k = _after_settle(est)
        assert np.max(e["tilt"][k] / e["tilt_sigma"][k]) < K_SIGMA, name
        k_after = int(np.searchsorted(est.time, case.extra["after_s"]))
        assert np.degrees(e["tilt"][k_after]) < after, name
    run = suite_runs["gyro_nan_block"][1].metadata["health"]["runs"][0]
    assert run["gyro_held"]["longest_s"] == pytest.approx(1.01)
    assert run["gyro_held"]["longest_at_s"] == pytest.approx(10.0)


@pytest.mark.slow
def test_a_bias_step_in_motion_is_flagged_and_relearnt(suite_runs):
    """A 2 deg/s x bias step at t = 30 s on the roll oscillation: the persistence test
    fires 3.2 s after it, the bias is relearnt (within 0.05 deg/s at the end) and the tilt
    is back within 0.5 deg 30 s after the step.  In motion the filter relearnt it before too
    (0.19 deg after 60 s), but through a 5.9 deg excursion (5.0 now) it called "ok"."""
    _case, est, e = suite_runs["bias_step_motion"]
    run = est.metadata["health"]["runs"][0]
    ev = run["persistent_gravity_innovation"]
    assert 30.0 < ev["first_at_s"] < 34.0
    assert abs(np.degrees(est.bias[0, -1, 0]) - 2.0) < 0.05
    assert np.degrees(e["tilt"][est.time >= 60.0]).max() < 0.5


@pytest.mark.slow
def test_a_field_turned_at_once_is_flagged_and_the_heading_held(suite_runs):
    """The field turned 20 deg about the vertical at t = 60 s (norm and dip kept: the norm
    and dip test cannot see it): the heading innovations stay on one side beyond their
    variance, the magnetometer is found inconsistent with the gyro 10 s later and no longer
    used, so the heading error stays at what it was then (5.9 deg; before: 17.3 deg with
    verdict "ok")."""
    from dualarc.estimators.models.magnetometer import F_MAG_INCONSISTENT

    _case, est, e = suite_runs["mag_turned"]
    flagged = np.flatnonzero(est.flags[0] & F_MAG_INCONSISTENT)
    assert 60.0 < est.time[flagged[0]] < 72.0
    assert np.degrees(e["heading"]).max() < 7.0
    assert not np.any(est.flags[0, est.time < 60.0] & F_MAG_INCONSISTENT)


@pytest.mark.slow
def test_a_field_turned_slowly_is_flagged_by_the_test_over_the_heading_s_follow_time(
        suite_runs):
    """The field turned 20 deg over 30 s from t = 60 s in the tumble: the heading follows it
    as fast as the magnetometer's information allows (about 30 s at the tumble's heading
    variance), so the 10 s test's mean never stands out (before the second test: heading
    15.2 deg off, 9 sigma, "ok").  Its second test, over that follow time
    (``MagneticRejection.follow_test``), flags it 4 s after the ramp's end (94 s) and the
    heading is held there: within 10 deg (9.1); without the second test the same log is not
    flagged and ends further off."""
    from dualarc.estimators.models import MagneticRejection, Magnetometer
    from dualarc.estimators.models.magnetometer import F_MAG_INCONSISTENT

    case, est, e = suite_runs["mag_turned_ramp"]
    flagged = np.flatnonzero(est.flags[0] & F_MAG_INCONSISTENT)
    assert 60.0 < est.time[flagged[0]] < 100.0
    assert not np.any(est.flags[0, est.time < 60.0] & F_MAG_INCONSISTENT)
    assert np.degrees(e["heading"]).max() < 10.0
    off = tuple(m for m in default_models(case.log) if not isinstance(m, Magnetometer))
    est_off = estimate(case.log, *off,
                       Magnetometer(rejection=MagneticRejection(follow_test=False)),
                       covariance="full")
    assert not np.any(est_off.flags[0] & F_MAG_INCONSISTENT)
    e_off = fault_cases.errors(est_off, case.q_true)
    assert np.degrees(e_off["heading"]).max() > np.degrees(e["heading"]).max() + 3.0


def test_a_field_turning_like_a_gyro_bias_cannot_be_told_from_one():
    """Not detectable from the data: a level sensor turning about the vertical whose field
    turns about the vertical at rho = 0.1 deg/s from t = 30 s (norm and dip kept) reads, to
    the last bit, what a sensor in an undisturbed field reads whose z gyro bias stepped by
    rho at t = 30 s (it turned rho slower than it seemed).  Both are physical; the filter
    takes the second (within the bias prior, the bias random walk allows it), so against the
    first truth its heading is off by rho t (15 deg after 150 s) while "ok": no test on
    these readings can tell the two apart, the magnetometer's disturbance detection
    included."""
    from dualarc.attitude import quat_conjugate, quat_rotate
    from dualarc.readers import heading_error

    rng = np.random.default_rng(7)
    n = 18001
    t = np.arange(n) / RATE
    omega, rho, t0 = 30.0 * DEG, 0.1 * DEG, 30.0
    turned = rho * np.clip(t - t0, 0.0, None)
    zero = np.zeros(n)
    q_a = euler_to_quat(zero, zero, omega * t)  # truth A: field turning
    q_b = euler_to_quat(zero, zero, omega * t - turned)  # truth B: bias step
    bias = np.array([0.1, -0.1, 0.2]) * DEG
    noise_g = 0.003 * rng.standard_normal((n, 3))
    noise_a = 0.02 * rng.standard_normal((n, 3))
    noise_m = 0.3 * rng.standard_normal((n, 3))
    field = fault_cases.FIELD
    g_ned = np.array([0.0, 0.0, -G0])
    # A: true rate omega, a constant bias, the field turned by `turned` about down
    c, s_ = np.cos(turned), np.sin(turned)
    field_a = np.stack([c * field[0] - s_ * field[1], s_ * field[0] + c * field[1],
                        np.full(n, field[2])], axis=-1)
    gyro_a = np.stack([zero, zero, omega + zero], axis=-1) + bias + noise_g
    mag_a = quat_rotate(quat_conjugate(q_a), field_a) + noise_m
    acc_a = quat_rotate(quat_conjugate(q_a), g_ned) + noise_a
    # B: true rate omega - rho after t0, the bias rho larger, the field undisturbed
    step = np.where(t > t0, rho, 0.0)
    gyro_b = (np.stack([zero, zero, omega - step], axis=-1) + bias
              + np.stack([zero, zero, step], axis=-1) + noise_g)
    mag_b = quat_rotate(quat_conjugate(q_b), np.broadcast_to(field, (n, 3))) + noise_m
    acc_b = quat_rotate(quat_conjugate(q_b), g_ned) + noise_a
    np.testing.assert_allclose(gyro_a, gyro_b, atol=1e-12)
    np.testing.assert_allclose(mag_a, mag_b, atol=1e-9)
    np.testing.assert_allclose(acc_a, acc_b, atol=1e-9)
    meta = {"gyro_noise_std": 0.003, "accel_noise_std": 0.02}
    est = estimate(SensorLog.from_arrays(gyro_a, acc_a, time=t, magnetometer=mag_a,
                                         metadata=meta))
    assert est.metadata["health"]["verdict"] == "ok"
    hdg_a = np.degrees(np.abs(heading_error(est.quaternion[0], q_a)))
    hdg_b = np.degrees(np.abs(heading_error(est.quaternion[0], q_b)))
    assert hdg_a[-1] > 10.0 and hdg_b[t > 60.0].max() < 2.0


def test_the_cli_summary_names_the_fault(tmp_path, capsys):
    """``dualarc estimate`` prints the health verdict with its reasons: the 1 s gyro gap and
    the 2 deg/s bias step at rest are named there (and a warning on stderr)."""
    from dualarc.cli import main

    for case, words in ((fault_cases.gyro_nan_block(), "gyro missing for 1.01 s"),
                        (fault_cases.bias_change("step", "rest", 2.0 * DEG),
                         "gravity innovations persistent")):
        path = tmp_path / f"{case.name}.npz"
        case.log.save(path)
        assert main(["estimate", str(path), "--no-plot", "--out",
                     str(tmp_path / f"{case.name}-out")]) == 0
        out, err = capsys.readouterr()
        (line,) = [x for x in out.splitlines() if x.strip().startswith("health")]
        assert "degraded" in line and words in line, line
        assert "the estimate is degraded" in err


def test_a_tapped_sensor_is_measuring_its_motion_not_spiking():
    """A sample far from both neighbours is a spike only where the neighbours agree with each
    other: a lone 5 rad/s glitch on a smooth rate is flagged; the same jump in a rate that
    changes as fast between the neighbours (a tapped or shaken sensor: BROAD trial 24) is
    motion, and integrated."""
    t, gyro, f, _, meta = _oscillation(seconds=20.0)
    k = 1000
    glitch = gyro.copy()
    glitch[k, 0] += 5.0
    tap = gyro.copy()
    tap[k - 1 : k + 2, 0] += [-2.0, 3.2, 1.0]  # rate swinging -2 -> +3.2 -> +1 rad/s
    flags = [estimate(SensorLog.from_arrays(g, f, time=t, metadata=meta)).flags[0]
             for g in (glitch, tap)]
    assert flags[0][k] & L.F_GYRO_SPIKE
    assert not (flags[1] & L.F_GYRO_SPIKE).any()


def test_no_re_levelling_onto_a_low_pass_restarted_after_a_hold():
    """After a gyro hold the gravity low-pass starts again, on the samples after it; one of
    them may hold any acceleration (a tap): a sample of gravity's size pointing 70 deg away
    right after a 1.5 s dropout must not turn the estimate onto itself (it re-levelled it there
    before: 73 deg off on BROAD trial 24), and the young low-pass's variance keeps the next
    samples' pull small."""
    t, gyro, f, roll, meta = fault_cases.still(seconds=30.0)
    meta["allow_missing"] = True
    g = gyro.copy()
    k0, k1 = int(10.0 * RATE), int(11.5 * RATE)
    g[k0:k1] = np.nan  # 1.5 s without the gyro: held, the low-pass restarts after it
    fa = f.copy()
    c, s = np.cos(70.0 * DEG), np.sin(70.0 * DEG)
    fa[k1] = G0 * np.array([0.0, s, -c])  # |f| = g, 70 deg off the vertical
    est = estimate(SensorLog.from_arrays(g, fa, time=t, metadata=meta))
    err = _roll_error_deg(est, roll)
    assert not (est.flags[0, k1:] & L.F_REALIGN).any()
    assert err[k1:].max() < 1.0


# --------------------------------------------------------------------------- re-alignment
#: Consecutive rejections before a re-alignment: ``FilterConfig.max_rejection_time`` (2 s)
#: at the 100 Hz of these logs.
MAX_REJ = 200


def _rejected_run_before(flags: np.ndarray, gated: int, k: int) -> np.ndarray:
    """The samples of the unbroken run of ``gated`` flags that ends at sample ``k``."""
    start = k
    while start > 0 and flags[start - 1] & gated:
        start -= 1
    return np.arange(start, k + 1)


#: The attitude variance a re-alignment restores about every axis: the largest initial one.
P0_ATT = float(np.max(FilterConfig().attitude_sigma)) ** 2


def _one_realignment(est, gated: int) -> tuple[np.ndarray, int, np.ndarray]:
    """Run 0's flags, the sample ``k`` of its one re-alignment (asserted the only one, with
    the attitude covariance there back to :data:`P0_ATT` about every axis, decorrelated) and
    the run of ``gated`` rejections that ends at it."""
    flags = est.flags[0]
    realigned = np.flatnonzero(flags & L.F_REALIGN)
    assert realigned.size == 1
    k = int(realigned[0])
    np.testing.assert_allclose(est.covariance[0, k, 0:3, 0:3], P0_ATT * np.eye(3), rtol=1e-9,
                               atol=1e-15)
    return flags, k, _rejected_run_before(flags, gated, k)


def _nav_bias_cov(est, k: int) -> np.ndarray:
    """The gyro-bias covariance at sample ``k`` in navigation axes (the error state's bias
    is in body axes)."""
    R = quat_to_dcm(est.quaternion[0, k])
    return R @ est.covariance[0, k, 3:6, 3:6] @ R.T


def test_gravity_rejected_for_2_s_running_is_realigned_and_relevelled():
    """A still sensor tipped 25 deg in roll at 10 s without its gyro seeing it: gravity
    disagrees far beyond its gate (not a gross error: under 60 deg).  After 200 rejections
    running (2 s at 100 Hz) the filter re-aligns (``F_REALIGN``, counted and timed in the
    health record): the attitude covariance re-inflated (the largest initial sigma, 10 deg,
    about every axis), the estimate re-levelled onto the observed gravity, the horizontal
    gyro bias as uncertain as at turn-on, and the next observation taken; the roll then
    converges on the new one (the released bias takes up part of the rest of the tip first:
    33 deg at 15 s, 25.05 at 40 s).  The persistence test of the gravity innovations is off
    (``persistence_window=0``): with it on, its threshold is crossed first (at 1.97 s of
    rejections here) and resets the covariance before the 200th rejection."""
    from dualarc.estimators.models import CoordinatedTurn, Gravity, ZeroRate
    from dualarc.estimators.models.gravity import F_GRAV_GATED, F_GRAV_USED

    t, gyro, f, _, meta = fault_cases.still(45.0)
    tip = fault_cases.roll_quaternion(np.array([25.0 * DEG]))[0]
    f = f.copy()
    f[t >= 10.0] = quat_rotate(quat_conjugate(tip), f[t >= 10.0])
    log = SensorLog.from_arrays(gyro, f, time=t, metadata=meta)
    est = estimate(log, Gravity(persistence_window=0.0), ZeroRate(), CoordinatedTurn(),
                   covariance="full")
    flags, k, run = _one_realignment(est, F_GRAV_GATED)
    assert run.size == MAX_REJ and t[run[0]] > 10.0  # rejected from the tip on, 2 s running
    assert np.count_nonzero(flags & F_GRAV_GATED) == MAX_REJ
    assert flags[k + 1] & F_GRAV_USED  # the next observation is taken
    assert np.all(np.diag(est.covariance[0, k - 1, 0:2, 0:2]) < 0.01 * P0_ATT)  # the tilt's
    bias0 = FilterConfig().bias_sigma ** 2
    before, after = _nav_bias_cov(est, k - 1), _nav_bias_cov(est, k)
    assert np.all(np.diag(before)[:2] < 0.01 * bias0)
    assert np.all(np.diag(after)[:2] >= bias0)       # north, east: as at turn-on
    assert after[2, 2] < 0.1 * bias0                 # down, unseen by gravity: kept
    roll = np.degrees(quat_to_euler(est.quaternion[0])[:, 0])
    assert abs(roll[k - 1]) < 1.0 and roll[k] - roll[k - 1] > 10.0  # re-levelled at once
    assert abs(roll[-1] - 25.0) < 0.1  # 35 s after the tip
    run0 = est.metadata["health"]["runs"][0]
    assert run0["realignments"] == 1 and run0["realignment_times_s"] == [float(t[k])]
    assert run0["verdict"] == "degraded" and "1 re-alignment(s)" in run0["reasons"]


def test_a_vector_rejected_for_2_s_running_re_inflates_the_attitude_covariance():
    """A direct vector observation (a unit reference along north, 100 Hz) that turns 15 deg
    about the vertical at 10 s on a still sensor: rejected from then on; at the 200th
    rejection running (2 s) the attitude covariance is back to the largest initial sigma
    about every axis (``F_REALIGN``), the next observation is taken and the heading follows
    the vector."""
    from dualarc.estimators.models import Gravity, VectorObservation, ZeroRate
    from dualarc.estimators.models.vector import F_VEC_GATED, F_VEC_USED

    t, gyro, f, _, meta = fault_cases.still(30.0)
    a = np.where(t >= 10.0, 15.0 * DEG, 0.0)
    rng = np.random.default_rng(4)
    y = np.stack([np.cos(a), -np.sin(a), np.zeros_like(a)], axis=-1)
    y += 0.02 * rng.standard_normal(y.shape)
    est = estimate(SensorLog.from_arrays(gyro, f, time=t, metadata=meta), Gravity(),
                   ZeroRate(), VectorObservation(y, 0.02, reference=(1.0, 0.0, 0.0)),
                   covariance="full")
    flags, k, run = _one_realignment(est, F_VEC_GATED)
    assert run.size == MAX_REJ and t[run[0]] == 10.0
    assert flags[k + 1] & F_VEC_USED
    heading = np.degrees(quat_to_euler(est.quaternion[0])[:, 2])
    assert abs(heading[k]) < 0.5 and abs(heading[-1] - 15.0) < 0.5
    assert est.metadata["health"]["runs"][0]["realignments"] == 1


def test_gnss_velocity_rejected_for_2_s_running_is_realigned():
    """GNSS velocity fixes at 10 Hz off by 5 m/s from 10 s on (a still sensor): rejected,
    and re-aligned 2 s after the first rejection, as the failure-mode table says."""
    from dualarc.estimators.models.gnss import F_VEL_GATED

    t, gyro, f, _, meta = fault_cases.still(40.0)
    rng = np.random.default_rng(5)
    v = np.full((t.size, 3), np.nan)
    fix = np.arange(0, t.size, 10)
    v[fix] = 0.05 * rng.standard_normal((fix.size, 3))
    v[fix[t[fix] >= 10.0], 0] += 5.0
    est = estimate(SensorLog.from_arrays(gyro, f, time=t, gnss_velocity=v,
                                         metadata=dict(meta, gnss_velocity_std=0.05)))
    flags = est.flags[0]
    first = t[np.argmax(flags & F_VEL_GATED)]
    realigned = t[np.flatnonzero(flags & L.F_REALIGN)]
    assert first == 10.0 and realigned.size >= 1
    assert first < realigned[0] <= first + 2.0  # this run's re-alignment, within 2 s
