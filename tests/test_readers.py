"""Readers of recorded logs (BROAD, PX4 ULog, CSV/NPZ dispatch), the BROAD metric, and the CLI
``estimate`` sub-command.

Real data live outside the project in ``<project root>/../shared/data`` (or the folder named by
the environment variable ``DUALARC_SHARED_DATA``); the tests that need them skip with the reason
when the data or the optional readers (``h5py``, ``pyulog``) are absent.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from dualarc.attitude import (
    euler_to_quat,
    quat_multiply,
    quat_to_dcm_ned_to_body,
    quat_to_euler,
)
from dualarc.cli import main
from dualarc.readers import (
    Q_ENU_TO_NED,
    SUPPORTED_FORMATS,
    attitude_metrics,
    broad_rmse,
    inclination_error,
    read_broad,
    read_log,
    read_px4,
)
from dualarc.sensors.log import SensorLog
from dualarc.units import DEG, G0, to_deg


def _project_root() -> Path:
    for parent in Path(__file__).resolve().parents:
        if (parent / "pyproject.toml").exists():
            return parent
    return Path(__file__).resolve().parents[1]


def _data_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    if env:
        return Path(env)
    return (_project_root() / ".." / "shared" / "data").resolve()


DATA = _data_dir()
BROAD = {
    "02": DATA / "broad" / "02_undisturbed_slow_rotation_B.hdf5",
    "15": DATA / "broad" / "15_undisturbed_fast_translation_A.hdf5",
}
PX4 = DATA / "px4" / "sample.ulg"


def _need(path: Path) -> None:
    if not path.exists():
        pytest.skip(f"real data not found: {path} (set DUALARC_SHARED_DATA to the folder that "
                    "holds broad/ and px4/)")


_broad_cache: dict[str, SensorLog] = {}


def _broad(key: str) -> SensorLog:
    pytest.importorskip("h5py", reason="h5py is not installed (pip install h5py)")
    _need(BROAD[key])
    if key not in _broad_cache:
        _broad_cache[key] = read_broad(BROAD[key])
    return _broad_cache[key]


@pytest.fixture(scope="module")
def px4_log() -> SensorLog:
    pytest.importorskip("pyulog", reason="pyulog is not installed (pip install pyulog)")
    _need(PX4)
    return read_px4(PX4)


def _rest(log: SensorLog) -> np.ndarray:
    """Samples of the initial rest phase (before the first movement sample, 1 s margin)."""
    mv = log.truth["movement"][0]
    first = int(np.flatnonzero(mv)[0])
    idx = np.arange(log.n_samples)
    return (idx > int(log.sample_rate)) & (idx < first - int(log.sample_rate))


def _body_rates_from_quaternion(q: np.ndarray, dt: float):
    """Central-difference body rates ``2 q^-1 (x) q_dot`` at the samples where q and both
    neighbours exist; returns (indices, rates)."""
    ok = np.all(np.isfinite(q), axis=-1)
    idx = np.flatnonzero(ok[:-2] & ok[1:-1] & ok[2:]) + 1
    qd = (q[idx + 1] - q[idx - 1]) / (2.0 * dt)
    conj = q[idx] * np.array([1.0, -1.0, -1.0, -1.0])
    return idx, 2.0 * quat_multiply(conj, qd)[:, 1:]


# ----------------------------------------------------------------------------------------
# BROAD
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("key", ["02", "15"])
def test_broad_reader_shapes_units_and_frames(key):
    log = _broad(key)
    n = log.n_samples
    assert log.gyro.shape == (1, n, 3) and log.accel.shape == (1, n, 3)
    assert log.reference_quaternion.shape == (1, n, 4)
    assert log.truth["movement"].shape == (1, n) and log.truth["movement"].dtype == bool
    assert log.sample_rate == pytest.approx(285.714, rel=1e-4)
    meta = log.metadata
    assert meta["reference"] == "optical motion capture (BROAD opt_quat)"
    assert "CC BY 4.0" in meta["licence"] and "Data 6(7)" in meta["citation"]
    # occluded reference rows stay NaN, whole rows only; the rest are unit quaternions
    ref = log.reference_quaternion[0]
    nan_rows = np.isnan(ref).any(axis=-1)
    assert np.all(np.isnan(ref[nan_rows]))
    assert nan_rows.mean() < 0.05
    np.testing.assert_allclose(np.linalg.norm(ref[~nan_rows], axis=-1), 1.0, atol=1e-12)

    rest = _rest(log) & ~nan_rows
    f = log.accel[0, rest]
    # specific force at rest: |f| ~ g, pointing up; the IMU lies flat with its z up, which the
    # reader turns into body z down: -g on z, as FRD reads at rest
    assert np.median(np.linalg.norm(f, axis=-1)) == pytest.approx(G0, rel=0.02)
    assert np.median(f[:, 2]) < -9.5
    assert "180 deg about its x axis" in meta["frames"]
    assert meta["frame_conversion"]["body_from_imu"] == [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    # the reference predicts the accelerometer: f = A(q_ref) (0, 0, -g) within a few degrees
    pred = np.einsum("nij,j->ni", quat_to_dcm_ned_to_body(ref[rest]), [0.0, 0.0, -G0])
    cosang = np.sum(f * pred, axis=-1) / (np.linalg.norm(f, axis=-1) * G0)
    ang = to_deg(np.arccos(np.clip(cosang, -1.0, 1.0)))
    print(f"trial {key}: accel vs A(q_ref)(0,0,-g) at rest: median {np.median(ang):.2f} deg, "
          f"max {ang.max():.2f} deg")
    assert np.median(ang) < 1.0 and np.percentile(ang, 99) < 2.0
    # the reference rotates body (IMU) vectors into NED: its body-frame kinematics match the
    # gyro (the NED-frame reading 2 q_dot q^-1 would not)
    mv = log.truth["movement"][0]
    idx, w_ref = _body_rates_from_quaternion(ref, log.dt)
    sel = mv[idx]
    w = log.gyro[0, idx[sel]]
    resid = np.median(np.linalg.norm(w_ref[sel] - w, axis=-1))
    assert resid < 0.15 * np.median(np.linalg.norm(w, axis=-1))
    # noise measured at rest, per sample: a MEMS gyro (0.05-0.2 deg/s) and accelerometer
    assert 0.05 * DEG < meta["gyro_noise_std"] < 0.2 * DEG
    assert 0.02 < meta["accel_noise_std"] < 0.1


def test_enu_to_ned_rotation():
    R = quat_to_dcm_ned_to_body(Q_ENU_TO_NED).T  # v_ned = R v_enu
    np.testing.assert_allclose(R, [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-15)


def test_inclination_error_is_heading_free_and_nan_aware():
    log = _broad("02")
    ref = log.reference_quaternion
    nan_rows = np.isnan(ref[..., 0])
    # a perfect estimate scores 0; NaN where the reference is NaN
    inc = inclination_error(ref, ref)
    assert np.all(np.isnan(inc[nan_rows]))
    assert np.nanmax(inc) < 1e-7
    assert broad_rmse(ref, log) < 1e-7
    # a pure heading rotation (about NED z) of the estimate scores 0 (constant or not)
    yaw = np.linspace(0.0, 4.0 * np.pi, log.n_samples)[None]
    q_yaw = euler_to_quat(np.zeros_like(yaw), np.zeros_like(yaw), yaw)
    turned = quat_multiply(q_yaw, np.nan_to_num(ref, nan=0.5))
    turned[nan_rows] = np.nan
    assert np.nanmax(inclination_error(turned, ref)) < 1e-7
    assert broad_rmse(turned, log) < 1e-7
    # a tilt about a horizontal NED axis scores the tilt angle
    q_tilt = euler_to_quat(3.0 * DEG, 0.0, 0.0)
    tilted = quat_multiply(q_tilt, np.nan_to_num(ref, nan=0.5))
    tilted[nan_rows] = np.nan
    np.testing.assert_allclose(inclination_error(tilted, ref)[~nan_rows], 3.0 * DEG, atol=1e-9)
    assert broad_rmse(tilted, log) == pytest.approx(3.0 * DEG, abs=1e-9)


def test_broad_style_file_of_a_known_attitude(tmp_path):
    """A BROAD-style file (z-up IMU, ENU optical reference) of an IMU at rest at a known
    attitude (body FRD -> NED: roll 20, pitch -10, yaw 30 deg), its datasets built with
    scipy's rotations (independently of the reader): the reader returns that attitude as the
    reference (to 1e-12), the specific force as body FRD reads it (``A(q) (0, 0, -g)``), the
    magnetometer in the same axes, and the estimate finds roll and pitch without a frame
    warning."""
    h5py = pytest.importorskip("h5py")
    from scipy.spatial.transform import Rotation

    from dualarc.estimators.filter import estimate

    n, rate = 3000, 285.714
    R_bn = Rotation.from_euler("ZYX", [30.0, -10.0, 20.0], degrees=True).as_matrix()
    M = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # v_ned = M v_enu
    C = np.diag([1.0, -1.0, -1.0])                                     # v_body = C v_imu
    R_opt = M.T @ R_bn @ C                                             # IMU -> ENU
    x, y, z, w = Rotation.from_matrix(R_opt).as_quat()
    rng = np.random.default_rng(3)
    f_imu = R_opt.T @ np.array([0.0, 0.0, G0])       # at rest the specific force points up
    m_enu = np.array([0.0, 20.0, -40.0])              # uT: north, down (northern hemisphere)
    data = {"imu_gyr": 0.001 * rng.standard_normal((n, 3)),
            "imu_acc": f_imu + 0.02 * rng.standard_normal((n, 3)),
            "imu_mag": np.tile(R_opt.T @ m_enu, (n, 1)),
            "opt_quat": np.tile([w, x, y, z], (n, 1)), "movement": np.zeros(n, bool)}
    path = tmp_path / "known.hdf5"
    with h5py.File(path, "w") as fh:
        for k, v in data.items():
            fh[k] = v
        fh.attrs["sampling_rate"] = rate
    log = read_broad(path)
    q_bn = Rotation.from_matrix(R_bn).as_quat()[[3, 0, 1, 2]]
    np.testing.assert_allclose(log.reference_quaternion[0], np.tile(q_bn, (n, 1)), atol=1e-12)
    np.testing.assert_array_equal(log.accel[0], data["imu_acc"] @ C)
    np.testing.assert_array_equal(log.gyro[0], data["imu_gyr"] @ C)
    np.testing.assert_allclose(np.mean(log.accel[0], axis=0), R_bn.T @ [0.0, 0.0, -G0],
                               atol=0.01)
    np.testing.assert_allclose(log.magnetometer[0, 0], R_bn.T @ (M @ m_enu), atol=1e-12)
    est = estimate(log)
    assert "warnings" not in est.metadata["health"]
    np.testing.assert_allclose(to_deg(est.euler[0, -1, :2]), [20.0, -10.0], atol=0.5)
    assert to_deg(np.nanmax(inclination_error(est, log.reference_quaternion))) < 0.5


# Inclination-RMSE bounds over the movement phase (deg) and why (peers: causal
# ``vqf.VQF.updateBatch``, and Fusion):
#   02 (slow rotation, no translation): VQF 0.43, Fusion 0.71.  The bound is Fusion's value:
#      the 6-axis filter must be in the peers' league.  Measured 0.428.
#   15 (fast translation): VQF 0.47, Fusion 14.5 (it follows the translational
#      accelerations).  The bound is VQF's value: the quasi-inertial low-pass of the gravity
#      model must survive translations as VQF's does.  Measured 0.461.
BROAD_BOUND_DEG = {"02": 0.71, "15": 0.47}


@pytest.mark.parametrize("key", ["02", "15"])
def test_broad_single_imu_filter_inclination(key):
    """The one filter on the IMU alone (``models_for(log, "gravity", "none",
    magnetometer=False)``: gravity, zero rate, coordinated turn; tuning from the gyro noise the
    reader measured at rest) on the BROAD trials, scored with the benchmark's inclination RMSE
    over the movement samples.

    Bounds (``BROAD_BOUND_DEG``): trial 02 no worse than the weaker peer (Fusion, 0.71 deg);
    trial 15, with its fast translations where Fusion fails (14.5 deg), no worse than causal
    VQF (0.47 deg).  At rest, before the movement, the estimate must match the optical
    reference to 1 deg (measured 0.43 deg: accelerometer bias and the residual IMU-to-marker
    alignment), which checks frames and the sign of gravity.
    """
    from dualarc.estimators import filter as F

    log = _broad(key)
    est = F.estimate(log, *F.models_for(log, "gravity", "none", magnetometer=False))
    assert np.all(est.status == -1)
    rmse = broad_rmse(est, log)
    inc = inclination_error(est, log.reference_quaternion)[0]
    rest = _rest(log)
    m = attitude_metrics(est, log)
    print(f"BROAD trial {key}: filter inclination RMSE {to_deg(rmse):.3f} deg "
          f"(bound {BROAD_BOUND_DEG[key]} deg), max {m['inclination_max_deg']:.2f} deg, "
          f"rest {to_deg(np.nanmedian(inc[rest])):.2f} deg")
    assert m["inclination_rmse_deg"] == pytest.approx(to_deg(rmse))
    assert m["scored_samples"] <= int(log.truth["movement"].sum())
    assert np.nanmax(inc[rest]) < 1.0 * DEG
    assert to_deg(rmse) < BROAD_BOUND_DEG[key]


def test_broad_metric_reproduces_vqf_published_here():
    """Cross-check of frames and metric with an independent filter: VQF given the IMU's z-up
    axes (FLU: the body's y and z negated back, as BROAD recorded them), its ENU quaternion
    turned into body FRD -> NED, scores 0.429 deg on trial 02 (shared/notes/peers.md)."""
    vqf = pytest.importorskip("vqf", reason="vqf is not installed (optional cross-check)")
    from dualarc.frames import quaternion_from_frames, vectors_from_body

    log = _broad("02")
    out = vqf.VQF(log.dt).updateBatch(
        np.ascontiguousarray(vectors_from_body(log.gyro[0], "FLU")),
        np.ascontiguousarray(vectors_from_body(log.accel[0], "FLU")))
    q = quaternion_from_frames(out["quat6D"], "FLU", "ENU")[None]
    assert to_deg(broad_rmse(q, log)) == pytest.approx(0.429, abs=0.01)


@pytest.mark.parametrize("key", ["02", "15"])
def test_broad_reader_converts_the_imu_frame(key):
    """The reader's conversion against the file itself: gyro, accelerometer and magnetometer
    are ``diag(1, -1, -1)`` times the datasets, exactly; the reference is the optical
    quaternion with its ENU turned into NED and its body turned half a turn about x, checked
    as rotation matrices (``R_ref = M_enu->ned R(opt_quat) C``); the estimate starts level
    (no frame warning) and its roll at rest is near 0, not near 180 deg."""
    h5py = pytest.importorskip("h5py")
    from dualarc.attitude import quat_to_dcm
    from dualarc.estimators.filter import estimate

    log = _broad(key)
    with h5py.File(BROAD[key], "r") as fh:
        raw = {k: np.asarray(fh[k][()], dtype=float) for k in ("imu_gyr", "imu_acc", "imu_mag",
                                                               "opt_quat")}
    C = np.diag([1.0, -1.0, -1.0])
    for name, field in (("imu_gyr", log.gyro), ("imu_acc", log.accel),
                        ("imu_mag", log.magnetometer)):
        np.testing.assert_array_equal(field[0], raw[name] @ C.T)
    ok = np.all(np.isfinite(raw["opt_quat"]), axis=-1)
    q_opt = raw["opt_quat"][ok] / np.linalg.norm(raw["opt_quat"][ok], axis=-1, keepdims=True)
    M = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # v_ned = M v_enu
    want = M @ quat_to_dcm(q_opt) @ C
    np.testing.assert_allclose(quat_to_dcm(log.reference_quaternion[0, ok]), want, atol=1e-12)
    assert np.all(np.isnan(log.reference_quaternion[0, ~ok]))
    est = estimate(log)
    assert not any("upside down" in w for w in est.metadata["health"].get("warnings", []))
    rest = _rest(log) & ok
    roll_est = to_deg(est.euler[0, rest, 0])
    roll_ref = to_deg(quat_to_euler(log.reference_quaternion[0, rest])[:, 0])
    print(f"trial {key}: roll at rest, estimate {np.median(roll_est):.2f} deg, reference "
          f"{np.median(roll_ref):.2f} deg")
    assert np.max(np.abs(roll_est)) < 10.0 and np.max(np.abs(roll_ref)) < 10.0


# ----------------------------------------------------------------------------------------
# PX4
# ----------------------------------------------------------------------------------------
def test_px4_reader(px4_log):
    log = px4_log
    n = log.n_samples
    assert n > 10_000 and log.gyro.shape == (1, n, 3) and log.accel.shape == (1, n, 3)
    assert log.time[0] == 0.0 and np.all(np.diff(log.time) > 0.0)
    assert log.sample_rate == pytest.approx(250.0, rel=0.02)
    assert log.reference_quaternion is not None
    assert log.metadata["reference"] == (
        "PX4 vehicle_attitude (PX4's own estimate, not ground truth)")
    ref = log.reference_quaternion[0]
    ok = np.all(np.isfinite(ref), axis=-1)
    assert ok.mean() > 0.99
    # FRD body: at rest the accelerometer reads about -g on z, and the PX4 attitude predicts it
    still = ok & (np.linalg.norm(log.gyro[0], axis=-1) < 1.0 * DEG)
    assert still.sum() > 1000
    f = log.accel[0, still]
    assert np.median(f[:, 2]) < -9.0
    pred = np.einsum("nij,j->ni", quat_to_dcm_ned_to_body(ref[still]), [0.0, 0.0, -G0])
    cosang = np.sum(f * pred, axis=-1) / (np.linalg.norm(f, axis=-1) * G0)
    assert np.median(to_deg(np.arccos(np.clip(cosang, -1, 1)))) < 1.0


def test_px4_filter_follows_px4_roll_pitch(px4_log):
    """The one filter on the IMU alone against PX4's own estimate (not truth) on the same IMU
    data.

    Measured: inclination RMSE 0.14 deg (max 1.2 deg, during the 2-5 s of handling at up to
    46 deg/s), roll/pitch RMSE 0.12 / 0.09 deg.  Both filters read the same accelerometer, so at
    rest they can differ only by what EKF2 models and this filter does not (its accelerometer bias
    estimate: 0.05 m/s^2 tilts by 0.3 deg; magnetometer and baro fusion) plus the interpolation
    of the 83 Hz reference.  Bounds: RMSE 0.5 deg (that 0.3 deg plus margin); max 3 deg, 3x the
    measured handling transient and far below what a frame or sign error gives (tens of deg).
    """
    from dualarc.estimators import filter as F

    est = F.estimate(px4_log, *F.models_for(px4_log, "gravity", "none", magnetometer=False))
    m = attitude_metrics(est, px4_log)
    print(f"PX4 sample.ulg: filter vs PX4 inclination RMSE {m['inclination_rmse_deg']:.3f} deg, "
          f"max {m['inclination_max_deg']:.2f} deg, roll {m['roll_rmse_deg']:.3f} deg, "
          f"pitch {m['pitch_rmse_deg']:.3f} deg")
    assert m["reference"].startswith("PX4 vehicle_attitude")
    assert m["scored_on"] == "samples with a reference"
    assert m["inclination_rmse_deg"] < 0.5
    assert m["roll_rmse_deg"] < 0.5 and m["pitch_rmse_deg"] < 0.5
    assert m["inclination_max_deg"] < 3.0


# ----------------------------------------------------------------------------------------
# dispatch, CSV/NPZ, errors
# ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sim_log() -> SensorLog:
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.sensors.simulate import measure

    sc = get_scenario("phase1").with_options(duration=4.0)
    traj = run_scenario(sc)
    return measure(traj, rng=np.random.default_rng(0), array=None)


def test_read_log_csv_and_npz_round_trip(sim_log, tmp_path):
    csv = sim_log.to_csv(tmp_path / "run.csv")
    back = read_log(csv)
    np.testing.assert_array_equal(back.time, sim_log.time)
    np.testing.assert_array_equal(back.gyro, sim_log.gyro)
    np.testing.assert_array_equal(back.accel, sim_log.accel)
    np.testing.assert_array_equal(back.reference_quaternion, sim_log.reference_quaternion)
    assert back.metadata["reference"] == "truth (simulation)"
    npz = sim_log.save(tmp_path / "run.npz")
    again = read_log(npz)
    np.testing.assert_array_equal(again.gyro, sim_log.gyro)
    assert set(again.truth) == set(sim_log.truth)


def test_read_log_errors(tmp_path, monkeypatch):
    bad = tmp_path / "flight.txt"
    bad.write_text("x")
    with pytest.raises(ValueError, match="unknown sensor log format") as info:
        read_log(bad)
    for ext in SUPPORTED_FORMATS:
        assert ext in str(info.value)
    with pytest.raises(FileNotFoundError, match="not found"):
        read_log(tmp_path / "absent.ulg")
    fake = tmp_path / "trial.hdf5"
    fake.write_bytes(b"")
    monkeypatch.setitem(sys.modules, "h5py", None)  # import h5py -> ImportError
    with pytest.raises(ImportError, match="h5py"):
        read_log(fake)
    monkeypatch.setitem(sys.modules, "pyulog", None)
    fake_ulg = tmp_path / "flight.ulg"
    fake_ulg.write_bytes(b"")
    with pytest.raises(ImportError, match="pyulog"):
        read_log(fake_ulg)


def test_attitude_metrics_without_reference(sim_log):
    from dataclasses import replace

    from dualarc.estimators.filter import estimate

    log = replace(sim_log, reference_quaternion=None)
    m = attitude_metrics(estimate(log), log)
    assert m["reference"] is None and "inclination_rmse_deg" not in m
    assert m["samples"] == log.n_samples and m["sample_rate_hz"] == pytest.approx(100.0)


# ----------------------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------------------
def test_cli_estimate_end_to_end(sim_log, tmp_path, capsys):
    csv = sim_log.to_csv(tmp_path / "phase1.csv")
    out = tmp_path / "out"
    code = main(["estimate", str(csv), "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    assert "inclination_rmse_deg" in text
    npz = out / "phase1-estimate.npz"
    metrics = json.loads((out / "phase1-metrics.json").read_text())
    with np.load(npz) as data:
        for key in ("time", "quaternion", "euler", "bias", "std", "nis", "flags", "label"):
            assert key in data.files
        assert data["quaternion"].shape == (1, sim_log.n_samples, 4)
        # a recorded log is smoothed by default (the forward filter fused with a backward one)
        assert str(data["label"]).startswith("smoothed (two-filter) filter: ")
    assert metrics["reference"] == "truth (simulation)"
    assert metrics["mode"] == "auto" and metrics["acceleration"] == "none"
    # the CSV log has GNSS velocity: by default the filter uses every aiding source it holds
    assert metrics["models"] == ["GnssVelocity", "ZeroRate"]
    assert metrics["health"]["verdict"] in ("ok", "degraded")
    # a calm Phase I manoeuvre with the thesis sensors: the attitude stays within a degree
    assert 0.0 <= metrics["inclination_rmse_deg"] < 1.0
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "plot skipped" in text
    else:
        assert (out / "phase1-estimate.png").stat().st_size > 0

    code = main(["estimate", str(csv), "--out", str(out), "--no-plot", "--mode", "gravity",
                 "--gyro-noise", "0.4", "--accel-noise", "0.04", "--gravity", "9.79",
                 "--gyro-sample", "instantaneous"])
    assert code == 0
    metrics = json.loads((out / "phase1-metrics.json").read_text())
    assert metrics["mode"] == "gravity"
    assert metrics["models"][0] == "Gravity"
    assert metrics["config"]["gyro_noise"] == pytest.approx(0.4 * DEG)
    assert metrics["gravity_m_s2"] == 9.79 and metrics["gyro_sample"] == "instantaneous"


def test_cli_estimate_errors(tmp_path, capsys, monkeypatch):
    assert main(["estimate", str(tmp_path / "absent.csv"), "--out", str(tmp_path)]) == 1
    assert "not found" in capsys.readouterr().err
    bad = tmp_path / "flight.txt"
    bad.write_text("x")
    assert main(["estimate", str(bad), "--out", str(tmp_path)]) == 1
    assert "supported" in capsys.readouterr().err
    fake = tmp_path / "trial.h5"
    fake.write_bytes(b"")
    monkeypatch.setitem(sys.modules, "h5py", None)
    assert main(["estimate", str(fake), "--out", str(tmp_path)]) == 1
    assert "h5py" in capsys.readouterr().err
    assert main(["estimate", str(bad), "--gyro-noise", "-1"]) == 2
