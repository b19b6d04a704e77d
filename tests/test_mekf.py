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
from dualarc.estimators.metrics import chi2_bounds, consistency, nees
from dualarc.plant.scenarios import Scenario, get_scenario, run_scenario
from dualarc.plant.simulate import Inputs
from dualarc.sensors.errors import get_preset
from dualarc.sensors.log import SensorLog
from dualarc.sensors.simulate import measure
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


NEES_MODES = {
    "gravity-with-reference-acceleration": {"source": "gravity", "acceleration": "reference"},
    "gnss-velocity": {"source": "gnss"},
}
NEES_SEEDS = (2026, 3, 1, 7)  # 3: the seed on which the former 90 %-inside assertion failed
NEES_ALPHA = 0.01  # false-alarm probability of each check below for a consistent filter


def _nees_statistics(stat: np.ndarray, dof: int, alpha: float = NEES_ALPHA) -> dict:
    """The two checks of :func:`test_nees_consistency_over_monte_carlo_runs` on ``stat``
    (M runs, N samples): the Bonferroni band of the run-averaged NEES and the Student-t
    interval of the time-averaged NEES (derivation there)."""
    from scipy import stats

    m, n = stat.shape
    avg = stat.mean(axis=0)
    a = alpha / n
    lo, hi = stats.chi2.ppf([a / 2, 1 - a / 2], m * dof) / m
    per_run = stat.mean(axis=1)
    half = stats.t.ppf(1 - alpha / 2, m - 1) * per_run.std(ddof=1) / np.sqrt(m)
    lo95, hi95 = chi2_bounds(dof, m)
    return {"band": (float(lo), float(hi)), "avg_min": float(avg.min()),
            "avg_max": float(avg.max()), "time_mean": float(per_run.mean()),
            "half": float(half),
            "inside_95": float(np.mean((avg >= lo95) & (avg <= hi95)))}


def _nees_inside(res: dict, dof: int) -> tuple[bool, bool]:
    band = res["band"][0] <= res["avg_min"] and res["avg_max"] <= res["band"][1]
    mean = abs(res["time_mean"] - dof) <= res["half"]
    return band, mean


@pytest.fixture(scope="module")
def nees_by_seed(mc50):
    """NEES (runs, samples) of 50 Monte Carlo runs per seed and mode, initial errors from P0."""
    out = {}
    for seed in NEES_SEEDS:
        traj, log = mc50 if seed == 2026 else _mc_logs(50, seed=seed)
        q0, b0 = _initial_errors(traj, log, PARAMS, np.random.default_rng([seed, 9]))
        for mode_id, mode in NEES_MODES.items():
            est = estimate(log, params=PARAMS, initial=q0, initial_bias=b0, **mode)
            assert "TRUTH" not in est.label or mode.get("acceleration") == "reference"
            out[seed, mode_id] = _nees(est, traj, log)[0]
    return out


@pytest.mark.parametrize("mode_id", list(NEES_MODES))
@pytest.mark.parametrize("seed", NEES_SEEDS)
def test_nees_consistency_over_monte_carlo_runs(nees_by_seed, seed, mode_id):
    r"""Phase III with severe turbulence, thesis sensors, initial errors drawn from P0, M = 50
    runs per seed, n = 6 states, N = 1001 samples; each check has false-alarm probability
    alpha = 0.01 for a consistent filter, whatever the correlation in time.

    Derivation.  For a consistent filter with Gaussian errors the NEES of run i at sample k,
    eps_ik = e^T P^-1 e, is chi-square(n), and the runs are independent (own noise, own
    turbulence, own initial error), so the run average eps_k = (1/M) sum_i eps_ik is
    chi-square(M n)/M at every sample.

    1. Every sample inside a family-wise band.  The former test counted the fraction of
       samples inside the 95 % bounds chi2(Mn)/M and asked for 90 %.  That fraction is not
       binomial(N, 0.95): the NEES is correlated over the whole 10 s (the bias error decays
       slowly).  Measured here, the integrated autocorrelation time of eps_ik is 360-620
       samples, so N_eff = N / tau ~ 2 independent looks: the fraction is close to a
       Bernoulli variable, and 0.84-0.86 (seed 3, GNSS) is as likely as 1.00 under consistency;
       no lower bound on it above ~0.5 can be defended.  Instead, by the union (Bonferroni)
       bound, which holds under any dependence between samples,
       P(some eps_k outside [chi2_{a/2}(Mn), chi2_{1-a/2}(Mn)]/M) <= N a = alpha for
       a = alpha / N: with M = 50, n = 6 the band is 4.08-8.42.
    2. Time-averaged NEES.  T_i = (1/N) sum_k eps_ik has mean n exactly, whatever the
       correlation in time, and the T_i are independent and identically distributed over
       the runs.  So (mean(T) - n) / (s_T / sqrt(M)) is Student t with M - 1 degrees of
       freedom (central limit theorem; s_T the sample standard deviation of T over runs,
       which carries the time correlation), and |mean(T) - n| <= t_{1-alpha/2}(M-1)
       s_T / sqrt(M) (about +/- 0.8 here, s_T ~ 2.4: a time average of ~2 independent
       chi-square(6) values).

    The fraction inside the 95 % bounds is printed, not asserted.  The pooled test below
    checks the time average over all seeds together, and that it detects a covariance off
    by 25 %."""
    stat = nees_by_seed[seed, mode_id]
    res = _nees_statistics(stat, 6)
    print(f"seed {seed} {mode_id}: run-averaged NEES {res['avg_min']:.2f}-{res['avg_max']:.2f}"
          f" in band {res['band'][0]:.2f}-{res['band'][1]:.2f}; time mean "
          f"{res['time_mean']:.3f} +/- {res['half']:.3f}; inside the 95 % bounds "
          f"{100 * res['inside_95']:.1f} % (not asserted)")
    assert res["band"] == pytest.approx((4.08, 8.42), abs=0.01)
    band, mean = _nees_inside(res, 6)
    assert band, res
    assert mean, res


@pytest.mark.parametrize("mode_id", list(NEES_MODES))
def test_pooled_nees_is_consistent_and_the_test_has_power(nees_by_seed, mode_id):
    """All seeds pooled (M = 200 independent runs): the time-averaged NEES within its Student-t
    interval (derivation above, about +/- 0.4), and the same check rejects the filter's
    covariance scaled by 1.25 or 1/1.25 (NEES / 1.25, NEES * 1.25): the test can see a 25 %
    covariance error."""
    stat = np.concatenate([nees_by_seed[s, mode_id] for s in NEES_SEEDS])
    res = _nees_statistics(stat, 6)
    print(f"pooled {mode_id} over {stat.shape[0]} runs: time mean {res['time_mean']:.3f} "
          f"+/- {res['half']:.3f}")
    assert res["half"] < 0.5
    assert all(_nees_inside(res, 6))
    for scale in (1.25, 1 / 1.25):
        assert not _nees_inside(_nees_statistics(stat / scale, 6), 6)[1], scale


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
