"""Tests of the sensor log (dualarc.sensors.log) and of ``measure`` (dualarc.sensors.simulate)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from dualarc.sensors.array import thesis_array
from dualarc.sensors.errors import PRESETS, AccelerometerModel, GyroModel, SensorSpec
from dualarc.sensors.log import CSV_COLUMNS, SensorLog
from dualarc.sensors.simulate import measure
from dualarc.units import DEG, G0


@pytest.fixture(scope="module")
def traj():
    from dualarc.plant.scenarios import run_scenario

    return run_scenario("phase3")


@pytest.fixture(scope="module")
def traj3(traj):
    """Three copies of the Phase III run (independent noise is what is tested)."""
    kw = {f.name: np.repeat(getattr(traj, f.name), 3, axis=0)
          for f in dataclasses.fields(traj) if f.name not in ("time", "metadata")}
    return dataclasses.replace(traj, **kw)


@pytest.fixture(scope="module")
def log(traj):
    return measure(traj, "thesis", np.random.default_rng(2024))


def _minimal(n=50, b=1, **kw):
    t = np.arange(n) * 0.01
    gyro = np.zeros((b, n, 3)) + 0.01
    accel = np.zeros((b, n, 3))
    accel[..., 2] = -G0
    return SensorLog(time=t, gyro=gyro, accel=accel, **kw)


# ------------------------------------------------------------------------------------------
# measure
# ------------------------------------------------------------------------------------------
def test_measure_shapes_and_metadata(traj, log):
    n = traj.n_samples
    assert (log.n_runs, log.n_samples) == (1, n)
    assert log.dt == pytest.approx(0.01) and log.sample_rate == pytest.approx(100.0)
    assert log.gyro.shape == log.accel.shape == (1, n, 3)
    assert log.array.shape == (1, n, 29) and log.geometry == thesis_array()
    assert log.saturated.shape == (1, n, 29) and not log.saturated.any()
    for name in ("airspeed", "alpha", "beta"):
        assert getattr(log, name).shape == (1, n)
    assert log.gnss_velocity.shape == (1, n, 3)
    fix = np.flatnonzero(np.isfinite(log.gnss_velocity[0, :, 0]))
    assert_array_equal(fix, np.arange(0, n, 10))  # 10 Hz on a 100 Hz grid
    assert np.isnan(log.gnss_velocity[0, 5]).all()
    assert_array_equal(log.reference_quaternion, traj.quaternion)
    assert log.metadata["reference"] == "truth (simulation)"
    assert log.metadata["spec"] == "thesis"
    assert log.metadata["units"]["accel"].startswith("m/s^2")
    assert log.metadata["trajectory"]["scenario"] == "phase3"
    assert log.metadata["sample_rate_hz"] == pytest.approx(100.0)
    assert log.metadata["rng"]["entropy"] == 2024
    assert log.metadata["accel_noise_std"] == PRESETS["thesis"].accelerometer.noise_std
    assert log.metadata["gyro_noise_std"] == PRESETS["thesis"].gyro.noise_std
    assert log.metadata["gnss_velocity_std"] == 0.1
    json.dumps(log.metadata, default=str)
    # The centre triad is the array's cx, cy, cz.
    assert_array_equal(log.accel, log.array[..., 26:29])
    assert "cx, cy, cz" in log.metadata["accel_source"]
    for key in ("gyro_bias", "omega", "omega_dot", "specific_force", "euler", "quaternion",
                "velocity_ned", "position_ned", "array_ideal", "accel_bias"):
        assert key in log.truth
    assert log.truth["gyro_bias"].shape == (1, n, 3)
    assert_allclose(log.truth["gyro_bias"][0, 0], [0.2 * DEG] * 3)


def test_measure_noise_levels(traj, log):
    spec = PRESETS["thesis"]
    e_acc = log.accel - traj.specific_force
    e_arr = log.array - log.truth["array_ideal"]
    e_gyr = log.gyro - traj.omega - log.truth["gyro_bias"]
    n = e_arr.size
    assert abs(e_arr.var() / spec.accelerometer.noise_std**2 - 1) < 5 * math.sqrt(2 / n)
    assert abs(e_acc.std() / spec.accelerometer.noise_std - 1) < 0.1
    assert abs(e_gyr.var() / spec.gyro.noise_std**2 - 1) < 5 * math.sqrt(2 / e_gyr.size)
    assert abs(np.std(log.airspeed - traj.airspeed) / 0.5 - 1) < 0.15
    assert abs(np.std(log.alpha - traj.alpha) / (0.2 * DEG) - 1) < 0.15
    assert abs(np.std(log.beta - traj.beta) / (0.2 * DEG) - 1) < 0.15
    fix = np.isfinite(log.gnss_velocity[..., 0])
    e_v = (log.gnss_velocity - traj.velocity_ned)[fix]
    assert abs(e_v.std() / 0.1 - 1) < 0.25


def test_measure_batch_seed_and_streams(traj, traj3):
    a = measure(traj3, "thesis", np.random.default_rng(7))
    b = measure(traj3, "thesis", np.random.default_rng(7))
    assert a.n_runs == 3
    for name in ("gyro", "accel", "array", "airspeed", "gnss_velocity"):
        assert_array_equal(getattr(a, name), getattr(b, name))
    # Each run has its own noise.
    assert not np.allclose(a.gyro[0], a.gyro[1]) and not np.allclose(a.array[1], a.array[2])
    c = measure(traj3, "thesis", np.random.default_rng(8))
    assert not np.allclose(a.gyro, c.gyro)
    # Run 0 of a batch is the single-run log with the same seed.
    one = measure(traj, "thesis", np.random.default_rng(7))
    assert_array_equal(one.gyro[0], a.gyro[0])
    assert_array_equal(one.array[0], a.array[0])
    # Switching the array, air data and GNSS off leaves the gyro draws unchanged.
    bare = measure(traj3, "thesis", np.random.default_rng(7), array=None, air_data_noise=None,
                   gnss_velocity_std=None, reference=False)
    assert_array_equal(bare.gyro, a.gyro)
    assert bare.array is None and bare.geometry is None and bare.airspeed is None
    assert bare.gnss_velocity is None and bare.reference_quaternion is None
    assert bare.metadata["reference"] is None
    assert "separate" in bare.metadata["accel_source"]
    assert bare.accel.shape == (3, traj.n_samples, 3)
    # An array without a centre triad: the triad is simulated separately.
    lon = measure(traj, "thesis", np.random.default_rng(7), array=thesis_array(centre=False))
    assert lon.array.shape[-1] == 26 and "separate" in lon.metadata["accel_source"]
    assert_array_equal(lon.array, one.array[..., :26])  # per-sensor streams


def test_measure_custom_spec_and_errors(traj):
    spec = SensorSpec("quiet", AccelerometerModel(noise_std=0.0),
                      GyroModel(bias=0.0, bias_slope=0.0, noise_std=0.0))
    log = measure(traj, spec, np.random.default_rng(0), air_data_noise=(0.0, 0.0),
                  gnss_velocity_std=0.0, gnss_rate_hz=5.0)
    assert_allclose(log.gyro, traj.omega, rtol=0, atol=0)
    assert_allclose(log.accel, traj.specific_force, rtol=0, atol=1e-12)
    assert np.count_nonzero(np.isfinite(log.gnss_velocity[0, :, 0])) == 51
    assert log.metadata["spec"] == "quiet"
    with pytest.raises(TypeError, match="'rng' must be a numpy"):
        measure(traj, "thesis")
    with pytest.raises(TypeError, match="'rng' must be a numpy"):
        measure(traj, "thesis", 3)
    with pytest.raises(ValueError, match="argument 'name' must be one of"):
        measure(traj, "nope", np.random.default_rng(0))
    with pytest.raises(ValueError, match="air_data_noise"):
        measure(traj, "thesis", np.random.default_rng(0), air_data_noise=(1.0,))
    with pytest.raises(ValueError, match="gnss_rate_hz"):
        measure(traj, "thesis", np.random.default_rng(0), gnss_rate_hz=0.0)
    bad = dataclasses.replace(traj, omega=np.where(traj.time[None, :, None] > 5, np.nan,
                                                   traj.omega))
    with pytest.raises(ValueError, match=r"non-finite values in run\(s\) \[0\]"):
        measure(bad, "thesis", np.random.default_rng(0))


# ------------------------------------------------------------------------------------------
# Validation
# ------------------------------------------------------------------------------------------
def test_validation_shapes_and_time():
    ok = _minimal()
    with pytest.raises(ValueError, match=r"field 'accel' must have shape \(1, 50, 3\)"):
        SensorLog(time=ok.time, gyro=ok.gyro, accel=ok.accel[:, :40])
    with pytest.raises(ValueError, match=r"field 'gyro' must have shape \(\?, 50, 3\)"):
        SensorLog(time=ok.time, gyro=ok.gyro[..., :2], accel=ok.accel)
    with pytest.raises(ValueError, match=r"field 'accel' must have shape \(1, 50, 3\)"):
        SensorLog(time=ok.time, gyro=ok.gyro, accel=np.repeat(ok.accel, 2, axis=0))
    t = ok.time.copy()
    t[10] = t[9]
    with pytest.raises(ValueError, match="field 'time' must be strictly increasing; sample 10"):
        SensorLog(time=t, gyro=ok.gyro, accel=ok.accel)
    with pytest.raises(ValueError, match=r"field 'airspeed' must have shape \(1, 50\)"):
        _minimal(airspeed=np.ones((1, 49)))
    geo = thesis_array()
    with pytest.raises(ValueError, match="field 'array' needs 'geometry'"):
        _minimal(array=np.zeros((1, 50, 29)))
    with pytest.raises(ValueError, match=r"field 'array' must have shape \(1, 50, 29\)"):
        _minimal(array=np.zeros((1, 50, 28)), geometry=geo)
    with pytest.raises(ValueError, match="'geometry' is given but 'array'"):
        _minimal(geometry=geo)
    with pytest.raises(ValueError, match="'saturated' is given but 'array' is not"):
        _minimal(saturated=np.zeros((1, 50, 29), bool))
    with pytest.raises(ValueError, match=r"truth\['x'\]' must be a batch-first array with B=1"):
        _minimal(truth={"x": np.zeros((2, 50))})


def test_complex_fields_are_refused_not_cast_to_real(tmp_path):
    """A complex field (a crafted .npz entry, found by tests/test_fuzz_readers.py) was cast to
    float with a ComplexWarning, its imaginary part dropped; it is refused naming the
    field and the dtype, also from a file (naming the file)."""
    ok = _minimal()
    with pytest.raises(TypeError, match=r"SensorLog field 'gyro' must be real numbers; got "
                                        r"complex128 values"):
        SensorLog(time=ok.time, gyro=ok.gyro + 1e-3j, accel=ok.accel)
    with pytest.raises(TypeError, match=r"field 'airspeed' must be real numbers; got complex64"):
        _minimal(airspeed=np.ones((1, 50), dtype=np.complex64))
    p = tmp_path / "complex.npz"
    ok.save(p)
    with np.load(p) as data:
        entries = {k: data[k] for k in data.files}
    entries["time"] = entries["time"].astype(complex)
    np.savez(p, **entries)
    with pytest.raises(TypeError, match=r"complex\.npz: SensorLog field 'time' must be real"):
        SensorLog.load(p)


def test_validation_nan_and_missing():
    ok = _minimal()
    g = ok.gyro.copy()
    g[0, 3, 1] = np.nan
    with pytest.raises(ValueError, match=r"field 'gyro' holds 1 NaN.*allow_missing"):
        SensorLog(time=ok.time, gyro=g, accel=ok.accel)
    log = SensorLog(time=ok.time, gyro=g, accel=ok.accel, metadata={"allow_missing": True})
    assert np.isnan(log.gyro[0, 3, 1])
    g[0, 3, 1] = np.inf
    with pytest.raises(ValueError, match="field 'gyro' must not hold infinite"):
        SensorLog(time=ok.time, gyro=g, accel=ok.accel, metadata={"allow_missing": True})
    with pytest.raises(ValueError, match="field 'time' holds 1 NaN"):
        SensorLog(time=np.r_[ok.time[:-1], np.nan], gyro=ok.gyro, accel=ok.accel)
    v = np.full((1, 50, 3), np.nan)
    v[0, ::10] = 1.0
    assert np.isnan(_minimal(gnss_velocity=v).gnss_velocity[0, 1]).all()
    v[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"field 'gnss_velocity' has 1 row.*partly NaN"):
        _minimal(gnss_velocity=v)
    q = np.zeros((1, 50, 4))
    q[..., 0] = 1.0
    q[0, 7] = np.nan
    assert _minimal(reference_quaternion=q).reference_quaternion.shape == (1, 50, 4)
    q[0, 8, 0] = 1.01
    with pytest.raises(ValueError, match="field 'reference_quaternion' must hold unit"):
        _minimal(reference_quaternion=q)


def test_unit_checks():
    ok = _minimal()
    with pytest.raises(
        ValueError,
        match=r"accel looks like it is in g \(median \|f\| = 1\.00\); convert to m/s\^2 "
        r"\(multiply by 9\.80665\)",
    ):
        SensorLog(time=ok.time, gyro=ok.gyro, accel=ok.accel / G0)
    with pytest.raises(ValueError, match="field 'gyro': gyro looks like deg/s"):
        SensorLog(time=ok.time, gyro=ok.gyro + 40.0, accel=ok.accel)
    with pytest.raises(ValueError, match="field 'alpha': alpha looks like degrees"):
        _minimal(alpha=np.full((1, 50), 5.0))
    geo = thesis_array()
    ideal = geo.readings(ok.accel, np.zeros(3), np.zeros(3))
    assert _minimal(array=ideal, geometry=geo).array.shape == (1, 50, 29)
    with pytest.raises(ValueError, match="field 'array': array looks like it is in g"):
        _minimal(array=ideal / G0, geometry=geo)
    # The checks can be switched off (e.g. a centrifuge test at exactly 1 g... in m/s^2 units).
    log = SensorLog(time=ok.time, gyro=ok.gyro, accel=ok.accel / G0,
                    metadata={"unit_check": False})
    assert log.accel[0, 0, 2] == pytest.approx(-1.0)


def _random_values(rng: np.random.Generator, n: int, kind: int) -> np.ndarray:
    """``n`` values with NaNs: normal, heavy ties, nearly equal, signed zeros and
    infinities, or spread over 600 decades."""
    if kind == 0:
        x = rng.standard_normal(n)
    elif kind == 1:
        x = rng.integers(0, 4, n).astype(float)
    elif kind == 2:
        x = 9.8 + 1e-12 * rng.standard_normal(n)
    elif kind == 3:
        x = rng.choice([0.0, -0.0, np.inf, -np.inf, 1.0, -2.0], n)
    else:
        x = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
    x[rng.random(n) < 0.25] = np.nan
    return x


@pytest.mark.parametrize("gather", [1 << 20, 7, 0])
def test_bounded_median_is_nanmedian(monkeypatch, gather):
    """The bounded median of the unit check is np.nanmedian's value to the last bit (odd
    and even counts, ties, infinities, blocks of any size), also when every pass narrows
    (``gather`` 0: down to all 64 bits); and the finite count."""
    import dualarc.sensors.plausibility as pl

    monkeypatch.setattr(pl, "MEDIAN_GATHER", gather)
    rng = np.random.default_rng(11)
    seen = set()
    for trial in range(250):
        n = int(rng.integers(1, 300))
        x = _random_values(rng, n, trial % 5)
        size = int(rng.integers(1, 60))
        got, finite = pl.nanmedian_blocks(
            lambda x=x, size=size: (x[i : i + size] for i in range(0, x.size, size)))
        assert finite == int(np.isfinite(x).sum())
        if np.isnan(x).all():
            assert math.isnan(got)
            continue
        want = np.nanmedian(x)
        assert got == want, (trial, got, want)
        seen.add(int(np.count_nonzero(~np.isnan(x)) % 2))
    assert seen == {0, 1}
    two = np.array([[1.0, np.nan], [3.0, 8.0]])  # 3 values, then 2 (their mean)
    assert pl.nanmedian_blocks(lambda: iter([two]))[0] == 3.0
    assert pl.nanmedian_blocks(lambda: iter([two[1]]))[0] == 5.5


def test_array_unit_check_takes_the_whole_arrays_medians_in_blocks(monkeypatch):
    """The array's unit check, blocks of 5 samples: the medians of |predicted| and |array|
    are np.nanmedian's of the whole arrays (two runs, NaN readings)."""
    import dualarc.sensors.log as log_mod

    ok = _minimal(n=50, b=2)
    accel = ok.accel + 0.5 * np.random.default_rng(4).standard_normal(ok.accel.shape)
    geo = thesis_array()
    ideal = geo.readings(accel, np.zeros(3), np.zeros(3))
    ideal[0, 3, 4] = ideal[1, 40, :] = np.nan
    missing = {"allow_missing": True}
    real, got = log_mod.nanmedian_blocks, []

    def record(blocks):
        got.append(real(blocks))
        return got[-1]

    monkeypatch.setattr(log_mod, "CHUNK", 5 * 2 * 29)
    monkeypatch.setattr(log_mod, "nanmedian_blocks", record)
    with pytest.raises(ValueError, match="field 'array': array looks like it is in g"):
        SensorLog(time=ok.time, gyro=ok.gyro, accel=accel, array=ideal / G0, geometry=geo,
                  metadata=missing)
    pred = np.abs(np.einsum("bnk,mk->bnm", accel, geo.axes))
    assert got[0] == (np.nanmedian(pred), int(np.isfinite(pred).sum()))
    assert got[1] == (np.nanmedian(np.abs(ideal / G0)), int(np.isfinite(ideal).sum()))
    got.clear()
    SensorLog(time=ok.time, gyro=ok.gyro, accel=accel, array=ideal, geometry=geo,
              metadata=missing)
    assert got[1][0] == np.nanmedian(np.abs(ideal))


def test_run_and_properties(traj3):
    log = measure(traj3, "thesis", np.random.default_rng(1))
    r = log.run(2)
    assert r.n_runs == 1 and r.metadata["run_index"] == 2
    assert_array_equal(r.gyro[0], log.gyro[2])
    assert_array_equal(r.truth["gyro_bias"][0], log.truth["gyro_bias"][2])
    assert log.run(-1).metadata["run_index"] == 2
    with pytest.raises(IndexError):
        log.run(3)
    assert "B=3" in repr(log)


# ------------------------------------------------------------------------------------------
# Files
# ------------------------------------------------------------------------------------------
_FIELDS = ("time", "gyro", "accel", "array", "airspeed", "alpha", "beta", "gnss_velocity",
           "reference_quaternion", "saturated")


def _same(a, b, fields=_FIELDS):
    for name in fields:
        x, y = getattr(a, name), getattr(b, name)
        if x is None:
            assert y is None, name
        else:
            assert_array_equal(x, y, err_msg=name)  # NaN positions compared too


def test_csv_round_trip_full(tmp_path, log):
    path = log.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:7] == list(CSV_COLUMNS[:7])
    assert header[7] == "lon01_m_s2" and "cz_m_s2" in header and "cz_saturated" in header
    for col in ("airspeed_m_s", "alpha_rad", "beta_rad", "gnss_vn_m_s", "ref_q0", "ref_qz"):
        assert col in header
    assert (tmp_path / "run.csv.geometry.json").exists()
    assert (tmp_path / "run.csv.metadata.json").exists()
    back = SensorLog.from_csv(path)
    _same(log, back)  # 17 significant digits: exact
    assert back.geometry == log.geometry
    assert back.metadata["reference"] == "truth (simulation)"
    assert back.truth == {}
    # Explicit geometry instead of the sidecar.
    (tmp_path / "run.csv.geometry.json").unlink()
    with pytest.raises(ValueError, match="look like array readings: pass geometry="):
        SensorLog.from_csv(path)
    again = SensorLog.from_csv(path, geometry=thesis_array())
    _same(log, again)
    part = SensorLog.from_csv(path, unknown_columns="ignore")
    assert part.array is None
    _same(log, part, ("time", "gyro", "accel", "gnss_velocity"))


def test_csv_round_trip_minimal_and_batch(tmp_path, traj3):
    log = _minimal()
    path = log.to_csv(tmp_path / "min.csv")
    assert path.read_text().splitlines()[0] == ",".join(CSV_COLUMNS[:7])
    assert not (tmp_path / "min.csv.geometry.json").exists()
    back = SensorLog.from_csv(path)
    _same(log, back)
    many = measure(traj3, "thesis", np.random.default_rng(3), array=None)
    with pytest.raises(ValueError, match="argument 'run' is required"):
        many.to_csv(tmp_path / "b.csv")
    many.to_csv(tmp_path / "b.csv", run=1)
    back = SensorLog.from_csv(tmp_path / "b.csv")
    _same(many.run(1), back)
    assert back.metadata["run_index"] == 1


def test_csv_user_file(tmp_path):
    """A hand-written file: a subset of columns, empty cells for missing GNSS fixes."""
    lines = ["time_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,"
             "accel_z_m_s2,airspeed_m_s,gnss_vn_m_s,gnss_ve_m_s,gnss_vd_m_s"]
    for k in range(20):
        gnss = "150.0,1.0,0.5" if k % 5 == 0 else ",,"
        lines.append(f"{k * 0.01},0.001,0.002,-0.001,0.1,0.0,-9.8,150.2,{gnss}")
    p = tmp_path / "mine.csv"
    p.write_text("\n".join(lines) + "\n")
    log = SensorLog.from_csv(p)
    assert log.n_samples == 20 and log.alpha is None and log.array is None
    assert np.isfinite(log.gnss_velocity[0, ::5]).all()
    assert np.isnan(log.gnss_velocity[0, 1]).all()
    assert log.metadata["source"].startswith("csv file")
    # Missing samples need allow_missing.
    p2 = tmp_path / "gap.csv"
    p2.write_text("\n".join([lines[0], lines[1].replace("0.001,", ",", 1), *lines[2:]]) + "\n")
    with pytest.raises(ValueError, match="field 'gyro' holds 1 NaN"):
        SensorLog.from_csv(p2)
    assert np.isnan(SensorLog.from_csv(p2, allow_missing=True).gyro[0, 0, 0])
    # Wrong units and unknown columns are errors that say what to do.
    p3 = tmp_path / "deg.csv"
    p3.write_text("time_s,gyro_x_deg_s,gyro_y_deg_s,gyro_z_deg_s,accel_x_m_s2,accel_y_m_s2,"
                  "accel_z_m_s2\n0,1,2,3,0,0,-9.8\n")
    with pytest.raises(ValueError, match=r"missing required column.*rad/s"):
        SensorLog.from_csv(p3)
    p4 = tmp_path / "extra.csv"
    p4.write_text(lines[0] + ",temperature_c\n" + lines[1] + ",20.0\n")
    with pytest.raises(ValueError, match=r"unrecognised column\(s\) \['temperature_c'\]"):
        SensorLog.from_csv(p4)
    assert SensorLog.from_csv(p4, unknown_columns="ignore").n_samples == 1
    p5 = tmp_path / "g.csv"
    p5.write_text(lines[0] + "\n" + "\n".join(
        ",".join([ln.split(",")[0], "0", "0", "0", "0", "0", "-1.0", *ln.split(",")[7:]])
        for ln in lines[1:]) + "\n")
    with pytest.raises(ValueError, match="accel looks like it is in g"):
        SensorLog.from_csv(p5)
    p6 = tmp_path / "part.csv"
    p6.write_text(lines[0].replace(",gnss_vd_m_s", "") + "\n" + lines[1][:-len(",0.5")]
                  + "\n")
    with pytest.raises(ValueError, match=r"GNSS velocity columns incomplete.*gnss_vd_m_s"):
        SensorLog.from_csv(p6)
    p6.write_text(lines[0] + "\n")
    with pytest.raises(ValueError, match="no data rows"):
        SensorLog.from_csv(p6)
    p6.write_text(lines[0] + "\n" + lines[1] + ",1.0\n")
    with pytest.raises(ValueError, match="rows have 12 values but the header names 11"):
        SensorLog.from_csv(p6)
    with pytest.raises(FileNotFoundError):
        SensorLog.from_csv(tmp_path / "none.csv")


def test_npz_round_trip(tmp_path, log):
    path = log.save(tmp_path / "log")
    assert path.suffix == ".npz"
    back = SensorLog.load(path)
    _same(log, back)
    assert back.geometry == log.geometry
    assert set(back.truth) == set(log.truth)
    for k in log.truth:
        assert_array_equal(back.truth[k], log.truth[k], err_msg=k)
    assert back.metadata["spec"] == "thesis"
    assert back.metadata["spec_parameters"]["gyro"]["bias"] == pytest.approx([0.2 * DEG] * 3)
    minimal = _minimal()
    m2 = SensorLog.load(minimal.save(tmp_path / "m.npz"))
    _same(minimal, m2)
    with pytest.raises(FileNotFoundError):
        SensorLog.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="not a dualarc sensor log"):
        SensorLog.load(tmp_path / "other.npz")
