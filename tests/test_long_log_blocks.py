"""Long BROAD-style HDF5 and PX4 ULog logs read block by block (issue 21): the readers'
block-read logs (``readers.read_log_in_blocks``: a ``BlockSensorLog`` whose fields are
``BlockArray``s) hold the values, metadata and warnings of the in-memory readers, refuse what
those refuse, and ``dualarc estimate`` on them writes the numbers of the in-memory long-log
path to the last bit; their sources are never asked for more than a block, no field is ever
converted whole, and pyulog loads no topic.  The files are written here (small, synthetic);
a few checks also use the shared PX4 log (skipped without ``DUALARC_SHARED_DATA``)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import struct
import warnings
import zlib
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import dualarc.readers as readers
import dualarc.readers_blocks as rb
from dualarc.attitude import euler_to_quat, quat_conjugate, quat_multiply, quat_rotate
from dualarc.cli import main
from dualarc.commands import estimate as cmd
from dualarc.estimators.filter import estimate, prepare
from dualarc.sensors.blocks import BlockArray
from dualarc.sensors.log import BlockSensorLog, SensorLog, SensorLogWarning

RATE = 100.0
N = 4000  # 40 s: a 4 s rest, then rolling while the heading swings
ESTIMATE_FILES = (("quaternion", np.float64), ("euler", np.float64), ("bias", np.float64),
                  ("std", np.float32), ("nis", np.float32), ("flags", np.uint32))
METRICS = ("inclination_rmse_deg", "inclination_max_deg", "inclination_mean_deg",
           "roll_rmse_deg", "pitch_rmse_deg", "heading_rmse_deg", "heading_offset_deg",
           "scored_samples", "scored_on", "sample_rate_hz", "samples", "duration_s",
           "reference", "estimator", "models", "gravity_m_s2", "gyro_sample", "health",
           "metrics_on", "failed_runs")


def _motion(n: int, rng: np.random.Generator):
    """Time, gyro, specific force, magnetometer (body FRD) and the body->NED attitude of a
    sensor at rest for 4 s that then rolls (0.3 rad, 0.5 Hz) while its heading swings."""
    t = np.arange(n) / RATE
    tau = np.maximum(t - 4.0, 0.0)
    w1, w2 = 2 * np.pi * 0.5, 2 * np.pi * 0.05
    roll = 0.3 * np.sin(w1 * tau)
    roll_dot = np.where(tau > 0, 0.3 * w1 * np.cos(w1 * tau), 0.0)
    yaw = 0.4 * (1.0 - np.cos(w2 * tau))
    yaw_dot = 0.4 * w2 * np.sin(w2 * tau)
    q = euler_to_quat(roll, np.zeros(n), yaw)
    gyro = np.stack([roll_dot, yaw_dot * np.sin(roll), yaw_dot * np.cos(roll)], axis=-1)
    gyro += np.array([0.004, -0.003, 0.002]) + 0.003 * rng.standard_normal((n, 3))
    accel = np.stack([np.zeros(n), -9.80665 * np.sin(roll), -9.80665 * np.cos(roll)], axis=-1)
    accel += 0.03 * rng.standard_normal((n, 3))
    mag = quat_rotate(quat_conjugate(q), np.array([20.0, 1.0, 45.0]))
    mag += 0.3 * rng.standard_normal((n, 3))
    return t, gyro, accel, mag, q


# --------------------------------------------------------------------------- BROAD HDF5
def write_broad(path: Path, seed: int = 1, *, occluded: bool = False, short: int = 0,
                off_unit: float = 0.0, chunks: int | None = None, mag: bool = True,
                gyro_scale: float = 1.0) -> Path:
    """A BROAD-style trial of the synthetic motion: the IMU's z-up axes (y and z negated),
    ``opt_quat`` IMU->ENU (the reader's conversion undone), ``movement``, ``opt_pos`` and
    ``imu_mag``; optionally occluded reference rows (NaN), rows off unit length, ``short``
    rows missing at the end of the optical data, datasets in gzip chunks of ``chunks`` rows
    (more than the data: resizable datasets, as HDF5 then needs)."""
    h5py = pytest.importorskip("h5py")
    rng = np.random.default_rng(seed)
    t, gyro, accel, m, q = _motion(N, rng)
    z_up = np.array([1.0, -1.0, -1.0])
    q_opt = quat_multiply(quat_multiply(quat_conjugate(readers.Q_ENU_TO_NED), q),
                          quat_conjugate(readers.Q_BODY_TO_IMU))
    if occluded:
        q_opt[1500:1530] = np.nan
        q_opt[2222] = np.nan
    if off_unit:
        q_opt[[700, 2900]] *= 1.0 + off_unit
    rows = N - short
    kw = {} if chunks is None else {"chunks": True, "compression": "gzip"}
    with h5py.File(path, "w") as fh:
        fh.attrs["sampling_rate"] = RATE
        fh.attrs["info"] = "synthetic trial"
        for name, value in (("imu_gyr", gyro * z_up * gyro_scale), ("imu_acc", accel * z_up),
                            ("opt_quat", q_opt[:rows]), ("opt_pos", 0.1 * np.cumsum(
                                rng.standard_normal((rows, 3)), axis=0)),
                            *((("imu_mag", m * z_up),) if mag else ())):
            c = {} if chunks is None else {"chunks": (chunks, value.shape[1])}
            if chunks is not None and chunks > value.shape[0]:  # a chunk longer than the data
                c["maxshape"] = (None, value.shape[1])
            fh.create_dataset(name, data=value, **{**kw, **c})
        c = {} if chunks is None else {"chunks": (chunks,)}
        if chunks is not None and chunks > N:
            c["maxshape"] = (None,)
        fh.create_dataset("movement", data=t >= 4.0, **{**kw, **c})
    return path


# --------------------------------------------------------------------------- PX4 ULog
SC_FORMAT = ("sensor_combined:uint64_t timestamp;float[3] gyro_rad;float gyro_integral_dt;"
             "int32_t accelerometer_timestamp_relative;float[3] accelerometer_m_s2;"
             "float accelerometer_integral_dt;float[3] magnetometer_ga;uint8_t[4] _padding0;")
ATT_FORMAT = ("vehicle_attitude:uint64_t timestamp;uint64_t timestamp_sample;float[4] q;"
              "float[4] delta_q_reset;uint8_t quat_reset_counter;uint8_t[7] _padding0;")
STATUS_FORMAT = "vehicle_status:uint64_t timestamp;uint8_t arming_state;"


def _msg(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _sensor_msg(msg_id: int, t_us: int, gyro, accel, mag) -> bytes:
    """A ``sensor_combined`` data message (the record of ``SC_FORMAT``, padding not logged)."""
    return _msg("D", struct.pack("<H", msg_id) + struct.pack(
        "<Q3ffi3ff3f", int(t_us), *gyro, 0.01, 0, *accel, 0.01, *mag))


def write_ulog(path: Path, seed: int = 2, *, stamps: np.ndarray | None = None,
               resize: dict[int, int] | None = None, mag_from: int = 0,
               insert: dict[int, bytes] | None = None, appended: bool = False,
               att_format: str = ATT_FORMAT, att_from: int = 0,
               append: tuple[int, bytes] | None = None,
               q_scale: dict[int, float] | None = None) -> Path:
    """A PX4 log of the synthetic motion as PX4 writes one: flag bits, formats (with
    trailing padding, not logged), info and a parameter; then subscriptions, and per sample
    ``sensor_combined`` (float32, the magnetometer zero before ``mag_from``), every second
    sample from ``att_from`` on ``vehicle_attitude`` (of the format ``att_format``, packed
    as ``ATT_FORMAT``), now and then ``vehicle_status``, a dropout and a logged message.
    ``stamps``: the sensor time stamps (us; default 10 ms apart); ``resize``: sample ->
    bytes cut from (< 0) or zeros added to (> 0) its ``sensor_combined`` message;
    ``insert``: sample -> bytes written after its messages; ``appended``: the flag bits
    say data is appended (with no offset: none is); ``append``: ``(shift, data)``: ``data``
    appended after the log, the flag bits' first appended offset where it begins plus
    ``shift`` bytes; ``q_scale``: sample -> factor its ``vehicle_attitude`` quaternion is
    multiplied by (off unit length)."""
    rng = np.random.default_rng(seed)
    _, gyro, accel, m, q = _motion(N, rng)
    m[:mag_from] = 0.0
    ts = (np.arange(N) * 10_000 + 1_000_000) if stamps is None else stamps
    resize, insert, q_scale = resize or {}, insert or {}, q_scale or {}
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", 1_000_000))
    out += _msg("B", bytes(8) + bytes([int(appended or append is not None)]) + bytes(31))
    for fmt in (SC_FORMAT, att_format, STATUS_FORMAT):
        out += _msg("F", fmt.encode())
    for key, value in ((b"char[7] sys_name", b"dualarc"), (b"char[4] ver_hw", b"SITL")):
        out += _msg("I", bytes([len(key)]) + key + value)
    key = b"int32_t MAV_TYPE"
    out += _msg("P", bytes([len(key)]) + key + struct.pack("<i", 2))
    for msg_id, name in enumerate((b"sensor_combined", b"vehicle_attitude", b"vehicle_status")):
        out += _msg("A", struct.pack("<BH", 0, msg_id) + name)
    for k in range(N):
        msg = _sensor_msg(0, ts[k], gyro[k], accel[k], m[k])
        cut = resize.get(k, 0)
        msg = msg[:cut] if cut < 0 else msg + bytes(cut)
        out += struct.pack("<H", len(msg) - 3) + msg[2:]
        if k % 2 == 1 and k >= att_from:
            out += _msg("D", struct.pack("<H", 1) + struct.pack(
                "<QQ4f4fB", int(ts[k]) + 300, int(ts[k]), *(q[k] * q_scale.get(k, 1.0)),
                0, 0, 0, 0, 0))
        if k % 500 == 7:
            out += _msg("D", struct.pack("<H", 2) + struct.pack("<QB", int(ts[k]), 1))
        if k == N // 2:
            out += _msg("O", struct.pack("<H", 35))
        if k == 10:
            out += _msg("L", struct.pack("<BQ", 54, int(ts[k])) + b"ready")
        out += insert.get(k, b"")
    if append is not None:
        struct.pack_into("<Q", out, 16 + 3 + 16, len(out) + append[0])
        out += append[1]
    path.write_bytes(bytes(out))
    return path


# --------------------------------------------------------------------------- helpers
def _whole(x):
    return x[:] if isinstance(x, BlockArray) else x


def assert_same_log(a: SensorLog, b: BlockSensorLog) -> None:
    """Every field, truth entry and the metadata of a block-read log equal the in-memory
    reader's (NaN where it has NaN)."""
    assert isinstance(b, BlockSensorLog) and not isinstance(a, BlockSensorLog)
    for name in ("time", "gyro", "accel", "reference_quaternion", "magnetometer"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert isinstance(y, BlockArray) or name == "time"
            np.testing.assert_array_equal(_whole(y), x, err_msg=name)
    assert sorted(a.truth) == sorted(b.truth)
    for key in a.truth:
        np.testing.assert_array_equal(_whole(b.truth[key]), a.truth[key], err_msg=key)
    assert dict(b.metadata) == dict(a.metadata)


def _read_both(path: Path, reader, block_reader, block: int):
    with warnings.catch_warnings(record=True) as wa:
        warnings.simplefilter("always")
        a = reader(path)
    with warnings.catch_warnings(record=True) as wb:
        warnings.simplefilter("always")
        b, why = block_reader(path, block=block)
    assert why == "" and b is not None
    assert [str(w.message) for w in wb] == [str(w.message) for w in wa]
    return a, b


def _estimate(path: Path, out: Path, *extra: str) -> dict:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["estimate", str(path), "--out", str(out), "--json", "-q", *extra]) == 0
    return json.loads(buf.getvalue())


@pytest.fixture
def long_paths(monkeypatch):
    """``dualarc estimate`` takes the long-log path above 1,000 samples, chunks of 333
    samples, reads of 97 samples."""
    monkeypatch.setattr(cmd, "LONG_LOG_SAMPLES", 1000)
    monkeypatch.setattr(cmd, "LONG_LOG_CHUNK", 333)
    monkeypatch.setattr(cmd, "LONG_LOG_BLOCK", 97)


def _chunked_vs_in_memory(path: Path, tmp_path: Path, monkeypatch, *extra: str):
    """The long-log path on ``path`` read block by block, then read whole (the readers'
    in-memory log, as before): its metrics of both, after checking that every written array
    is the same to the last bit."""
    blocks = _estimate(path, tmp_path / "blocks", *extra)
    with monkeypatch.context() as m:
        m.setattr(readers, "read_log_in_blocks", lambda *a, **k: (None, ""))
        whole = _estimate(path, tmp_path / "whole", *extra)
    assert blocks["chunked"] and whole["chunked"]
    assert blocks["log_read_in_blocks"] and not whole["log_read_in_blocks"]
    for name, dtype in ESTIMATE_FILES:
        got = np.load(Path(blocks["estimate_folder"]) / f"{name}.npy")
        want = np.load(Path(whole["estimate_folder"]) / f"{name}.npy")
        assert got.dtype == dtype and got.shape[1] == N
        np.testing.assert_array_equal(got, want, err_msg=name)
    for key in METRICS:
        assert blocks.get(key) == whole.get(key), key
    return blocks, whole


# --------------------------------------------------------------------------- BlockArray
@pytest.mark.parametrize("block", [1, 7, 64, 5000])
def test_block_array_indexes_as_the_array_and_asks_for_a_block_at_most(block):
    rng = np.random.default_rng(0)
    for n, trailing in ((1000, (3,)), (777, (4,))):
        a = rng.standard_normal((n, *trailing))
        asked = []

        def read(s0, s1, k, a=a, asked=asked):
            asked.append(len(range(s0, s1, k)))
            return a[s0:s1:k].copy()

        x = BlockArray(n, trailing, read, what="gyro", block=block)
        keys = [(slice(None), slice(3, 500)), (slice(None), slice(None, None, 3)),
                (slice(None), slice(5, None, 70)), (slice(0, 1), slice(0, 10), 0),
                (0, slice(2, 9)), (0, np.array([[5, 3], [n - 1, 0]])), (-1, 4),
                (slice(None), slice(None, None, 2000)), (slice(1, 2), slice(0, 5))]
        for key in keys:
            np.testing.assert_array_equal(x[key], a[None][key], err_msg=str(key))
        np.testing.assert_array_equal(x[0][np.arange(0, n, 13)], a[::13])
        assert x.shape == (1, n, *trailing) and x.ndim == 3 and x.size == a.size
        assert asked and max(asked) <= block
        with pytest.raises(TypeError, match=r"gyro of a log read block by block .* not "
                                            r"converted whole"):
            np.asarray(x)


def test_a_sensor_log_refuses_block_fields_and_a_block_log_refuses_whole_use():
    n = 500
    rng = np.random.default_rng(3)
    g = 0.01 * rng.standard_normal((n, 3))
    f = np.array([0.0, 0.0, -9.81]) + 0.05 * rng.standard_normal((n, 3))
    gyro = BlockArray(n, (3,), lambda s0, s1, k: g[s0:s1:k].copy(), what="gyro", block=64)
    accel = BlockArray(n, (3,), lambda s0, s1, k: f[s0:s1:k].copy(), what="accel", block=64)
    t = np.arange(n) / RATE
    with pytest.raises(TypeError, match=r"SensorLog field 'gyro' is BlockArray.*a "
                                        r"BlockSensorLog holds such fields"):
        SensorLog(time=t, gyro=gyro, accel=accel)
    log = BlockSensorLog(time=t, gyro=gyro, accel=accel)
    with pytest.raises(TypeError, match="read block by block"):
        prepare(log)  # the one-shot filter's plan needs the log whole
    # estimate(log) takes the chunked path (tests/test_long_log_api.py), which writes the
    # whole covariance to a file, mapped
    full = estimate(log, covariance="full")
    assert isinstance(full.covariance, np.memmap) and full.covariance.shape == (1, n, 6, 6)
    for call in (lambda: log.save("x.npz"), lambda: log.to_csv("x.csv"), lambda: log.run(0)):
        with pytest.raises(TypeError, match="not held in memory"):
            call()
    bad = g.copy()
    bad[123, 1] = np.inf
    with pytest.raises(ValueError, match="'gyro' must not hold infinite values"):
        BlockSensorLog(time=t, gyro=BlockArray(n, (3,), lambda s0, s1, k: bad[s0:s1:k].copy(),
                                               what="gyro", block=64), accel=accel)


# --------------------------------------------------------------------------- readers
@pytest.mark.parametrize("variant", ["plain", "damaged reference", "gzip chunks", "no mag"])
def test_broad_read_in_blocks_holds_read_broads_log(tmp_path, variant):
    kw = {"damaged reference": {"occluded": True, "short": 37, "off_unit": 3e-4},
          "gzip chunks": {"chunks": 500}, "no mag": {"mag": False}}.get(variant, {})
    path = write_broad(tmp_path / "trial.hdf5", **kw)
    a, b = _read_both(path, readers.read_broad, readers.read_broad_blocks, block=97)
    assert_same_log(a, b)
    if variant == "damaged reference":
        assert a.metadata["reference_short_by"] == {"opt_quat": 37, "opt_pos": 37}
        assert a.metadata["reference_renormalised"]["samples"] == 2
        assert a.metadata["reference_missing_samples"] == 37 + 31


@pytest.mark.parametrize("variant", ["plain", "stamps out of order", "magnetometer late"])
def test_px4_read_in_blocks_holds_read_px4s_log(tmp_path, monkeypatch, variant):
    pytest.importorskip("pyulog")
    stamps = None
    if variant == "stamps out of order":
        stamps = np.arange(N) * 10_000 + 1_000_000
        stamps[[100, 101]] = stamps[[101, 100]]
        stamps[2000] = stamps[1999]
    path = write_ulog(tmp_path / "flight.ulg", stamps=stamps,
                      mag_from=300 if variant == "magnetometer late" else 0)
    # walk and read back in small pieces: messages cut across the walk's blocks
    monkeypatch.setattr(rb, "ULOG_WALK_BLOCK", 1000)
    monkeypatch.setattr(rb, "ULOG_SPAN", 3000)
    a, b = _read_both(path, readers.read_px4, readers.read_px4_blocks, block=97)
    assert_same_log(a, b)
    assert a.metadata["file_check"]["logger_dropouts"] == {"count": 1, "total_ms": 35}
    assert a.metadata["system"] == {"sys_name": "dualarc", "ver_hw": "SITL"}
    if variant == "stamps out of order":
        # the sample stamped before the one logged ahead of it and the repeated stamp:
        # dropped, in logged order (never sorted into place)
        assert a.metadata["dropped_samples"] == 2 and a.n_samples == N - 2
        # N messages, but N - 2 samples once those two are dropped
        assert readers.read_px4_blocks(path, more_than=N - 2) == (None, "")
        with pytest.warns(SensorLogWarning, match="dropped to keep time strictly"):
            assert readers.read_px4_blocks(path, more_than=N - 3)[0].n_samples == N - 2
    if variant == "magnetometer late":
        assert np.isnan(a.magnetometer[0, :300]).all()



@pytest.mark.parametrize("longest", ["short", "long"])
def test_px4_time_gaps_are_counted_and_the_long_one_warned(tmp_path, monkeypatch, longest):
    """Steps of the sensor time over 5 median steps: counted in ``file_check['time_gaps']``
    with the longest and where it starts; a warning only when the longest exceeds 0.1 s
    (both readers).  A step of 8 sample steps (0.08 s) is a gap without a warning, one of
    exactly 5 steps is no gap, one of 0.5 s is warned."""
    pytest.importorskip("pyulog")
    stamps = np.arange(N) * 10_000 + 1_000_000
    stamps[1001:] += 70_000   # 10.00 -> 10.08 s: 8 steps
    stamps[2001:] += 40_000   # 5 steps: not more than 5
    if longest == "long":
        stamps[3001:] += 490_000  # 30.11 -> 30.61 s
    path = write_ulog(tmp_path / "gaps.ulg", stamps=stamps)
    monkeypatch.setattr(rb, "ULOG_WALK_BLOCK", 1000)
    a, b = _read_both(path, readers.read_px4, readers.read_px4_blocks, block=97)
    assert_same_log(a, b)
    gaps = a.metadata["file_check"]["time_gaps"]
    said = [w for w in a.metadata.get("warnings", []) if "gap(s)" in w]
    if longest == "short":
        assert gaps == {"count": 1, "longest_s": pytest.approx(0.08, abs=1e-9),
                        "longest_at_s": pytest.approx(10.0, abs=1e-9)}
        assert said == []
    else:
        assert gaps == {"count": 2, "longest_s": pytest.approx(0.5, abs=1e-9),
                        "longest_at_s": pytest.approx(30.11, abs=1e-9)}
        assert said == ["sensor_combined has 2 gap(s) in time longer than 5 sample steps; "
                        "the longest 0.5 s at t = 30.11 s "
                        "(metadata['file_check']['time_gaps'])"]
    # without gaps: nothing recorded
    plain = readers.read_px4(write_ulog(tmp_path / "plain.ulg"))
    assert "time_gaps" not in plain.metadata["file_check"]


def test_px4_attitude_off_unit_length_is_renormalised_or_left_out(tmp_path, monkeypatch):
    """``vehicle_attitude`` samples off unit length: by up to 1e-2, renormalised
    (``reference_renormalised``: how many, the largest error); beyond, left out of the
    reference (``file_check['reference_left_out']``); a warning for each (both readers).
    The reference interpolated onto the sensor times stays unit and on the true attitude
    (the samples left out bridged by their neighbours)."""
    pytest.importorskip("pyulog")
    scale = {101: 1.0 + 3e-4, 203: 1.0 - 5e-3, 301: 1.5, 403: 0.9}
    path = write_ulog(tmp_path / "offunit.ulg", q_scale=scale)
    monkeypatch.setattr(rb, "ULOG_WALK_BLOCK", 1000)
    a, b = _read_both(path, readers.read_px4, readers.read_px4_blocks, block=97)
    assert_same_log(a, b)
    meta, check = a.metadata, a.metadata["file_check"]
    assert meta["reference_renormalised"] == {"samples": 2,
                                              "max_norm_error": pytest.approx(5e-3, abs=1e-6)}
    assert check["reference_left_out"] == 2
    assert check["reference_samples"] == N // 2 - 2  # every second sample, less the two
    said = [w for w in meta["warnings"] if w.startswith("vehicle_attitude:")]
    assert said == [
        "vehicle_attitude: 2 sample(s) with |q| off unit length by more than 0.01 "
        "(corrupted) left out of the reference",
        "vehicle_attitude: 2 sample(s) not of unit length (|q| off by up to 0.005); "
        "renormalised (metadata['reference_renormalised'])"]
    ref = a.reference_quaternion[0, 1:]  # the first attitude sample is at sensor sample 1
    np.testing.assert_allclose(np.linalg.norm(ref, axis=-1), 1.0, rtol=0, atol=1e-9)
    clean = readers.read_px4(write_ulog(tmp_path / "unit.ulg"))
    # the renormalised samples are the clean log's (to float32); where a sample was left out
    # its neighbours are interpolated across it, within 1e-3 rad of the true attitude
    bridged = np.r_[300:303, 402:405]
    same = np.setdiff1d(np.arange(1, N), bridged)
    np.testing.assert_allclose(a.reference_quaternion[0, same],
                               clean.reference_quaternion[0, same], rtol=0, atol=1e-6)
    q_true = _motion(N, np.random.default_rng(2))[4][bridged]
    dots = np.abs(np.sum(a.reference_quaternion[0, bridged] * q_true, axis=-1))
    assert np.all(2.0 * np.arccos(np.minimum(dots, 1.0)) < 1e-3)
    assert "reference_renormalised" not in clean.metadata
    assert clean.metadata["file_check"]["reference_left_out"] == 0
    assert not any(w.startswith("vehicle_attitude:") for w in clean.metadata.get("warnings", []))


SYNC = b"\x2f\x73\x13\x20\x25\x0c\xbb\x12"  # the ULog sync sequence


def _subscribe(msg_id: int, name: bytes, multi_id: int = 0) -> bytes:
    return _msg("A", struct.pack("<BH", multi_id, msg_id) + name)


def _appended_sensor(count: int, msg_id: int = 0, t0_us: int = 1_000_000 + N * 10_000
                     ) -> bytes:
    """``count`` sensor_combined messages of a sensor at rest, 10 ms apart from ``t0_us``
    (after the log's last sample by default)."""
    return b"".join(_sensor_msg(msg_id, t0_us + 10_000 * k, (0.01, 0.0, 0.0),
                                (0.0, 0.0, -9.8), (20.0, 1.0, 45.0)) for k in range(count))


#: Files pyulog parses its own way (issue 21: read whole before), as written by write_ulog,
#: and what pyulog makes of them (the log read whole: sensor samples, reference samples,
#: corrupted, a line pyulog printed or a warning).
ODD_ULOGS = {
    "message 2 bytes short": ({"resize": {1500: -2}}, N - 1, N // 2, True, None),
    # pyulog's largest size accepted is counted without the trailing padding: skipped too
    "message with its padding": ({"resize": {1500: 4}}, N - 1, N // 2, True, None),
    "message longer than its padding": ({"resize": {1500: 9}}, N - 1, N // 2, True, None),
    "data of no subscription": ({"insert": {1200: _msg("D", struct.pack("<H", 9) + bytes(20))}},
                                N, N // 2, True, "no subscription found for message id 9"),
    # the attitude's subscription taken again: its data before is lost
    "attitude subscribed again": ({"insert": {1000: _subscribe(1, b"vehicle_attitude")}},
                                  N, (N - 1000) // 2, False, None),
    # a filtered topic on the sensor's message id: the sensor's subscription stays
    "sensor id given to a filtered topic": ({"insert": {1000: _subscribe(0, b"vehicle_status")}},
                                            N, N // 2, False, None),
    "unknown message type": ({"insert": {1300: _msg("X", b"12345")}}, N, N // 2, True,
                             "first unknown message type at byte"),
    # the sync sequence inside an unknown message: read on from there (garbage, then the
    # header of the next message found byte by byte)
    "sync in an unknown message": ({"insert": {1300: _msg("X", b"ab" + SYNC + b"cd")}},
                                   N, N // 2, True, None),
    # a corrupt header (size 0, type 0), 3,000 random bytes (walk blocks of 1,000), a sync
    "garbage, then a sync": ({"insert": {1300: b"\0\0\0" + np.random.default_rng(5).integers(
        1, 256, 3000, dtype=np.uint8).tobytes() + _msg("S", SYNC)}}, N, N // 2, True, None),
    # zeros and no sync in the file: pyulog steps on byte by byte to the next header
    "zeros, no sync": ({"insert": {1300: bytes(50)}}, N, N // 2, True, None),
    # a dropout message of 3 bytes: pyulog's read of the file ends there
    "a dropout pyulog stops at": ({"insert": {2500: _msg("O", b"\x01\x02\x03")}}, 2501,
                                  1250, False, "pyulog stops reading the file at byte"),
    # pyulog prints no error for the parse error (the file is corrupted already), its parse
    # without topics would: read whole before
    "a skipped message and a parse error": (
        {"resize": {1500: -2}, "insert": {2000: _subscribe(5, b"no_such_topic")}}, N - 1,
        N // 2, True, None),
    # data appended (the flag bits' offset): pyulog reads the log up to the offset, then the
    # appended section, whose subscriptions are its own; the log's instance comes first
    "data appended, subscribed again": ({"append": (0, _subscribe(0, b"sensor_combined")
                                                    + _appended_sensor(50))},
                                        N, N // 2, False, None),
    # the appended section's data on the log's message id, not subscribed there again
    "data appended, not subscribed again": ({"append": (0, _appended_sensor(50))}, N, N // 2,
                                            True, "no subscription found for message id 0"),
    # the offset 10 bytes into the log's last message (an attitude record, lost): pyulog
    # reads on from there (zeros: a corrupt header, byte by byte) into the appended section
    "appended offset inside a message": ({"append": (-10, _subscribe(0, b"sensor_combined")
                                                     + _appended_sensor(50))},
                                         N, N // 2 - 1, True, None),
    # a second subscription of the sensor's instance (message id 7, 30 records): pyulog
    # holds both, and the later subscription's comes first in its data list
    "two subscriptions of the sensor instance": ({"insert": {1000: _subscribe(
        7, b"sensor_combined") + _appended_sensor(30, msg_id=7, t0_us=11_005_000)}},
        30, N // 2, False, None),
    # an attitude format without a field named timestamp: pyulog's read ends (a struct error
    # it does not catch) after the first attitude record, at sample 3001
    "attitude without timestamp": ({"att_format": ATT_FORMAT.replace(
        "uint64_t timestamp;", "uint64_t time_us;"), "att_from": 3001}, 3002, 1, False,
        "has no field 'timestamp'"),
}


@pytest.mark.parametrize("case", list(ODD_ULOGS))
def test_px4_odd_files_read_in_blocks_hold_pyulogs_whole_read(tmp_path, monkeypatch, case):
    """A ULog file pyulog parses its own way (a data message of another size, of no
    subscription, a message id subscribed again, an unknown message type with or without a
    sync sequence after it, a message pyulog's read stops at) is read block by block (it was
    read whole before) as pyulog reads it whole: the same samples, metadata, warnings."""
    pytest.importorskip("pyulog")
    kw, sensor, reference, corrupted, said = ODD_ULOGS[case]
    path = write_ulog(tmp_path / "odd.ulg", **kw)
    monkeypatch.setattr(rb, "ULOG_WALK_BLOCK", 1000)
    monkeypatch.setattr(rb, "ULOG_SPAN", 3000)
    a, b = _read_both(path, readers.read_px4, readers.read_px4_blocks, block=97)
    assert_same_log(a, b)
    check = a.metadata["file_check"]
    assert (check["sensor_samples"], check["reference_samples"]) == (sensor, reference)
    assert check["corrupted"] is corrupted
    if said is not None:
        assert any(said in line for line in (*check.get("reader_messages", ()),
                                             *a.metadata["warnings"])), said


UNTIMED_ATT_FORMAT = ATT_FORMAT.replace("uint64_t timestamp;", "uint64_t time_us;")


@pytest.mark.parametrize("appended", [False, True])
def test_px4_topic_without_timestamp_says_where_pyulogs_read_stops(tmp_path, monkeypatch,
                                                                   appended):
    """pyulog 1.3 reads each record's time stamp at its field ``timestamp``; after the first
    record of a topic whose format has none, its read of the file ends (a struct error it
    takes for the end of the file), silently.  Both readers say so (issue 21): the topic,
    the byte where the read stops and the bytes not read from there; with data appended,
    pyulog reads on from the appended offset, and the warning says so."""
    pytest.importorskip("pyulog")
    tail = _subscribe(0, b"sensor_combined") + _appended_sensor(50)
    path = write_ulog(tmp_path / "untimed.ulg", att_format=UNTIMED_ATT_FORMAT, att_from=3001,
                      **({"append": (0, tail)} if appended else {}))
    data = path.read_bytes()
    # the first attitude message (after sample 3001), as write_ulog packs it
    q, ts = _motion(N, np.random.default_rng(2))[4][3001], 3001 * 10_000 + 1_000_000
    first = _msg("D", struct.pack("<H", 1) + struct.pack("<QQ4f4fB", ts + 300, ts, *q,
                                                         0, 0, 0, 0, 0))
    stop = data.index(first) + len(first)
    resumes = len(data) - len(tail) if appended else len(data)
    monkeypatch.setattr(rb, "ULOG_WALK_BLOCK", 1000)
    a, b = _read_both(path, readers.read_px4, readers.read_px4_blocks, block=97)
    assert_same_log(a, b)
    check = a.metadata["file_check"]
    # the appended section's instance (50 samples) comes after the log's, which is used
    assert check["sensor_samples"] == 3002
    assert check["unread_from_byte"] == stop
    assert check["unread_after_topic"] == "vehicle_attitude"
    said = [w for w in a.metadata["warnings"] if "no field 'timestamp'" in w]
    assert len(said) == 1, a.metadata["warnings"]
    assert "'vehicle_attitude'" in said[0] and f"at byte {stop}" in said[0]
    assert f"the {resumes - stop} bytes from there" in said[0]
    assert (f"up to the data appended at byte {resumes}" in said[0]) is appended


@pytest.mark.parametrize("reader", ["read_px4", "read_px4_blocks"])
def test_px4_sensor_topic_without_timestamp_is_refused_by_name(tmp_path, reader):
    """A ``sensor_combined`` format without ``timestamp``: refused naming the file, the topic
    and the field (it was 'holds no samples', though pyulog had read one)."""
    pytest.importorskip("pyulog")
    path = write_ulog(tmp_path / "untimed-sensor.ulg")
    fmt = _msg("F", SC_FORMAT.encode())
    untimed = _msg("F", SC_FORMAT.replace("uint64_t timestamp;", "uint64_t tstamp_us;").encode())
    path.write_bytes(path.read_bytes().replace(fmt, untimed, 1))
    with warnings.catch_warnings(), pytest.raises(ValueError) as err:
        warnings.simplefilter("ignore")
        getattr(readers, reader)(path)
    assert str(err.value) == (f"{path}: topic 'sensor_combined' has no field 'timestamp' in "
                              "its format, so its samples have no time (and pyulog's read of "
                              "the file ends after its first record)")


def _shared_data() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    return Path(env) if env else (Path(__file__).resolve().parents[1] / ".." / "shared"
                                  / "data").resolve()


def test_px4_real_log_and_its_truncated_copy_in_blocks(tmp_path):
    pytest.importorskip("pyulog")
    px4 = _shared_data() / "px4" / "sample.ulg"
    if not px4.exists():
        pytest.skip(f"real data not found: {px4} (set DUALARC_SHARED_DATA to the folder that "
                    "holds broad/ and px4/)")
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(px4.read_bytes()[: px4.stat().st_size // 2 + 11])
    for path in (px4, cut):
        a, b = _read_both(path, readers.read_px4, readers.read_px4_blocks, block=1000)
        assert_same_log(a, b)
    assert b.metadata["file_check"]["truncated_bytes"] > 0


@pytest.mark.parametrize("damage", ["not unit", "infinite gyro", "deg/s"])
def test_block_readers_refuse_what_the_readers_refuse(tmp_path, damage):
    path = tmp_path / "bad.hdf5"
    write_broad(path, off_unit=0.1 if damage == "not unit" else 0.0,
                gyro_scale=1.0 / np.deg2rad(1.0) if damage == "deg/s" else 1.0)
    if damage == "infinite gyro":
        import h5py

        with h5py.File(path, "r+") as fh:
            fh["imu_gyr"][1234, 2] = np.inf
    with pytest.raises(ValueError) as whole:
        readers.read_broad(path)
    with pytest.raises(ValueError) as blocks:
        readers.read_broad_blocks(path, block=97)
    assert str(blocks.value) == str(whole.value)
    assert {"not unit": "must hold unit quaternions", "infinite gyro": "infinite values",
            "deg/s": "gyro looks like deg/s"}[damage] in str(whole.value)


def test_a_ulog_pyulog_parses_otherwise_is_read_whole_and_says_why(tmp_path, monkeypatch,
                                                                    long_paths):
    """Where pyulog's parse cannot be followed (a pyulog whose ULog has no subscription
    class to give offset buffers, unlike 1.3's), the command reads the log whole and says
    why; a file with the appended-data flag but no offset is read in blocks, as pyulog
    reads it; a short HDF5 trial is not read in blocks."""
    pyulog = pytest.importorskip("pyulog")
    path = write_ulog(tmp_path / "odd.ulg", appended=True)
    log, why = readers.read_px4_blocks(path)
    assert log is not None and why == "" and log.n_samples == N

    class Otherwise(pyulog.ULog):
        _MessageAddLogged = None

    monkeypatch.setattr(readers, "ulog_offsets",
                        lambda ULog, *a: rb.ulog_offsets(Otherwise, *a))
    log, why = readers.read_px4_blocks(path)
    assert log is None and why == ("odd.ulg: pyulog's parse cannot be followed (pyulog's ULog "
                                   "has no _MessageAddLogged subscription class): read whole")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = _estimate(path, tmp_path / "out")
    assert out["chunked"] and not out["log_read_in_blocks"]
    assert out["notes"] == [why]
    h5 = write_broad(tmp_path / "chunked.hdf5", chunks=2000)
    assert readers.read_log_in_blocks(h5, more_than=N) == (None, "")  # a short log


def test_hdf5_chunked_in_more_rows_than_a_million_is_read_in_blocks(tmp_path, monkeypatch,
                                                                   long_paths):
    """A dataset stored in gzip chunks of 2,000,000 rows (more than the 1,048,576 above
    which the file was read whole before) is read in blocks of 1,500 rows (its chunk, 48
    MB, read once and kept: ``H5Rows``): the log of read_broad, and dualarc estimate's
    numbers of the log read whole."""
    path = write_broad(tmp_path / "big-chunks.hdf5", chunks=2_000_000)
    import h5py

    with h5py.File(path) as fh:
        assert fh["imu_gyr"].chunks == (2_000_000, 3)
    a, b = _read_both(path, readers.read_broad, readers.read_broad_blocks, block=1500)
    assert_same_log(a, b)
    monkeypatch.setattr(cmd, "LONG_LOG_BLOCK", 1500)
    _chunked_vs_in_memory(path, tmp_path, monkeypatch)


class _CountingFile(io.BytesIO):
    """An in-memory HDF5 file that counts the bytes HDF5 reads from it."""

    read_bytes = 0

    def read(self, size=-1):
        out = super().read(size)
        self.read_bytes += len(out)
        return out

    def readinto(self, b):
        k = super().readinto(b)
        self.read_bytes += k
        return k


def test_hdf5_chunks_larger_than_the_cache_are_inflated_once_per_pass(monkeypatch):
    """A dataset in gzip chunks larger than the file's chunk cache (1 MiB here, 2.4 MB
    chunks): read by h5py in blocks of 1,000 rows, each block reads (and inflates) its whole
    chunk again, 100 times the file; read by ``H5Rows``, which keeps the last chunk read,
    the pass reads the file once, and the same rows (strided reads too).  A chunk above
    ``H5_CHUNK_CACHE_MAX`` is read by h5py."""
    h5py = pytest.importorskip("h5py")
    x = np.random.default_rng(4).standard_normal((200_000, 3))
    buf = io.BytesIO()
    with h5py.File(buf, "w") as fh:
        fh.create_dataset("imu_gyr", data=x, chunks=(100_000, 3), compression="gzip")
    raw = buf.getvalue()
    read = {}
    for cache in (False, True):
        fo = _CountingFile(raw)
        with h5py.File(fo, "r", rdcc_nbytes=1 << 20) as fh:
            rows = rb.H5Rows(Path("mem.hdf5"), fh["imu_gyr"], 3, chunk_cache=cache)
            assert rows.chunk_rows == (100_000 if cache else 0)
            got = np.concatenate([rows.read(s0, s0 + 1000) for s0 in range(0, x.shape[0],
                                                                             1000)])
            np.testing.assert_array_equal(got, x)
            read[cache] = fo.read_bytes
            # every k-th row (the metrics' stride) across a chunk's end and past the data
            for s0, s1, step in ((99_000, 101_500, 10), (5, 20_000, 3), (7, 50, 40),
                                 (199_000, 200_400, 7), (150, 180_000, 999)):
                want = np.full((len(range(s0, s1, step)), 3), np.nan)
                part = x[s0:s1:step]
                want[: part.shape[0]] = part
                np.testing.assert_array_equal(rows.read(s0, s1, step), want)
    assert read[False] > 50 * len(raw)
    assert read[True] < 1.1 * len(raw)
    monkeypatch.setattr(rb, "H5_CHUNK_CACHE_MAX", 100_000 * 3 * 8 - 1)
    with h5py.File(io.BytesIO(raw), "r", rdcc_nbytes=1 << 20) as fh:
        assert rb.H5Rows(Path("mem.hdf5"), fh["imu_gyr"], 3).chunk_rows == 0


_ZLIB_DECOMPRESSOBJ = zlib.decompressobj


class _CountingInflate:
    """``zlib.decompressobj`` counting the bytes it inflates (into ``total``)."""

    total: ClassVar[list[int]] = [0]

    def __init__(self, *a):
        self._z = _ZLIB_DECOMPRESSOBJ(*a)

    def decompress(self, data, max_length=0):
        out = self._z.decompress(data, max_length)
        self.total[0] += len(out)
        return out

    def __getattr__(self, name):
        return getattr(self._z, name)


def test_hdf5_chunks_too_large_to_keep_are_inflated_as_a_stream(tmp_path, monkeypatch):
    """A dataset in deflate chunks larger than ``H5_CHUNK_CACHE_MAX`` (a BROAD trial is one
    chunk per dataset, 240-320 MB at 10 M samples; h5py inflated the whole chunk for every
    read in it, 2.2 s a read) is inflated from the file as a stream: a pass in blocks read
    with 40 rows of context on either side (as the estimate reads its chunks: each read goes
    into the stream's next piece and the next one starts before it) inflates the data once,
    h5py reads none of it, and every read (strided, out of order, past the data, into a
    chunk never written) gives h5py's rows; damaged compressed bytes are an error naming
    the file."""
    h5py = pytest.importorskip("h5py")
    x = np.random.default_rng(6).standard_normal((200_000, 3))
    path = tmp_path / "one-chunk.hdf5"
    with h5py.File(path, "w") as fh:
        fh.create_dataset("two", data=x, chunks=(100_000, 3), compression="gzip")
        fh.create_dataset("one", data=x, chunks=(250_000, 3), maxshape=(None, 3),
                          compression="gzip", compression_opts=9)
        sparse = fh.create_dataset("sparse", (200_000, 3), dtype="f8", chunks=(100_000, 3),
                                   compression="gzip", fillvalue=7.0)
        sparse[:100_000] = x[:100_000]
    monkeypatch.setattr(rb, "H5_CHUNK_CACHE_MAX", 1 << 20)  # the chunks are 2.4 and 6 MB
    monkeypatch.setattr(rb, "H5_STREAM_ROWS", 1000, raising=False)
    monkeypatch.setattr(zlib, "decompressobj", _CountingInflate)
    asked = []
    get = h5py.Dataset.__getitem__
    with h5py.File(path, "r") as fh:
        monkeypatch.setattr(h5py.Dataset, "__getitem__",
                            lambda self, key: asked.append(self.name) or get(self, key))
        for name in ("two", "one"):
            rows = rb.H5Rows(path, fh[name], 3)
            assert rows.chunk_rows == 0  # not kept whole: too large
            _CountingInflate.total[0] = 0
            n = x.shape[0]
            got = np.concatenate([rows.read(max(0, s0 - 40), min(n, s0 + 1040))[
                min(s0, 40) : min(s0, 40) + 1000] for s0 in range(0, n, 1000)])
            np.testing.assert_array_equal(got, x)
            assert asked == []
            assert _CountingInflate.total[0] <= x.nbytes
            for s0, s1, step in ((99_000, 101_500, 10), (5, 20_000, 3), (7, 50, 40),
                                 (199_000, 200_400, 7), (150, 180_000, 999), (0, 3, 1)):
                want = np.full((len(range(s0, s1, step)), 3), np.nan)
                part = x[s0:s1:step]
                want[: part.shape[0]] = part
                np.testing.assert_array_equal(rows.read(s0, s1, step), want)
        rows = rb.H5Rows(path, fh["sparse"], 3)
        np.testing.assert_array_equal(rows.read(99_990, 100_010, 1), np.concatenate(
            [x[99_990:100_000], np.full((10, 3), 7.0)]))
        info = fh["one"].id.get_chunk_info(0)
    data = bytearray(path.read_bytes())
    data[info.byte_offset + 1000 : info.byte_offset + 5000] = np.random.default_rng(1).integers(
        0, 256, 4000, dtype=np.uint8).tobytes()
    bad = tmp_path / "damaged.hdf5"
    bad.write_bytes(bytes(data))
    with h5py.File(bad, "r") as fh:
        rows = rb.H5Rows(bad, fh["one"], 3)
        with pytest.raises(ValueError, match=r"damaged\.hdf5: the HDF5 file cannot be read, "
                                             r"truncated or corrupted \(error: Error -3"):
            for s0 in range(0, x.shape[0], 997):
                rows.read(s0, s0 + 997)


def test_a_one_chunk_broad_trial_through_the_command_is_streamed(tmp_path, monkeypatch,
                                                                 long_paths):
    """A BROAD trial as BROAD stores one (a gzip chunk per dataset) whose chunks are too
    large to keep (``H5_CHUNK_CACHE_MAX`` set below them): ``dualarc estimate`` streams its
    datasets (h5py reads none of the IMU rows) and writes the numbers of the log read
    whole."""
    import h5py

    path = write_broad(tmp_path / "one-chunk.hdf5", chunks=N)
    with h5py.File(path) as fh:
        assert fh["imu_gyr"].chunks == (N, 3)
    monkeypatch.setattr(rb, "H5_CHUNK_CACHE_MAX", 50_000)  # the chunks: 96,000 bytes or more
    monkeypatch.setattr(rb, "H5_STREAM_ROWS", 500, raising=False)
    asked: set[str] = set()
    get = h5py.Dataset.__getitem__

    def recording(self, key):
        asked.add(self.name.strip("/"))
        return get(self, key)

    with monkeypatch.context() as m:
        m.setattr(h5py.Dataset, "__getitem__", recording)
        blocks = _estimate(path, tmp_path / "blocks")
    assert blocks["log_read_in_blocks"]
    assert not asked & {"imu_gyr", "imu_acc", "imu_mag", "opt_quat"}, asked
    _chunked_vs_in_memory(path, tmp_path / "again", monkeypatch)


# --------------------------------------------------------------------------- the command
@pytest.mark.parametrize("fmt", ["hdf5", "ulg"])
def test_cli_long_log_read_in_blocks_writes_the_in_memory_numbers(tmp_path, monkeypatch,
                                                                  long_paths, fmt):
    """``dualarc estimate`` on a long BROAD trial (occluded reference rows, a magnetometer)
    and PX4 log read block by block (reads of 97 samples, chunks of 333) writes every array
    of the same long-log path on the log read whole, and the same metrics and health."""
    if fmt == "ulg":
        pytest.importorskip("pyulog")
        path = write_ulog(tmp_path / "flight.ulg")
    else:
        path = write_broad(tmp_path / "trial.hdf5", occluded=True)
    blocks, _ = _chunked_vs_in_memory(path, tmp_path, monkeypatch)
    assert blocks["models"][-1] == "Magnetometer"
    assert blocks["inclination_rmse_deg"] is not None and blocks["scored_samples"] > 3000


def test_cli_frame_of_a_block_read_log_is_turned_block_by_block(tmp_path, monkeypatch,
                                                                long_paths):
    path = write_broad(tmp_path / "trial.hdf5")
    blocks, _ = _chunked_vs_in_memory(path, tmp_path, monkeypatch, "--frame", "RFU",
                                      "--output-frame", "ENU", "--quaternion-order", "xyzw")
    assert blocks["frame"] == "RFU"


def test_hdf5_datasets_are_read_a_block_at_a_time(tmp_path, monkeypatch, long_paths):
    """Through the whole command (reading, checks, filter, metrics) every read of a
    per-sample dataset asks for 97 rows at most."""
    import h5py

    path = write_broad(tmp_path / "trial.hdf5", occluded=True)
    asked: dict[str, list[int]] = {}
    get = h5py.Dataset.__getitem__

    def recording(self, key):
        key_0 = key[0] if isinstance(key, tuple) else key
        rows = (len(range(*key_0.indices(self.shape[0]))) if isinstance(key_0, slice)
                else self.shape[0])
        asked.setdefault(self.name.strip("/"), []).append(rows)
        return get(self, key)

    monkeypatch.setattr(h5py.Dataset, "__getitem__", recording)
    out = _estimate(path, tmp_path / "out")
    assert out["log_read_in_blocks"]
    # the optical position is carried (truth['position_enu']), never needed whole or read
    assert set(asked) == {"imu_gyr", "imu_acc", "imu_mag", "opt_quat", "movement"}
    assert max(max(v) for v in asked.values()) <= 97
    assert sum(asked["imu_gyr"]) >= 3 * N  # read more than once, never whole


def test_ulog_is_read_a_block_at_a_time_and_pyulog_loads_no_topic(tmp_path, monkeypatch,
                                                                  long_paths):
    pyulog = pytest.importorskip("pyulog")
    path = write_ulog(tmp_path / "flight.ulg")
    asked, filters = [], []
    read = rb.UlogRecords.read

    def recording(self, s0, s1, step=1, fields=None):
        asked.append(len(range(s0, s1, step)))
        return read(self, s0, s1, step, fields)

    class Recorded(pyulog.ULog):
        def __init__(self, path, names=None, *a, **k):
            super().__init__(path, names, *a, **k)
            # the filter, and the records its topic arrays hold
            filters.append((names, sum(v.size for d in self.data_list for v in d.data.values())))

    monkeypatch.setattr(rb.UlogRecords, "read", recording)
    monkeypatch.setattr(pyulog, "ULog", Recorded)
    out = _estimate(path, tmp_path / "out")
    assert out["log_read_in_blocks"] and out["health"]["verdict"] == "ok"
    # the definitions, then the parse that keeps the two topics' offsets: no record held
    assert filters == [([], 0), (["sensor_combined", "vehicle_attitude"], 0)]
    assert asked and max(asked) <= 97 and sum(asked) >= 3 * N
