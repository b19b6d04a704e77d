"""The measurement models' shared signal statistics (``estimators/models/signals.py``): the
running mean of a positive quantity, the high-passed power of a signal beyond its own white
noise, and what the air-data models and the rest detector take from them."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.models import signals as S
from dualarc.estimators.models.gravity import gyro_through_airspeed
from dualarc.estimators.models.zero_rate import ZeroRate

DT = 0.01


def _transient(n: int = 3000) -> np.ndarray:
    """A positive series with one large burst (the squared high-passed air data of a roll-in)."""
    x = np.full((1, n, 1), 0.8)
    x[0, 500:700, 0] = 100.0
    return x


def test_running_mean_of_a_positive_series_never_undershoots():
    """After a burst the second-order low-pass swings below zero (the reason for the running
    mean); the running mean stays between the series' least and greatest values."""
    x = _transient()
    lp = S.lowpass(x, 2.0, DT)
    rm = S.running_mean(x, 2.0, DT)
    assert lp.min() < 0.0  # the negative lobe: what a variance must not use
    assert rm.min() >= 0.8 - 1e-12
    assert rm.max() <= 100.0 + 1e-9


def test_running_mean_starts_as_the_plain_mean_then_forgets_with_its_time_constant():
    rng = np.random.default_rng(3)
    x = rng.normal(5.0, 1.0, (1, 400, 1))
    rm = S.running_mean(x, 2.0, DT)
    k = 150  # fewer samples than the window (2 s): the mean of those so far
    assert rm[0, k - 1, 0] == pytest.approx(np.mean(x[0, :k, 0]), rel=1e-12)
    step = np.concatenate([np.zeros((1, 1000, 1)), np.ones((1, 1000, 1))], axis=1)
    out = S.running_mean(step, 2.0, DT)
    # 2 s (200 samples) after the step: 1 - exp(-1) of the way
    assert out[0, 1199, 0] == pytest.approx(1.0 - np.exp(-1.0), abs=2e-3)


def test_running_mean_slice_by_slice_equals_one_call_and_holds_nan_samples():
    rng = np.random.default_rng(4)
    x = rng.random((2, 1000, 3))
    x[0, :40] = np.nan  # not started yet
    x[1, 500:520, 1] = np.nan  # a gap: the last input held
    whole = S.running_mean(x, 1.5, DT)
    state = S.running_mean_state(2, 3)
    parts = np.concatenate([S.running_mean(x[:, a:a + 333], 1.5, DT, state=state)
                            for a in range(0, 1000, 333)], axis=1)
    np.testing.assert_array_equal(parts, whole)
    assert np.all(np.isnan(whole[0, :40])) and np.all(np.isfinite(whole[0, 40:]))
    filled = x.copy()
    filled[1, 500:520, 1] = x[1, 499, 1]
    np.testing.assert_array_equal(S.running_mean(filled, 1.5, DT)[1], whole[1])


def test_running_mean_refuses_a_wrong_state_and_tau():
    with pytest.raises(ValueError, match="argument 'state' must have shape"):
        S.running_mean(np.zeros((1, 5, 1)), 1.0, DT, state=np.zeros((1, 1, 2)))
    with pytest.raises(ValueError, match="tau"):
        S.running_mean(np.zeros((1, 5, 1)), 0.0, DT)


def test_highpass_power_reads_white_noise_as_no_excess_and_gusts_as_excess():
    """Noise alone: ``total`` above ``floor`` on under 1 % of the samples (about 0.1 %
    expected); a 1 m/s gust-like wander on top of the same noise: above on most samples."""
    rng = np.random.default_rng(5)
    n = 20000
    noise = rng.normal(0.0, [0.5, 0.54, 0.54], (8, n, 3))
    v = np.array([154.0, 0.0, 8.0]) + noise
    total, floor = S.highpass_power(v, 2.0, DT, {})
    assert np.mean(total > floor) < 0.01
    t = np.arange(n) * DT
    gust = np.sin(2 * np.pi * 0.4 * t)[None, :, None] * np.array([1.0, 1.0, 1.0])
    total_g, floor_g = S.highpass_power(v + gust, 2.0, DT, {})
    assert np.mean(total_g[:, 1000:] > floor_g[:, 1000:]) > 0.9


def test_highpass_power_slice_by_slice_equals_one_call():
    rng = np.random.default_rng(6)
    v = 100.0 + rng.normal(0.0, 0.5, (2, 2000, 3))
    whole = S.highpass_power(v, 2.0, DT, {})
    state: dict = {}
    parts = [S.highpass_power(v[:, a:a + 700], 2.0, DT, state) for a in range(0, 2000, 700)]
    # the first slice sets the low-pass's start from its own head; whole and sliced agree
    # when that head lies inside the first slice (700 >= tau / dt samples)
    for i in range(2):
        np.testing.assert_array_equal(np.concatenate([p[i] for p in parts], axis=1), whole[i])


def test_lowpass_state_at_starts_the_filter_steady():
    u = np.array([[3.0, -2.0]])
    out = S.lowpass(np.broadcast_to(u[:, None, :], (1, 50, 2)).copy(), 2.0, DT,
                    state=S.lowpass_state_at(u, 2.0, DT))
    np.testing.assert_allclose(out, np.broadcast_to(u[:, None, :], (1, 50, 2)), rtol=1e-12)


def test_the_gyro_noise_through_the_airspeed_is_perpendicular_to_it():
    """``sigma_v^2 / dt (|V|^2 I - V V^T)``: nothing along the velocity, ``(sigma V)^2`` per
    sample across it."""
    from dualarc.estimators.filter_core import C_SV2, CONFIG

    cfg = CONFIG.vector()
    cfg[C_SV2] = 4.57e-7
    v = np.array([154.0, 0.0, 0.0])
    rm = np.zeros((3, 3))
    gyro_through_airspeed(cfg, v, 1.0, DT, rm)
    assert rm[0, 0] == pytest.approx(0.0, abs=1e-15)
    assert rm[1, 1] == pytest.approx(4.57e-7 / DT * 154.0**2)
    assert rm[2, 2] == pytest.approx(rm[1, 1])
    np.testing.assert_allclose(rm, rm.T)


def _air_log(gusty: bool, seed: int):
    from dualarc.estimators import consistency as C
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(seed)
    traj = run_scenario(C.level_scenario(20.0), turbulence="light" if gusty else None,
                        rng=rng, batch=2)
    return measure(traj, "thesis", rng)


def test_rest_needs_steady_air_data():
    """An aircraft in light turbulence can read a steady gyro and accelerometer for a second
    or two; its air data show the gusts, so no rest is taken where they do (on a held-out
    seed of a light-turbulence turn a 0.3 s "rest" made the bias NEES 39 in one run).  In calm
    air the air data read their noise only, and rest is taken as without the test."""
    from dualarc.estimators.filter import prepare
    from dualarc.estimators.models.zero_rate import COL_REST

    calm = _air_log(False, 1)
    with_test = prepare(calm, ZeroRate()).inputs.get(COL_REST) > 0
    without = prepare(calm, ZeroRate(air_tau=0.0)).inputs.get(COL_REST) > 0
    assert without.mean() > 0.5
    np.testing.assert_array_equal(with_test, without)
    gusty = _air_log(True, 2)
    steady = ZeroRate().air_steady(gusty, prepare(gusty, ZeroRate(air_tau=0.0)).inputs)
    assert steady[:, 500:].mean() < 0.2


def test_the_rest_test_on_air_data_refuses_a_negative_time_constant():
    with pytest.raises(ValueError, match="argument 'air_tau' must be a finite non-negative"):
        ZeroRate(air_tau=-1.0)
    assert ZeroRate(air_tau=0.0).air_tau == 0.0  # 0: the test is off


def test_zero_rate_onset_settings_are_checked():
    """``ZeroRate``'s onset test: a window in seconds (0: off) and a false-alarm
    probability in (0, 1), each refused by name otherwise."""
    with pytest.raises(ValueError, match="argument 'onset_window' must be a finite non-negative"):
        ZeroRate(onset_window=-0.1)
    for p in (0.0, 1.0, float("nan")):
        with pytest.raises(ValueError, match="argument 'onset_false_alarm' must be a probability"):
            ZeroRate(onset_false_alarm=p)
    assert ZeroRate(onset_window=0.0).onset_window == 0.0  # 0: the test is off
