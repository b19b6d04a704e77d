"""The composable filter (dualarc.estimators.filter): Jacobians, batch = streaming, single-run
arrays, the flight regimes, GNSS heading independence, faults and recovery, API checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dualarc.attitude import euler_to_quat, quat_multiply, quat_rotate, quat_to_euler
from dualarc.estimators import filter_core as L
from dualarc.estimators import filter_kernel as K
from dualarc.estimators.filter import (
    AttitudeFilter,
    FilterConfig,
    default_models,
    estimate,
    estimate_arrays,
    models_for,
    prepare,
    run,
    screen_inputs,
    with_config,
)
from dualarc.estimators.models import (
    AirData,
    AirDataVelocity,
    BiasObservation,
    CoordinatedTurn,
    GnssVelocity,
    Gravity,
    ReferenceAcceleration,
    ThesisPipeline,
    VectorObservation,
    ZeroRate,
    butterworth2,
    lowpass,
    rest_detection,
)
from dualarc.estimators.models.bias import F_BIASOBS_GATED
from dualarc.estimators.models.zero_rate import RestDetector
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.log import SensorLog
from dualarc.sensors.simulate import measure
from dualarc.units import DEG

RNG_SEED = 20261216


def _wrap_deg(e):
    return np.degrees((e + np.pi) % (2.0 * np.pi) - np.pi)


@pytest.fixture(scope="module")
def turn_logs():
    """The built-in plant's 100 s, 60 deg banked turn (calm), 3 runs, thesis sensors."""
    rng = np.random.default_rng(RNG_SEED)
    traj = run_scenario("turn60", turbulence=None, rng=rng, batch=3)
    return measure(traj, "thesis", rng)


@pytest.fixture(scope="module")
def phase3_log():
    rng = np.random.default_rng(RNG_SEED + 1)
    traj = run_scenario("phase3", turbulence=True, rng=rng, batch=2)
    return measure(traj, "thesis", rng)


# ---------------------------------------------------------------------------------------
# measurement Jacobians against finite differences
# ---------------------------------------------------------------------------------------
def _state(q):
    x = np.zeros(K.NX)
    x[L.X_Q : L.X_Q + 4] = q
    return x


def test_gravity_jacobian_matches_finite_difference():
    rng = np.random.default_rng(1)
    q = euler_to_quat(0.4, -0.3, 1.1)
    H = np.zeros((3, 6))
    h = np.zeros(3)
    L.gravity_H(_state(q), 6, 9.81, H, h)
    for _ in range(5):
        d = rng.normal(size=3) * 1e-6
        x2 = _state(q)
        L.quat_step(x2, L.X_Q, d[0], d[1], d[2])
        H2 = np.zeros((3, 6))
        h2 = np.zeros(3)
        L.gravity_H(x2, 6, 9.81, H2, h2)
        np.testing.assert_allclose(h2 - h, H[:, :3] @ d, rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(h, 9.81 * np.asarray(quat_rotate(
        np.array([1.0, -1, -1, -1]) * q, np.array([0.0, 0.0, 1.0]))), atol=1e-12)


def test_turn_observation_bias_jacobian():
    # y = g s (w - beta) / |w - beta|: d y / d beta_true = g (I - u u^T) / |w| (see kernel)
    w = np.array([0.02, 0.05, 0.09])
    beta = np.array([0.001, -0.002, 0.0015])

    def y(b):
        v = w - b
        return 9.81 * v / np.linalg.norm(v)

    u = (w - beta) / np.linalg.norm(w - beta)
    J = 9.81 * (np.eye(3) - np.outer(u, u)) / np.linalg.norm(w - beta)
    d = np.array([1e-7, -2e-7, 1.5e-7])
    # y(beta_hat) = y(beta_true) + J dbeta with dbeta = beta_true - beta_hat
    np.testing.assert_allclose(y(beta - d) - y(beta), J @ d, rtol=1e-4)


def test_air_velocity_jacobian_matches_finite_difference():
    # h = A(q) (v - w): dh = [h x] dalpha + A dv - A dw
    rng = np.random.default_rng(2)
    q = euler_to_quat(0.5, 0.1, -2.0)
    v = np.array([100.0, 40.0, -3.0])
    wnd = np.array([5.0, -2.0, 0.5])
    conj = np.array([1.0, -1, -1, -1])

    def h(qq, vv, ww):
        return np.asarray(quat_rotate(conj * qq, vv - ww))

    h0 = h(q, v, wnd)
    A = np.asarray([quat_rotate(conj * q, e) for e in np.eye(3)]).T
    Hh = np.array([[0, -h0[2], h0[1]], [h0[2], 0, -h0[0]], [-h0[1], h0[0], 0]])
    d = rng.normal(size=3) * 1e-6
    x2 = _state(q)
    L.quat_step(x2, L.X_Q, *d)
    np.testing.assert_allclose(h(x2[:4], v, wnd) - h0, Hh @ d, rtol=1e-4, atol=1e-9)
    dv = rng.normal(size=3) * 1e-3
    np.testing.assert_allclose(h(q, v + dv, wnd) - h0, A @ dv, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(h(q, v, wnd + dv) - h0, -A @ dv, rtol=1e-9, atol=1e-12)


def test_joseph_update_equals_textbook_form():
    rng = np.random.default_rng(3)
    n = 9
    M = rng.normal(size=(n, n))
    P = M @ M.T + n * np.eye(n)
    H = np.zeros((3, n))
    H[:, 0:3] = rng.normal(size=(3, 3))
    R = np.diag([0.3, 0.2, 0.4])
    nu = rng.normal(size=3)
    ws = K.workspace()
    innov = np.zeros(K.N_INNOV)
    nis = np.zeros(K.N_NIS)
    P1 = P.copy()
    x = _state(np.array([1.0, 0, 0, 0]))
    assert L.update3(x, P1, n, H, nu, R, 0.0, ws, innov, nis, 0, 0, False, 0, 3)
    S = H @ P @ H.T + R
    Kg = P @ H.T @ np.linalg.inv(S)
    IKH = np.eye(n) - Kg @ H
    np.testing.assert_allclose(P1, IKH @ P @ IKH.T + Kg @ R @ Kg.T, rtol=1e-10, atol=1e-12)
    assert nis[0] == pytest.approx(nu @ np.linalg.solve(S, nu), rel=1e-10)


def test_lowpass_matches_its_compiled_twin_and_has_unit_gain():
    b0, b1, b2, a1, a2 = butterworth2(3.0, 0.01)
    assert b0 + b1 + b2 == pytest.approx(1.0 + a1 + a2)
    x = np.random.default_rng(4).normal(size=(1, 500, 3)) + 5.0
    y = lowpass(x, 3.0, 0.01)
    st = np.zeros(K.NX)
    st[L.X_LP : L.X_LP + 6] = np.nan
    cfg = np.zeros(K.N_CFG)
    cfg[L.C_LP_B0 : L.C_LP_A2 + 1] = (b0, b1, b2, a1, a2)
    out = np.empty((500, 3))
    for k in range(500):
        L.lowpass3(st, cfg, x[0, k], L.X_LP, L.X_LPY)
        out[k] = st[L.X_LPY : L.X_LPY + 3]
    np.testing.assert_allclose(out, y[0], rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------------------
# batch = streaming; single-run arrays
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("models", [
    (Gravity(), ZeroRate(), CoordinatedTurn()),
    (GnssVelocity(), ZeroRate()),
    (AirData(), ZeroRate()),
])
def test_batch_equals_streaming(phase3_log, models):
    log = phase3_log.run(1)
    est = estimate(log, *models)
    flt = AttitudeFilter(log, *models)
    q = flt.replay()
    np.testing.assert_allclose(q, est.quaternion[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(flt.bias, est.bias[0, -1], rtol=0, atol=1e-12)


def test_single_run_arrays_give_the_batch_result(phase3_log):
    log = dataclasses.replace(phase3_log.run(0), array=None, geometry=None, saturated=None)
    est = estimate(log, Gravity(), ZeroRate())
    one = estimate_arrays(log.gyro[0], log.accel[0], Gravity(), ZeroRate(), time=log.time,
                          metadata=dict(log.metadata))
    np.testing.assert_array_equal(one.quaternion, est.quaternion)
    with pytest.raises(ValueError, match=r"'time'.*'rate_hz'"):
        SensorLog.from_arrays(log.gyro[0], log.accel[0])
    with pytest.raises(ValueError, match="one run too"):
        SensorLog(time=log.time, gyro=log.gyro[0], accel=log.accel)


def test_dataframe_and_labels(phase3_log):
    est = estimate(phase3_log, ReferenceAcceleration())
    assert est.label.startswith("filter: TRUTH-FED") and est.truth_fed
    est2 = estimate(phase3_log, ThesisPipeline())
    assert "TRUTH-FED" in est2.label and est2.truth_fed
    honest = estimate(phase3_log, ReferenceAcceleration(acceleration=np.zeros(
        phase3_log.gyro.shape)))
    assert not honest.truth_fed and "TRUTH-FED" not in honest.label
    est3 = estimate(phase3_log, Gravity())
    assert "TRUTH-FED" not in est3.label
    pd = pytest.importorskip("pandas")
    df = est3.to_dataframe(run=1)
    assert isinstance(df, pd.DataFrame) and len(df) == phase3_log.n_samples
    assert {"roll_deg", "pitch_deg", "yaw_deg", "bias_x_deg_s"} <= set(df.columns)


# ---------------------------------------------------------------------------------------
# flight regimes (the banked turn)
# ---------------------------------------------------------------------------------------
def test_rest_detection_finds_level_calm_flight_and_not_the_turn(turn_logs):
    rest = rest_detection(turn_logs.gyro, turn_logs.accel, turn_logs.dt)
    t = turn_logs.time
    assert rest[:, (t > 5) & (t < 19)].mean() > 0.9  # straight and level, calm: w = 0
    assert not rest[:, (t > 30) & (t < 85)].any()  # 6 deg/s of turn rate


def test_rest_detection_needs_a_steady_accelerometer():
    """A sensor turning at 3 deg/s about a horizontal axis whose gyro bias cancels that rate
    (a bias ramp caught at the peak of a motion) reads a steady near-zero rate: the rate tests
    take it for rest; its accelerometer sweeps by g w per second, and the steady-specific-
    force test does not (the fault table's bias ramp in motion: 25.5 -> 1.65 deg of tilt)."""
    from dualarc.attitude import euler_to_quat, quat_to_dcm

    dt = 0.01
    t = np.arange(1000) * dt
    w = np.radians(3.0)
    rng = np.random.default_rng(4)
    q = euler_to_quat(w * t, np.zeros_like(t), np.zeros_like(t))
    f = np.einsum("nji,j->ni", quat_to_dcm(q), np.array([0.0, 0.0, -9.81]))
    f = (f + 0.02 * rng.standard_normal(f.shape))[None]
    gyro = 0.003 * rng.standard_normal((1, t.size, 3))  # true rate + bias = 0
    assert not rest_detection(gyro, f, dt).any()
    assert rest_detection(gyro, f, dt, RestDetector(steady_tilt=np.radians(90.0)))[:, 200:].all()
    still = np.array([0.0, 0.0, -9.81]) + 0.02 * rng.standard_normal((1, t.size, 3))
    assert rest_detection(gyro, still, dt)[:, 200:].all()


@pytest.mark.parametrize("field", ["gyro_threshold", "min_duration", "steady_tilt"])
def test_rest_detector_refuses_a_threshold_that_is_not_positive(field):
    with pytest.raises(ValueError, match=f"argument '{field}' must be a finite positive"):
        RestDetector(**{field: 0.0})
    with pytest.raises(TypeError, match="argument 'detector' must be a RestDetector"):
        rest_detection(np.zeros((1, 5, 3)), np.zeros((1, 5, 3)), 0.01, {"tau": 0.5})


def test_banked_turn_without_aiding_holds_roll(turn_logs):
    """60 deg banked turn held 60 s, no aiding at all: the accelerometer reads 'level' in the
    turn, the flight-regime logic and the rate-vector pseudo-measurement keep the roll.  The
    filter starts from the true attitude with the gyro bias (0.2 deg/s per axis) unknown."""
    log = turn_logs
    init = log.truth["quaternion"][:, 0]
    w = log.time >= 20.0
    est = estimate(log, *models_for(log, "gravity", "none", "aircraft"), initial=init)
    e = np.abs(_wrap_deg(est.euler - log.truth["euler"]))[:, w]
    assert e[..., 0].max() < 2.0 and e[..., 1].max() < 2.0
    # the accelerometer alone (a generic filter's assumption) loses the roll in the turn
    generic = estimate(log, Gravity(), ZeroRate(), initial=init)
    eg = np.abs(_wrap_deg(generic.euler - log.truth["euler"]))[:, w]
    assert eg[..., 0].max() > 2.0 * e[..., 0].max()
    # and it is not worse than integrating the gyro (rest updates included) on this trajectory
    gyro = estimate(log, ZeroRate(), initial=init)
    e_gyro = np.abs(_wrap_deg(gyro.euler - log.truth["euler"]))[:, w]
    assert e[..., 0].max() <= e_gyro[..., 0].max() + 0.2


def test_banked_turn_with_air_data_holds_roll(turn_logs):
    log = turn_logs
    est = estimate(log, *models_for(log, "gravity", "air-data"),
                   initial=log.truth["quaternion"][:, 0])
    e = np.abs(_wrap_deg(est.euler - log.truth["euler"]))[:, log.time >= 20.0]
    assert e[..., 0].max() < 2.0 and e[..., 1].max() < 2.0
    assert est.metadata["health"]["verdict"] == "ok"


def test_air_data_ins_with_wind_states_in_calm_air(turn_logs):
    log = turn_logs
    est = estimate(log, AirDataVelocity(), ZeroRate(), initial=log.truth["quaternion"][:, 0])
    e = np.abs(_wrap_deg(est.euler - log.truth["euler"]))[:, log.time >= 20.0]
    assert e[..., 0].max() < 1.0 and e[..., 1].max() < 1.0


# ---------------------------------------------------------------------------------------
# GNSS: heading from the course, heading independence
# ---------------------------------------------------------------------------------------
def _turned(log, psi):
    qz = euler_to_quat(0.0, 0.0, psi)
    truth = dict(log.truth)
    truth["quaternion"] = quat_multiply(qz, truth["quaternion"])
    truth["euler"] = quat_to_euler(truth["quaternion"])
    gv = np.where(np.isfinite(log.gnss_velocity),
                  quat_rotate(qz, np.nan_to_num(log.gnss_velocity)), np.nan)
    return dataclasses.replace(log, gnss_velocity=gv, truth=truth,
                               reference_quaternion=quat_multiply(qz, log.reference_quaternion))


def test_gnss_mode_is_heading_independent(turn_logs):
    base = estimate(turn_logs)  # GNSS in the log: INS with GNSS velocity
    assert base.metadata["models"][0] == "GnssVelocity"
    assert base.metadata["heading_from"].startswith("GNSS course")
    w = turn_logs.time >= 20.0
    for psi in (90.0, 200.0):
        lg = _turned(turn_logs, psi * DEG)
        est = estimate(lg)
        np.testing.assert_allclose(est.euler[..., :2], base.euler[..., :2], atol=1e-6)
        e = np.abs(_wrap_deg(est.euler - lg.truth["euler"]))[:, w]
        assert e[..., 0].max() < 1.0 and e[..., 1].max() < 1.0
        assert e[..., 2].max() < 20.0  # heading: observable only through the accelerations


def test_gnss_gravity_from_metadata_and_argument(phase3_log):
    lg = dataclasses.replace(phase3_log, metadata={**phase3_log.metadata,
                                                   "gravity_m_s2": 9.7615})
    assert estimate(lg).metadata["gravity_m_s2"] == 9.7615
    assert estimate(lg, config=with_config(gravity=9.79)).metadata["gravity_m_s2"] == 9.79
    with pytest.raises(ValueError, match="gravity_m_s2"):
        estimate(dataclasses.replace(phase3_log, metadata={**phase3_log.metadata,
                                                           "gravity_m_s2": -9.81}))
    with pytest.raises(ValueError, match=r"argument 'gravity'.*got 1000000\.0"):
        FilterConfig(gravity=1e6)
    with pytest.raises(ValueError, match=r"gravity_m_s2.*got 'nine'"):
        estimate(dataclasses.replace(phase3_log, metadata={**phase3_log.metadata,
                                                           "gravity_m_s2": "nine"}))


def test_unknown_vehicle_metadata_is_an_error_not_generic(phase3_log):
    from dualarc.estimators.filter import vehicle_of

    assert vehicle_of(phase3_log) == "aircraft"
    lg = dataclasses.replace(phase3_log, metadata={**phase3_log.metadata, "vehicle": "plane"})
    with pytest.raises(ValueError, match=r"vehicle.*plane"):
        estimate(lg)


def test_gyro_sample_convention(phase3_log):
    inst = estimate(phase3_log, Gravity(), config=with_config(gyro_sample="instantaneous"))
    mean = estimate(phase3_log, Gravity(), config=with_config(gyro_sample="interval-mean"))
    assert inst.metadata["gyro_sample"] == "instantaneous"
    assert mean.metadata["gyro_sample"] == "interval-mean"
    assert not np.allclose(inst.quaternion, mean.quaternion)
    with pytest.raises(ValueError, match="gyro_sample"):
        FilterConfig(gyro_sample="midpoint")


# ---------------------------------------------------------------------------------------
# faults, recovery, health
# ---------------------------------------------------------------------------------------
def _level_log(n=3000, rate=100.0, seed=5):
    rng = np.random.default_rng(seed)
    gyro = np.radians(0.2) + 0.002 * rng.standard_normal((n, 3))
    acc = np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((n, 3))
    return SensorLog.from_arrays(gyro, acc, rate_hz=rate, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03})


def _tilt_deg(est):
    e = quat_to_euler(est.quaternion)
    return np.degrees(np.hypot(e[..., 0], e[..., 1]))[0]


def test_screen_flags_frozen_gyro_spikes_dead_accelerometer_and_gaps():
    log = _level_log()
    g = log.gyro.copy()
    f = log.accel.copy()
    t = log.time.copy()
    g[0, 1000:1100] = g[0, 1000]  # frozen for 1 s
    f[0, 0] = [50.0, -30.0, 80.0]  # a spike on the very first sample
    f[0, 2000:2100] = 0.0  # dead accelerometer
    t[2500:] += 1.0  # a 1 s gap
    _, f2, flags = screen_inputs(t, g, f)
    assert (flags[0, 1000:1100] & L.F_GYRO_FROZEN).all()
    assert flags[0, 0] & L.F_ACC_OUTLIER and np.isnan(f2[0, 0]).all()
    assert (flags[0, 2000:2100] & L.F_ACC_FROZEN).all()
    assert flags[0, 2500] & L.F_TIME_GAP
    assert not (flags[0, 100:900] & (L.F_GYRO_FROZEN | L.F_ACC_OUTLIER | L.F_ACC_FROZEN)).any()


def test_filter_recovers_from_a_spike_on_the_first_sample_and_says_so():
    log = _level_log()
    acc = log.accel.copy()
    acc[0, 0] = [50.0, -30.0, 80.0]
    est = estimate(dataclasses.replace(log, accel=acc))
    base = estimate(log)
    assert _tilt_deg(est)[100:].max() < _tilt_deg(base)[100:].max() + 0.05
    assert _tilt_deg(est)[500:].max() < 0.5
    run = est.metadata["health"]["runs"][0]
    assert run["verdict"] == "degraded"
    assert run["faults"][0]["first_at_s"] == 0.0


def test_filter_recovers_from_a_stuck_gyro_and_flags_it_with_its_time():
    log = _level_log()
    g = log.gyro.copy()
    g[0, 1000:1200] = g[0, 1000] + np.radians([5.0, 0.0, 0.0])  # stuck at a wrong value, 2 s
    est = estimate(dataclasses.replace(log, gyro=g))
    tilt = _tilt_deg(est)
    assert tilt[2000:].max() < 0.5  # recovered 8 s later
    fault = est.metadata["health"]["runs"][0]["faults"][0]
    assert "frozen" in fault["fault"] and fault["first_at_s"] == pytest.approx(10.0)


def test_filter_recovers_from_a_wrong_initial_attitude():
    log = _level_log()
    est = estimate(log, initial=euler_to_quat(np.pi, 0.3, 0.0))  # upside down
    assert _tilt_deg(est)[1:].max() < 0.5  # re-levelled at the first sample
    assert est.metadata["health"]["runs"][0]["realignments"] >= 1


def test_gnss_gap_does_not_lose_the_attitude(phase3_log):
    gv = phase3_log.gnss_velocity.copy()
    gv[:, 200:700] = np.nan  # 5 s without a fix
    lg = dataclasses.replace(phase3_log, gnss_velocity=gv)
    est = estimate(lg, initial=lg.truth["quaternion"][:, 0])
    base = estimate(phase3_log, initial=lg.truth["quaternion"][:, 0])
    e = np.abs(_wrap_deg(est.euler - lg.truth["euler"]))[..., :2]
    e0 = np.abs(_wrap_deg(base.euler - lg.truth["euler"]))[..., :2]
    assert e.max() < e0.max() + 2.0
    assert e[:, 800:].max() < e0[:, 800:].max() + 0.5  # converged again 1 s after the fixes
    assert est.metadata["health"]["verdict"] != "failed"


def test_failed_run_outputs_are_nan_not_garbage():
    log = _level_log(n=500)
    g = log.gyro.copy()
    g[0, 100:] = 1e300 * np.random.default_rng(6).normal(size=(400, 3))  # overflows
    bad = dataclasses.replace(log, gyro=g, metadata={**log.metadata, "unit_check": False})
    est = estimate(bad, Gravity())
    k = int(est.status[0])
    assert 100 <= k <= 102
    assert np.isfinite(est.quaternion[0, :k]).all()
    assert np.isnan(est.quaternion[0, k:]).all() and np.isnan(est.std[0, k:]).all()
    assert np.isnan(est.euler[0, k:]).all()
    assert est.metadata["health"]["verdict"] == "failed"
    assert est.metadata["health"]["runs"][0]["failed_at_s"] == pytest.approx(log.time[k])


def test_models_for_and_defaults(phase3_log):
    assert [type(m).__name__ for m in default_models(phase3_log)] == ["GnssVelocity",
                                                                     "ZeroRate"]
    no_gnss = dataclasses.replace(phase3_log, gnss_velocity=None)
    assert type(default_models(no_gnss)[0]).__name__ == "AirData"
    bare = dataclasses.replace(no_gnss, airspeed=None, alpha=None, beta=None)
    m = default_models(bare)
    assert type(m[0]).__name__ == "Gravity" and m[2].discount_manoeuvres  # an aircraft log
    with pytest.raises(ValueError, match="mode"):
        models_for(phase3_log, "magic")
    with pytest.raises(TypeError, match="MeasurementModel"):
        estimate(phase3_log, "gravity")


def test_bias_observation_converges_and_flags_disagreement(phase3_log):
    log = phase3_log.run(0)
    true_b = log.truth["gyro_bias"][0]
    rng = np.random.default_rng(9)
    obs = true_b + rng.normal(size=true_b.shape) * 0.05 * DEG
    est = estimate(log, Gravity(), BiasObservation(obs, 0.05 * DEG))
    err = np.degrees(np.abs(est.bias[0, -100:] - true_b[-100:]))
    assert err.max() < 0.02  # 1000 observations of 0.05 deg/s: about 0.002 deg/s
    bad = obs.copy()
    bad[500:, 0] += 2.0 * DEG  # the independent rate and the gyro disagree by 2 deg/s
    est2 = estimate(log, Gravity(), BiasObservation(bad, 0.05 * DEG))
    rec = est2.metadata["health"]["runs"][0]["bias_observation"]
    assert rec["gated"] > 400
    first = int(np.argmax((est2.flags[0] & F_BIASOBS_GATED) > 0))
    assert 500 <= first <= 510  # flagged within 0.1 s


def test_long_log_to_disk_in_chunks_equals_one_run(tmp_path):
    log = _level_log(n=5000)
    g = log.gyro.copy()
    g[0, :, 0] += 0.3 * np.sin(np.arange(5000) * 0.01)
    log = dataclasses.replace(log, gyro=g)
    est = estimate(log)
    from dualarc.estimators.filter import estimate_to_disk

    meta = estimate_to_disk(log, tmp_path / "est", chunk=1234)
    q = np.load(tmp_path / "est" / "quaternion.npy", mmap_mode="r")
    np.testing.assert_array_equal(q, est.quaternion)
    np.testing.assert_array_equal(np.load(tmp_path / "est" / "flags.npy"), est.flags)
    np.testing.assert_allclose(np.load(tmp_path / "est" / "std.npy"), est.std, rtol=1e-6)
    assert meta["health"]["verdict"] == est.metadata["health"]["verdict"]
    with pytest.raises(FileExistsError, match="folder"):
        estimate_to_disk(log, tmp_path / "est")


def test_batch_on_every_core_gives_the_serial_numbers(phase3_log, monkeypatch):
    import dualarc.estimators.filter as F

    serial = estimate(phase3_log, GnssVelocity(), ZeroRate())
    monkeypatch.setattr(F, "THREAD_MIN_SAMPLES", 0)
    monkeypatch.setattr(F.os, "cpu_count", lambda: 2)
    threaded = estimate(phase3_log, GnssVelocity(), ZeroRate())
    np.testing.assert_array_equal(threaded.quaternion, serial.quaternion)
    np.testing.assert_array_equal(threaded.flags, serial.flags)


def test_prepare_then_run_is_estimate_and_a_plan_runs_twice_alike(phase3_log):
    """The public seam: ``run(prepare(log, ...))`` is ``estimate``, to the last bit, and a
    plan is not consumed by a run (the initial state is copied)."""
    models = (GnssVelocity(), ZeroRate())
    plan = prepare(phase3_log, *models)
    x0 = plan.x0.copy()
    a, b = run(plan), run(plan, covariance="full")
    ref = estimate(phase3_log, *models)
    np.testing.assert_array_equal(plan.x0, x0)
    for est in (a, b):
        np.testing.assert_array_equal(est.quaternion, ref.quaternion)
        np.testing.assert_array_equal(est.flags, ref.flags)
        np.testing.assert_array_equal(est.std, ref.std)
    assert plan.n_states == 12
    # GNSS fixes and the rest flags travel per sample, the GNSS covariance once per run
    from dualarc.estimators.models.gnss import COL_VEL_R, COL_VEL_Y
    from dualarc.estimators.models.zero_rate import COL_REST

    at = set(plan.columns.dense_at.tolist())
    assert {COL_VEL_Y, COL_REST} <= at and COL_VEL_R not in at
    assert plan.columns.held.shape == (phase3_log.n_runs, L.COLUMNS.size)


@pytest.mark.parametrize("pair, what", [
    ("vectors", "direct vector observation"),
    ("vector-air", "direct vector observation"),
    ("air", "air-relative velocity"),
    ("states", "error states 9:12"),
    ("gravity", "gravity observation"),
])
def test_two_models_that_fill_the_same_channel_are_refused(phase3_log, pair, what):
    """More models of one kind than the filter has column sets for would overwrite each
    other (only the last was fused while both were reported as used): refused, naming two of
    them and what they share (a third direct vector; the air-data INS, which reports through
    the first direct vector's slots, beside one)."""
    y = np.zeros(phase3_log.gyro.shape)
    models = {
        "vectors": (VectorObservation(y, 0.1), VectorObservation(y + 1.0, 0.1),
                    VectorObservation(y + 2.0, 0.1)),
        "vector-air": (AirDataVelocity(), VectorObservation(y, 0.1)),
        "air": (AirData(), AirDataVelocity()),
        "states": (GnssVelocity(), AirDataVelocity()),
        "gravity": (Gravity(), AirData()),
    }[pair]
    with pytest.raises(ValueError, match=what) as err:
        estimate(phase3_log, *models)
    assert type(models[-2]).__name__ in str(err.value)
    assert type(models[-1]).__name__ in str(err.value)
    # the same refusal in the long-log path
    with pytest.raises(ValueError, match=what):
        from dualarc.estimators.filter import estimate_to_disk

        estimate_to_disk(phase3_log.run(0), "/nonexistent/never-written", *models)
    # one of each kind is fine; GNSS without accelerometer-bias states leaves 9:12 free
    assert estimate(phase3_log.run(0), GnssVelocity(accel_bias=False),
                    AirDataVelocity()).status[0] == -1


def test_two_direct_vectors_are_both_fused(tmp_path):
    """Two ``VectorObservation``s in one run get a column set each (issue 19: before, the
    second silently replaced the first): gravity alone cannot see a 20 deg initial heading
    error (it wanders, 14 deg at the end); gravity plus a second reference vector with a
    horizontal part (a magnetic field of 60 deg dip) removes it.  Each instance reports its
    own flag bits and NIS slot, the order of the two changes the estimate only at the
    linearisation's level, and the long-log path gives each slice the same instances."""
    from dualarc.estimators.filter import estimate_to_disk
    from dualarc.estimators.models.vector import (
        F_VEC2_USED,
        F_VEC_USED,
        NIS_VEC,
        NIS_VEC2,
    )

    rng = np.random.default_rng(8)
    n, rate = 3000, 100.0
    q = euler_to_quat(0.1, -0.05, 0.7)
    g_ned = np.array([0.0, 0.0, 9.81])
    m_ned = np.array([np.cos(np.radians(60.0)), 0.0, np.sin(np.radians(60.0))])
    body = lambda v: quat_rotate(np.array([q[0], -q[1], -q[2], -q[3]]), v)  # noqa: E731
    gyro = 0.002 * rng.standard_normal((n, 3))
    accel = np.tile(-body(g_ned), (n, 1)) + 0.02 * rng.standard_normal((n, 3))
    log = SensorLog.from_arrays(gyro, accel, rate_hz=rate)
    y_g = np.tile(body(g_ned), (n, 1)) + 0.02 * rng.standard_normal((n, 3))
    y_m = np.tile(body(m_ned), (n, 1)) + 0.01 * rng.standard_normal((n, 3))
    start = quat_multiply(euler_to_quat(0.0, 0.0, np.radians(20.0)), q)
    grav = VectorObservation(y_g, 0.02, reference=tuple(g_ned))
    mag = VectorObservation(y_m, 0.01, reference=tuple(m_ned))
    cfg = FilterConfig(gyro_noise=0.002, gyro_sample="instantaneous")
    yaw_true = quat_to_euler(q[None])[0, 2]

    def heading_error(est):
        return abs((est.euler[0, -1, 2] - yaw_true + np.pi) % (2 * np.pi) - np.pi)

    alone = estimate(log, grav, config=cfg, initial=start)
    both = estimate(log, grav, mag, config=cfg, initial=start)
    swapped = estimate(log, mag, grav, config=cfg, initial=start)
    assert heading_error(alone) > np.radians(5.0)
    assert heading_error(both) < np.radians(0.5)
    assert np.all(both.flags[0] & F_VEC_USED) and np.all(both.flags[0] & F_VEC2_USED)
    assert not (alone.flags[0] & F_VEC2_USED).any()
    assert np.isfinite(both.nis[0, :, NIS_VEC]).all()
    assert np.isfinite(both.nis[0, :, NIS_VEC2]).all()
    np.testing.assert_allclose(swapped.quaternion[0, -1], both.quaternion[0, -1], atol=1e-6)
    meta = estimate_to_disk(log, tmp_path / "long", grav, mag, config=cfg, initial=start,
                            chunk=700)
    q_disk = np.load(tmp_path / "long" / "quaternion.npy")
    np.testing.assert_array_equal(q_disk, both.quaternion)
    assert meta["models"] == ["VectorObservation", "VectorObservation"]


def test_air_data_bias_jacobian_is_the_low_passed_compensation_sensitivity():
    """In straight flight (``R(q_I)`` and ``V_b`` constant) the low-passed sensitivity of
    the air-data compensation to a bias error is ``rho R(q_I) [V_b x]``, ``rho`` the
    low-pass's step response since the air data started (what the Jacobian held before it
    was low-passed); in a turn it lags the current ``R [V x]``."""
    from dualarc.attitude import quat_to_dcm
    from dualarc.estimators.models import gravity as G

    cfg = np.zeros(K.N_CFG)
    b0, b1, b2, a1, a2 = butterworth2(3.0, 0.01)
    cfg[L.C_LP_B0], cfg[L.C_LP_B1], cfg[L.C_LP_B2] = b0, b1, b2
    cfg[L.C_LP_A1], cfg[L.C_LP_A2] = a1, a2
    R = quat_to_dcm(euler_to_quat(0.3, -0.2, 1.0))
    v = np.array([150.0, 3.0, 8.0])
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    x = np.zeros(K.NX)
    sr = np.zeros(2)  # rho: the step response, as the kernel's X_SR recursion
    for k in range(400):
        G.air_jacobian_step(x, cfg, R, v, k == 0)
        y = b0 + sr[0]
        sr[0], sr[1] = b1 - a1 * y + sr[1], b2 - a2 * y
        expect = 0.0 if k == 0 else y
        np.testing.assert_allclose(x[G.X_AJ : G.X_AJ + 9].reshape(3, 3), expect * R @ vx,
                                   rtol=1e-12, atol=1e-9)
    # turning at 0.11 rad/s about the NED vertical (a 60 deg bank at 300 kt): L lags R [V x]
    x[:] = 0.0
    w, dt = 0.11, 0.01
    for k in range(3000):
        Rk = quat_to_dcm(euler_to_quat(0.0, 0.0, w * k * dt))
        G.air_jacobian_step(x, cfg, Rk, v, k == 0)
    Lm = x[G.X_AJ : G.X_AJ + 9].reshape(3, 3)
    now = Rk @ vx
    ang = np.degrees(np.arccos(np.sum(Lm[:2, 0] * now[:2, 0])
                               / np.linalg.norm(Lm[:2, 0]) / np.linalg.norm(now[:2, 0])))
    # the low-pass's own phase lag at the turn rate (its transfer function at exp(i w dt))
    z = np.exp(1j * w * dt)
    lag = -np.degrees(np.angle((b0 + b1 / z + b2 / z**2) / (1.0 + a1 / z + a2 / z**2)))
    assert lag > 15.0
    assert abs(ang - lag) < 0.1


def test_air_data_learns_the_bias_entering_a_turn(turn_logs):
    """The banked turn flown backwards in time (the smoother's backward pass: it starts in
    the level flight after the roll-out, where the aircraft still pitches and no rest is
    detected, then enters the turn) with the bias unknown: the air-data compensation's
    Jacobian and its bias-change correction follow the turning compensation, so the bias is
    learnt in the turn within its own uncertainty (under 3 sigma; measured 1.2) and, over the
    turn's last 23 s, to within half its 0.2 deg/s (measured 0.071; with the current
    ``[V x]`` alone it was 0.12 deg/s off, roll 1.8 deg, measured while the air data's
    turbulence variance could swing to zero after the roll-in and the bias was learnt faster,
    to 0.05 deg/s at 1.96 sigma)."""
    from dualarc.estimators.smoother import reversed_log

    rev = reversed_log(turn_logs, "instantaneous")
    est = estimate(rev, *models_for(rev, "gravity", "air-data", "aircraft"),
                   initial=turn_logs.truth["quaternion"][:, -1])
    b_true = -np.broadcast_to(turn_logs.truth["gyro_bias"], est.bias.shape)
    turn = (rev.time >= 30.0) & (rev.time <= 75.0)
    err = np.degrees(est.bias - b_true)[:, turn]
    assert np.all(np.abs(err) < 3.0 * np.degrees(est.std[..., 3:6])[:, turn])
    late = (rev.time >= 52.0) & (rev.time <= 75.0)
    assert np.abs(np.degrees(est.bias - b_true)[:, late]).max() < 0.1
    z2 = ((est.bias - b_true) / est.std[..., 3:6])[:, turn] ** 2
    assert z2.mean() < 2.0  # per-axis squared error over its variance: 1 expected
    e = np.abs(_wrap_deg(np.flip(est.euler, axis=1) - turn_logs.truth["euler"]))
    # pitch and roll within 1.5 deg once the bias is learnt (measured 0.79; over the whole
    # turn 1.58, while the bias is still being learnt, at 0.15 of the attitude's sigma)
    assert e[:, np.flip(late), :2].max() < 1.5
    sig = np.degrees(np.flip(est.std[..., 0:3], axis=1)).max(axis=-1, keepdims=True)
    assert np.all(e[:, np.flip(turn), :2] < 3.0 * sig[:, np.flip(turn)])
