"""``da.read_log(path).to_dataframe()``: one time-aligned table per log (the log's own time
base), the CSV columns, read back by ``da.estimate(df)``; a clear ImportError without
pandas."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import dualarc as da
from dualarc.sensors.log import SensorLog


def _log() -> SensorLog:
    rng = np.random.default_rng(4)
    n = 600
    g = 0.003 * rng.standard_normal((n, 3))
    a = np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((n, 3))
    vel = np.full((n, 3), np.nan)
    vel[::10] = [1.0, 0.5, 0.0]  # a 10 Hz source on the 100 Hz samples: NaN between fixes
    ref = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    mag = np.tile([20.0, 1.0, 45.0], (n, 1))
    return SensorLog.from_arrays(g, a, rate_hz=100.0, gnss_velocity=vel, airspeed=np.full(n, 20.0),
                                 alpha=np.zeros(n), beta=np.zeros(n), reference_quaternion=ref,
                                 magnetometer=mag, metadata={"vehicle": "aircraft"})


def test_one_table_in_the_log_time_base(tmp_path):
    pytest.importorskip("pandas")
    log = _log()
    path = log.to_csv(tmp_path / "log.csv")
    df = da.read_log(path).to_dataframe()
    assert list(df.columns[:7]) == ["time_s", "gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s",
                                    "accel_x_m_s2", "accel_y_m_s2", "accel_z_m_s2"]
    for col in ("airspeed_m_s", "alpha_rad", "beta_rad", "gnss_vn_m_s", "ref_q0", "mag_z"):
        assert col in df.columns
    assert len(df) == log.n_samples
    np.testing.assert_array_equal(df["time_s"].to_numpy(), log.time)
    np.testing.assert_array_equal(df["gnss_vn_m_s"].to_numpy(), log.gnss_velocity[0, :, 0])
    assert df["gnss_vn_m_s"].isna().sum() == log.n_samples - log.n_samples // 10
    assert df.attrs["units"]["gyro_x_rad_s"] == "rad/s"
    assert df.attrs["units"]["accel_x_m_s2"] == "m/s^2"
    assert df.attrs["units"]["gnss_vn_m_s"] == "m/s"
    assert df.attrs["metadata"]["vehicle"] == "aircraft"
    assert "time base" in df.attrs["alignment"]
    # the table is what da.estimate reads: the same estimate as from the log
    e1 = da.estimate(df, metadata=df.attrs["metadata"])
    e2 = da.estimate(da.read_log(path))
    np.testing.assert_array_equal(e1.quaternion, e2.quaternion)


def test_errors_name_the_argument_and_pandas(monkeypatch):
    log = _log()
    with pytest.raises(IndexError, match="argument 'run'"):
        log.to_dataframe(run=3)
    with pytest.raises(TypeError, match="argument 'run'"):
        log.to_dataframe(run=1.5)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"needs pandas.*pip install pandas"):
        log.to_dataframe()
