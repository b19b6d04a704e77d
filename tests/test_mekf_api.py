"""The defects of the original MEKF API named by the estimation issue, each with its test:
``adaptive`` honoured as given, the streaming GNSS filter using the local gravity, per-axis
initial variances, a reachable ``slope_window``."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.mekf import Mekf, MekfParameters, estimate, gravity_observation
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.errors import get_preset
from dualarc.sensors.simulate import measure
from dualarc.units import DEG


@pytest.fixture(scope="module")
def log():
    rng = np.random.default_rng(42)
    traj = run_scenario("phase3", turbulence=True, rng=rng, batch=1)
    return measure(traj, "thesis", rng)


def test_adaptive_is_used_as_given_in_reference_mode(log):
    _, _, r_default, _ = gravity_observation(log, acceleration="reference")
    _, _, r_one, _ = gravity_observation(log, acceleration="reference", adaptive=1.0)
    assert np.all(r_default == 0.0)  # the mode's default: a known acceleration, no inflation
    assert np.any(r_one > 0.0)  # an explicit 1.0 is no longer turned into 0
    _, _, r_none_default, _ = gravity_observation(log)
    _, _, r_none_one, _ = gravity_observation(log, adaptive=1.0)
    np.testing.assert_array_equal(r_none_default, r_none_one)
    with pytest.raises(ValueError, match="adaptive"):
        gravity_observation(log, adaptive=-1.0)


def test_slope_window_reaches_the_air_data_derivative(log):
    y5, *_ = gravity_observation(log, acceleration="air-data", slope_window=5)
    y50, *_ = gravity_observation(log, acceleration="air-data", slope_window=50)
    assert not np.allclose(y5, y50)
    a = estimate(log, source="gravity", acceleration="air-data", slope_window=5)
    b = estimate(log, source="gravity", acceleration="air-data", slope_window=50)
    assert not np.allclose(a.quaternion, b.quaternion)
    with pytest.raises(ValueError, match="slope_window"):
        gravity_observation(log, acceleration="air-data", slope_window=1)


def test_per_axis_initial_variances():
    p = MekfParameters(sigma_v=1e-3, sigma_u=1e-6, p0_attitude=((1 * DEG) ** 2,
                                                                (2 * DEG) ** 2,
                                                                (30 * DEG) ** 2))
    flt = Mekf(p)
    np.testing.assert_allclose(np.diag(flt.P)[:3], np.array([1.0, 2.0, 30.0]) ** 2 * DEG**2)
    with pytest.raises(ValueError, match="p0_attitude"):
        MekfParameters(sigma_v=1e-3, sigma_u=1e-6, p0_attitude=(1.0, 2.0))
    with pytest.raises(ValueError, match=r"p0_bias\[1\]"):
        MekfParameters(sigma_v=1e-3, sigma_u=1e-6, p0_bias=(1.0, -2.0, 1.0))


def test_streaming_gnss_filter_uses_the_local_gravity(log):
    g = 9.7615
    params = MekfParameters.from_spec(get_preset("thesis"), log.dt)
    est = estimate(log, source="gnss", params=params, gravity=g, gate=None,
                   initial=log.truth["quaternion"][:, 0], covariance="full")
    from dualarc.estimators.mekf import specific_force_lsq

    f, _ = specific_force_lsq(log)
    first = int(np.argmax(np.all(np.isfinite(log.gnss_velocity[0]), axis=-1)))
    flt = Mekf(params, initial=log.truth["quaternion"][0, 0], gnss=True, gate=None,
               gravity=g, velocity0=log.gnss_velocity[0, first],
               gnss_std=log.metadata["gnss_velocity_std"], dt_nominal=log.dt)
    for k in range(log.n_samples):
        dt = log.time[k] - log.time[k - 1] if k else 0.0
        v = log.gnss_velocity[0, k]
        out = flt.step(log.gyro[0, k], dt, velocity=v if np.all(np.isfinite(v)) else None,
                       specific_force=f[0, k])
    np.testing.assert_allclose(out["quaternion"], est.quaternion[0, -1], atol=1e-12)
    np.testing.assert_allclose(out["velocity"], est.velocity[0, -1], atol=1e-9)
    # with standard gravity the two would drift apart by 0.045 m/s^2 of vertical acceleration
    flt0 = Mekf(params, initial=log.truth["quaternion"][0, 0], gnss=True, gate=None,
                velocity0=log.gnss_velocity[0, first])
    assert not np.allclose(flt0._g, flt._g)
