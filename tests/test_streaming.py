"""The streaming filter (``da.Filter``, :mod:`dualarc.estimators.streaming`) gives the numbers of
the batch estimate on the whole recording, to 1e-12: sample by sample and in uneven chunks, on
a synthetic rotating IMU (with input faults across chunk boundaries) and on BROAD trial 02
when ``../shared/data`` is there."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import dualarc as da
from dualarc.attitude import quat_multiply, quat_rotate
from dualarc.estimators import filter_core as L
from dualarc.estimators.filter import (
    FilterConfig,
    clip_level,
    default_models,
    estimate,
    estimate_arrays,
)
from dualarc.estimators.models import AirData, GnssVelocity, Magnetometer
from dualarc.estimators.streaming import StreamingFilter
from dualarc.sensors.log import SensorLog

RATE = 100.0
TOL = 1e-12


def _synthetic(n: int = 6000, rate: float = RATE, seed: int = 1):
    """3 s at rest, then a sensor tumbling about all three axes (up to 0.6 rad/s), with a
    gyro bias, white noise and a magnetometer."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    w = np.stack([0.6 * np.sin(0.5 * t), 0.4 * np.sin(0.31 * t + 1.0), 0.3 * np.cos(0.2 * t)],
                 axis=-1)
    w[: int(3 * rate)] = 0.0
    q = np.empty((n, 4))
    q[0] = [np.cos(0.1), np.sin(0.1), 0.0, 0.0]
    for k in range(1, n):
        a = w[k - 1] / rate
        ang = float(np.linalg.norm(a))
        dq = (np.array([np.cos(ang / 2), *(np.sin(ang / 2) * a / ang)]) if ang > 0
              else np.array([1.0, 0.0, 0.0, 0.0]))
        q[k] = quat_multiply(q[k - 1], dq)
    qi = q * np.array([1.0, -1.0, -1.0, -1.0])
    f = quat_rotate(qi, np.array([0.0, 0.0, -9.80665])) + 0.03 * rng.standard_normal((n, 3))
    m = quat_rotate(qi, np.array([20.0, 1.0, 45.0])) + 0.3 * rng.standard_normal((n, 3))
    g = w + np.array([0.01, -0.02, 0.005]) + 0.003 * rng.standard_normal((n, 3))
    return g, f, m


@pytest.fixture(scope="module")
def imu():
    g, f, m = _synthetic()
    g[2010] += 5.0  # a gyro spike beside the chunk boundary at 2011 (lag samples later)
    g[2200:2230] = g[2200]  # frozen for 0.3 s across a boundary
    f[4001] += 80.0  # an accelerometer spike
    return g, f, m


def _check(sf: StreamingFilter, est, k: int) -> None:
    np.testing.assert_allclose(sf.quaternion, est.quaternion[0, k], rtol=0, atol=TOL)
    np.testing.assert_allclose(sf.bias, est.bias[0, k], rtol=0, atol=TOL)
    np.testing.assert_allclose(sf.std, est.std[0, k], rtol=0, atol=TOL)


def _close(a, b, path="health"):
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for key in a:
            _close(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12), path
    else:
        assert a == b, path


@pytest.mark.parametrize("nine", [False, True], ids=["6-axis", "9-axis"])
def test_update_sample_by_sample_equals_batch(imu, nine):
    g, f, m = imu
    n = 2500
    est = estimate_arrays(g, f, rate_hz=RATE, **({"magnetometer": m} if nine else {}))
    sf = da.Filter(rate_hz=RATE)
    assert sf.lag == 20
    for k in range(n):
        out = sf.update(g[k], f[k], m[k] if nine else None)
        if not sf.started:  # the start buffer: the levelling window and the look-ahead
            assert out is None and np.all(np.isnan(sf.quaternion)) and sf.time is None
            continue
        j = sf.samples - 1
        assert j == k - sf.lag and out == est.flags[0, j]
        _check(sf, est, j)
    assert sf.samples == n - sf.lag and sf.time == pytest.approx((n - sf.lag - 1) / RATE)
    assert [type(x).__name__ for x in sf.models] == est.metadata["models"]
    assert np.any(sf.flags & L.F_GYRO_SPIKE) and np.any(sf.flags & L.F_GYRO_FROZEN)


def test_update_batch_in_uneven_chunks_equals_batch(imu):
    g, f, m = imu
    est = estimate(SensorLog.from_arrays(g, f, rate_hz=RATE, magnetometer=m),
                   covariance="full")
    sf = da.Filter(rate_hz=RATE)
    cuts = [0, 7, 29, 31, 400, 1333, 1334, 2031, 2215, 4000, 4022, 6000]
    for a, b in itertools.pairwise(cuts):
        sf.update_batch(g[a:b], f[a:b], m[a:b])
        if sf.started:
            _check(sf, est, sf.samples - 1)
    left = sf.finish()
    assert left.size == sf.lag and sf.samples == g.shape[0]
    _check(sf, est, -1)
    np.testing.assert_allclose(sf.covariance, est.covariance[0, -1], rtol=0, atol=TOL)
    np.testing.assert_array_equal(sf.flags, est.flags[0])
    assert np.any(sf.flags & L.F_ACC_OUTLIER) and np.any(sf.flags & L.F_GYRO_FROZEN)
    _close(sf.health(), est.metadata["health"])
    assert sf.heading_from == est.metadata["heading_from"]
    assert sf.label == est.label
    with pytest.raises(RuntimeError, match="finish"):
        sf.update(g[0], f[0])


def test_frames_and_output_order_as_da_estimate(imu):
    """z-up (FLU) data, the quaternion asked for in ENU, scalar last: as da.estimate gives."""
    g, f, _ = imu
    flu = np.array([1.0, -1.0, -1.0])
    g, f = g[:1500] * flu, f[:1500] * flu
    # the streaming filter is causal: compare with the causal batch estimate
    est = da.estimate(g, f, rate_hz=RATE, frame="FLU", output_frame="ENU",
                      quaternion_order="xyzw", smoother=False)
    sf = da.Filter(rate_hz=RATE, frame="FLU", output_frame="ENU", quaternion_order="xyzw")
    sf.update_batch(g[:900], f[:900])
    sf.update_batch(g[900:], f[900:])
    sf.finish()
    np.testing.assert_allclose(sf.quaternion, est.quaternion[0, -1], rtol=0, atol=TOL)
    np.testing.assert_allclose(sf.body_quaternion, est.body_quaternion[0, -1], rtol=0,
                               atol=TOL)


def test_metadata_config_and_clip_level_as_batch(imu):
    """The log's metadata (noise levels, vehicle) and a config reach both the same way; the
    gyro's full-scale plateau, a statistic of the whole log, is given (``clip_level``)."""
    g, f, _ = imu
    g = np.clip(g[:3000], -0.5, 0.5)  # a gyro that saturates at 0.5 rad/s
    meta = {"gyro_noise_std": 0.003, "accel_noise_std": 0.03, "vehicle": "aircraft"}
    config = FilterConfig(gate=0.999, update_rate_hz=50.0)
    est = estimate_arrays(g, f[:3000], rate_hz=RATE, metadata=meta, config=config)
    clip = clip_level(lambda: (g,))
    assert clip == 0.5
    sf = da.Filter(rate_hz=RATE, config=config, clip_level=clip, **meta)
    for a in range(0, 3000, 250):
        sf.update_batch(g[a : a + 250], f[a : a + 250])
    sf.finish()
    _check(sf, est, -1)
    np.testing.assert_array_equal(sf.flags, est.flags[0])
    assert np.any(sf.flags & L.F_GYRO_SATURATED)


def test_refusals_name_the_argument(imu):
    g, f, m = imu
    for model in (AirData(), GnssVelocity(), Magnetometer(values=m)):
        with pytest.raises(ValueError, match="argument 'models'"):
            da.Filter(rate_hz=RATE, models=(model,))
    with pytest.raises(ValueError, match=r"argument 'rate_hz'.*got -1"):
        da.Filter(rate_hz=-1)
    with pytest.raises(ValueError, match="argument 'clip_level'"):
        da.Filter(rate_hz=RATE, clip_level=-1.0)
    sf = da.Filter(rate_hz=RATE)
    with pytest.raises(ValueError, match=r"argument 'gyr'.*\(3,\).*\(2,\)"):
        sf.update(g[0, :2], f[0])
    with pytest.raises(ValueError, match=r"argument 'acc'.*\(10, 3\)"):
        sf.update_batch(g[:10], f[:9])
    # a field that first arrives after a start without a magnetometer
    sf.update_batch(g[:200], f[:200])
    with pytest.raises(ValueError, match=r"argument 'mag'.*Magnetometer"):
        sf.update_batch(g[200:300], f[200:300], m[200:300])
    # a Magnetometer asked for, but no field in the start buffer
    sf = da.Filter(rate_hz=RATE, models=default_models(
        SensorLog.from_arrays(g, f, rate_hz=RATE, magnetometer=m)))
    with pytest.raises(ValueError, match=r"argument 'mag'.*start buffer"):
        sf.update_batch(g[:200], f[:200])


def test_broad_02_streaming_equals_batch():
    """BROAD trial 02 (285.7 Hz, 9-axis): ``update`` sample by sample for 3000 samples and
    ``update_batch`` in uneven chunks for the whole log, against ``estimate_arrays`` on the
    whole recording with the same models (its times ``k / rate``: the streaming filter's),
    the magnetometer read as it comes (``delay=0.0``: a stream takes the field so, where the
    batch default fits the trial's delay of about 13 ms)."""
    from dataclasses import replace

    from dualarc.estimators.models import Magnetometer
    from test_readers import _broad

    log = _broad("02")
    rate = float(log.metadata["sample_rate_hz"])
    g, a, m = log.gyro[0], log.accel[0], log.magnetometer[0]
    meta = {k: log.metadata[k] for k in ("gyro_noise_std", "accel_noise_std")}
    models = tuple(replace(x, delay=0.0) if isinstance(x, Magnetometer) else x
                   for x in default_models(log))
    est = estimate_arrays(g, a, *models, rate_hz=rate, magnetometer=m, metadata=meta)
    clip = clip_level(lambda: (g,))
    sf = da.Filter(rate_hz=rate, models=models, clip_level=clip, **meta)
    for k in range(3000):
        sf.update(g[k], a[k], m[k])
        if sf.started:
            _check(sf, est, sf.samples - 1)
    assert sf.samples == 3000 - sf.lag
    sf = da.Filter(rate_hz=rate, models=models, clip_level=clip, **meta)
    rng = np.random.default_rng(2)
    cuts = np.unique(np.concatenate([[0, 5, 60, 61], rng.integers(0, g.shape[0], 40),
                                     [g.shape[0]]]))
    for s0, s1 in itertools.pairwise(cuts):
        sf.update_batch(g[s0:s1], a[s0:s1], m[s0:s1])
        if sf.started:
            _check(sf, est, sf.samples - 1)
    sf.finish()
    _check(sf, est, -1)
    np.testing.assert_array_equal(sf.flags, est.flags[0])
    _close(sf.health(), est.metadata["health"])
