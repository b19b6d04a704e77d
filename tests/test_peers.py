"""Peer attitude filters: frame conversions (static and rotating logs at known attitudes), the
common initial attitude, output shapes on a Phase II log, gyro-only drift bound, bias frame,
batch = run by run, and the messages for missing packages."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from dualarc.attitude import euler_to_quat, quat_propagate, quat_to_dcm
from dualarc.estimators import peers as P
from dualarc.estimators.filter_core import F_GYRO_HELD
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.log import SensorLog
from dualarc.sensors.simulate import measure
from dualarc.units import DEG, G0

DT = 0.01
ROLL, PITCH, YAW = 20.0 * DEG, -10.0 * DEG, 30.0 * DEG
LEVEL = np.array([1.0, 0.0, 0.0, 0.0])

#: (peer name, module that must import for it)
ADAPTERS = [("gyro-only", None), ("madgwick", "ahrs"), ("mahony", "ahrs"),
            ("ahrs-ekf", "ahrs"), ("fusion", "imufusion"), ("vqf", "vqf")]
ACCEL_AIDED = [a for a in ADAPTERS if a[0] != "gyro-only"]


def _need(module):
    if module is not None:
        pytest.importorskip(module)


def _gravity_body(q):
    """Specific force of a body at rest (or rotating about its CG) at attitude q."""
    return np.einsum("...ji,j->...i", quat_to_dcm(q), np.array([0.0, 0.0, -G0]))


def _static_log(seconds=30.0, bias=(0.0, 0.0, 0.0), seed=1):
    rng = np.random.default_rng(seed)
    n = round(seconds / DT) + 1
    q = euler_to_quat(ROLL, PITCH, YAW)
    acc = _gravity_body(q) + 0.01 * rng.standard_normal((1, n, 3))
    gyro = np.asarray(bias) + 0.1 * DEG * rng.standard_normal((1, n, 3))
    return SensorLog(time=np.arange(n) * DT, gyro=gyro, accel=acc), q


def _rate(t):
    return DEG * np.stack([20.0 * np.sin(2 * np.pi * t / 8.0), 10.0 * np.sin(2 * np.pi * t / 5.0),
                           15.0 * np.cos(2 * np.pi * t / 7.0)], axis=-1)


def _rotating_log(seconds=20.0, seed=2):
    """Rotation about the CG (no translation), so the accelerometer sees gravity only."""
    rng = np.random.default_rng(seed)
    n = round(seconds / DT) + 1
    t = np.arange(n) * DT
    q = np.empty((n, 4))
    q[0] = euler_to_quat(ROLL, PITCH, YAW)
    sub = 20
    for k in range(1, n):
        qk = q[k - 1]
        for j in range(sub):
            tm = t[k - 1] + (j + 0.5) * DT / sub
            qk = quat_propagate(qk, _rate(tm), DT / sub)
        q[k] = qk / np.linalg.norm(qk)
    acc = _gravity_body(q)[None] + 0.01 * rng.standard_normal((1, n, 3))
    gyro = _rate(t)[None] + 0.1 * DEG * rng.standard_normal((1, n, 3))
    return SensorLog(time=t, gyro=gyro, accel=acc), q


@pytest.fixture(scope="module")
def static_log():
    return _static_log()


@pytest.fixture(scope="module")
def rotating_log():
    return _rotating_log()


@pytest.fixture(scope="module")
def phase2_log():
    return measure(run_scenario("phase2"), "thesis", np.random.default_rng(0), array=None)


# ------------------------------------------------------------------ frame conversions
@pytest.mark.parametrize(("name", "module"), ACCEL_AIDED)
def test_static_attitude_from_level_start(name, module, static_log):
    """Started level, each accelerometer-aided peer settles at roll 20, pitch -10 deg (yaw
    free): a wrong vertical (z up vs down) would settle upside down (roll near +/-160 deg)."""
    _need(module)
    log, _ = static_log
    est = P.run_peer(name, log, initial=LEVEL)
    settled = est.euler[0, -500:, :2] / DEG  # last 5 s of 30 s
    assert np.max(np.abs(settled - [20.0, -10.0])) < 0.5, (name, settled[-1])


@pytest.mark.parametrize(("name", "module"), ADAPTERS)
def test_static_attitude_from_true_start(name, module, static_log):
    """Started at the truth, sample 0 is the common initial attitude exactly and the estimate
    stays within 0.5 deg in roll and pitch (checks the NED -> peer frame conversion of the
    initial attitude; the yaw of 30 deg is kept too, as nothing observes it)."""
    _need(module)
    log, q_true = static_log
    est = P.run_peer(name, log, initial=q_true)
    np.testing.assert_allclose(est.quaternion[0, 0], q_true, atol=1e-9)
    err = est.euler[0, :, :2] / DEG - [20.0, -10.0]
    assert np.max(np.abs(err)) < 0.5, name
    assert abs(est.euler[0, 0, 2] / DEG - 30.0) < 1e-6


def test_static_alignment_default(static_log):
    log, _ = static_log
    est = P.gyro_only(log)
    f0 = log.accel[0, 0]
    assert est.euler[0, 0, 0] == pytest.approx(np.arctan2(-f0[1], -f0[2]))
    assert est.euler[0, 0, 2] == 0.0
    assert est.metadata["initial"].startswith("static alignment")


@pytest.mark.parametrize(("name", "module"), ADAPTERS)
def test_rotating_attitude_tracked(name, module, rotating_log):
    """Rates on all three axes (up to 20 deg/s) with the accelerometer seeing gravity only:
    every peer follows roll and pitch within 1.5 deg (a wrong gyro sign or unit would not)."""
    _need(module)
    log, q_true = rotating_log
    est = P.run_peer(name, log, initial=q_true[0])
    # tilt error: angle between the estimated and the true body 'down' direction
    down_est = quat_to_dcm(est.quaternion[0])[:, 2, :]
    down_true = quat_to_dcm(q_true)[:, 2, :]
    tilt = np.arccos(np.clip(np.sum(down_est * down_true, axis=-1), -1, 1)) / DEG
    assert np.max(tilt) < 1.5, (name, np.max(tilt))


def test_vqf_bias_in_body_frame_rad_s():
    pytest.importorskip("vqf")
    b = np.array([0.3, -0.2, 0.1]) * DEG
    log, _ = _static_log(bias=b)
    est = P.vqf(log)
    np.testing.assert_allclose(est.bias[0, -1], b, atol=0.02 * DEG)
    sig = est.std[0, -1]
    assert np.all(np.isnan(sig[:3])) and np.all(sig[3:] > 0) and sig[3] == sig[5]


# ------------------------------------------------------------------ Phase II
@pytest.mark.parametrize(("name", "module"), ADAPTERS)
def test_phase2_outputs(name, module, phase2_log):
    _need(module)
    log = phase2_log
    b, n = log.n_runs, log.n_samples
    est = P.run_peer(name, log)
    assert est.quaternion.shape == (b, n, 4)
    assert np.all(np.isfinite(est.quaternion))
    np.testing.assert_allclose(np.linalg.norm(est.quaternion, axis=-1), 1.0, atol=1e-9)
    assert np.all(est.quaternion[..., 0] >= 0.0)
    assert est.euler.shape == (b, n, 3) and np.all(np.isfinite(est.euler))
    assert est.bias.shape == (b, n, 3)
    assert est.std.shape == (b, n, 6)
    assert est.innovations.shape == (b, n, 6) and est.nis.shape == (b, n, 2)
    assert est.flags.shape == (b, n) and est.status.shape == (b,)
    assert np.all(est.status == -1)
    assert est.velocity is None
    assert isinstance(est.label, str) and est.label
    assert est.metadata["peer"] == name
    np.testing.assert_array_equal(est.time, log.time)


def test_gyro_only_phase2_drift_bound(phase2_log):
    """Gyro integration from the true attitude drifts by the gyro bias: the roll error stays
    within  b t (1 + 2 tan|theta|max) + 4 sigma_w sqrt(dt t).

    b = 0.2 deg/s is the thesis gyro bias on each axis (its ramp, 0.05 deg/s/hr, adds 1e-4 deg
    in 10 s), so the body-x drift reaches 0.2 deg/s * 10 s = 2 deg; the y and z drifts enter
    the Euler roll through tan(theta) (|theta| <= 4.7 deg in Phase II: at most 0.33 deg); the
    white noise sigma_w = 0.387 deg/s integrates to an angle random walk of
    sigma_w sqrt(dt t) = 0.12 deg at 10 s, of which 4 sigma is allowed.  Trapezoidal
    integration errors (coning, second order in the step) are below 1e-3 deg here."""
    log = phase2_log
    q_true = log.truth["quaternion"]
    est = P.gyro_only(log, initial=q_true[:, 0])
    e_true = log.truth["euler"]
    err = np.abs(est.euler[..., 0] - e_true[..., 0]) / DEG
    t = log.time - log.time[0]
    spec = log.metadata["spec_parameters"]["gyro"]
    b = np.max(np.abs(spec["bias"])) / DEG
    assert b == pytest.approx(0.2)
    s_w = spec["noise_std"] / DEG
    tan_t = np.tan(np.max(np.abs(e_true[..., 1])))
    bound = b * t * (1.0 + 2.0 * tan_t) + 4.0 * s_w * np.sqrt(log.dt * t) + 1e-3
    assert np.all(err <= bound)
    assert err[0, -1] > 1.0  # the drift is real: this is not a vacuous bound
    # the end of the run is near the 2 deg the bias alone predicts
    assert err[0, -1] == pytest.approx(0.2 * t[-1], abs=0.5)


def test_gyro_only_bias_and_held_samples(static_log):
    log, q_true = static_log
    gyro = log.gyro.copy()
    gyro[0, 100] = np.nan
    meta = {"allow_missing": True}
    holed = SensorLog(time=log.time, gyro=gyro, accel=log.accel, metadata=meta)
    est = P.gyro_only(holed, initial=q_true, bias=(0.0, 0.0, 0.0))
    assert est.flags[0, 100] == F_GYRO_HELD and np.count_nonzero(est.flags) == 1
    assert np.all(np.isfinite(est.quaternion))
    if _has("ahrs"):
        with pytest.raises(ValueError, match="finite gyro"):
            P.mahony(holed)


def _has(module):
    try:
        __import__(module)
    except ImportError:
        return False
    return True


@pytest.mark.parametrize(("name", "module"), ADAPTERS)
def test_batch_equals_runs(name, module, static_log, rotating_log):
    """Batch logs run run by run, each with a fresh filter."""
    _need(module)
    a, qa = static_log
    r, qr = rotating_log
    n = min(a.n_samples, r.n_samples)
    log = SensorLog(time=a.time[:n], gyro=np.concatenate([a.gyro[:, :n], r.gyro[:, :n]]),
                    accel=np.concatenate([a.accel[:, :n], r.accel[:, :n]]))
    init = np.stack([qa, qr[0]])
    both = P.run_peer(name, log, initial=init)
    one = P.run_peer(name, SensorLog(time=r.time[:n], gyro=r.gyro[:, :n],
                                     accel=r.accel[:, :n]), initial=qr[0])
    np.testing.assert_allclose(both.quaternion[1], one.quaternion[0], atol=1e-12)


# ------------------------------------------------------------------ registry and messages
def test_registry():
    assert set(P.PEERS) == {"gyro-only", "madgwick", "mahony", "ahrs-ekf", "fusion", "vqf"}
    avail = P.available_peers()
    assert "gyro-only" in avail
    for name, module in ADAPTERS[1:]:
        assert (name in avail) == _has(module)
    with pytest.raises(ValueError, match="unknown peer"):
        P.run_peer("kalman", None)


def test_missing_package_message(monkeypatch, static_log):
    log, _ = static_log
    for module in ("ahrs", "imufusion", "vqf"):
        monkeypatch.setitem(sys.modules, module, None)  # makes `import module` fail
    assert P.available_peers() == ["gyro-only"]
    for name in ("madgwick", "fusion", "vqf"):
        with pytest.raises(ImportError, match=r"dualarc\[peers\]"):
            P.run_peer(name, log)


def test_ahrs_ekf_frame_fixed(static_log):
    pytest.importorskip("ahrs")
    with pytest.raises(ValueError, match="frame='NED'"):
        P.ahrs_ekf(static_log[0], frame="ENU")


def test_fusion_settings_read_back(static_log):
    """imufusion 1.3.3's AhrsSettings constructor drops `convention`; the adapter sets every
    field afterwards and records what it read back."""
    imufusion = pytest.importorskip("imufusion")
    est = P.fusion(static_log[0])
    assert est.metadata["params"]["convention"] == imufusion.CONVENTION_NED
