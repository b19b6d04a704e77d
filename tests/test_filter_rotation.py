"""The gravity observation of a turning sensor: the low-pass in the quasi-inertial frame lags
by ``M dbeta`` (``Gravity.bias_lag``), and the filter that knows it learns the right bias.

The recordings are those of ``tests/test_magnetometer.py`` (gravity only, no translation).
"""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.filter import FilterConfig, estimate_arrays
from dualarc.estimators.models import Gravity, ZeroRate
from dualarc.readers import inclination_error
from test_magnetometer import CONFIG, RATE, _recording, _turning, _wander

BIAS = np.array([0.1, -0.1, 0.3])


@pytest.mark.parametrize("motion", [_turning, _wander], ids=["steady turn", "tumble"])
def test_lag_aware_gravity_learns_the_bias_of_a_turning_sensor(motion):
    """Measured at seed 0 (inclination rms after 20 s, deg): the steady 23 deg/s turn 0.05
    with the lag term; without it the bias runs into its 5 deg/s clip and the tilt error
    reaches 26 deg (docs/estimators.md, claimed there; 0.84 and 0.5 deg/s off when this test
    was written); tumble 0.28 / 0.08 when it was written.  The gravity
    variance is the fixed ``residual_std`` one (``sensor_noise=False``), which isolates the
    lag term; with the default sensor-derived variance the gain is lower and the tumble's
    rms is 0.150 deg (:func:`test_the_default_sensor_noise_still_learns_the_bias`)."""
    t, g, a, _, q = _recording(120.0, motion, bias=BIAS)
    late = t > 20.0
    out = {}
    for lag in (False, True):
        est = estimate_arrays(g, a, Gravity(bias_lag=lag, sensor_noise=False), ZeroRate(),
                              rate_hz=RATE, config=CONFIG)
        inc = np.degrees(inclination_error(est.quaternion[0], q))[late]
        out[lag] = (float(np.sqrt(np.mean(inc**2))),
                    float(np.max(np.abs(np.degrees(est.bias[0, -1]) - BIAS))))
    assert out[True][0] < 0.15
    assert out[True][1] < 0.02  # deg/s, every axis
    assert out[False][0] > 2.0 * out[True][0]


def test_lag_term_holds_with_the_default_scale_factor_noise():
    """With the filter's default 2 % gyro scale-factor noise (a recorded IMU's) the steady
    turn still learns the bias (measured 0.06 deg rms; 0.37 without the lag term)."""
    t, g, a, _, q = _recording(120.0, _turning, bias=BIAS)
    est = estimate_arrays(g, a, Gravity(), ZeroRate(), rate_hz=RATE, config=FilterConfig())
    inc = np.degrees(inclination_error(est.quaternion[0], q))[t > 20.0]
    assert np.sqrt(np.mean(inc**2)) < 0.15
    assert np.max(np.abs(np.degrees(est.bias[0, -1]) - BIAS)) < 0.02


@pytest.mark.parametrize("motion", [_turning, _wander], ids=["steady turn", "tumble"])
def test_the_default_sensor_noise_still_learns_the_bias(motion):
    """The default gravity variance (from the sensor: accelerometer noise and the gyro's angle
    random walk over the low-pass window, ``gravity_variance``) lowers the gain; the lag-aware
    filter still learns the bias to 0.02 deg/s on every axis.  Measured at seed 0
    (inclination rms after 20 s): steady turn 0.063 deg, tumble 0.150 deg (0.08 with the
    fixed variance: the price of a covariance that is consistent, tests/test_consistency.py)."""
    t, g, a, _, q = _recording(120.0, motion, bias=BIAS)
    est = estimate_arrays(g, a, Gravity(), ZeroRate(), rate_hz=RATE, config=CONFIG)
    inc = np.degrees(inclination_error(est.quaternion[0], q))[t > 20.0]
    print(f"inclination rms {np.sqrt(np.mean(inc**2)):.3f} deg, bias error "
          f"{np.max(np.abs(np.degrees(est.bias[0, -1]) - BIAS)):.4f} deg/s")
    assert np.max(np.abs(np.degrees(est.bias[0, -1]) - BIAS)) < 0.02
    assert np.sqrt(np.mean(inc**2)) < 0.2
