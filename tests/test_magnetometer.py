"""The magnetometer model (heading only, VQF's disturbance rejection) and the decoupling of
inclination and heading (``FilterConfig.decouple_heading``).

Synthetic 9-axis recordings are made here: an attitude history from a chosen body rate, the
gyro with a bias, the accelerometer at rest (gravity only) and the magnetometer seeing a
constant Earth field, each with white noise; a magnet is added where a test needs one.
"""

from __future__ import annotations

import numpy as np
import pytest

import fault_cases
from dualarc.attitude import euler_to_quat, quat_conjugate, quat_propagate, quat_rotate
from dualarc.estimators import filter_core as L
from dualarc.estimators.filter import (
    AttitudeFilter,
    FilterConfig,
    default_models,
    estimate,
    estimate_arrays,
)
from dualarc.estimators.models import (
    Gravity,
    MagneticRejection,
    Magnetometer,
    ZeroRate,
)
from dualarc.estimators.models.magnetometer import F_MAG_DISTURBED, F_MAG_GATED, F_MAG_USED
from dualarc.readers import attitude_metrics, heading_error, heading_rmse, inclination_error
from dualarc.sensors.log import SensorLog

DEG = np.pi / 180.0
RATE = 100.0
#: Earth field in NED (uT): 48 uT, dip 65 deg, pointing to magnetic north.
FIELD = 48.0 * np.array([np.cos(65 * DEG), 0.0, np.sin(65 * DEG)])
#: The simulated gyro has no scale-factor error: the filter is told so (its default, 2 %,
#: stands for an uncalibrated recorded IMU and would hide a 0.1 deg/s bias in a tumble).
CONFIG = FilterConfig(scale_factor=0.002)


def _recording(seconds, body_rate, *, q0=None, bias=(0.1, -0.1, 0.3), magnet=None, seed=0,
               field=FIELD):
    """(time, gyro, accel, mag, q_true): ``body_rate(t)`` (N, 3) rad/s; ``magnet(t, q)``
    returns an extra field (N, 3) in body axes, or None."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE) + 1
    t = np.arange(n) / RATE
    w = body_rate(t)
    q = np.empty((n, 4))
    q[0] = euler_to_quat(0.0, 0.0, 0.0) if q0 is None else q0
    for k in range(1, n):
        q[k] = quat_propagate(q[k - 1], 0.5 * (w[k - 1] + w[k]), 1.0 / RATE)
    a_q = quat_conjugate(q)
    gyro = w + np.asarray(bias) * DEG + rng.normal(0.0, 0.003, (n, 3))
    accel = quat_rotate(a_q, np.array([0.0, 0.0, -9.81])) + rng.normal(0.0, 0.02, (n, 3))
    mag = quat_rotate(a_q, field) + rng.normal(0.0, 0.3, (n, 3))
    if magnet is not None:
        mag = mag + magnet(t, q)
    return t, gyro, accel, mag, q


def _wander(t):
    """A slow tumble: the heading sweeps round while the tilt goes to +-30 deg."""
    return np.stack([0.4 * np.sin(0.3 * t), 0.3 * np.cos(0.23 * t), 0.25 + 0.0 * t], axis=-1)


def _turning(t):
    """Turning about the vertical at 23 deg/s, nearly level: the vertical gyro bias stays
    invisible to gravity."""
    return np.stack([0.02 * np.sin(0.5 * t), 0.02 * np.cos(0.4 * t), 0.4 + 0.0 * t], axis=-1)


def _still(t):
    return np.zeros((t.size, 3))


def _heading_dev(est, q):
    """Heading error (deg) against the truth, both in the same (magnetic) frame."""
    return np.degrees(np.abs(heading_error(est.quaternion[0], q)))


def test_magnetometer_bounds_the_heading_a_6_axis_filter_loses():
    t, g, a, m, q = _recording(120.0, _turning)
    six = estimate_arrays(g, a, Gravity(), ZeroRate(), rate_hz=RATE, config=CONFIG)
    nine = estimate_arrays(g, a, Gravity(), ZeroRate(), Magnetometer(), rate_hz=RATE,
                          magnetometer=m, config=CONFIG)
    late = t > 60.0
    assert nine.metadata["heading_from"] == "magnetometer over the first 0.1 s"
    # the 0.3 deg/s vertical bias is not observable from gravity alone: the 6-axis heading
    # drifts by degrees (its start is arbitrary: compare its change, not its value)
    drift6 = np.degrees(np.abs(heading_error(six.quaternion[0], q)[late]
                               - heading_error(six.quaternion[0, :1], q[:1])))
    assert drift6.max() > 3.0
    # the magnetometer holds the heading, and through it the bias is learnt on every axis
    assert _heading_dev(nine, q)[late].max() < 1.5
    assert np.all(np.abs(np.degrees(nine.bias[0, -1]) - [0.1, -0.1, 0.3]) < 0.05)
    health = nine.metadata["health"]["runs"][0]
    assert health["magnetometer"]["used"] > 0 and health["verdict"] == "ok"


def test_initial_heading_and_declination():
    true_heading = 200.0 * DEG
    q0 = euler_to_quat(10 * DEG, -5 * DEG, true_heading)
    # a field whose horizontal part points 12 deg east of (true) north
    decl = 12.0 * DEG
    field = 48.0 * np.array([np.cos(65 * DEG) * np.cos(decl), np.cos(65 * DEG) * np.sin(decl),
                             np.sin(65 * DEG)])
    _t, g, a, m, q = _recording(5.0, _still, q0=q0, field=field)
    plain = estimate_arrays(g, a, Magnetometer(), rate_hz=RATE, magnetometer=m,
                            config=CONFIG)
    told = estimate_arrays(g, a, Magnetometer(declination=decl), rate_hz=RATE,
                           magnetometer=m)
    # without the declination the heading is magnetic: 12 deg short of the true one
    assert np.degrees(heading_error(plain.quaternion[0, 0], q[0])) == pytest.approx(-12.0,
                                                                                   abs=1.0)
    assert abs(np.degrees(heading_error(told.quaternion[0, 0], q[0]))) < 1.0
    # still from the start, the field is never confirmed as the Earth's (VQF's rule: 5 s of
    # turning): the heading is the alignment's and the gyro's, the field flagged disturbed
    assert np.all((told.flags[0] & F_MAG_DISTURBED) > 0)
    assert not np.any((told.flags[0] & F_MAG_USED) > 0)


def _magnet_from(t0, t1, strength=30.0):
    """A magnet fixed in the room near the sensor from t0 to t1 s (NED (20, 20, 10) uT
    scaled), seen in body axes."""
    def magnet(t, q):
        on = ((t >= t0) & (t < t1))[:, None]
        d = strength * np.array([0.5, 0.8, -0.3])
        return np.where(on, quat_rotate(quat_conjugate(q), d), 0.0)
    return magnet


def test_disturbance_is_detected_at_once_and_rejected():
    t, g, a, m, q = _recording(100.0, _wander, magnet=_magnet_from(70.0, 80.0))
    guarded = estimate_arrays(g, a, Gravity(), ZeroRate(), Magnetometer(), rate_hz=RATE,
                          magnetometer=m, config=CONFIG)
    naive = estimate_arrays(g, a, Gravity(), ZeroRate(), Magnetometer(rejection=None),
                            rate_hz=RATE, magnetometer=m,
                            config=CONFIG)
    flagged = (guarded.flags[0] & F_MAG_DISTURBED) > 0
    # the first reference needs 5 s of turning faster than 20 deg/s: this tumble turns at
    # about 30 deg/s, so the field is a reference well before the magnet arrives
    assert not flagged[(t > 30.0) & (t < 70.0)].any()
    first = t[np.argmax(flagged & (t >= 70.0))]
    assert 70.0 <= first <= 70.1  # detected within 0.1 s (the norm and dip low-pass: 0.05 s)
    assert flagged[(t > 70.1) & (t < 80.0)].all()
    during = (t > 70.0) & (t < 82.0)
    before = (t > 60.0) & (t < 70.0)
    # rejected: the heading holds what it had (the gyro with a learnt bias drifts little)
    assert _heading_dev(guarded, q)[during].max() < _heading_dev(guarded, q)[before].max() + 0.5
    assert _heading_dev(naive, q)[during].max() > 3.0
    # the field is back: it is the reference again within the undisturbed time (0.5 s)
    assert not flagged[t > 81.0].any()
    share = guarded.metadata["health"]["runs"][0]["magnetic_disturbance_fraction"]
    assert share == pytest.approx(float(np.mean(flagged)))


def test_magnet_attached_to_the_sensor():
    """A magnet fixed to the sensor from 40 s on (BROAD's hardest disturbance): the field's
    norm and dip then change as the sensor turns, so it is flagged on most samples and never
    becomes the reference; where its norm and dip happen to match the Earth's for half a
    second it slips through.  Measured at seed 0: flagged on 96 % of the samples of its first
    60 s, heading error 3.3 deg against 9.9 deg unguarded; after the 60 s of rejection
    the field is used with twice its standard deviation (VQF's rule) and the error grows."""
    def attached(t, q):
        return np.where((t >= 40.0)[:, None], np.array([15.0, -10.0, 8.0]), 0.0)

    t, g, a, m, q = _recording(120.0, _wander, magnet=attached)
    guarded = estimate_arrays(g, a, Gravity(), ZeroRate(), Magnetometer(), rate_hz=RATE,
                              magnetometer=m, config=CONFIG)
    naive = estimate_arrays(g, a, Gravity(), ZeroRate(), Magnetometer(rejection=None),
                            rate_hz=RATE, magnetometer=m, config=CONFIG)
    flagged = (guarded.flags[0] & F_MAG_DISTURBED) > 0
    first = (t >= 40.0) & (t < 100.0)
    assert flagged[first].mean() > 0.85
    assert _heading_dev(guarded, q)[first].max() < 0.5 * _heading_dev(naive, q)[first].max()


def test_magnetometer_never_tilts_the_estimate():
    """A magnet that turns the field by tens of degrees, unrejected: the heading suffers; the
    heading updates correct the attitude and the bias along the vertical only, so the
    inclination moves only as far as a wrong vertical bias, turned horizontal as the sensor
    tumbles, takes it: far less than the heading error."""
    t, g, a, m, q = _recording(60.0, _wander, magnet=_magnet_from(20.0, 40.0, strength=60.0))
    six = estimate_arrays(g, a, Gravity(), ZeroRate(), rate_hz=RATE, config=CONFIG)
    nine = estimate_arrays(g, a, Gravity(), ZeroRate(), Magnetometer(rejection=None),
                           rate_hz=RATE, magnetometer=m,
                            config=CONFIG)
    inc6 = np.degrees(inclination_error(six.quaternion[0], q))
    inc9 = np.degrees(inclination_error(nine.quaternion[0], q))
    heading_damage = _heading_dev(nine, q)[(t > 20.0) & (t < 40.0)].max()
    assert heading_damage > 10.0
    assert np.max(np.abs(inc9 - inc6)) < 0.05 * heading_damage


@pytest.mark.parametrize("roll", [0.0, 178.0])
def test_gravity_updates_do_not_turn_a_still_sensor(roll):
    """At rest, its bias known, a sensor's heading cannot change: gravity carries none.
    With the plain EKF gain and no error-state reset the linearisation leaks tilt
    corrections into the heading (measured at seed 0: 0.66 / 0.38 deg in 30 s, level /
    upside down): each correction turns the estimate, and a covariance left in the old axes
    holds a share of the large heading variance where the tilt was.  The reset
    (``FilterConfig.error_reset``, the default) takes a share of it away (0.37 / 0.23 deg),
    the decoupling of heading (the default too) keeps it to 0.22 / 0.17 deg (what remains
    comes through the vertical bias, which gravity still corrects: past rotations make it
    observable).  Before the gravity low-pass was shifted exactly for a bias correction
    (``models.gravity.shift_lowpass_for_bias_change``) the leak was 1.8 / 1.1 deg, 0.83 /
    0.48 with the reset, 0.29 / 0.25 with both (commit c40b81c): most of the leak came
    through that shift."""
    q0 = euler_to_quat(roll * DEG, -1.4 * DEG, 30.0 * DEG)
    bias = np.array([-0.1, -0.08, 0.45])
    _t, g, a, _, _q = _recording(30.0, _still, q0=q0, bias=bias)
    turn = {}
    for decouple, reset in ((True, True), (False, True), (False, False)):
        # the fixed gravity variance (a higher gain) shows the leak the options remove
        est = estimate_arrays(g, a, Gravity(sensor_noise=False), rate_hz=RATE,
                              initial_bias=bias * DEG,
                              config=FilterConfig(decouple_heading=decouple,
                                                  error_reset=reset))
        turn[decouple, reset] = np.degrees(np.abs(heading_error(est.quaternion[0],
                                                                est.quaternion[0, :1]))).max()
    assert turn[True, True] < 0.5
    assert turn[False, False] > 2.0 * turn[True, True]  # the leak the options remove
    assert turn[False, True] < turn[False, False] / 1.5  # the reset's share of it


def test_streaming_equals_batch_with_magnetometer():
    _t, g, a, m, _q = _recording(20.0, _wander, magnet=_magnet_from(12.0, 14.0))
    log = SensorLog.from_arrays(g, a, rate_hz=RATE, magnetometer=m)
    models = (Gravity(), ZeroRate(), Magnetometer())
    batch = estimate(log, *models)
    stream = AttitudeFilter(log, *models).replay()
    np.testing.assert_allclose(stream, batch.quaternion[0], rtol=0, atol=1e-12)


def test_log_carries_the_magnetometer(tmp_path):
    t, g, a, m, _q = _recording(3.0, _wander)
    m[5] = np.nan  # a missing sample is a NaN row
    log = SensorLog.from_arrays(g, a, rate_hz=RATE, magnetometer=m)
    assert log.magnetometer.shape == (1, t.size, 3)
    assert any(type(x).__name__ == "Magnetometer" for x in default_models(log))
    assert not any(type(x).__name__ == "Magnetometer"
                   for x in default_models(log, magnetometer=False))
    for back in (SensorLog.load(log.save(tmp_path / "x.npz")),
                 SensorLog.from_csv(log.to_csv(tmp_path / "x.csv"))):
        np.testing.assert_array_equal(back.magnetometer, log.magnetometer)
    assert log.run(0).magnetometer.shape == log.magnetometer.shape
    with pytest.raises(ValueError, match="magnetometer"):
        SensorLog.from_arrays(g, a, rate_hz=RATE, magnetometer=m[:, :2])


def test_bad_magnetometer_arguments_are_named():
    _t, g, a, m, _q = _recording(1.0, _still)
    with pytest.raises(ValueError, match="no finite, non-zero field"):
        estimate_arrays(g, a, Magnetometer(values=np.zeros_like(m)), rate_hz=RATE)
    with pytest.raises(ValueError, match=r"needs log\.magnetometer"):
        estimate_arrays(g, a, Magnetometer(), rate_hz=RATE)
    with pytest.raises(ValueError, match="declination"):
        Magnetometer(declination=400.0)
    with pytest.raises(ValueError, match="heading_std"):
        Magnetometer(heading_std=-1.0)
    with pytest.raises(ValueError, match="norm_tolerance"):
        MagneticRejection(norm_tolerance=0.0)
    with pytest.raises(TypeError, match="rejection"):
        Magnetometer(rejection="vqf")


def test_heading_rmse_removes_the_constant_offset():
    t, g, a, _m, q = _recording(10.0, _wander)
    turned = np.stack([euler_to_quat(0.0, 0.0, 25.0 * DEG)] * t.size)
    from dualarc.attitude import quat_multiply

    est_q = quat_multiply(turned, q)[None]  # the truth in a frame turned 25 deg
    log = SensorLog.from_arrays(g, a, rate_hz=RATE, reference_quaternion=q)
    rmse, offset = heading_rmse(est_q, log)
    assert rmse < 1e-9
    assert np.degrees(offset) == pytest.approx(25.0, abs=1e-9)
    # two runs turned by different angles (two 6-axis starts): each run's offset is removed
    other = quat_multiply(np.stack([euler_to_quat(0.0, 0.0, -70.0 * DEG)] * t.size), q)
    two = SensorLog.from_arrays(g, a, rate_hz=RATE, reference_quaternion=q)
    batch = SensorLog(time=two.time, gyro=np.repeat(two.gyro, 2, axis=0),
                      accel=np.repeat(two.accel, 2, axis=0),
                      reference_quaternion=np.repeat(two.reference_quaternion, 2, axis=0))
    m = attitude_metrics(np.stack([est_q[0], other]), batch)
    assert m["heading_rmse_deg"] < 1e-7
    assert m["heading_offset_deg"] == pytest.approx([25.0, -70.0], abs=1e-7)


def test_heading_rejected_for_2_s_running_is_realigned_on_the_magnetometer():
    """The field turned 60 deg about the vertical at once at 60 s of a tumble (norm and dip
    kept), seen by a magnetometer trusted to 0.2 deg (its NIS gate then at 25 deg; at the
    default 3 deg over 5 s it lies beyond 180 deg at 100 Hz, so no heading is ever rejected)
    and without disturbance rejection: the heading is rejected from 60 s, and at the 200th
    rejection running (2 s) re-aligned on the magnetometer, a turn about the vertical
    (``F_REALIGN``, counted): the heading error jumps to the field's 60 deg, the tilt does
    not move, and the next heading is used."""
    case = fault_cases.mag_turned(angle=60.0 * DEG)
    t = case.log.time
    est = estimate(case.log, Gravity(), ZeroRate(),
                   Magnetometer(heading_std=0.2 * DEG, rejection=None))
    flags = est.flags[0]
    gated = np.flatnonzero(flags & F_MAG_GATED)
    np.testing.assert_array_equal(gated, np.arange(6000, 6200))  # from 60 s, 2 s running
    realigned = np.flatnonzero(flags & L.F_REALIGN)
    np.testing.assert_array_equal(realigned, [6199])
    k = 6199
    assert flags[k + 1] & F_MAG_USED
    heading = np.degrees(heading_error(est.quaternion[0], case.q_true))
    assert abs(heading[k - 1]) < 0.5 and abs(heading[k] + 60.0) < 2.0
    assert abs(heading[-1] + 60.0) < 1.0  # it stays on the field
    tilt = np.degrees(inclination_error(est.quaternion[0], case.q_true))
    assert abs(tilt[k] - tilt[k - 1]) < 0.01
    run = est.metadata["health"]["runs"][0]
    assert run["realignments"] == 1 and run["realignment_times_s"] == [float(t[k])]



@pytest.mark.parametrize("trial", ["02", "15"])
def test_the_heading_consistency_tests_stay_quiet_on_undisturbed_real_trials(trial):
    """On the shared BROAD trials (real MEMS IMU and magnetometer, undisturbed field), 9-axis
    with the default models, neither heading persistence test (over 10 s, and over the time
    the heading takes to follow the field: ``MagneticRejection.follow_test``) fires on any
    sample: the tests' false-alarm probability holds on real sensor noise, not only on the
    simulated white noise they were derived for."""
    from dualarc.estimators.models.magnetometer import F_MAG_INCONSISTENT
    from test_readers import _broad

    log = _broad(trial)
    est = estimate(log)
    assert any(isinstance(m, Magnetometer) for m in default_models(log))
    used = (est.flags[0] & F_MAG_USED) != 0
    # the tests ran: they see the innovations of the updates that use the field (most of the
    # covariance steps, every other sample at the trials' 285.7 Hz: 37 % of the samples)
    assert used.mean() > 0.3
    assert not np.any(est.flags[0] & F_MAG_INCONSISTENT)
