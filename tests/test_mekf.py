"""The MEKF: exact discretisation, consistency over Monte Carlo runs, bias convergence,
streaming = batch, robustness and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from dualarc.attitude import quat_multiply, rotvec_to_quat, skew
from dualarc.estimators import mekf_kernel as K
from dualarc.estimators.mekf import (
    Mekf,
    MekfParameters,
    estimate,
    gravity_observation,
    specific_force_lsq,
)
from dualarc.estimators.metrics import chi2_bounds, consistency, nees, sigma_fractions
from dualarc.plant.scenarios import Scenario, get_scenario, run_scenario
from dualarc.plant.simulate import Inputs
from dualarc.sensors.errors import get_preset
from dualarc.sensors.log import SensorLog, measure
from dualarc.units import DEG, G0, to_deg

DT = 0.01
SPEC = get_preset("thesis")
PARAMS = MekfParameters.from_spec(SPEC, DT, p0_attitude=(0.5 * DEG) ** 2,
                                  p0_bias=(0.3 * DEG) ** 2)


def _f_matrix(w):
    F = np.zeros((6, 6))
    F[:3, :3] = -skew(w)
    F[:3, 3:] = -np.eye(3)
    return F


@pytest.mark.parametrize("w", [(0.0, 0.0, 0.0), (1e-6, -2e-6, 5e-7), (3e-3, 0.0, -1e-3),
                               (0.3, -0.5, 0.8), (2.0, 1.0, -3.0)])
def test_transition_matches_matrix_exponential(w):
    w = np.asarray(w)
    phi = np.empty((6, 6))
    K.transition(w, DT, 6, np.zeros(3), np.eye(3), phi)
    np.testing.assert_allclose(phi, expm(_f_matrix(w) * DT), rtol=0, atol=1e-12)


@pytest.mark.parametrize("w", [(0.0, 0.0, 0.0), (0.3, -0.5, 0.8)])
def test_process_noise_matches_van_loan(w):
    """Closed-form Q_k against Van Loan's exact discretisation of G Q G^T.

    Exact at w = 0; at |w| = 1 rad/s the closed form neglects the rotation of the noise within
    the step, a relative 3e-9 (absolute 1e-17), far below anything a filter can see."""
    w = np.asarray(w)
    sv2, su2 = PARAMS.sigma_v**2, (1e-5) ** 2
    q = np.empty((6, 6))
    K.process_noise(DT, 6, sv2, su2, 0.0, q)
    G = np.diag([-1.0, -1, -1, 1, 1, 1])
    Qc = np.diag([sv2] * 3 + [su2] * 3)
    F = _f_matrix(w)
    M = np.zeros((12, 12))
    M[:6, :6] = -F
    M[:6, 6:] = G @ Qc @ G.T
    M[6:, 6:] = F.T
    E = expm(M * DT)
    q_vl = E[6:, 6:].T @ E[:6, 6:]
    assert np.abs(q - q_vl).max() < 1e-12
    rel = np.abs(q - q_vl).max() / np.abs(q_vl).max()
    assert rel < (1e-12 if not np.any(w) else 1e-7)


def test_quaternion_stays_unit_over_one_hour_at_100_hz():
    n = 360_001
    rng = np.random.default_rng(3)
    t = np.arange(n) * DT
    gyro = (np.array([0.3, -0.2, 0.5]) + 0.05 * rng.standard_normal((n, 3)))[None]
    log = SensorLog(time=t, gyro=gyro, accel=np.tile([0.0, 0.0, -G0], (1, n, 1)),
                    metadata={"unit_check": False})
    est = estimate(log, source="gravity", acceleration="none", params=PARAMS,
                   covariance="diag", gate=None)
    norm = np.linalg.norm(est.quaternion[0], axis=-1)
    assert np.abs(norm - 1.0).max() < 1e-12
    assert est.status[0] == -1


def _mc_logs(runs: int, seed: int, scenario="phase3", turbulence=True):
    rng = np.random.default_rng(seed)
    traj = run_scenario(scenario, turbulence=turbulence, rng=rng, batch=runs)
    return traj, measure(traj, SPEC, rng)


def _initial_errors(traj, log, params, rng):
    b = traj.n_runs
    da = rng.standard_normal((b, 3)) * np.sqrt(params.p0_attitude)
    q0 = quat_multiply(traj.quaternion[:, 0], rotvec_to_quat(-da))
    db = rng.standard_normal((b, 3)) * np.sqrt(params.p0_bias)
    b0 = log.truth["gyro_bias"][:, 0] - db
    return q0, b0


def _nees(est, traj, log):
    err = np.concatenate([est.attitude_error(traj.quaternion),
                          log.truth["gyro_bias"] - est.bias], axis=-1)
    return nees(err, est.covariance[..., :6, :6]), err


@pytest.fixture(scope="module")
def mc50():
    return _mc_logs(50, seed=2026)


@pytest.mark.parametrize(
    "mode",
    [
        {"source": "gravity", "acceleration": "reference"},
        {"source": "gnss"},
    ],
    ids=["gravity-with-reference-acceleration", "gnss-velocity"],
)
def test_nees_consistency_over_50_monte_carlo_runs(mc50, mode):
    """Phase III with severe turbulence, thesis sensors, initial errors drawn from P0: the
    run-averaged NEES (6 states) stays inside the two-sided 95 % chi-square bounds for at
    least 90 % of the samples, and its time mean is within 10 % of the 6 degrees of freedom.

    Across other seeds (docs/estimators.md) the mean stays within 7 % of 6 while the fraction
    inside the narrow 50-run bounds varies from 0.83 to 1.00: the average NEES is strongly
    correlated in time, so the fraction is a noisy statistic; the seed here was fixed before
    the filter was tuned."""
    traj, log = mc50
    q0, b0 = _initial_errors(traj, log, PARAMS, np.random.default_rng(9))
    est = estimate(log, params=PARAMS, initial=q0, initial_bias=b0, **mode)
    stat, err = _nees(est, traj, log)
    res = consistency(stat, dof=6)
    fr = sigma_fractions(err, est.std[..., :6])
    print(f"{est.label}: NEES mean {res['mean']:.2f}, bounds {res['bounds'][0]:.2f}-"
          f"{res['bounds'][1]:.2f}, inside {100 * res['fraction_inside']:.1f} %, "
          f"within 1 sigma {100 * fr['within_1sigma'].mean():.1f} %, "
          f"3 sigma {100 * fr['within_3sigma'].mean():.1f} %")
    assert res["bounds"] == pytest.approx((5.08, 7.00), abs=0.01)
    assert res["fraction_inside"] >= 0.90
    assert 5.4 <= res["mean"] <= 6.6
    assert "TRUTH" not in est.label or mode.get("acceleration") == "reference"


def test_nis_of_the_gravity_observation_is_consistent(mc50):
    traj, log = mc50
    q0, b0 = _initial_errors(traj, log, PARAMS, np.random.default_rng(9))
    est = estimate(log, params=PARAMS, initial=q0, initial_bias=b0, source="gravity",
                   acceleration="reference")
    res = consistency(est.nis[..., 0], dof=3)
    print(f"NIS mean {res['mean']:.2f}, bounds {res['bounds']}, "
          f"inside {res['fraction_inside']:.2f}")
    assert res["fraction_inside"] >= 0.90


def test_unaided_mode_is_reported_inconsistent_in_manoeuvres(mc50):
    """With a = 0 assumed, manoeuvre accelerations are unmodelled: the NEES leaves its bounds
    and the metrics say so (the physics, findings.md section 2)."""
    traj, log = mc50
    est = estimate(log, params=PARAMS, source="gravity", acceleration="none")
    stat, _ = _nees(est, traj, log)
    assert consistency(stat, dof=6)["fraction_inside"] < 0.5


def test_bias_converges_on_a_static_then_manoeuvre_log():
    """20 s of straight and level flight, then a combined pull and roll: with GNSS velocity
    aiding the x and y gyro biases converge.  Tolerance from the covariance: the final error
    is inside 3 sigma of P, and 3 sigma itself is below 0.05 deg/s (a quarter of the 0.2 deg/s
    bias)."""
    q = get_scenario("phase3").inputs
    inputs = Inputs(pitch_rate=lambda t: q.pitch_rate(t - 20.0) * (t > 20.0),
                    roll_rate=lambda t: q.roll_rate(t - 20.0) * (t > 20.0),
                    loops=q.loops)
    sc = Scenario("level-then-phase3", "20 s level, then Phase III", inputs, duration=30.0,
                  law=get_scenario("phase3").law)
    rng = np.random.default_rng(77)
    traj = run_scenario(sc, batch=4)
    log = measure(traj, SPEC, rng)
    params = MekfParameters.from_spec(SPEC, DT, p0_bias=(0.5 * DEG) ** 2)
    est = estimate(log, params=params, source="gnss", initial=traj.quaternion[:, 0])
    err = log.truth["gyro_bias"][:, -1] - est.bias[:, -1]
    sig = est.std[:, -1, 3:6]
    print("final bias error (deg/s):", np.round(to_deg(err), 4), "3 sigma:",
          np.round(to_deg(3 * sig), 4))
    assert np.all(np.abs(err[:, :2]) <= 3 * sig[:, :2])
    assert np.all(3 * sig[:, :2] < 0.05 * DEG)


def test_streaming_equals_batch():
    traj, log = _mc_logs(1, seed=5)
    y, r_base, r_add, _ = gravity_observation(log, acceleration="air-data")
    est = estimate(log, params=PARAMS, source="gravity", acceleration="air-data",
                   initial=traj.quaternion[:, 0])
    flt = Mekf(PARAMS, initial=traj.quaternion[0, 0], dt_nominal=DT)
    for k in range(log.n_samples):
        dt = log.time[k] - log.time[k - 1] if k else 0.0
        out = flt.step(log.gyro[0, k], dt, vector=y[0, k],
                       R_vector=r_base[0] + r_add[0, k] * np.eye(3))
        np.testing.assert_allclose(out["quaternion"], est.quaternion[0, k], atol=1e-12)
        np.testing.assert_allclose(out["bias"], est.bias[0, k], atol=1e-12)
        np.testing.assert_allclose(out["P"], est.covariance[0, k], atol=1e-12)


def test_same_seed_same_numbers():
    a = estimate(_mc_logs(2, seed=11)[1], params=PARAMS, source="gnss")
    b = estimate(_mc_logs(2, seed=11)[1], params=PARAMS, source="gnss")
    np.testing.assert_array_equal(a.quaternion, b.quaternion)
    np.testing.assert_array_equal(a.covariance, b.covariance)


def test_missing_samples_skip_updates_and_saturated_sensors_are_excluded():
    traj, log = _mc_logs(1, seed=8, scenario="phase1", turbulence=False)
    accel = log.accel.copy()
    gyro = log.gyro.copy()
    array = log.array.copy()
    accel[:, 100:150] = np.nan
    array[:, 100:150] = np.nan
    gyro[:, 300:305] = np.nan
    meta = dict(log.metadata, allow_missing=True)
    holey = SensorLog(time=log.time, gyro=gyro, accel=accel, array=array,
                      geometry=log.geometry, truth=log.truth, metadata=meta)
    est = estimate(holey, params=PARAMS, source="gravity", acceleration="reference",
                   initial=traj.quaternion[:, 0])
    assert np.all(np.isfinite(est.quaternion))
    assert np.all(est.flags[0, 100:150] & K.F_VEC_MISSING)
    assert np.all(est.flags[0, 300:305] & K.F_GYRO_HELD)
    err = to_deg(np.abs(est.euler[..., :2] - traj.euler[..., :2])).max()
    assert err < 1.0
    # a clipped sensor flagged as saturated is excluded from the least-squares force
    sat = np.zeros(log.array.shape, dtype=bool)
    sat[..., 0] = True
    clipped = log.array.copy()
    clipped[..., 0] = 3.0
    with_sat = SensorLog(time=log.time, gyro=log.gyro, accel=log.accel, array=clipped,
                         geometry=log.geometry, saturated=sat, metadata=log.metadata)
    sub = log.geometry.subset(list(range(1, log.geometry.M)))
    without = SensorLog(time=log.time, gyro=log.gyro, accel=log.accel,
                        array=log.array[..., 1:], geometry=sub, metadata=log.metadata)
    np.testing.assert_allclose(specific_force_lsq(with_sat)[0], specific_force_lsq(without)[0],
                               atol=1e-9)


def test_divergence_is_detected_and_reported():
    _, log = _mc_logs(1, seed=8, scenario="phase1", turbulence=False)
    gyro = log.gyro.copy()
    gyro[:, 200:] = 1e300
    bad = SensorLog(time=log.time, gyro=gyro, accel=log.accel, metadata={"unit_check": False})
    est = estimate(bad, params=PARAMS, source="gravity", acceleration="none")
    assert est.status[0] >= 200
    assert est.metadata["failed_runs"] == [0]
    assert np.all(np.isnan(est.quaternion[0, est.status[0] :]))


def test_thesis_pipeline_labels():
    traj, log = _mc_logs(1, seed=4, scenario="phase1", turbulence=False)
    fed = estimate(log, source="thesis", params=MekfParameters.table_4_7())
    assert fed.label.startswith("MEKF: TRUTH-FED")
    row = to_deg(np.abs(fed.euler[0, 50:, 1] - traj.euler[0, 50:, 1])).max()
    assert row < 1.0  # fed the truth, the filter follows it
    closed = estimate(log, source="thesis", thesis_reference="filter", params=PARAMS,
                      initial=traj.quaternion[:, 0])
    assert "TRUTH" not in closed.label and "closed loop" in closed.label


def test_chi2_bounds_match_the_notes():
    assert chi2_bounds(6, 1) == pytest.approx((1.24, 14.45), abs=0.01)
    assert chi2_bounds(6, 50) == pytest.approx((5.08, 7.00), abs=0.01)
    assert chi2_bounds(2, 25) == pytest.approx((1.29, 2.86), abs=0.01)
    assert chi2_bounds(3, 25) == pytest.approx((2.12, 4.03), abs=0.01)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"source": "magic"}, "source"),
        ({"acceleration": "psychic"}, "acceleration"),
        ({"covariance": "some"}, "covariance"),
        ({"source": "thesis", "thesis_reference": "oracle"}, "thesis_reference"),
    ],
)
def test_bad_estimator_input(kwargs, match):
    _, log = _mc_logs(1, seed=1, scenario="phase1", turbulence=False)
    with pytest.raises(ValueError, match=match):
        estimate(log, params=PARAMS, **kwargs)


def test_bad_parameters_and_missing_inputs():
    with pytest.raises(ValueError, match="sigma_v"):
        MekfParameters(sigma_v=-1.0, sigma_u=0.0)
    t = np.arange(10) * DT
    log = SensorLog(time=t, gyro=np.zeros((1, 10, 3)), accel=np.tile([0, 0, -G0], (1, 10, 1)))
    with pytest.raises(ValueError, match="gnss"):
        estimate(log, source="gnss", params=PARAMS)
    with pytest.raises(ValueError, match="airspeed"):
        estimate(log, source="gravity", acceleration="air-data", params=PARAMS)
    with pytest.raises(ValueError, match="reference"):
        estimate(log, source="gravity", acceleration="reference", params=PARAMS)
