"""The accelerometer bias considered in the reported tilt covariance (issue 20, honest
covariance on real sensors: :mod:`dualarc.estimators.considered`)."""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest

from dualarc.attitude import quat_to_dcm
from dualarc.estimators import consistency as C
from dualarc.estimators.considered import add_tilt_variance, tilt_variance
from dualarc.estimators.filter import FilterConfig, estimate
from dualarc.estimators.models import GnssVelocity, Gravity, Magnetometer, ZeroRate

RUNS = 12


def _random_quaternions(n: int, rng: np.random.Generator) -> np.ndarray:
    q = rng.standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def test_the_considered_covariance_is_horizontal_in_the_navigation_frame_at_any_attitude():
    """``var (I - u u^T)`` in the body error state is ``var diag(1, 1, 0)`` in NED whatever
    the attitude (upside down and on its side included); the diagonal form is its diagonal."""
    rng = np.random.default_rng(3)
    q = np.concatenate([_random_quaternions(200, rng),
                        [[0.0, 1.0, 0.0, 0.0], [math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0]]])
    var = 2.5e-5
    P = np.zeros((q.shape[0], 6, 6))
    add_tilt_variance(q, P, var)
    R = quat_to_dcm(q)
    nav = R @ P[:, :3, :3] @ np.swapaxes(R, -1, -2)
    np.testing.assert_allclose(nav, np.broadcast_to(np.diag([var, var, 0.0]), nav.shape),
                               atol=1e-15)
    assert np.all(P[:, 3:, :] == 0.0) and np.all(P[:, :, 3:] == 0.0)  # the bias untouched
    d = np.zeros((q.shape[0], 6, 1))
    add_tilt_variance(q, d, var)
    np.testing.assert_allclose(d[..., 0], np.einsum("nii->ni", P), atol=1e-18)
    before = P.copy()
    add_tilt_variance(q, P, 0.0)
    assert np.array_equal(P, before)


def test_only_an_unestimated_bias_behind_an_accelerometer_tilt_is_considered():
    s, g = 0.1, 9.81
    assert tilt_variance((Gravity(), ZeroRate()), s, g) == pytest.approx((s / g) ** 2)
    assert tilt_variance((GnssVelocity(accel_bias=False), ZeroRate()), s, g) > 0.0
    # the bias states carry it in the filter's own covariance
    assert tilt_variance((GnssVelocity(), ZeroRate()), s, g) == 0.0
    # no tilt from the accelerometer (the gyro alone, the magnetometer's heading)
    assert tilt_variance((ZeroRate(), Magnetometer()), s, g) == 0.0
    assert tilt_variance((Gravity(),), 0.0, g) == 0.0


def test_the_result_says_what_it_considered_and_a_sensor_without_bias_adds_nothing():
    """An unspecified sensor gets the documented 0.1 m/s^2; a log that states its bias std
    (``metadata['accel_bias_std']``, or a sensor spec) gets its own; 0 adds nothing."""
    rng = np.random.default_rng(5)
    n = 2001
    gyro = rng.standard_normal((n, 3)) * 0.003
    accel = np.array([0.0, 0.0, -9.81]) + rng.standard_normal((n, 3)) * 0.02
    from dualarc.estimators.filter import estimate_arrays

    est = estimate_arrays(gyro, accel, rate_hz=100.0)
    rec = est.metadata["considered"]
    assert rec["accel_bias_sigma_m_s2"] == 0.1
    assert rec["tilt_sigma_rad"] == pytest.approx(0.1 / 9.80665)
    # level: the considered sigma sits on the body x and y axes (about north and east)
    assert est.std[0, -1, 0] >= 0.1 / 9.80665 and est.std[0, -1, 1] >= 0.1 / 9.80665
    own = estimate_arrays(gyro, accel, rate_hz=100.0, metadata={"accel_bias_std": 0.02})
    assert own.metadata["considered"]["accel_bias_sigma_m_s2"] == 0.02
    off = estimate_arrays(gyro, accel, rate_hz=100.0,
                          config=FilterConfig(accel_bias_sigma=0.0))
    assert off.metadata["considered"] is None
    np.testing.assert_array_equal(off.quaternion, est.quaternion)  # the filter itself unchanged
    np.testing.assert_array_equal(off.std[..., 3:], est.std[..., 3:])
    assert np.all(off.std[0, :, :2] < est.std[0, :, :2])
    # (s/g)^2 (1 - u_i^2) on each body axis: on the level sensor about x and y, not z
    np.testing.assert_allclose(est.std[0] ** 2 - off.std[0] ** 2,
                               np.pad((0.1 / 9.80665) ** 2 * (1.0 - _vertical(
                                   est.quaternion[0]) ** 2), ((0, 0), (0, 3))),
                               rtol=1e-6, atol=1e-14)


def _vertical(q: np.ndarray) -> np.ndarray:
    """Body components of the navigation vertical (N, 3)."""
    return quat_to_dcm(q)[:, 2, :]


@functools.cache
def _biased_flight(seed: int, bias_std: float, misalignment_std: float) -> tuple:
    """Calm level flight (30 s, 12 runs) sensed by the thesis sensors with an accelerometer
    bias of ``bias_std`` (m/s^2) and a misalignment of each sensing axis of
    ``misalignment_std`` (rad) per sensor, drawn per run, the plant and sensor streams of
    :func:`~dualarc.estimators.consistency.monte_carlo`."""
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.errors import get_preset
    from dualarc.sensors.simulate import measure

    spec = get_preset("thesis")
    spec = replace(spec, accelerometer=replace(spec.accelerometer, bias_std=bias_std,
                                               misalignment_std=misalignment_std))
    r_plant, r_sens, _ = np.random.default_rng(seed).spawn(3)
    traj = run_scenario(C.level_scenario(30.0), rng=r_plant, batch=RUNS)
    log = measure(traj, spec, r_sens)
    return (log, np.asarray(log.truth["quaternion"], dtype=float),
            np.asarray(log.truth["gyro_bias"], dtype=float))


@pytest.mark.parametrize("seed", range(1, 11))
@pytest.mark.parametrize("bias_std, misalignment_std", [(0.05, 0.0), (0.0, 0.005)])
def test_an_accelerometer_bias_or_misalignment_keeps_the_tilt_nees_in_its_band(
        seed, bias_std, misalignment_std):
    """Calm level flight, no aiding, the accelerometers biased by 0.05 m/s^2 each (per axis,
    drawn per run; behind the array's least-squares combination), or their axes misaligned
    by 0.005 rad (a misaligned axis reads g times its tilt: the spec's misalignment counts as
    a bias of ``g`` times it): the time-averaged tilt NEES inside its 99 % band on each of
    ten seeds with the error considered (measured over seeds 1-10: bias 1.38 - 2.55,
    misalignment 1.34 - 1.73 on seeds 1-3, against 0.82 - 3.80), above it without
    (``accel_bias_sigma=0``: the filter's own covariance, blind to a tilt error the
    accelerometer sets)."""
    flight = _biased_flight(seed, bias_std, misalignment_std)
    kw = dict(rng=np.random.default_rng(seed), log=flight, runs=RUNS, models="none")
    considered = C.monte_carlo(**kw).summary()["tilt"]
    _, hi = C.band(2, RUNS)
    assert considered["inside"], considered
    blind = C.monte_carlo(**kw, config=FilterConfig(accel_bias_sigma=0.0)).summary()["tilt"]
    assert blind["nees"] > hi, blind


def _broad(name: str):
    from test_readers import _broad as read

    return read(name)


@pytest.mark.parametrize("trial", ["02", "15"])
def test_on_real_trials_the_reported_tilt_sigma_bounds_the_error(trial):
    """Against BROAD's optical reference (from 10 s on) the inclination error exceeds 3 of the
    reported tilt sigmas (the larger of the north-east covariance's) on fewer than 1 % of the
    samples, forward and smoothed (a consistent 2-dof Gaussian: at most exp(-4.5), 1.1 %);
    with the filter's own covariance alone (no bias considered) on over 30 %: the
    over-confidence this removes."""
    from dualarc.estimators.smoother import smooth
    from dualarc.readers import inclination_error

    log = _broad(trial)

    def beyond(est) -> float:
        sigma = est.tilt_sigma()
        err = inclination_error(est.quaternion[0], log.reference_quaternion[0])
        k = np.isfinite(err) & (est.time >= est.time[0] + 10.0)
        return float(np.mean(err[k] > 3.0 * sigma[k]))

    causal = estimate(log, covariance="full")
    assert causal.metadata["considered"]["accel_bias_sigma_m_s2"] == 0.1
    assert beyond(causal) < 0.01
    assert beyond(smooth(log)) < 0.01
    blind = estimate(log, covariance="full", config=FilterConfig(accel_bias_sigma=0.0))
    assert beyond(blind) > 0.30


def test_the_chunked_path_reports_the_considered_covariance_of_one_run(tmp_path):
    """``estimate_to_disk`` (chunks of 700 samples) writes the sigmas and covariances that
    ``estimate`` returns, the considered tilt variance in them, and says so in its metadata
    (the streaming filter against ``estimate`` on BROAD 02: ``tests/test_streaming.py``)."""
    from dualarc.estimators.filter import estimate_to_disk
    from dualarc.sensors.log import SensorLog

    rng = np.random.default_rng(8)
    n = 3000
    t = np.arange(n) / 100.0
    gyro = 0.3 * np.stack([np.sin(0.5 * t), np.cos(0.3 * t), 0.2 * np.sin(0.1 * t)], -1)
    gyro += rng.standard_normal((n, 3)) * 0.003
    accel = np.array([0.0, 0.0, -9.81]) + rng.standard_normal((n, 3)) * 0.02
    log = SensorLog.from_arrays(gyro, accel, rate_hz=100.0)
    est = estimate(log, covariance="full")
    meta = estimate_to_disk(log, tmp_path / "est", chunk=700, dtypes="full",
                            keep=("covariance",))
    assert meta["considered"] == est.metadata["considered"]
    np.testing.assert_array_equal(np.load(tmp_path / "est" / "std.npy"), est.std)
    np.testing.assert_array_equal(np.load(tmp_path / "est" / "covariance.npy"),
                                  est.covariance)
    own = estimate(log, covariance="full", config=FilterConfig(accel_bias_sigma=0.0))
    assert np.all(est.std[0, :, :2] > own.std[0, :, :2])


def test_the_estimate_gives_its_covariance_about_the_navigation_axes_and_its_tilt_sigma():
    """``navigation_covariance`` is ``R P_aa R^T``; ``tilt_sigma`` the larger std of its
    north-east block (on a level run: the larger of the body x and y sigmas); both need the
    full covariance and say so."""
    from dualarc.sensors.log import SensorLog

    rng = np.random.default_rng(2)
    n = 1001
    gyro = rng.standard_normal((n, 3)) * 0.003
    accel = np.array([0.0, 0.0, -9.81]) + rng.standard_normal((n, 3)) * 0.02
    log = SensorLog.from_arrays(gyro, accel, rate_hz=100.0)
    est = estimate(log, covariance="full")
    P = est.navigation_covariance()
    R = quat_to_dcm(est.quaternion[0])
    np.testing.assert_allclose(P, R @ est.covariance[0, :, :3, :3] @ np.swapaxes(R, 1, 2))
    np.testing.assert_allclose(est.tilt_sigma(), np.max(est.std[0, :, :2], axis=-1),
                               rtol=2e-3)
    with pytest.raises(ValueError, match="covariance='full'"):
        estimate(log).tilt_sigma()


@pytest.mark.parametrize("value", [-0.1, float("nan"), "0.1 m/s^2", 98.1])
def test_a_log_s_stated_accelerometer_bias_is_checked(value):
    from dualarc.estimators.filter import estimate_arrays

    gyro = np.zeros((300, 3))
    accel = np.tile([0.0, 0.0, -9.81], (300, 1))
    with pytest.raises(ValueError, match=r"metadata\['accel_bias_std'\].*got"):
        estimate_arrays(gyro, accel, rate_hz=100.0, metadata={"accel_bias_std": value})
