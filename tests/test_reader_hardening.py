"""Malformed sensor logs and study configs fail with messages that name the file, the place,
what was expected and what was given (and well-formed variants are accepted)."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.sensors.log import SensorLog

HEADER = ("time_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,"
          "accel_z_m_s2")


def _rows(n: int = 50) -> list[str]:
    return [f"{k * 0.01:.2f},0.001,0.002,-0.001,0.1,0.0,-9.8" for k in range(n)]


def _write(tmp_path, lines: list[str], name: str = "log.csv", encoding: str = "utf-8"):
    p = tmp_path / name
    p.write_bytes(("\n".join(lines) + "\n").encode(encoding))
    return p


# ---------------------------------------------------------------- 1. text in a numeric cell
def test_text_in_numeric_cell_is_an_error_naming_file_line_column_text(tmp_path):
    rows = _rows()
    rows[3] = rows[3].replace("0.002", "abc", 1)  # file line 5 (header is line 1)
    p = _write(tmp_path, [HEADER, *rows])
    for allow in (False, True):
        with pytest.raises(ValueError) as err:
            SensorLog.from_csv(p, allow_missing=allow)
        msg = str(err.value)
        assert str(p) in msg and "line 5" in msg and "gyro_y_rad_s" in msg and "'abc'" in msg
        assert "NaN" not in msg


def test_empty_cell_is_still_a_missing_sample(tmp_path):
    rows = _rows()
    rows[3] = rows[3].replace("0.002", "", 1)
    p = _write(tmp_path, [HEADER, *rows])
    with pytest.raises(ValueError, match=r"holds 1 NaN.*allow_missing"):
        SensorLog.from_csv(p)
    log = SensorLog.from_csv(p, allow_missing=True)
    assert np.isnan(log.gyro[0, 3, 1]) and np.isfinite(log.gyro[0, 4, 1])


def test_row_length_mismatch_names_the_line(tmp_path):
    rows = _rows()
    rows[7] += ",1.0"
    p = _write(tmp_path, [HEADER, *rows])
    with pytest.raises(ValueError, match=r"rows have 8 values but the header names 7 "
                                         r"columns \(line 9\)"):
        SensorLog.from_csv(p)


# ---------------------------------------------------------------- 2. BOM, quoted numbers
def test_utf8_bom_is_accepted(tmp_path):
    plain = SensorLog.from_csv(_write(tmp_path, [HEADER, *_rows()], "plain.csv"))
    bom = SensorLog.from_csv(_write(tmp_path, [HEADER, *_rows()], "bom.csv", "utf-8-sig"))
    assert np.array_equal(plain.time, bom.time) and np.array_equal(plain.gyro, bom.gyro)
    assert np.array_equal(plain.accel, bom.accel)


def test_quoted_numbers_are_accepted(tmp_path):
    plain = SensorLog.from_csv(_write(tmp_path, [HEADER, *_rows()], "plain.csv"))
    quoted_header = ",".join(f'"{h}"' for h in HEADER.split(","))
    quoted = [",".join(f'"{c}"' for c in r.split(",")) for r in _rows()]
    log = SensorLog.from_csv(_write(tmp_path, [quoted_header, *quoted], "quoted.csv"))
    assert np.array_equal(plain.time, log.time) and np.array_equal(plain.gyro, log.gyro)
    assert np.array_equal(plain.accel, log.accel)
    # a quoted decimal comma is still text, not a number
    bad = list(quoted)
    bad[0] = bad[0].replace('"0.001"', '"0,001"', 1)
    with pytest.raises(ValueError, match=r"line 2, column 'gyro_x_rad_s': '0,001' is not a "
                                         r"number"):
        SensorLog.from_csv(_write(tmp_path, [quoted_header, *bad], "comma.csv"))


def test_csv_values_match_the_written_log(tmp_path):
    """Round trip of a written log is exact (no change for valid input)."""
    t = np.arange(40) * 0.01
    rng = np.random.default_rng(1)
    g = rng.normal(0, 0.01, (1, 40, 3))
    a = np.array([0.0, 0.0, -9.80665]) + rng.normal(0, 0.01, (1, 40, 3))
    log = SensorLog(time=t, gyro=g, accel=a)
    back = SensorLog.from_csv(log.to_csv(tmp_path / "w.csv"))
    assert np.array_equal(back.time, t) and np.array_equal(back.gyro, g)
    assert np.array_equal(back.accel, a)


# ---------------------------------------------------------------- 3. too few samples
@pytest.mark.parametrize("n", [1, 2])
def test_filter_refuses_fewer_than_three_samples(tmp_path, n):
    from dualarc.estimators.filter import estimate, prepare

    p = _write(tmp_path, [HEADER, *_rows(n)])
    log = SensorLog.from_csv(p)
    from dualarc.estimators.filter import estimate_to_disk

    def to_disk(lg):
        return estimate_to_disk(lg, tmp_path / "never-written")

    for fn in (prepare, estimate, to_disk):
        with pytest.raises(ValueError, match=rf"\({p}\) holds {n} sample\(s\); the filter "
                                             r"needs at least 3"):
            fn(log)
    assert not (tmp_path / "never-written").exists()


def test_filter_accepts_three_samples():
    from dualarc.estimators.filter import estimate

    t = np.arange(3) * 0.01
    log = SensorLog(time=t, gyro=np.zeros((1, 3, 3)),
                    accel=np.tile([0.0, 0.0, -9.80665], (1, 3, 1)))
    assert estimate(log).quaternion.shape == (1, 3, 4)


# ---------------------------------------------------------------- 4. deeply nested JSON
DEEP = "[" * 100_000 + "]" * 100_000


@pytest.mark.parametrize("sidecar", ["metadata", "geometry"])
def test_deeply_nested_sidecar_is_a_clear_error(tmp_path, sidecar):
    p = _write(tmp_path, [HEADER, *_rows()])
    side = tmp_path / f"log.csv.{sidecar}.json"
    side.write_text(DEEP)
    with pytest.raises(ValueError, match="nested too deep") as err:
        SensorLog.from_csv(p)
    assert str(side) in str(err.value)


def test_deeply_nested_npz_metadata_is_a_clear_error(tmp_path):
    t = np.arange(10) * 0.01
    log = SensorLog(time=t, gyro=np.zeros((1, 10, 3)),
                    accel=np.tile([0.0, 0.0, -9.80665], (1, 10, 1)))
    p = log.save(tmp_path / "log.npz")
    with np.load(p) as data:
        entries = {k: data[k] for k in data.files}
    entries["metadata"] = np.array(DEEP)
    np.savez_compressed(p, **entries)
    from dualarc.readers import read_log

    with pytest.raises(ValueError, match=r"entry 'metadata' is nested too deep") as err:
        read_log(p)
    assert str(p) in str(err.value)


# ---------------------------------------------------------------- 5. TOML types
@pytest.mark.parametrize(("line", "pattern"), [
    ('scenarios = "phase1"', r"field 'scenarios' must be an array of strings.*got 'phase1'"),
    ("scenarios = [1]", r"field 'scenarios' must be an array of strings.*element 1 is int"),
    ("turbulence = [1, 2]", r"field 'turbulence' must be an array of booleans \(true/false\)"
                            r".*got \[1, 2\]"),
    ("turbulence = true", r"field 'turbulence' must be an array of booleans.*got True"),
    ('peers = "madgwick"', r"field 'peers' must be an array of strings.*got 'madgwick'"),
    ("sensors = 3", r"field 'sensors' must be a string.*got 3"),
    ("plant = [\"builtin\"]", r"field 'plant' must be a string"),
])
def test_toml_type_errors_name_key_type_and_value(tmp_path, line, pattern):
    from dualarc.studies.study import load_config

    p = tmp_path / "study.toml"
    p.write_text(f"[study]\n{line}\n")
    with pytest.raises(ValueError, match=pattern) as err:
        load_config(p)
    assert str(p) in str(err.value)


def test_toml_well_typed_lists_are_accepted(tmp_path):
    from dualarc.studies.study import load_config

    p = tmp_path / "study.toml"
    p.write_text('[study]\nscenarios = ["phase1"]\nturbulence = [false, true]\n'
                 'peers = []\nsensors = "thesis"\nplant = "builtin"\n')
    cfg = load_config(p)
    assert cfg.scenarios == ("phase1",) and cfg.turbulence == (False, True)
    assert cfg.peers == () and cfg.sensors == "thesis"
