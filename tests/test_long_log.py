"""Long logs in bounded memory: ``estimate_to_disk`` prepares the models' inputs chunk by chunk,
every causal state (low-passes, the rest and turn detectors, the manoeuvre hold-off, the
input screening) carried across chunks, and gives the numbers of the one-shot ``estimate``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dualarc.attitude import quat_rotate
from dualarc.estimators import filter_core as L
from dualarc.estimators.filter import estimate, estimate_to_disk
from dualarc.estimators.models import (
    AirData,
    CoordinatedTurn,
    GnssVelocity,
    Gravity,
    Magnetometer,
    ZeroRate,
    lowpass,
    lowpass_state,
    rest_detection,
    rest_state,
)
from dualarc.estimators.models.gnss import F_VEL_USED
from dualarc.estimators.models.magnetometer import F_MAG_USED
from dualarc.estimators.models.turn import F_TURN
from dualarc.estimators.models.zero_rate import F_REST
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.log import SensorLog
from dualarc.sensors.simulate import measure

RATE = 100.0
REST = 400  # samples of rest before the turn scenario
CHUNK = 333  # splits the rest episode (150-400) and the turn episodes


@pytest.fixture(scope="module")
def long_log():
    """4 s at rest, then the plant's 100 s 60 deg banked turn (calm): one IMU, a
    magnetometer, GNSS velocity at 10 Hz (none at rest), air data; a frozen gyro stretch and
    an accelerometer spike across chunk boundaries."""
    rng = np.random.default_rng(20261216)
    traj = run_scenario("turn60", turbulence=None, rng=rng, batch=1)
    src = measure(traj, "thesis", rng)
    gyro, acc = src.gyro[0], src.accel[0]
    q = src.truth["quaternion"][0]
    rest_g = src.truth["gyro_bias"][0, :1] + 0.002 * rng.standard_normal((REST, 3))
    rest_a = src.truth["specific_force"][0, :1] + 0.03 * rng.standard_normal((REST, 3))
    g = np.concatenate([rest_g, gyro])
    a = np.concatenate([rest_a, acc])
    n = g.shape[0]
    g[2990:3030] = g[2990]  # frozen for 0.4 s across the boundary at 2997
    a[1998] += 80.0  # a spike next to the boundary at 1998
    qq = np.concatenate([np.repeat(q[:1], REST, axis=0), q])
    q_inv = qq * np.array([1.0, -1.0, -1.0, -1.0])
    mag = quat_rotate(q_inv, np.array([20.0, 1.0, 45.0])) + 0.3 * rng.standard_normal((n, 3))
    vel = np.full((n, 3), np.nan)
    vel[REST::10] = src.truth["velocity_ned"][0, ::10] + 0.1 * rng.standard_normal(
        (math.ceil(gyro.shape[0] / 10), 3))
    air = {k: np.concatenate([np.full(REST, src.truth[k][0, 0]), src.truth[k][0]])
           for k in ("airspeed", "alpha", "beta")}
    meta = {k: src.metadata[k] for k in ("gyro_noise_std", "accel_noise_std")
            if k in src.metadata}
    meta["vehicle"] = "aircraft"
    return SensorLog.from_arrays(g, a, rate_hz=RATE, magnetometer=mag, gnss_velocity=vel,
                                 metadata=meta, **air)


def health_close(a, b, path="health"):
    """The health records agree (sums of the NIS in another order: to 1e-12)."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            health_close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            health_close(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12), path
    else:
        assert a == b, path


def _same(est, folder, meta):
    out = {k: np.load(folder / f"{k}.npy") for k in ("quaternion", "euler", "bias", "std",
                                                      "nis", "flags")}
    np.testing.assert_array_equal(out["quaternion"], est.quaternion)
    np.testing.assert_array_equal(out["euler"], est.euler)
    np.testing.assert_array_equal(out["bias"], est.bias)
    np.testing.assert_array_equal(out["std"], est.std.astype(np.float32))
    np.testing.assert_array_equal(out["nis"], est.nis.astype(np.float32))
    np.testing.assert_array_equal(out["flags"], est.flags.astype(np.uint32))
    health_close(meta["health"], est.metadata["health"])
    assert meta["label"] == est.label
    assert meta["heading_from"] == est.metadata["heading_from"]
    return out["flags"][0]


def _split(flags, bit):
    """Chunk boundaries inside an episode of ``bit``."""
    on = (flags & bit) > 0
    k = np.arange(CHUNK, flags.size, CHUNK)
    return int(np.sum(on[k] & on[k - 1]))


def test_gravity_rest_turn_magnetometer_in_chunks_equal_one_run(long_log, tmp_path):
    models = (Gravity(), ZeroRate(), CoordinatedTurn(discount_manoeuvres=True), Magnetometer())
    est = estimate(long_log, *models)
    meta = estimate_to_disk(long_log, tmp_path / "a", *models, chunk=CHUNK)
    fl = _same(est, tmp_path / "a", meta)
    assert _split(fl, F_REST) >= 1 and _split(fl, F_TURN) >= 3
    assert np.any(fl & L.F_GYRO_FROZEN) and np.any(fl & L.F_ACC_OUTLIER)
    assert np.any(fl & F_MAG_USED)


def test_gnss_mode_in_chunks_equals_one_run(long_log, tmp_path):
    models = (GnssVelocity(), ZeroRate(), Magnetometer())
    est = estimate(long_log, *models)
    meta = estimate_to_disk(long_log, tmp_path / "g", *models, chunk=CHUNK)
    fl = _same(est, tmp_path / "g", meta)
    assert est.quaternion.shape[1] > CHUNK and np.any(fl & F_VEL_USED)
    assert meta["n_states"] == 12


def test_air_data_and_default_models_in_chunks_equal_one_run(long_log, tmp_path):
    models = (AirData(motion_leakage=0.5), ZeroRate(), CoordinatedTurn())
    est = estimate(long_log, *models)
    _same(est, tmp_path / "air", estimate_to_disk(long_log, tmp_path / "air", *models,
                                                  chunk=CHUNK))
    est = estimate(long_log)  # the defaults: GNSS + rest + magnetometer for this log
    _same(est, tmp_path / "d", estimate_to_disk(long_log, tmp_path / "d", chunk=1000))


def test_detectors_carry_their_state_across_slices(long_log):
    g, a = long_log.gyro, long_log.accel
    whole = rest_detection(g, a, 0.01)
    st = rest_state(1)
    parts = [rest_detection(g[:, s : s + 250], a[:, s : s + 250], 0.01, state=st)
             for s in range(0, g.shape[1], 250)]
    np.testing.assert_array_equal(np.concatenate(parts, axis=1), whole)
    assert whole.any()
    x = np.array(g)
    x[0, :30, 1] = np.nan  # a leading gap: the filter starts on the first finite sample
    lp = lowpass_state(1, 3)
    parts = [lowpass(x[:, s : s + 100], 0.7, 0.01, state=lp) for s in range(0, x.shape[1], 100)]
    np.testing.assert_array_equal(np.concatenate(parts, axis=1), lowpass(x, 0.7, 0.01))
    with pytest.raises(ValueError, match="state"):
        lowpass(x, 0.7, 0.01, state=lowpass_state(2, 3))


def test_float32_arrays_still_log_in_chunks_equals_one_run(tmp_path):
    rng = np.random.default_rng(3)
    n = 3000
    g = (0.003 * rng.standard_normal((n, 3))).astype(np.float32)
    a = (np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((n, 3))).astype(
        np.float32)
    log = SensorLog.from_arrays(g, a, rate_hz=RATE)
    meta = estimate_to_disk(log, tmp_path / "f", chunk=700)
    q = np.load(tmp_path / "f" / "quaternion.npy", mmap_mode="r")
    np.testing.assert_array_equal(q, estimate(log).quaternion)
    assert meta["health"]["runs"][0]["rest_fraction"] > 0.5


def test_leading_gap_longer_than_a_chunk(long_log, tmp_path):
    """Inputs missing for longer than the first chunk: the first chunk grows until every
    low-pass can start where the one-shot run starts it."""
    g, a = np.array(long_log.gyro[0, :3000]), np.array(long_log.accel[0, :3000])
    a[:500] = np.nan
    g[:700, 2] = np.nan
    # (unit_check off: the plausibility statistics warn on a log that starts with a gap)
    log = SensorLog.from_arrays(g, a, rate_hz=RATE, metadata={
        "allow_missing": True, "vehicle": "aircraft", "unit_check": False})
    models = (Gravity(motion_leakage=0.5), ZeroRate(), CoordinatedTurn(discount_manoeuvres=True))
    est = estimate(log, *models)
    meta = estimate_to_disk(log, tmp_path / "gap", *models, chunk=200)
    _same(est, tmp_path / "gap", meta)
