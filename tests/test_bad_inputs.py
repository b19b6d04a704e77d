"""A corpus of bad inputs, generated here into ``tmp_path``: every reader and the sensor log
give a clear error naming the file (never a traceback from numpy, h5py or pyulog, never
numpy's advice to load with pickle), or read what they can and say so in
``metadata['warnings']``; unit and time mistakes are caught from more than the peak value.

Issue 12 (reliability review), items 2, 5 and 7; ``docs/reliability.md`` lists the same.
"""

from __future__ import annotations

import json
import os
import pickle
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

from dualarc.readers import read_broad, read_log, read_px4
from dualarc.sensors.log import SensorLog, SensorLogWarning
from dualarc.sensors.simulate import measure
from dualarc.units import DEG, G0
from dualarc.validation import load_toml

DATA = Path(os.environ.get("DUALARC_SHARED_DATA")
            or Path(__file__).resolve().parents[1] / ".." / "shared" / "data").resolve()
PX4 = DATA / "px4" / "sample.ulg"
BROAD02 = DATA / "broad" / "02_undisturbed_slow_rotation_B.hdf5"


def _data_reason(path: Path) -> str:
    return (f"real data not found: {path}; set DUALARC_SHARED_DATA to the folder that holds "
            "broad/ and px4/ (default: ../shared/data beside the project)")


# skip marks, evaluated per test, so that pytest reports each skip at its own test (a skip
# raised inside a fixture or helper is reported at the helper's line)
needs_broad02 = pytest.mark.skipif(not BROAD02.exists(), reason=_data_reason(BROAD02))
needs_px4 = pytest.mark.skipif(not PX4.exists(), reason=_data_reason(PX4))


def _rest_log(n=400, rate=100.0, **meta):
    """A log at rest: gyro bias + noise in rad/s, accelerometer -g on z."""
    rng = np.random.default_rng(5)
    t = np.arange(n) / rate
    gyro = np.array([0.004, -0.003, 0.002]) + 0.002 * rng.standard_normal((n, 3))
    accel = np.tile([0.0, 0.0, -G0], (n, 1)) + 0.03 * rng.standard_normal((n, 3))
    return t, gyro, accel, meta


def _log(t, gyro, accel, meta=None, **kw):
    return SensorLog(time=t, gyro=gyro[None], accel=accel[None], metadata=meta or {}, **kw)


@pytest.fixture(scope="module")
def flight():
    """Phase III in severe turbulence with the thesis sensors: a flight log peaking at
    24 deg/s (the review's case), with its reference attitude."""
    from dualarc.plant.scenarios import run_scenario

    traj = run_scenario("phase3", turbulence="severe", rng=np.random.default_rng(1))
    return measure(traj, rng=np.random.default_rng(0), array=None, air_data_noise=None,
                   gnss_velocity_std=None)


@pytest.fixture(scope="module")
def good_npz(tmp_path_factory):
    t, g, a, _ = _rest_log()
    path = tmp_path_factory.mktemp("npz") / "good.npz"
    _log(t, g, a, {"source": "test"}).save(path)
    return path


def _no_pickle_advice(exc: BaseException) -> None:
    text = str(exc)
    assert "allow_pickle=True" not in text and "allow_pickle = True" not in text
    assert "Traceback" not in text


# ------------------------------------------------------------------------------------------
# .npz
# ------------------------------------------------------------------------------------------
def test_npz_empty_truncated_garbage_and_npy(tmp_path, good_npz):
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    with pytest.raises(ValueError, match=r"empty\.npz: empty file") as info:
        read_log(empty)
    _no_pickle_advice(info.value)

    data = good_npz.read_bytes()
    for cut in (len(data) // 2, len(data) - 30, 40):
        trunc = tmp_path / f"trunc{cut}.npz"
        trunc.write_bytes(data[:cut])
        with pytest.raises(ValueError, match=rf"trunc{cut}\.npz") as info:
            read_log(trunc)
        _no_pickle_advice(info.value)
        assert "truncated" in str(info.value) or "damaged" in str(info.value)

    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(os.urandom(2000))
    with pytest.raises(ValueError, match=r"garbage\.npz: not a dualarc sensor log") as info:
        read_log(garbage)
    _no_pickle_advice(info.value)
    assert "pickle" not in str(info.value)  # numpy would advise allow_pickle here

    npy = tmp_path / "array.npz"
    with open(npy, "wb") as fh:
        np.save(fh, np.zeros(3))
    with pytest.raises(ValueError, match=r"array\.npz: not a dualarc sensor log: an \.npz"):
        read_log(npy)

    # a corrupted member (CRC or deflate error) inside an intact zip directory
    bad = tmp_path / "crc.npz"
    raw = bytearray(data)
    mid = len(raw) // 3
    raw[mid : mid + 16] = bytes(16)
    bad.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match=r"crc\.npz") as info:
        read_log(bad)
    _no_pickle_advice(info.value)


def test_npz_without_metadata_or_fields(tmp_path):
    t, g, a, _ = _rest_log()
    p = tmp_path / "nometa.npz"
    np.savez(p, format=np.array("dualarc.SensorLog/1"), time=t, gyro=g[None], accel=a[None])
    with pytest.raises(ValueError, match=r"nometa\.npz: the archive lacks the entry "
                                         r"\['metadata'\]"):
        SensorLog.load(p)
    p2 = tmp_path / "badmeta.npz"
    np.savez(p2, format=np.array("dualarc.SensorLog/1"), time=t, gyro=g[None], accel=a[None],
             metadata=np.array("{not json"))
    with pytest.raises(ValueError, match=r"badmeta\.npz: entry 'metadata' is not valid JSON"):
        SensorLog.load(p2)
    p3 = tmp_path / "shape.npz"
    np.savez(p3, format=np.array("dualarc.SensorLog/1"), time=t, gyro=g[None, :10],
             accel=a[None], metadata=np.array("{}"))
    with pytest.raises(ValueError, match=r"shape\.npz: SensorLog field 'gyro' must have shape"):
        SensorLog.load(p3)
    p4 = tmp_path / "other.npz"
    np.savez(p4, x=np.zeros(3))
    with pytest.raises(ValueError, match="not a dualarc sensor log"):
        SensorLog.load(p4)


class _Payload:
    """Unpickling this would create the marker file (code running from a crafted file)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def test_npz_never_unpickles(tmp_path):
    """Already held before issue 12 (allow_pickle=False); kept held."""
    marker = tmp_path / "pwned"
    t, g, a, _ = _rest_log()
    evil = tmp_path / "evil.npz"
    obj = np.empty(1, dtype=object)
    obj[0] = _Payload(marker)
    np.savez(evil, format=np.array("dualarc.SensorLog/1"), time=t, gyro=g[None], accel=a[None],
             metadata=obj)
    assert not marker.exists()
    with pytest.raises(ValueError, match=r"evil\.npz: entry 'metadata' holds Python objects "
                                         r"\(pickled\).*never loaded") as info:
        read_log(evil)
    _no_pickle_advice(info.value)
    assert not marker.exists()
    # a raw pickle named .npz: not a zip archive, refused before numpy sees it
    raw = tmp_path / "raw.npz"
    raw.write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(ValueError, match=r"raw\.npz: not a dualarc sensor log"):
        read_log(raw)
    assert not marker.exists()
    with zipfile.ZipFile(evil) as z:  # the payload really is in the file
        assert any(n.startswith("metadata") for n in z.namelist())


# ------------------------------------------------------------------------------------------
# CSV and its sidecars
# ------------------------------------------------------------------------------------------
_HEADER = ("time_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,"
           "accel_z_m_s2")


def _csv(path: Path, n=300, rate=100.0, scale_t=1.0, gyro=(0.001, 0.002, -0.001)) -> Path:
    rows = [_HEADER] + [f"{k / rate * scale_t!r},{gyro[0]},{gyro[1]},{gyro[2]},0.1,0.0,-9.8"
                        for k in range(n)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_csv_utf8_and_sidecar_errors_name_the_file(tmp_path):
    p = tmp_path / "latin.csv"
    p.write_bytes(_HEADER.encode() + b"\n0,0,0,0,0,0,-9.8 \xe9t\xe9\n")
    with pytest.raises(ValueError, match=r"latin\.csv: the CSV sensor log is not UTF-8 text "
                                         r"\(byte 0xe9 at offset"):
        read_log(p)
    ok = _csv(tmp_path / "ok.csv")
    side = tmp_path / "ok.csv.metadata.json"
    side.write_text("{broken")
    with pytest.raises(ValueError, match=r"ok\.csv\.metadata\.json: the metadata sidecar is not "
                                         "valid JSON"):
        read_log(ok)
    side.write_bytes(b'{"source": "caf\xe9"}')
    with pytest.raises(ValueError, match=r"ok\.csv\.metadata\.json: the metadata sidecar is not "
                                         "UTF-8"):
        read_log(ok)
    side.write_text("[1, 2]")
    with pytest.raises(ValueError, match="must be a JSON object"):
        read_log(ok)
    side.unlink()
    geo = tmp_path / "ok.csv.geometry.json"
    geo.write_text('{"names": 1}')
    with pytest.raises(ValueError, match=r"ok\.csv\.geometry\.json: not a valid array geometry"):
        read_log(ok)
    geo.unlink()
    assert read_log(ok).n_samples == 300


@pytest.mark.parametrize("value", [-9.81, 1e6, 0.0, 9.80665 / G0, "abc", True, float("nan")])
def test_sidecar_gravity_out_of_range_is_refused(tmp_path, value):
    p = _csv(tmp_path / "g.csv")
    Path(str(p) + ".metadata.json").write_text(json.dumps({"gravity_m_s2": value}))
    with pytest.raises(ValueError, match=r"g\.csv: SensorLog metadata\['gravity_m_s2'\] \(from "
                                         r".*g\.csv\) must be the local gravity magnitude in "
                                         r"m/s\^2, 9 to 10\.5"):
        read_log(p)


def test_gravity_in_range_and_in_trajectory_metadata():
    t, g, a, _ = _rest_log()
    assert _log(t, g, a, {"gravity_m_s2": 9.7615}).metadata["gravity_m_s2"] == 9.7615
    with pytest.raises(ValueError, match=r"metadata\['trajectory'\]\['gravity_m_s2'\]"):
        _log(t, g, a, {"trajectory": {"gravity_m_s2": -9.81}})


def test_time_order_error_prints_plain_floats():
    t, g, a, _ = _rest_log()
    t = t.copy()
    t[9] = t[8]
    with pytest.raises(ValueError) as info:
        _log(t, g, a)
    text = str(info.value)
    assert "np.float64" not in text
    assert "sample 9 (t = 0.08 s) follows t = 0.08 s" in text


# ------------------------------------------------------------------------------------------
# units and time
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("scale", "unit", "how"), [(1e3, "milliseconds", "divide by 1e3"),
                                                     (1e6, "microseconds", "divide by 1e6"),
                                                     (1e9, "nanoseconds", "divide by 1e9")])
def test_time_in_ms_us_ns_is_caught(tmp_path, scale, unit, how):
    p = _csv(tmp_path / "t.csv", scale_t=scale)
    with pytest.raises(ValueError) as info:
        read_log(p)
    text = str(info.value)
    assert "t.csv: SensorLog field 'time'" in text
    assert f"implies a sample rate of {100.0 / scale:.6g} Hz" in text
    assert f"time looks like it is in {unit} (that would be 100 Hz)" in text and how in text
    assert "metadata['unit_check'] = False" in text


def test_time_too_fast_and_the_opt_out():
    t, g, a, _ = _rest_log(rate=50_000.0)
    with pytest.raises(ValueError, match=r"50000 Hz, outside 1 Hz - 10000 Hz"):
        _log(t, g, a)
    assert _log(t, g, a, {"unit_check": False}).sample_rate == pytest.approx(50_000.0)


def test_time_in_ns_is_refused_before_any_estimator(tmp_path):
    """Time in ns gave ZeroDivisionError from the compiled kernel; now the log is refused
    when it is read, with the unit, whatever reads it."""
    t, g, a, _ = _rest_log(n=200)
    with pytest.raises(ValueError, match="nanoseconds"):
        _log(t * 1e9, g, a)
    p = _csv(tmp_path / "ns.csv", scale_t=1e9)
    with pytest.raises(ValueError, match=r"ns\.csv: SensorLog field 'time'.*nanoseconds"):
        read_log(p)


def test_gyro_in_deg_s_caught_in_a_flight_log_peaking_at_24_deg_s(flight):
    assert np.abs(flight.gyro).max() / DEG == pytest.approx(23.7, abs=0.5)
    deg = flight.gyro / DEG
    # as simulated (reference attitude and sensor spec in the log)
    with pytest.raises(ValueError, match=r"field 'gyro': gyro looks like deg/s: read as rad/s "
                                         r"it turns 5\d\.\d times as far as the log's reference"):
        SensorLog(time=flight.time, gyro=deg, accel=flight.accel,
                  reference_quaternion=flight.reference_quaternion,
                  metadata=dict(flight.metadata))
    # as a user's file: no reference, no spec
    with pytest.raises(ValueError) as info:
        SensorLog(time=flight.time, gyro=deg, accel=flight.accel)
    text = str(info.value)
    assert "gyro looks like deg/s" in text and "white noise" in text and "calmest" in text
    assert "multiply by pi/180" in text and "metadata['unit_check'] = False" in text
    # the same log in rad/s passes, every variant
    SensorLog(time=flight.time, gyro=flight.gyro, accel=flight.accel)
    SensorLog(time=flight.time, gyro=flight.gyro, accel=flight.accel,
              reference_quaternion=flight.reference_quaternion, metadata=dict(flight.metadata))
    # and the opt-out
    SensorLog(time=flight.time, gyro=deg, accel=flight.accel, metadata={"unit_check": False})


def test_gyro_in_deg_s_caught_at_rest():
    """At rest: bias 0.23-0.5 deg/s and noise 0.1 deg/s read as rad/s are 13-29 deg/s of
    rotation the accelerometer does not see, and an implausible noise."""
    n = 1500
    rng = np.random.default_rng(2)
    t = np.arange(n) / 200.0
    gyro_deg = np.array([0.3, -0.2, 0.4]) + 0.1 * rng.standard_normal((n, 3))
    accel = np.tile([0.0, 0.0, -G0], (n, 1)) + 0.03 * rng.standard_normal((n, 3))
    with pytest.raises(ValueError, match="gyro looks like deg/s") as info:
        _log(t, gyro_deg, accel)
    assert "turns gravity" in str(info.value) or "white noise" in str(info.value)
    assert _log(t, gyro_deg * DEG, accel).n_samples == n


def test_gyro_in_deg_s_caught_from_the_accelerometer_rotation():
    """A hand-held motion without reference or spec: the accelerometer's change of direction
    is what the gyro gives read as deg/s."""
    n, rate = 3000, 100.0
    t = np.arange(n) / rate
    # roll about x at up to 22 deg/s: specific force (0, -g sin roll, -g cos roll)
    roll = 0.6 * np.sin(2 * np.pi * 0.1 * t)
    p = np.gradient(roll, t)
    gyro = np.stack([p, 0 * p, 0 * p], axis=-1)
    accel = G0 * np.stack([0 * roll, -np.sin(roll), -np.cos(roll)], axis=-1)
    ok = _log(t, gyro, accel)
    assert ok.n_samples == n
    from dualarc.sensors.plausibility import gyro_unit_evidence

    ev = gyro_unit_evidence(t, gyro[None] / DEG, accel[None])
    assert ev.votes_verdict == "deg/s" and ev.votes_deg >= 0.5 * ev.voting_windows
    assert gyro_unit_evidence(t, gyro[None], accel[None]).votes_verdict == "rad/s"
    with pytest.raises(ValueError, match="the accelerometer's change of direction"):
        _log(t, gyro / DEG, accel)


def test_gyro_spike_is_an_outlier_not_a_unit_error():
    t, g, a, _ = _rest_log(n=600)
    g = g.copy()
    g[250, 1] = 1e30
    with pytest.warns(SensorLogWarning, match=r"gyro: 1 sample\(s\) beyond 35 rad/s \(max "
                                              r"1e\+30; the first at t = 2\.5 s, sample 250\): "
                                              "isolated outliers"):
        log = _log(t, g, a)
    out = log.metadata["gyro_outliers"]
    assert out["count"] == 1 and out["first_sample"] == 250 and out["first_time_s"] == 2.5
    assert any("not a unit error" in w for w in log.metadata["warnings"])
    # rebuilding the log (replace, run) keeps one warning, not two
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = log.run(0)
    assert len(again.metadata["warnings"]) == 1
    # an accelerometer spike (x1e29) is flagged the same way
    spiked = a.copy()
    spiked[100] *= 1e29
    with pytest.warns(SensorLogWarning, match="accel: 1 sample"):
        log = _log(t, g * (np.abs(g) < 1.0), spiked)
    assert log.metadata["accel_outliers"]["first_sample"] == 100
    # many values beyond 35 rad/s are not outliers: the old peak rule, with its numbers
    with pytest.raises(ValueError, match=r"gyro looks like deg/s: max \|w\| = 40\.0; 100\.0 % of "
                                         r"the samples beyond 35 rad/s"):
        _log(t, g * 0 + 40.0, a)


def test_unit_messages_name_the_opt_out():
    t, g, a, _ = _rest_log()
    with pytest.raises(ValueError, match=r"accel looks like it is in g.*unit_check'\] = False"):
        _log(t, g, a / G0)
    assert _log(t, g, a / G0, {"unit_check": False}).accel[0, 0, 2] == pytest.approx(-1, 0.1)


def test_allow_missing_first_accelerometer_row_nan_is_accepted():
    t, g, a, _ = _rest_log()
    a = a.copy()
    a[0] = np.nan
    with pytest.raises(ValueError, match="allow_missing"):
        _log(t, g, a)
    log = _log(t, g, a, {"allow_missing": True})
    assert np.isnan(log.accel[0, 0]).all() and np.isfinite(log.accel[0, 1:]).all()



def _banked_log(missing: int, n: int = 1500, roll_deg: float = 30.0) -> SensorLog:
    """A log at rest banked ``roll_deg`` (two runs), its accelerometer missing for its first
    ``missing`` samples in run 0 only."""
    from dualarc.attitude import euler_to_quat, quat_to_dcm_ned_to_body

    rng = np.random.default_rng(7)
    t = np.arange(n) / 100.0
    f_body = quat_to_dcm_ned_to_body(euler_to_quat(roll_deg * DEG, 0.0, 0.0)) @ [0, 0, -G0]
    accel = f_body + 0.03 * rng.standard_normal((2, n, 3))
    accel[0, :missing] = np.nan
    gyro = 0.002 * rng.standard_normal((2, n, 3))
    return SensorLog(time=t, gyro=gyro, accel=accel, metadata={"allow_missing": True})


def test_an_accelerometer_that_starts_late_levels_from_its_first_valid_samples(tmp_path):
    from dualarc.estimators.filter import estimate, estimate_to_disk

    log = _banked_log(missing=50)  # 0.5 s: the first 0.1 s holds no specific force
    est = estimate(log)
    roll0 = est.euler[:, 0, 0] / DEG
    # both runs start at the 30 deg bank (the late one from its first valid 0.1 s), not level
    np.testing.assert_allclose(roll0, 30.0, atol=0.3)
    run0 = est.metadata["health"]["runs"][0]
    assert run0["realignments"] == 0 and run0["faults"] == []  # missing is not a spike
    assert run0["accel_missing_samples"] == 50 and run0["verdict"] == "ok"  # 3 %: tolerated
    assert any("run(s) [0]: no valid specific force at the start" in n_
               for n_ in est.metadata["notes"])
    # the chunked path, its chunks shorter than the gap, finds the same start
    meta = estimate_to_disk(log, tmp_path / "chunks", chunk=16)
    np.testing.assert_array_equal(np.load(tmp_path / "chunks" / "quaternion.npy"),
                                  est.quaternion)
    assert meta["notes"] == est.metadata["notes"]


def test_a_log_without_accelerometer_data_is_degraded_and_says_it_started_level():
    from dualarc.estimators.filter import estimate

    est = estimate(_banked_log(missing=1500))
    run0, run1 = est.metadata["health"]["runs"]
    assert run0["verdict"] == "degraded"
    assert "accelerometer missing on 100 % of the samples" in run0["reasons"]
    assert any("run(s) [0]: no valid specific force in the whole log; started level" in n_
               for n_ in est.metadata["notes"])
    assert run1["verdict"] == "ok" and abs(est.euler[1, -1, 0] / DEG - 30.0) < 0.3

# ------------------------------------------------------------------------------------------
# BROAD (HDF5)
# ------------------------------------------------------------------------------------------
def _broad_file(path: Path, n=1200, rate=285.714, q=None, **over):
    h5py = pytest.importorskip("h5py")
    rng = np.random.default_rng(0)
    data = {
        "imu_gyr": 0.002 * rng.standard_normal((n, 3)),
        "imu_acc": np.tile([0.0, 0.0, G0], (n, 1)) + 0.05 * rng.standard_normal((n, 3)),
        "opt_quat": np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)) if q is None else q,
        "movement": np.r_[np.zeros(n // 2, bool), np.ones(n - n // 2, bool)],
        "opt_pos": np.zeros((n, 3)),
    }
    rate = over.pop("sampling_rate", rate)
    data.update(over)
    with h5py.File(path, "w") as fh:
        for k, v in data.items():
            if v is not None:
                fh[k] = v
        fh.attrs["sampling_rate"] = rate
    return path


def test_broad_good_synthetic_file(tmp_path):
    log = read_broad(_broad_file(tmp_path / "ok.hdf5"))
    assert log.n_samples == 1200 and "warnings" not in log.metadata


@pytest.mark.parametrize("rate", [0.0, float("nan"), float("inf"), -285.7, "fast"])
def test_broad_sampling_rate_refused(tmp_path, rate):
    p = _broad_file(tmp_path / "rate.hdf5", sampling_rate=rate)
    with pytest.raises(ValueError, match=r"rate\.hdf5: attribute 'sampling_rate' must be a "
                                         r"finite positive rate in Hz"):
        read_broad(p)


def test_broad_unequal_lengths_and_shapes(tmp_path):
    rng = np.random.default_rng(1)
    p = _broad_file(tmp_path / "len.hdf5", imu_acc=rng.standard_normal((1100, 3)))
    with pytest.raises(ValueError, match=r"len\.hdf5: datasets of unequal length \{'imu_gyr': "
                                         r"1200, 'imu_acc': 1100, 'movement': 1200\}"):
        read_broad(p)
    p = _broad_file(tmp_path / "mv.hdf5", movement=np.zeros(10, bool))
    with pytest.raises(ValueError, match="unequal length"):
        read_broad(p)
    p = _broad_file(tmp_path / "shape.hdf5", imu_gyr=np.zeros((1200, 2)))
    with pytest.raises(ValueError, match=r"shape\.hdf5: dataset 'imu_gyr' must have shape "
                                         r"\(N, 3\); got \(1200, 2\)"):
        read_broad(p)
    p = _broad_file(tmp_path / "long.hdf5", opt_quat=np.tile([1.0, 0, 0, 0], (1300, 1)))
    with pytest.raises(ValueError, match=r"'opt_quat' has 1300 rows, more than the 1200 IMU"):
        read_broad(p)


def test_broad_reference_not_unit_length_is_flagged_or_refused(tmp_path):
    q = np.tile([1.0, 0.0, 0.0, 0.0], (1200, 1))
    q[100:110] *= 1.001
    with pytest.warns(SensorLogWarning, match=r"opt_quat: 10 row\(s\) not of unit length"):
        log = read_broad(_broad_file(tmp_path / "q.hdf5", q=q))
    assert log.metadata["reference_renormalised"]["samples"] == 10
    np.testing.assert_allclose(np.linalg.norm(log.reference_quaternion[0], axis=-1), 1.0,
                               atol=1e-12)
    q[200] = [2.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"q2\.hdf5: opt_quat must hold unit quaternions; 1 "
                                         r"row\(s\) have \|q\| from 2 to 2.*refused"):
        read_broad(_broad_file(tmp_path / "q2.hdf5", q=q))


def test_broad_reference_shorter_than_the_data_is_said(tmp_path):
    q = np.tile([1.0, 0.0, 0.0, 0.0], (1000, 1))
    with pytest.warns(SensorLogWarning, match=r"opt_quat has 1000 rows for 1200 IMU samples: "
                                              r"the last 200 sample"):
        log = read_broad(_broad_file(tmp_path / "short.hdf5", q=q))
    assert log.metadata["reference_short_by"] == {"opt_quat": 200}
    ref = log.reference_quaternion[0]
    assert np.isnan(ref[1000:]).all() and np.isfinite(ref[:1000]).all()
    assert log.metadata["reference_missing_samples"] == 200


def test_broad_garbage_and_truncated_files(tmp_path):
    pytest.importorskip("h5py")
    g = tmp_path / "garbage.hdf5"
    g.write_bytes(os.urandom(4096))
    with pytest.raises(ValueError, match=r"garbage\.hdf5: cannot be read as an HDF5 file"):
        read_broad(g)
    good = _broad_file(tmp_path / "full.h5", n=20_000).read_bytes()
    t = tmp_path / "trunc.h5"
    t.write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match=r"trunc\.h5: "):
        read_broad(t)


@needs_broad02
def test_broad_real_trial_in_deg_s_is_caught():
    pytest.importorskip("h5py")
    log = read_broad(BROAD02)
    with pytest.raises(ValueError, match="gyro looks like deg/s"):
        SensorLog(time=log.time, gyro=log.gyro / DEG, accel=log.accel)
    with pytest.raises(ValueError, match="times as far as the log's reference"):
        SensorLog(time=log.time, gyro=log.gyro / DEG, accel=log.accel,
                  reference_quaternion=log.reference_quaternion)


# ------------------------------------------------------------------------------------------
# PX4 ULog
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def px4_bytes():
    pytest.importorskip("pyulog")
    if not PX4.exists():  # the tests carry needs_px4; this guards a new one that forgets it
        pytest.skip(_data_reason(PX4))
    return PX4.read_bytes()


@needs_px4
def test_ulog_truncated_is_read_in_part_and_says_so(tmp_path, px4_bytes):
    p = tmp_path / "cut.ulg"
    p.write_bytes(px4_bytes[: len(px4_bytes) // 4 + 7])
    with pytest.warns(SensorLogWarning, match="the file is truncated: its last message is cut"):
        log = read_px4(p)
    check = log.metadata["file_check"]
    assert check["truncated_bytes"] > 0 and not check["corrupted"]
    assert any("truncated" in w for w in log.metadata["warnings"])
    assert log.n_samples > 1000


@needs_px4
def test_ulog_corrupted_is_flagged(tmp_path, px4_bytes, capsys):
    raw = bytearray(px4_bytes[: len(px4_bytes) // 3])
    rng = np.random.default_rng(0)
    for pos in rng.integers(len(raw) // 4, 3 * len(raw) // 4, 20):
        raw[pos] ^= 0xFF
    p = tmp_path / "bad.ulg"
    p.write_bytes(bytes(raw))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = read_px4(p)
    assert any("the file is corrupted" in str(w.message) for w in caught)
    assert all(w.category is SensorLogWarning for w in caught)
    assert log.metadata["file_check"]["corrupted"]
    assert [str(w.message) for w in caught] == log.metadata["warnings"]
    assert capsys.readouterr().out == ""  # pyulog's prints are captured, not shown


@needs_px4
def test_ulog_empty_garbage_and_header_only(tmp_path, px4_bytes):
    for name, data in (("empty.ulg", b""), ("noise.ulg", os.urandom(3000)),
                       ("head.ulg", px4_bytes[:16]), ("defs.ulg", px4_bytes[:3000])):
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(ValueError, match=rf"{name.replace('.', '[.]')}: ") as info:
            read_px4(p)
        assert "Traceback" not in str(info.value)


@needs_px4
def test_px4_real_log_in_deg_s_is_caught(px4_bytes, tmp_path):
    log = read_px4(PX4)
    assert "warnings" not in log.metadata  # the intact sample has nothing to report
    with pytest.raises(ValueError, match="gyro looks like deg/s"):
        SensorLog(time=log.time, gyro=log.gyro / DEG, accel=log.accel,
                  reference_quaternion=log.reference_quaternion)


# ------------------------------------------------------------------------------------------
# TOML configuration
# ------------------------------------------------------------------------------------------
def test_toml_duration_1e308_and_other_bad_configs(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text("[study]\nduration = 1e308\nruns = 2\n")
    with pytest.raises(ValueError, match=r"config file .*study\.toml: field 'duration' must be "
                                         r"0 < duration <= 3600 s; got 1e\+308"):
        load_toml(p, table="study")
    p.write_text("runs = 0\n")
    with pytest.raises(ValueError, match=r"field 'runs' must be 1 <= runs <= 1e\+06; got 0"):
        load_toml(p)
    p.write_text("runs = 2.5\n")
    with pytest.raises(ValueError, match="field 'runs' must be an integer"):
        load_toml(p)
    p.write_text("gyro_bias_deg_s = -1\n")
    with pytest.raises(ValueError, match="gyro_bias_deg_s"):
        load_toml(p)
    p.write_text("duration = = 3\n")
    with pytest.raises(ValueError, match=r"study\.toml: not valid TOML"):
        load_toml(p)
    p.write_bytes(b"sensors = '\xff'\n")
    with pytest.raises(ValueError, match=r"study\.toml: not UTF-8"):
        load_toml(p)
    p.write_text("[study]\nduration = 20.0\nruns = 3\n")
    assert load_toml(p, table="study") == {"duration": 20.0, "runs": 3}


def test_sweep_cell_duration_out_of_range_names_the_field():
    from dualarc.scale import Sweep
    from dualarc.studies.feasibility import CaseConfig

    with pytest.raises(ValueError, match=r"sweep 'x', cell \{'duration': 1e\+308\}: field "
                                         r"'duration' must be 0 < duration <= 3600 s"):
        Sweep("x", CaseConfig(), axes={"duration": [10.0, 1e308]})
