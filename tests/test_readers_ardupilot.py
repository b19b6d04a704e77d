"""The ArduPilot DataFlash reader (``read_ardupilot``, ``read_log`` on ``.bin``) on logs the
test writes itself: pymavlink has no DataFlash writer, so :class:`DataFlash` packs the FMT
messages and the data messages as ArduPilot 4.x does (``A3 95 id`` then the packed fields).

The motion is the project's simulated 60 deg turn (the aircraft rolls into it from 20 s):
its gyro and accelerometer as the IMU at 100 Hz, its GNSS velocity as GPS (10 Hz), its
airspeed as ARSP (10 Hz), a field of 50 uT rotated into the body as MAG (50 Hz), its true
attitude as ATT (10 Hz, centidegrees), as ArduPilot stores each (float32, int16
centidegrees, milligauss).
"""

from __future__ import annotations

import math
import struct
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from dualarc.attitude import euler_to_quat, quat_rotate, quat_to_euler
from dualarc.readers import SUPPORTED_FORMATS, inclination_error, read_log
from dualarc.readers_ardupilot import read_ardupilot
from dualarc.units import DEG

pytest.importorskip("pymavlink", reason="pymavlink is not installed (pip install pymavlink, "
                                        "or the 'ardupilot' extra)")

#: struct codes of the DataFlash format characters (pymavlink's FORMAT_TO_STRUCT).
STRUCT = {"b": "b", "B": "B", "h": "h", "H": "H", "i": "i", "I": "I", "f": "f", "d": "d",
          "q": "q", "Q": "Q", "n": "4s", "N": "16s", "Z": "64s", "c": "h", "C": "H", "e": "i",
          "E": "I", "L": "i", "M": "b"}
#: ArduPilot 4.x message formats (libraries/AP_Logger/LogStructure.h and the libraries that
#: log them): name -> (id, format, columns).
FORMATS = {
    "IMU": (10, "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz"),
    "GPS": (11, "QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,"
                                   "Yaw,U"),
    "ARSP": (12, "QBffcffBBffB", "TimeUS,I,Airspeed,DiffPress,Temp,RawPress,Offset,U,H,Hp,TR,Pri"),
    "MAG": (13, "QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S"),
    "ATT": (14, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "MSG": (15, "QZ", "TimeUS,Message"),
    "PARM": (16, "QNff", "TimeUS,Name,Value,Default"),
}
T0_US = 12_345_678  # microseconds since boot of the first IMU sample
MAG_NED_MG = np.array([200.0, 30.0, 430.0])  # milligauss, north and down


class DataFlash:
    """A DataFlash log being written: ``fmt(name)`` once per message type, then
    ``msg(name, *values)`` in the order of the format's columns."""

    def __init__(self, formats: dict[str, tuple[int, str, str]] | None = None) -> None:
        self.formats = dict(FORMATS if formats is None else formats)
        self.buf = bytearray(b"\xa3\x95\x80" + struct.pack(
            "<BB4s16s64s", 0x80, 89, b"FMT", b"BBnNZ", b"Type,Length,Name,Format,Columns"))
        for name in self.formats:
            self.fmt(name)

    def _struct(self, name: str) -> struct.Struct:
        return struct.Struct("<" + "".join(STRUCT[c] for c in self.formats[name][1]))

    def fmt(self, name: str) -> None:
        mid, fmt, cols = self.formats[name]
        self.buf += b"\xa3\x95\x80" + struct.pack(
            "<BB4s16s64s", mid, 3 + self._struct(name).size, name.encode(), fmt.encode(),
            cols.encode())

    def msg(self, name: str, *values) -> None:
        vals = [v.encode() if isinstance(v, str) else v for v in values]
        self.buf += bytes([0xA3, 0x95, self.formats[name][0]]) + self._struct(name).pack(*vals)

    def write(self, path: Path) -> Path:
        path.write_bytes(bytes(self.buf))
        return path


def _sim():
    """The simulated 60 deg turn, 40 s at 100 Hz (the roll-in from 20 s)."""
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(7)
    sc = get_scenario("turn60").with_options(duration=40.0)
    return measure(run_scenario(sc, rng=rng), "thesis", rng, array=None)


def _centideg(a_rad: np.ndarray, wrap: bool = False) -> np.ndarray:
    d = np.degrees(a_rad)
    if wrap:
        d = np.mod(d, 360.0)
    return np.rint(d * 100.0).astype(int) % 36000 if wrap else np.rint(d * 100.0).astype(int)


def _write(path: Path, sim, *, firmware="ArduPlane V4.5.7 (2b6f3a1c)", q_enable=0.0,
           imu=True, n: int | None = None) -> dict:
    """The log of ``sim`` (its first ``n`` samples) as ArduPilot stores it; returns what was
    written (time stamps, the integer magnetometer and attitude, the true attitude)."""
    df = DataFlash()
    us = T0_US + np.rint((sim.time - sim.time[0]) * 1e6).astype(np.int64)
    q_true = sim.truth["quaternion"][0]
    eul = quat_to_euler(q_true)
    mag_mg = np.rint(quat_rotate(q_true * np.array([1, -1, -1, -1]), MAG_NED_MG)).astype(int)
    att = {"roll": _centideg(eul[:, 0]), "pitch": _centideg(eul[:, 1]),
           "yaw": _centideg(eul[:, 2], wrap=True)}
    v = sim.gnss_velocity[0]
    if firmware:
        df.msg("MSG", int(us[0]) - 1000, firmware)
    df.msg("PARM", int(us[0]) - 900, "Q_ENABLE", q_enable, 0.0)
    df.msg("GPS", int(us[0]) - 500, 0, 1, 0, 0, 0, 99, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 1)  # no fix
    for k in range(sim.n_samples if n is None else n):
        t = int(us[k])
        if imu:
            g, a = sim.gyro[0, k], sim.accel[0, k]
            df.msg("IMU", t, 0, *g, *a, 0, 0, 25.0, 1, 1, 400, 400)
            df.msg("IMU", t, 1, *(g + 0.1), *(a + 1.0), 0, 0, 25.0, 1, 1, 400, 400)
        if np.isfinite(v[k, 0]):
            spd = math.hypot(v[k, 0], v[k, 1])
            crs = math.degrees(math.atan2(v[k, 1], v[k, 0])) % 360.0
            df.msg("GPS", t, 0, 3, 0, 2300, 12, 80, 524000000, 134000000, 600000,
                   spd, crs, v[k, 2], 0.0, 1)
        if k % 10 == 5:
            df.msg("ARSP", t, 0, sim.airspeed[0, k], 0.0, 1500, 0.0, 0.0, 1, 1, 0.0, 0.0, 1)
        if k % 2 == 0:
            df.msg("MAG", t, 0, *mag_mg[k], 0, 0, 0, 0, 0, 0, 1, 0)
        if k % 10 == 0:
            df.msg("ATT", t, 0, att["roll"][k], 0, att["pitch"][k], 0, att["yaw"][k], 0, 0, 1)
    df.write(path)
    return {"us": us, "mag_mg": mag_mg, "att": att, "q_true": q_true}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    sim = _sim()
    path = tmp_path_factory.mktemp("ardupilot") / "plane.bin"
    info = _write(path, sim)
    return sim, path, info


def test_the_arrays_come_back_as_logged(written):
    """Time, gyro and accelerometer exactly (float32 as stored); the first IMU instance (the
    second's readings are offset and must not appear); FRD/NED, no conversion."""
    sim, path, info = written
    log = read_ardupilot(path)
    assert log.n_samples == sim.n_samples
    np.testing.assert_allclose(log.time, (info["us"] - T0_US) * 1e-6, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log.gyro[0], sim.gyro[0].astype(np.float32))
    np.testing.assert_array_equal(log.accel[0], sim.accel[0].astype(np.float32))
    meta = log.metadata
    assert meta["start_time_us"] == T0_US
    assert meta["messages"]["imu"] == "IMU (instance 0 of [0, 1])"
    assert "no conversion" in meta["frames"] and "FRD" in meta["frames"]
    assert "NED" in meta["frames"]
    assert meta["sample_rate_hz"] == pytest.approx(100.0, rel=1e-9)
    assert meta["gyro_sample"] == "instantaneous"
    assert "warnings" not in meta and not meta["file_check"]["corrupted"]


def test_gnss_airspeed_magnetometer_units_and_alignment(written):
    """GPS: NED from speed, course (deg) and VZ, at the fix's own IMU sample, NaN between,
    the no-fix message left out; ARSP held from its sample on (NaN before the first);
    MAG milligauss -> uT, held."""
    sim, path, info = written
    log = read_ardupilot(path)
    v_sim = sim.gnss_velocity[0]
    fixes = np.isfinite(v_sim[:, 0])
    vel = log.gnss_velocity[0]
    np.testing.assert_array_equal(np.isfinite(vel[:, 0]), fixes)
    # float32 storage of speed (154 m/s) and course (deg): within 2e-4 m/s
    np.testing.assert_allclose(vel[fixes], v_sim[fixes], atol=2e-4)
    air = log.airspeed[0]
    k = np.arange(log.n_samples)
    last = (k - 5) // 10 * 10 + 5  # the latest ARSP sample (written at k % 10 == 5)
    assert np.all(np.isnan(air[:5]))
    np.testing.assert_array_equal(air[5:], sim.airspeed[0, last[5:]].astype(np.float32))
    assert log.metadata["allow_missing"] is True  # the airspeed before its first sample
    mag = log.magnetometer[0]
    np.testing.assert_allclose(mag, 0.1 * info["mag_mg"][k // 2 * 2], rtol=0, atol=1e-12)
    assert log.metadata["units"]["magnetometer"].startswith("uT")
    assert "3D fixes" in log.metadata["messages"]["gnss"]


def test_reference_from_att_degrees(written):
    """ATT (centidegrees) -> body->NED quaternion: at ATT's samples the Euler angles as
    logged; between them interpolated: within 0.05 deg of the true attitude through the
    roll-in (measured 0.019 deg: centidegree steps and the curvature of the path between
    samples 0.1 s apart; ATT held instead of interpolated would be off by up to 1 deg)."""
    _, path, info = written
    log = read_ardupilot(path)
    ref = log.reference_quaternion[0]
    at = np.arange(0, log.n_samples, 10)
    att = info["att"]
    want = euler_to_quat(att["roll"][at] / 100.0 * DEG, att["pitch"][at] / 100.0 * DEG,
                         att["yaw"][at] / 100.0 * DEG)
    d = np.minimum(np.abs(ref[at] - want).max(-1), np.abs(ref[at] + want).max(-1))
    assert d.max() < 1e-12
    inc = inclination_error(ref[: at[-1] + 1], info["q_true"][: at[-1] + 1])
    assert np.degrees(inc.max()) < 0.05
    assert np.all(np.isnan(ref[at[-1] + 1:]))  # after the last ATT sample: no reference
    assert log.metadata["reference"].startswith("ArduPilot ATT")
    assert log.metadata["reference_rate_hz"] == pytest.approx(10.0, rel=1e-9)


def test_vehicle_from_the_firmware(tmp_path, written):
    """ArduPlane: an aircraft; a QuadPlane (Q_ENABLE 1) and ArduCopter: generic, as the PX4
    reader's MAV_TYPE; no firmware message: no vehicle said."""
    sim, path, _ = written
    meta = read_ardupilot(path).metadata
    assert meta["vehicle"] == "aircraft"
    assert "ArduPlane" in meta["vehicle_from"] and "Q_ENABLE = 0" in meta["vehicle_from"]
    cases = {"quadplane.bin": ("ArduPlane V4.5.7 (2b6f3a1c)", 1.0, "generic"),
             "copter.bin": ("ArduCopter V4.5.7 (2b6f3a1c)", 0.0, "generic")}
    for name, (fw, q, vehicle) in cases.items():
        _write(tmp_path / name, sim, firmware=fw, q_enable=q, n=200)
        meta = read_ardupilot(tmp_path / name).metadata
        assert meta["vehicle"] == vehicle, name
        assert fw in meta["vehicle_from"]
    _write(tmp_path / "none.bin", sim, firmware=None, n=200)
    assert "vehicle" not in read_ardupilot(tmp_path / "none.bin").metadata


def test_read_log_dispatch_and_one_table(written):
    pd = pytest.importorskip("pandas")
    sim, path, _ = written
    assert ".bin" in SUPPORTED_FORMATS
    log = read_log(path)
    df = log.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == sim.n_samples
    for col in ("gyro_x_rad_s", "airspeed_m_s", "gnss_vn_m_s", "ref_q0", "mag_x"):
        assert col in df.columns
    assert "ATT interpolated" in df.attrs["alignment"]


def test_the_estimator_runs_on_it(written):
    """The default estimate of the log (an aircraft: GNSS-aided, the magnetometer): no run
    fails, and it follows ArduPilot's attitude (here the simulation's truth) through the
    roll into the 60 deg turn."""
    from dualarc.estimators.filter import estimate

    _, path, _ = written
    log = read_ardupilot(path)
    est = estimate(log)
    assert np.all(est.status == -1)
    inc = np.degrees(inclination_error(est, log.reference_quaternion)[0])
    print(f"ArduPilot log: inclination against ATT, RMSE {np.sqrt(np.nanmean(inc**2)):.3f} "
          f"deg, max {np.nanmax(inc):.3f} deg; verdict {est.metadata['health']['verdict']}")
    assert np.sqrt(np.nanmean(inc**2)) < 0.5
    assert est.metadata["health"]["verdict"] == "ok"


# ------------------------------------------------------------------------------ bad input
def test_truncated_file_is_read_as_far_as_it_goes(tmp_path, written):
    _, path, _ = written
    data = path.read_bytes()
    cut = tmp_path / "cut.bin"
    cut.write_bytes(data[: len(data) // 2 + 7])
    with pytest.warns(UserWarning, match="truncated"):
        log = read_ardupilot(cut)
    assert 0 < log.n_samples < 4001
    assert log.metadata["file_check"]["truncated_bytes"] > 0
    assert any("truncated" in w for w in log.metadata["warnings"])


def test_no_imu_is_refused_naming_the_file(tmp_path, written):
    sim, path, _ = written
    p = tmp_path / "noimu.bin"
    _write(p, sim, imu=False, n=300)
    with pytest.raises(ValueError, match=r"noimu\.bin: no IMU message in the log.*ATT"):
        read_ardupilot(p)
    # cut inside the FMT messages: no IMU message either, and the file is said truncated
    head = tmp_path / "head.bin"
    head.write_bytes(path.read_bytes()[:300])
    with pytest.raises(ValueError, match=r"head\.bin: no IMU message.*truncated"):
        read_ardupilot(head)


def test_not_a_dataflash_file(tmp_path):
    p = tmp_path / "garbage.bin"
    p.write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(ValueError, match=r"garbage\.bin: not an ArduPilot DataFlash log.*A3 95 80"):
        read_ardupilot(p)
    empty = tmp_path / "empty.bin"
    empty.write_bytes(b"")
    with pytest.raises(ValueError, match="not an ArduPilot DataFlash log"):
        read_log(empty)


def test_corrupted_bytes_are_skipped_and_said(tmp_path, written, capfd):
    """Five bytes that are no message, between two messages: skipped, said (a warning,
    ``file_check``, pymavlink's own words kept there, not printed), every sample read."""
    sim, path, _ = written
    data = path.read_bytes()
    mid = data.find(b"\xa3\x95", len(data) // 2)  # a message boundary
    bad = tmp_path / "bad.bin"
    bad.write_bytes(data[:mid] + b"\x01\x02\x03\x04\x05" + data[mid:])
    with pytest.warns(UserWarning, match="corrupted: 5 byte"):
        log = read_ardupilot(bad)
    check = log.metadata["file_check"]
    assert check["corrupted"] and check["bad_bytes"] == 5 and check["bad_at"] == mid
    assert any("bad header" in m or "Skipped" in m for m in check["reader_messages"])
    assert log.n_samples == sim.n_samples
    np.testing.assert_array_equal(log.gyro, read_ardupilot(path).gyro)
    out, err = capfd.readouterr()
    assert "bad header" not in out + err


def test_imu_without_a_field_is_refused(tmp_path, written):
    sim, _, _ = written
    formats = dict(FORMATS, IMU=(10, "QBfffffIIfBBHH",
                                 "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,EG,EA,T,GH,AH,GHz,AHz"))
    p = tmp_path / "noaccz.bin"
    df = DataFlash(formats)
    df.msg("IMU", T0_US, 0, *sim.gyro[0, 0], *sim.accel[0, 0, :2], 0, 0, 25.0, 1, 1, 400, 400)
    df.write(p)
    with pytest.raises(ValueError, match=r"noaccz\.bin: message IMU lacks field\(s\) \['AccZ'\]"):
        read_ardupilot(p)


def test_missing_pymavlink_names_the_extra(tmp_path, written, monkeypatch):
    _, path, _ = written
    monkeypatch.setitem(sys.modules, "pymavlink", None)
    with pytest.raises(ImportError, match=r"pymavlink.*dualarc\[ardupilot\]"):
        read_ardupilot(path)


# ------------------------------------------------------------------------------ IMU rows
def _imu_only(path: Path, n: int = 300, *, stamps=None, unhealthy=None) -> np.ndarray:
    """A log of ``n`` IMU samples of a still sensor at 100 Hz, instance 0 and 1, each
    sample's gyro x its row number x 1e-4 rad/s (to tell the rows apart); ``stamps``:
    instance 0's TimeUS (default 10 ms apart); ``unhealthy``: row -> (GH, AH) of instance
    0.  Instance 1 is unhealthy on every row.  Returns instance 0's gyro as logged."""
    df = DataFlash()
    us = T0_US + 10_000 * np.arange(n) if stamps is None else np.asarray(stamps)
    gyro = np.zeros((n, 3), np.float32)
    gyro[:, 0] = 1e-4 * np.arange(n)
    for k in range(n):
        gh, ah = (unhealthy or {}).get(k, (1, 1))
        df.msg("IMU", int(us[k]), 0, *gyro[k], 0.0, 0.0, -9.8, 0, 0, 25.0, gh, ah, 400, 400)
        df.msg("IMU", int(us[k]), 1, *gyro[k], 0.0, 0.0, -9.8, 0, 0, 25.0, 0, 0, 400, 400)
    df.write(path)
    return gyro.astype(float)


def test_imu_samples_flagged_unhealthy_are_counted_and_kept(tmp_path):
    """IMU rows with ``GH`` or ``AH`` = 0 (ArduPilot's own health bits): counted in
    ``file_check['imu_unhealthy_samples']``, one warning, every sample kept as logged; the
    instance not read (1, unhealthy throughout) does not count."""
    bad = {**{k: (0, 1) for k in range(50, 55)}, **{k: (1, 0) for k in range(120, 123)},
           200: (0, 0)}
    logged = _imu_only(tmp_path / "unhealthy.bin", unhealthy=bad)
    with pytest.warns(UserWarning, match="flagged unhealthy"):
        log = read_ardupilot(tmp_path / "unhealthy.bin")
    assert log.metadata["file_check"]["imu_unhealthy_samples"] == 9
    said = [w for w in log.metadata["warnings"] if "unhealthy" in w]
    assert said == ["9 IMU sample(s) flagged unhealthy by ArduPilot (GH or AH = 0) kept as "
                    "logged"]
    assert log.n_samples == 300
    np.testing.assert_array_equal(log.gyro[0], logged)
    _imu_only(tmp_path / "healthy.bin")
    clean = read_ardupilot(tmp_path / "healthy.bin")
    assert clean.metadata["file_check"]["imu_unhealthy_samples"] == 0
    assert not any("unhealthy" in w for w in clean.metadata.get("warnings", []))


def test_imu_samples_with_a_repeated_time_stamp_are_dropped_and_said(tmp_path):
    """Two IMU samples with the TimeUS of the one before them: dropped (the first of the
    three kept), ``metadata['dropped_samples']`` and ``file_check['dropped_samples']`` 2,
    one warning; the time then strictly increasing."""
    stamps = T0_US + 10_000 * np.arange(300)
    stamps[[100, 101]] = stamps[99]
    logged = _imu_only(tmp_path / "repeated.bin", stamps=stamps)
    with pytest.warns(UserWarning, match="dropped to keep time strictly increasing"):
        log = read_ardupilot(tmp_path / "repeated.bin")
    assert log.metadata["dropped_samples"] == 2
    assert log.metadata["file_check"]["dropped_samples"] == 2
    said = [w for w in log.metadata["warnings"] if "dropped" in w]
    assert said == ["2 IMU sample(s) with a repeated or earlier TimeUS dropped to keep time "
                    "strictly increasing (metadata['file_check'])"]
    assert log.n_samples == 298 and np.all(np.diff(log.time) > 0)
    np.testing.assert_array_equal(log.gyro[0], np.delete(logged, [100, 101], axis=0))


def test_an_imu_sample_with_an_earlier_time_stamp_is_dropped_and_said(tmp_path):
    """An IMU sample stamped before the one logged ahead of it (and repeating no stamp):
    dropped, counted and warned, as the failure-mode table says."""
    stamps = T0_US + 10_000 * np.arange(300)
    stamps[200] = stamps[150] + 5_000
    _imu_only(tmp_path / "earlier.bin", stamps=stamps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = read_ardupilot(tmp_path / "earlier.bin")
    assert log.metadata["dropped_samples"] == 1 and log.n_samples == 299
    assert any("dropped" in w for w in log.metadata.get("warnings", []))
