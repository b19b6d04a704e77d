"""The magnetometer's delay against the gyro, found from the log
(:mod:`dualarc.sensors.timing`), and the magnetometer model that reads its field that much
later (``Magnetometer.delay``); an in-log reference attitude's clock against the gyro's
(``reference_delay``, ``aligned_reference``).

Synthetic recordings of ``tests/test_magnetometer.py`` (instantaneous gyro samples, the
attitude propagated trapezoidally, white noise on every sensor) with the magnetometer's
samples held back by whole samples.
"""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.filter import FilterConfig, default_models, estimate
from dualarc.estimators.models import Magnetometer
from dualarc.sensors import timing
from dualarc.sensors.log import SensorLog
from dualarc.sensors.timing import delayed_rows, magnetometer_delay
from test_magnetometer import RATE, _heading_dev, _recording, _turning

CFG = FilterConfig(scale_factor=0.002, gyro_sample="instantaneous")


def _shake(t):
    """A hand shaking the sensor: rates of about 1 rad/s changing at 0.5-0.7 Hz (the
    angular acceleration is what makes a delay visible)."""
    return np.stack([1.2 * np.sin(2 * np.pi * 0.7 * t), 0.9 * np.sin(2 * np.pi * 0.5 * t + 1),
                     1.0 * np.sin(2 * np.pi * 0.6 * t + 2)], axis=-1)


def _late(mag: np.ndarray, samples: int) -> np.ndarray:
    """The field read ``samples`` late: sample k holds the reading of k - samples."""
    if samples == 0:
        return mag
    return np.vstack([np.full((samples, 3), np.nan), mag[:-samples]])


@pytest.mark.parametrize("late", [1, 3])
def test_a_late_magnetometer_is_found_to_a_tenth_of_a_sample(late):
    for seed in (0, 1):
        _, g, _, m, _ = _recording(60.0, _shake, seed=seed)
        delay, z = magnetometer_delay(g, _late(m, late), 1.0 / RATE, interval_mean=False)
        assert abs(delay - late) < 0.1 and z > 10.0, (seed, delay, z)


def test_no_delay_and_an_unobservable_delay_are_zero():
    """No delay: 0 (the best lag's gain over none is noise, under 5 standard errors).  A
    constant rate (the 23 deg/s turn about the vertical) makes every delay fit alike, the
    delay then a constant heading offset: 0 too, even with the field 3 samples late."""
    for seed in (0, 1, 2):
        _, g, _, m, _ = _recording(60.0, _shake, seed=seed)
        assert magnetometer_delay(g, m, 1.0 / RATE, interval_mean=False)[0] == 0.0
        _, g, _, m, _ = _recording(60.0, _turning, seed=seed)
        assert magnetometer_delay(g, _late(m, 3), 1.0 / RATE, interval_mean=False)[0] == 0.0


def test_the_gyro_sample_convention_sets_where_no_delay_is():
    """Interval means (sample k the mean rate over the interval ending at k) put the gyro's
    rotation half a sample earlier than instantaneous samples (the trapezoid of the
    interval's ends) do: the same readings, taken as interval means, fit half a sample
    more."""
    _, g, _, m, _ = _recording(60.0, _shake, seed=0)
    inst = magnetometer_delay(g, _late(m, 3), 1.0 / RATE, interval_mean=False)[0]
    mean = magnetometer_delay(g, _late(m, 3), 1.0 / RATE, interval_mean=True)[0]
    assert mean - inst == pytest.approx(0.5, abs=0.1)


def test_bad_arguments_are_named():
    g = np.zeros((100, 3))
    with pytest.raises(ValueError, match="'gyro' and 'mag' must have the same shape"):
        magnetometer_delay(g, np.zeros((99, 3)), 0.01)
    with pytest.raises(ValueError, match="'dt'"):
        magnetometer_delay(g, g, -0.01)
    with pytest.raises(ValueError, match=r"Magnetometer\.delay"):
        Magnetometer(delay=2.0)
    with pytest.raises(ValueError, match=r"Magnetometer\.delay"):
        Magnetometer(delay="late")


def test_delayed_rows_read_later_and_interpolate():
    v = np.arange(30.0).reshape(10, 3)
    np.testing.assert_array_equal(delayed_rows(v, 0, 10, 0.0), v)
    out = delayed_rows(v, 5, 5, 2.0)
    np.testing.assert_array_equal(out[:3], v[7:10])
    assert np.all(np.isnan(out[3:]))  # past the log's end
    np.testing.assert_allclose(delayed_rows(v, 0, 3, 0.5), 0.5 * (v[0:3] + v[1:4]))
    assert np.all(np.isnan(delayed_rows(v, 0, 2, -1.0)[0]))  # before its start


def test_the_filter_reads_a_late_field_later():
    """A shaken sensor whose magnetometer is 30 ms late: with ``delay="auto"`` (the default)
    the filter finds the delay, says so in its label, and its heading error is within 2 % of
    the heading error on the same log read on time; read as it comes (``delay=0``) it is
    worse by more than 4 % (when written: 1.182 on time, 1.184 found, 1.256 deg as read; the
    magnetometer's heading weighs little against the gyro's here, as its ``heading_std``
    says)."""
    t, g, a, m, q = _recording(60.0, _shake, seed=0)
    meta = {"gyro_noise_std": 0.003, "accel_noise_std": 0.02}

    def heading_rms(mag, magnetometer):
        log = SensorLog.from_arrays(g, a, time=t, magnetometer=mag, metadata=meta)
        models = tuple(x for x in default_models(log) if not isinstance(x, Magnetometer))
        est = estimate(log, *models, magnetometer, config=CFG)
        return float(np.sqrt(np.mean(_heading_dev(est, q)[t > 10.0] ** 2))), est.label

    on_time, _ = heading_rms(m, Magnetometer())
    found, label = heading_rms(_late(m, 3), Magnetometer())
    as_read, label0 = heading_rms(_late(m, 3), Magnetometer(delay=0.0))
    found_ms = float(label.split("its samples ")[1].split(" ms behind the gyro: found")[0])
    assert found_ms == pytest.approx(30.0, abs=1.0)
    assert "behind the gyro" not in label0
    assert found < 1.02 * on_time and as_read > 1.04 * on_time, (on_time, found, as_read)


def test_the_smoother_turns_the_delay_round_for_its_backward_pass():
    """The reversed log's magnetometer is early by what the forward one is late: the backward
    pass's model gets the forward delay negated, not a fit of its own."""
    from dualarc.estimators.filter import prepare
    from dualarc.estimators.smoother import _backward_models, reversed_log

    t, g, a, m, _ = _recording(60.0, _shake, seed=0)
    log = SensorLog.from_arrays(g, a, time=t, magnetometer=_late(m, 3))
    plan = prepare(log, config=CFG)
    models_b, _ = _backward_models(plan.models, reversed_log(log, "instantaneous"),
                                   plan.inputs)
    (mag_b,) = [x for x in models_b if isinstance(x, Magnetometer)]
    assert mag_b.delay == pytest.approx((-0.03,), abs=1e-3)


def test_the_streaming_filter_takes_the_field_as_it_comes():
    from dualarc.estimators.streaming import StreamingFilter

    with pytest.raises(ValueError, match=r"Magnetometer\(delay=\.\.\.\)"):
        StreamingFilter(rate_hz=RATE, models=(Magnetometer(delay=0.01),))


def test_the_shared_real_trials_magnetometer_is_late():
    """BROAD's IMU (real MEMS, interval-mean gyro samples at 285.7 Hz): its magnetometer is
    found 3.3-4.0 samples (12-14 ms) late on both shared trials, far beyond the fit's noise
    (z over 5)."""
    from dualarc.readers import heading_rmse
    from test_readers import _broad

    for trial in ("02", "15"):
        log = _broad(trial)
        delay, z = magnetometer_delay(log.gyro[0], log.magnetometer[0], log.dt)
        assert 3.3 < delay < 4.0 and z > 5.0, (trial, delay, z)
        if trial == "02":
            # the causal heading with the delay found, and with the field read as it comes
            # (when written: 0.542 against 0.639 deg)
            models = tuple(x for x in default_models(log) if not isinstance(x, Magnetometer))
            found = heading_rmse(estimate(log), log)[0]
            as_read = heading_rmse(estimate(log, *models, Magnetometer(delay=0.0)), log)[0]
            assert found < 0.9 * as_read


def test_a_long_log_in_chunks_reads_the_late_field_as_one_run_does(tmp_path):
    """``estimate_to_disk`` prepares the field slice by slice: each slice reads its rows the
    run's delay later (into the next slice's), the delay fitted once per run, so the
    chunked estimate is the one-shot estimate to the last bit."""
    from dualarc.estimators.filter import estimate_to_disk

    t, g, a, m, _ = _recording(30.0, _shake, seed=1)
    log = SensorLog.from_arrays(g, a, time=t, magnetometer=_late(m, 3))
    est = estimate(log, config=CFG)
    assert "ms behind the gyro: found in the log" in est.label
    estimate_to_disk(log, tmp_path / "est", config=CFG, chunk=777)
    np.testing.assert_array_equal(np.load(tmp_path / "est" / "quaternion.npy"),
                                  est.quaternion)


def test_a_field_given_on_some_rows_only_keeps_its_rows_when_delayed():
    """A magnetometer sampled slower than the log, NaN between its samples: a delay moves its
    rows (the nearer finite neighbour within half a sample) instead of interpolating every
    row with a NaN neighbour away."""
    v = np.arange(30.0).reshape(10, 3)
    sparse = v.copy()
    sparse[1::2] = np.nan
    out = delayed_rows(sparse, 0, 10, 0.4)
    np.testing.assert_array_equal(out[0::2], v[0::2])
    assert np.all(np.isnan(out[1::2]))
    out = delayed_rows(sparse, 0, 10, 1.0)
    np.testing.assert_array_equal(out[1:8:2], v[2:9:2])
    assert np.isfinite(out).all(axis=1).sum() == 4  # the last sample moved past the log's end


# ------------------------------------------------------------- a reference's clock (BROAD's)
FINE = 40  # integration steps per sample of the synthetic truth


def _clocked(seconds: float, early: float, noise: float = 0.005, seed: int = 0):
    """(gyro (N, 3), reference (N, 4), dt): the hand's shake integrated finely; gyro sample k
    the mean rate over the interval ending at k (the rotation between the two samples), with
    white noise; reference sample k the attitude ``early`` samples later than k (a
    reference whose clock runs ``early`` samples ahead)."""
    from dualarc.attitude import quat_conjugate, quat_multiply, quat_to_rotvec, rotvec_to_quat

    dt = 1.0 / RATE
    n = int(seconds * RATE)
    pad = 3 * FINE
    t = (np.arange((n + 6) * FINE) - pad) * dt / FINE
    steps = rotvec_to_quat(_shake(t) * dt / FINE)
    q = np.empty_like(steps)
    acc = np.array([1.0, 0.0, 0.0, 0.0])
    for i, s in enumerate(steps):
        acc = quat_multiply(acc, s)
        q[i] = acc / np.linalg.norm(acc)
    at = pad + np.arange(n) * FINE
    ref = q[at + round(early * FINE)]
    gyro = quat_to_rotvec(quat_multiply(quat_conjugate(q[at - FINE]), q[at])) / dt
    gyro += noise * np.random.default_rng(seed).standard_normal(gyro.shape)
    return gyro, ref, dt


@pytest.mark.parametrize("early", [0.6, -1.3, 0.0])
def test_a_reference_clock_offset_is_found_from_the_rates_alone(early):
    """The reference's delay against the gyro (its rates read off consecutive attitudes) to
    a fiftieth of a sample: -0.6 for a reference 0.6 samples early, +1.3 for one that late;
    none found (0) where the clocks agree."""
    from dualarc.sensors.timing import reference_delay

    gyro, ref, dt = _clocked(30.0, early)
    delay, z = reference_delay(gyro, ref, dt)
    if early == 0.0:
        assert delay == 0.0 or abs(delay) < 0.02, (delay, z)
    else:
        assert delay == pytest.approx(-early, abs=0.02) and z > 10.0, (delay, z)


def test_the_aligned_reference_reads_the_reference_at_the_gyro_s_times():
    """Read ``delay`` samples later (earlier for a negative one), the reference of a clock
    0.6 samples early is the attitude at the gyro's times to the interpolation's error
    (under 2 % of the offset's); a delay of 0 gives it back unchanged, its missing rows kept;
    rows read next to a missing one, or beyond the ends, are NaN."""
    from dualarc.readers import inclination_error
    from dualarc.sensors.timing import aligned_reference, reference_delay

    _, truth, _ = _clocked(20.0, 0.0, noise=0.0)
    gyro, ref, dt = _clocked(20.0, 0.6, noise=0.0)
    delay = reference_delay(gyro, ref, dt)[0]
    aligned = aligned_reference(ref, delay)
    raw = np.degrees(inclination_error(truth, ref))
    err = np.degrees(inclination_error(truth, aligned))
    assert np.nanmax(err) < 0.02 * np.nanmax(raw)
    # read 0.6 samples earlier: the first row lies before the log, the last inside it
    assert np.isnan(aligned[0]).all() and np.isfinite(aligned[-1]).all()
    gap = ref.copy()
    gap[100:103] = np.nan
    same = aligned_reference(gap, 0.0)
    assert np.array_equal(same, gap, equal_nan=True)
    assert np.isnan(aligned_reference(gap, -0.5)[100:104]).all()


def test_reference_delay_arguments_are_checked_and_a_still_log_finds_none():
    from dualarc.sensors.timing import aligned_reference, reference_delay

    gyro, ref, dt = _clocked(5.0, 0.0)
    with pytest.raises(ValueError, match="'reference_quaternion' must be"):
        reference_delay(gyro, ref[:-1], dt)
    with pytest.raises(ValueError, match="'dt'"):
        reference_delay(gyro, ref, -dt)
    with pytest.raises(ValueError, match="'delay'"):
        aligned_reference(ref, float("nan"))
    still = np.tile([1.0, 0.0, 0.0, 0.0], (gyro.shape[0], 1))
    assert reference_delay(np.zeros_like(gyro), still, dt) == (0.0, 0.0)


def test_the_shared_real_trials_reference_is_early_and_scored_aligned_is_closer():
    """BROAD's optical reference runs 0.5-0.7 samples (about 2 ms) ahead of the IMU on both
    shared trials (z over 5); scored against it aligned, the filter's inclination RMSE falls
    and its error stays within 3 reported sigmas on the 1.1 % a consistent 2-dof error
    allows."""
    from dualarc.readers import inclination_error
    from dualarc.sensors.timing import aligned_reference, reference_delay
    from test_readers import _broad

    for trial in ("02", "15"):
        log = _broad(trial)
        ref = log.reference_quaternion[0]
        delay, z = reference_delay(log.gyro[0], ref, log.dt)
        assert -0.7 < delay < -0.5 and z > 5.0, (trial, delay, z)
        est = estimate(log, covariance="full")
        k = est.time >= est.time[0] + 10.0
        sigma = est.tilt_sigma()
        raw = inclination_error(est.quaternion[0], ref)
        aligned = inclination_error(est.quaternion[0], aligned_reference(ref, delay))
        ok, ka = k & np.isfinite(raw), k & np.isfinite(aligned)
        assert np.sqrt(np.mean(aligned[ka] ** 2)) < 0.95 * np.sqrt(np.mean(raw[ok] ** 2))
        assert np.mean(aligned[ka] > 3.0 * sigma[ka]) < 0.011


def test_the_metrics_name_the_reference_s_clock_and_score_against_it_aligned():
    """``attitude_metrics`` (what ``dualarc estimate`` prints and writes) gives the reference's
    delay against the gyro and the inclination RMSE against the reference aligned, beside
    the one against it as recorded; a reference on the IMU's clock: delay 0, no aligned
    score; a log without a gyro (the chunked estimate's view): neither key."""
    from types import SimpleNamespace

    from dualarc.readers import attitude_metrics
    from test_readers import _broad

    log = _broad("02")
    m = attitude_metrics(estimate(log), log)
    assert -0.7 < m["reference_delay_samples"] < -0.5
    assert m["inclination_rmse_aligned_deg"] < 0.95 * m["inclination_rmse_deg"]
    gyro, ref, dt = _clocked(20.0, 0.0, noise=0.0)
    acc = np.tile([0.0, 0.0, -9.80665], (gyro.shape[0], 1))
    synth = SensorLog.from_arrays(gyro, acc, rate_hz=1.0 / dt, reference_quaternion=ref)
    m = attitude_metrics(SimpleNamespace(quaternion=ref[None], label="truth"), synth)
    assert m["reference_delay_samples"] == 0.0 and m["inclination_rmse_aligned_deg"] is None
    view = SimpleNamespace(reference_quaternion=ref[None], truth={}, metadata={}, n_runs=1,
                           n_samples=ref.shape[0], time=synth.time, sample_rate=1.0 / dt)
    m = attitude_metrics(SimpleNamespace(quaternion=ref[None], label="truth"), view)
    assert "reference_delay_samples" not in m and m["inclination_rmse_deg"] < 1e-12


@pytest.mark.parametrize("second", [(500, 3), (3,)])
def test_the_fits_cross_product_is_numpys_to_the_last_bit(second):
    """The delay fit's own cross product (faster than ``np.cross`` on its rows) gives
    numpy's values exactly, for rows by rows and rows by one vector: the fitted delays of a
    log do not depend on which of the two computed them."""
    rng = np.random.default_rng(7)
    a, b = rng.standard_normal((500, 3)), rng.standard_normal(second)
    assert np.array_equal(timing._cross(a, b), np.cross(a, b))
