"""Tests of the sensor error models and presets (dualarc.sensors.errors).

Statistical checks use bounds of five standard deviations of the estimator (sample variance:
relative standard error sqrt(2 / (n - 1)); sample mean: sigma / sqrt(n); sample correlation of
independent series: 1 / sqrt(n)), so a correct model fails them with probability well below
1e-5 per check; every generator is seeded, so the results are reproducible anyway.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from dualarc.sensors.array import thesis_array
from dualarc.sensors.errors import (
    PRESETS,
    AccelerometerModel,
    GyroModel,
    SensorSpec,
    get_preset,
    simulate_accelerometers,
    simulate_gyro,
)
from dualarc.units import DEG, G0, HOUR

ARR = thesis_array()


def _static(nb, n):
    f = np.broadcast_to([0.0, 0.0, -G0], (nb, n, 3))
    z = np.zeros((nb, n, 3))
    return f, z, z


def _motion(nb, n, seed=0):
    rng = np.random.default_rng(seed)
    f = rng.normal(size=(nb, n, 3)) * 15.0
    w = rng.normal(size=(nb, n, 3)) * 0.5
    wd = rng.normal(size=(nb, n, 3)) * 2.0
    return f, w, wd


def _var_ok(sample_var, true_var, n, k=5.0):
    return abs(sample_var / true_var - 1.0) < k * math.sqrt(2.0 / (n - 1))


# ------------------------------------------------------------------------------------------
# Defaults and presets
# ------------------------------------------------------------------------------------------
def test_defaults_are_thesis_values():
    acc, gyro = AccelerometerModel(), GyroModel()
    assert acc.noise_std == pytest.approx(math.sqrt(0.000015) * G0)
    assert acc.noise_std / G0 == pytest.approx(0.00387, abs=5e-6)
    assert (acc.bias_std, acc.scale_factor_std, acc.misalignment_std) == (0.0, 0.0, 0.0)
    assert acc.saturation is None and acc.quantisation is None
    assert gyro.bias == pytest.approx((0.2 * DEG,) * 3)
    assert gyro.bias_slope == pytest.approx((0.05 * DEG / HOUR,) * 3)
    assert gyro.noise_std == pytest.approx(math.sqrt(0.15) * DEG)
    assert gyro.noise_std / DEG == pytest.approx(0.3873, abs=5e-5)
    assert gyro.rate_random_walk == 0.0
    # sigma_v = noise_std sqrt(dt): 6.8e-4 rad/s^0.5 at 0.01 s (findings.md section 4).
    assert gyro.angle_random_walk(0.01) == pytest.approx(6.76e-4, rel=1e-3)
    g2 = GyroModel.from_angle_random_walk(gyro.angle_random_walk(0.01), 0.01)
    assert g2.noise_std == pytest.approx(gyro.noise_std)
    assert GyroModel(bias=0.01).bias == (0.01, 0.01, 0.01)


@pytest.mark.parametrize(
    ("name", "acc_g", "gyro_deg_s", "sat_g", "sat_deg_s"),
    [
        ("thesis", 0.00387, 0.387, None, None),
        ("table-4.26", 2.0387e-4, 0.03, None, None),
        ("adxrs450-adxl326-a", 0.00155, 0.1407, 16.0, 300.0),
        ("adxrs450-adxl326-b", 0.00310, 0.2814, 16.0, 300.0),
        ("adxrs450-adxl326-c", 0.00465, 0.4421, 16.0, 300.0),
    ],
)
def test_presets_table_values(name, acc_g, gyro_deg_s, sat_g, sat_deg_s):
    spec = get_preset(name)
    assert isinstance(spec, SensorSpec) and spec.name == name and spec.description
    assert spec.accelerometer.noise_std / G0 == pytest.approx(acc_g, rel=2e-3)
    assert spec.gyro.noise_std / DEG == pytest.approx(gyro_deg_s, rel=2e-3)
    assert spec.gyro.bias == pytest.approx((0.2 * DEG,) * 3)
    assert spec.gyro.bias_slope == pytest.approx((0.05 * DEG / HOUR,) * 3)
    if sat_g is None:
        assert spec.accelerometer.saturation is None and spec.gyro.saturation is None
    else:
        assert spec.accelerometer.saturation == pytest.approx(sat_g * G0)
        assert spec.gyro.saturation == pytest.approx(sat_deg_s * DEG)


def test_preset_c_flagged_and_table_47():
    assert "0.4221" in PRESETS["adxrs450-adxl326-c"].description
    t47 = get_preset("table-4.7")
    assert t47.gyro.noise_std == pytest.approx(0.1)  # 1e-2 rad/s^0.5 / sqrt(0.01 s)
    assert t47.gyro.rate_random_walk == pytest.approx(1e-6)
    assert get_preset("THESIS") is PRESETS["thesis"]


def test_get_preset_unknown():
    with pytest.raises(ValueError, match=r"argument 'name' must be one of 'thesis', .*"
                                         r"'adxrs450-adxl326-c'.*got 'adxl'"):
        get_preset("adxl")


@pytest.mark.parametrize(
    ("cls", "kwargs", "match"),
    [
        (AccelerometerModel, {"noise_std": -1.0}, "'noise_std' must be a finite non-negative"),
        (AccelerometerModel, {"saturation": 0.0}, "'saturation' must be a finite positive"),
        (AccelerometerModel, {"misalignment_std": float("nan")}, "'misalignment_std'"),
        (GyroModel, {"bias": (1.0, 2.0)}, "'bias' must be a finite number or three"),
        (GyroModel, {"bias_slope": "x"}, "'bias_slope'"),
        (GyroModel, {"rate_random_walk": -1e-6}, "'rate_random_walk'"),
        (GyroModel, {"quantisation": -1.0}, "'quantisation'"),
    ],
)
def test_model_validation(cls, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cls(**kwargs)


def test_rng_required():
    f, w, wd = _static(1, 10)
    with pytest.raises(TypeError, match=r"'rng' must be a numpy\.random\.Generator"):
        simulate_accelerometers(ARR, f, w, wd, AccelerometerModel(), 42)
    with pytest.raises(TypeError, match=r"'rng' must be a numpy\.random\.Generator"):
        simulate_gyro(np.arange(10) * 0.01, w, GyroModel(), None)


# ------------------------------------------------------------------------------------------
# Accelerometers
# ------------------------------------------------------------------------------------------
def test_accel_white_noise_statistics():
    nb, n = 4, 5000
    f, w, wd = _static(nb, n)
    model = AccelerometerModel()
    out = simulate_accelerometers(ARR, f, w, wd, model, np.random.default_rng(1))
    assert out.readings.shape == (nb, n, ARR.M) and out.saturated.shape == (nb, n, ARR.M)
    e = out.readings - out.ideal
    assert_allclose(out.ideal[0, 0, :13], G0 * np.cos(ARR.arc_angles["longitudinal"]),
                    atol=1e-13)
    # Pooled and per sensor.
    assert _var_ok(e.var(ddof=1), model.noise_std**2, e.size)
    per = e.reshape(-1, ARR.M).var(axis=0, ddof=1)
    assert np.all(np.abs(per / model.noise_std**2 - 1) < 5 * math.sqrt(2 / (nb * n - 1)))
    assert abs(e.mean()) < 5 * model.noise_std / math.sqrt(e.size)
    # Independent streams: sensors uncorrelated with each other, runs with each other.
    c = np.corrcoef(e.reshape(-1, ARR.M).T)
    off = c[~np.eye(ARR.M, dtype=bool)]
    assert np.max(np.abs(off)) < 5 / math.sqrt(nb * n)
    cr = np.corrcoef(e[:, :, 0])
    assert np.max(np.abs(cr[~np.eye(nb, dtype=bool)])) < 5 / math.sqrt(n)


def test_accel_bias_recovered():
    nb, n = 20, 2000
    f, w, wd = _static(nb, n)
    model = AccelerometerModel(bias_std=0.05)
    out = simulate_accelerometers(ARR, f, w, wd, model, np.random.default_rng(2))
    assert out.bias.shape == (nb, ARR.M)
    assert _var_ok(np.mean(out.bias**2), 0.05**2, out.bias.size)  # zero-mean draws
    est = (out.readings - out.ideal).mean(axis=1)  # time average per run and sensor
    assert np.max(np.abs(est - out.bias)) < 5 * model.noise_std / math.sqrt(n)


def test_accel_scale_factor():
    nb = 40
    f, w, wd = _motion(nb, 50, seed=3)
    model = AccelerometerModel(noise_std=0.0, scale_factor_std=1e-3)
    out = simulate_accelerometers(ARR, f, w, wd, model, np.random.default_rng(4))
    assert_allclose(out.readings, (1.0 + out.scale_factor[:, None, :]) * out.ideal, rtol=1e-14)
    ratio = out.readings / out.ideal - 1.0
    mask = np.abs(out.ideal) > 1.0
    assert_allclose(np.where(mask, ratio, 0.0),
                    np.where(mask, np.broadcast_to(out.scale_factor[:, None, :], ratio.shape),
                             0.0), atol=1e-12)
    assert _var_ok(np.mean(out.scale_factor**2), 1e-6, out.scale_factor.size)


def test_accel_misalignment():
    nb = 60
    f, w, wd = _motion(nb, 40, seed=5)
    s = 2e-3
    model = AccelerometerModel(noise_std=0.0, misalignment_std=s)
    out = simulate_accelerometers(ARR, f, w, wd, model, np.random.default_rng(6))
    assert out.axes.shape == (nb, ARR.M, 3)
    assert_allclose(np.linalg.norm(out.axes, axis=-1), 1.0, atol=1e-15)
    tilt = np.arccos(np.clip(np.einsum("bmk,mk->bm", out.axes, ARR.axes), -1, 1))
    # Tilt^2 / s^2 is chi-square with 2 degrees of freedom: mean 2, variance 4.
    x = (tilt / s) ** 2
    assert abs(x.mean() - 2.0) < 5 * 2.0 / math.sqrt(x.size)
    # Readings are the exact projection on the misaligned axes.
    vec = ARR.point_specific_force(f, w, wd)  # (B, N, M, 3)
    assert_allclose(out.readings, np.einsum("bnmk,bmk->bnm", vec, out.axes), rtol=1e-12,
                    atol=1e-12)
    assert not np.allclose(out.readings, out.ideal, atol=1e-6)


def test_accel_saturation_and_quantisation():
    nb, n = 2, 400
    rng = np.random.default_rng(7)
    f = rng.normal(size=(nb, n, 3)) * 12.0 * G0
    z = np.zeros((nb, n, 3))
    sat = 16.0 * G0
    out = simulate_accelerometers(ARR, f, z, z, AccelerometerModel(noise_std=0.0,
                                                                   saturation=sat),
                                  np.random.default_rng(8))
    assert np.all(np.abs(out.readings) <= sat)
    assert_array_equal(out.saturated, np.abs(out.ideal) > sat)
    assert 0 < out.saturated.mean() < 0.5
    assert_allclose(out.readings[~out.saturated], out.ideal[~out.saturated])
    assert_allclose(np.abs(out.readings[out.saturated]), sat)
    lsb = 0.01
    q = simulate_accelerometers(ARR, f / 10, z, z, AccelerometerModel(quantisation=lsb),
                                np.random.default_rng(9))
    k = q.readings / lsb
    assert_allclose(k, np.round(k), atol=1e-6)
    assert not q.saturated.any()
    q0 = simulate_accelerometers(ARR, f / 10, z, z,
                                 AccelerometerModel(noise_std=0.0, quantisation=lsb),
                                 np.random.default_rng(9))
    assert np.max(np.abs(q0.readings - q0.ideal)) <= lsb / 2 + 1e-12


def test_accel_streams_reproducible_and_separate():
    f, w, wd = _motion(3, 300, seed=10)
    full = AccelerometerModel(bias_std=0.1, scale_factor_std=1e-3, misalignment_std=1e-3)
    a = simulate_accelerometers(ARR, f, w, wd, full, np.random.default_rng(123))
    b = simulate_accelerometers(ARR, f, w, wd, full, np.random.default_rng(123))
    assert_array_equal(a.readings, b.readings)
    c = simulate_accelerometers(ARR, f, w, wd, full, np.random.default_rng(124))
    assert not np.allclose(a.readings, c.readings)
    # Switching sources off leaves the other draws unchanged.
    no_bias = AccelerometerModel(scale_factor_std=1e-3, misalignment_std=1e-3)
    d = simulate_accelerometers(ARR, f, w, wd, no_bias, np.random.default_rng(123))
    assert_allclose(d.readings, a.readings - a.bias[:, None, :], rtol=0, atol=1e-12)
    assert_array_equal(d.axes, a.axes)
    assert_array_equal(d.scale_factor, a.scale_factor)
    noise_only = simulate_accelerometers(ARR, f, w, wd, AccelerometerModel(),
                                         np.random.default_rng(123))
    clean = simulate_accelerometers(ARR, f, w, wd, AccelerometerModel(noise_std=0.0),
                                    np.random.default_rng(123))
    no_noise_full = simulate_accelerometers(
        ARR, f, w, wd, AccelerometerModel(noise_std=0.0, bias_std=0.1, scale_factor_std=1e-3,
                                          misalignment_std=1e-3), np.random.default_rng(123))
    assert_allclose(a.readings - no_noise_full.readings, noise_only.readings - clean.readings,
                    rtol=0, atol=1e-12)
    # Sensor i's stream does not depend on the sensors after it; run b not on the batch size.
    short = ARR.subset("longitudinal")
    e = simulate_accelerometers(short, f, w, wd, AccelerometerModel(), np.random.default_rng(5))
    g = simulate_accelerometers(ARR, f, w, wd, AccelerometerModel(), np.random.default_rng(5))
    assert_array_equal(e.readings, g.readings[..., :13])
    h = simulate_accelerometers(ARR, f[:1], w[:1], wd[:1], AccelerometerModel(),
                                np.random.default_rng(5))
    assert_array_equal(h.readings[0], g.readings[0])


def test_accel_input_errors():
    f, w, wd = _static(1, 5)
    with pytest.raises(ValueError, match="same shape"):
        simulate_accelerometers(ARR, f, w[:, :4], wd, AccelerometerModel(),
                                np.random.default_rng(0))
    with pytest.raises(TypeError, match="'model' must be an AccelerometerModel"):
        simulate_accelerometers(ARR, f, w, wd, GyroModel(), np.random.default_rng(0))
    one = simulate_accelerometers(ARR, f[0], w[0], wd[0], AccelerometerModel(),
                                  np.random.default_rng(0))
    assert one.readings.shape == (1, 5, ARR.M)


# ------------------------------------------------------------------------------------------
# Gyro
# ------------------------------------------------------------------------------------------
def test_gyro_white_noise_and_bias():
    nb, n, dt = 4, 20000, 0.01
    t = np.arange(n) * dt
    rng = np.random.default_rng(20)
    w = rng.normal(size=(nb, n, 3)) * 0.3
    model = GyroModel()
    out = simulate_gyro(t, w, model, np.random.default_rng(21))
    assert out.readings.shape == out.bias.shape == (nb, n, 3)
    det = np.array(model.bias) + np.array(model.bias_slope) * t[:, None]
    assert_allclose(out.bias, np.broadcast_to(det, out.bias.shape), rtol=0, atol=1e-18)
    e = out.readings - w - out.bias
    assert _var_ok(e.var(ddof=1), model.noise_std**2, e.size)
    c = np.corrcoef(e.reshape(-1, 3).T)
    assert np.max(np.abs(c[~np.eye(3, dtype=bool)])) < 5 / math.sqrt(nb * n)
    # Constant bias recovered by regression on time (the thesis slope is invisible in 200 s).
    x = np.column_stack([np.ones(n), t])
    coef = np.linalg.lstsq(x, (out.readings - w)[0], rcond=None)[0]
    se0 = model.noise_std * math.sqrt(4.0 / n)  # s.e. of the intercept over [0, T]
    assert_allclose(coef[0], model.bias, rtol=0, atol=5 * se0)


def test_gyro_bias_and_slope_regression():
    n, dt = 6000, 0.01
    t = 5.0 + np.arange(n) * dt  # slope applied from the first sample
    w = np.zeros((1, n, 3))
    model = GyroModel(bias=(0.01, -0.02, 0.03), bias_slope=(1e-3, -2e-3, 5e-4), noise_std=0.0)
    out = simulate_gyro(t, w, model, np.random.default_rng(0))
    x = np.column_stack([np.ones(n), t - t[0]])
    coef = np.linalg.lstsq(x, out.readings[0], rcond=None)[0]
    assert_allclose(coef[0], model.bias, rtol=0, atol=1e-14)
    assert_allclose(coef[1], model.bias_slope, rtol=0, atol=1e-15)
    noisy = simulate_gyro(t, w, GyroModel(bias=model.bias, bias_slope=model.bias_slope),
                          np.random.default_rng(1))
    coef = np.linalg.lstsq(x, noisy.readings[0], rcond=None)[0]
    sd = GyroModel().noise_std
    span = t[-1] - t[0]
    se_slope = sd * math.sqrt(12.0 / n) / span
    assert_allclose(coef[1], model.bias_slope, rtol=0, atol=5 * se_slope)
    assert_allclose(coef[0], model.bias, rtol=0, atol=5 * sd * math.sqrt(4.0 / n))


def test_gyro_turn_on_bias_and_scale_factor():
    nb, n = 200, 20
    t = np.arange(n) * 0.01
    w = np.broadcast_to([0.5, -0.3, 0.2], (nb, n, 3))
    model = GyroModel(bias=0.0, bias_slope=0.0, noise_std=0.0, bias_std=1e-3,
                      scale_factor_std=2e-3)
    out = simulate_gyro(t, w, model, np.random.default_rng(3))
    b0 = out.bias[:, 0, :]
    assert_allclose(out.bias, np.broadcast_to(b0[:, None, :], out.bias.shape))
    assert _var_ok(np.mean(b0**2), 1e-6, b0.size)
    assert _var_ok(np.mean(out.scale_factor**2), 4e-6, out.scale_factor.size)
    assert_allclose(out.readings, (1 + out.scale_factor[:, None, :]) * w + out.bias,
                    rtol=1e-14, atol=1e-16)


def test_gyro_rate_random_walk():
    nb, n, dt = 2000, 401, 0.01
    t = np.arange(n) * dt
    su = 1e-3
    model = GyroModel(bias=0.0, bias_slope=0.0, noise_std=0.0, rate_random_walk=su)
    out = simulate_gyro(t, np.zeros((nb, n, 3)), model, np.random.default_rng(30))
    beta = out.bias
    assert_array_equal(beta[:, 0, :], 0.0)
    for k in (50, 200, 400):
        v = beta[:, k, :].var(axis=0, ddof=1)  # across runs
        assert np.all(np.abs(v / (su**2 * t[k]) - 1) < 5 * math.sqrt(2 / (nb - 1)))
    # Increments are independent with variance sigma_u^2 dt.
    inc = np.diff(beta, axis=1)
    assert _var_ok(inc.var(ddof=1), su**2 * dt, inc.size)
    # Measurement minus the bias at the sample: -(increment)/2 + white of var sigma_u^2 dt/12,
    # together sigma_u^2 dt / 3 (the interval average of the discrete simulation form).
    e = (out.readings - beta)[:, 1:, :]
    assert _var_ok(e.var(ddof=1), su**2 * dt / 3.0, e.size)


def test_gyro_saturation_quantisation_and_streams():
    n = 500
    t = np.arange(n) * 0.01
    w = np.random.default_rng(40).normal(size=(2, n, 3)) * 4.0
    sat = 300 * DEG
    out = simulate_gyro(t, w, GyroModel(saturation=sat, noise_std=0.0, bias=0.0,
                                        bias_slope=0.0), np.random.default_rng(0))
    assert np.all(np.abs(out.readings) <= sat)
    assert_array_equal(out.saturated, np.abs(w) > sat)
    lsb = 0.01 * DEG
    q = simulate_gyro(t, w / 100, GyroModel(quantisation=lsb), np.random.default_rng(0))
    k = q.readings / lsb
    assert_allclose(k, np.round(k), atol=1e-6)
    a = simulate_gyro(t, w, GyroModel(), np.random.default_rng(9))
    b = simulate_gyro(t, w, GyroModel(), np.random.default_rng(9))
    assert_array_equal(a.readings, b.readings)
    # Switching a turn-on bias on leaves the white-noise draws untouched.
    c = simulate_gyro(t, w, GyroModel(bias_std=1e-3), np.random.default_rng(9))
    assert_allclose(c.readings - c.bias, a.readings - a.bias, rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match="'time' must be strictly increasing"):
        simulate_gyro(t[::-1], w, GyroModel(), np.random.default_rng(0))
    with pytest.raises(ValueError, match="'time' must have N=500"):
        simulate_gyro(t[:-1], w, GyroModel(), np.random.default_rng(0))
