"""Input faults the screening must name (issue 20's fault table): gyro spikes and a gyro
clipped at a small full scale, on a clean roll oscillation whose truth is known."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.attitude import euler_to_quat, quat_to_dcm, quat_to_euler
from dualarc.estimators import filter_core as L
from dualarc.estimators.filter import clip_level, estimate
from dualarc.sensors.log import SensorLog
from dualarc.units import DEG, G0

RATE = 100.0


def _oscillation(seconds=120.0, amplitude=20.0 * DEG, period=30.0, bias=(0.0, 0.0, 0.0),
                 seed=3):
    """A sensor rolling +-amplitude about body x (rotation about the sensor, so the
    accelerometer sees gravity only): gyro and accelerometer with white noise, the true roll."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * RATE) + 1) / RATE
    w = 2.0 * np.pi / period
    roll = amplitude * np.sin(w * t)
    q = euler_to_quat(roll, np.zeros_like(t), np.zeros_like(t))
    gyro = np.zeros((t.size, 3))
    gyro[:, 0] = amplitude * w * np.cos(w * t)
    gyro += np.asarray(bias) + 0.003 * rng.standard_normal(gyro.shape)
    f = np.einsum("nji,j->ni", quat_to_dcm(q), np.array([0.0, 0.0, -G0]))
    f += 0.03 * rng.standard_normal(f.shape)
    meta = {"gyro_noise_std": 0.003, "accel_noise_std": 0.03}
    return t, gyro, f, roll, meta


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


def test_a_gyro_bias_step_at_rest_is_relearnt_after_a_realignment():
    """A still sensor whose x gyro bias steps by 5 deg/s at t = 30 s: the gravity rejections
    that follow end in a re-alignment that makes the horizontal bias as uncertain as at
    turn-on (the vertical part, which gravity cannot see, is left alone), so the bias is
    relearnt: the tilt is within 1 deg 30 s after the step and the vertical bias unchanged
    (before: 16 re-alignments and 18 deg of tilt 30 s after, 26 deg in the issue's case),
    the run degraded naming the re-alignment."""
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
    assert run["verdict"] == "degraded" and 1 <= run["realignments"] <= 3


def test_no_rest_at_the_turning_points_of_an_oscillation():
    """A clean 600 s roll oscillation (+-20 deg, 30 s period) with a 0.2 deg/s x bias: near
    each turning point the rate stays under the rest detector's 2 deg/s for seconds, but it
    sweeps through zero; the detector requires the low-passed rate steady (within 0.5 deg/s
    over the stretch), so no rest is detected and the default models do as well as gravity
    alone (before: rest on 22 % of the samples, roll 5.2 deg max, x bias 0.89 deg/s, 'ok').
    Measured: roll error 0.208 deg max after 10 s (still converging: the sensor-derived
    gravity variance gives a gain of about 1/T_g), 0.04 deg over the last minute."""
    from dualarc.estimators.models import Gravity

    t, gyro, f, roll, meta = _oscillation(seconds=600.0, bias=(0.2 * DEG, 0.0, 0.0))
    log = SensorLog.from_arrays(gyro, f, time=t, metadata=meta)
    est, alone = estimate(log), estimate(log, Gravity())
    assert est.metadata["health"]["runs"][0]["rest_fraction"] == 0.0
    err, err_alone = _roll_error_deg(est, roll)[1000:], _roll_error_deg(alone, roll)[1000:]
    assert err.max() <= err_alone.max() + 0.05
    assert err[-6000:].max() < 0.1
    assert abs(np.degrees(est.bias[0, -1, 0]) - 0.2) < 0.02
