"""The memory-lean readers of long logs (issue 21): the CSV read block by block, the
chunked estimate's files read back every k-th sample without a memory map; the same values
as the whole-file versions."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import dualarc.sensors.log as log_module
from dualarc.estimators.filter import load_every_kth
from dualarc.sensors.log import SensorLog, read_text


def _reference_values(path, header_len: int) -> np.ndarray:
    """The data rows as the whole-text reader parsed them (splitlines of the whole file)."""
    text = read_text(path)
    if text.startswith("\ufeff"):
        text = text[1:]
    rows = []
    for ln in text.splitlines()[1:]:
        ln = ln.split("#", 1)[0]
        if ln.strip():
            rows.append([float(c) if c.strip() else math.nan
                         for c in next(csv.reader([ln]))])
    return np.array(rows, dtype=float).reshape(len(rows), header_len)


HEADER = ("time_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,"
          "accel_z_m_s2")


def _write(path, n: int, seed: int = 3, newline: str = "\n", bom: bool = False) -> None:
    rng = np.random.default_rng(seed)
    lines = [HEADER]
    for k in range(n):
        g = 0.01 * rng.standard_normal(3)
        f = np.array([0.0, 0.0, -9.81]) + 0.05 * rng.standard_normal(3)
        cells = [repr(k / 100.0)] + [repr(float(v)) for v in (*g, *f)]
        if k % 7 == 3:
            cells[1] = f'"{cells[1]}"'  # a quoted number
        if k % 11 == 5:
            cells[4] = f" {cells[4]} "  # spaces around a number
        line = ",".join(cells)
        if k % 13 == 2:
            line += "  # a comment"
        lines.append(line)
        if k % 17 == 4:
            lines.append("")  # a blank line
    text = newline.join(lines) + newline
    path.write_bytes((("\ufeff" if bom else "") + text).encode("utf-8"))


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
@pytest.mark.parametrize("block", [1, 7, 64, 1 << 22])
def test_csv_read_in_blocks_gives_the_whole_file_values(tmp_path, monkeypatch, newline, block):
    path = tmp_path / "log.csv"
    _write(path, 300, newline=newline, bom=block == 7)
    monkeypatch.setattr(log_module, "CSV_BLOCK", block)
    monkeypatch.setattr(log_module, "CSV_ROWS", 5 if block < 100 else 1 << 16)
    log = SensorLog.from_csv(path)
    ref = _reference_values(path, 7)
    np.testing.assert_array_equal(log.time, ref[:, 0])
    np.testing.assert_array_equal(log.gyro[0], ref[:, 1:4])
    np.testing.assert_array_equal(log.accel[0], ref[:, 4:7])


def test_csv_errors_name_the_line_across_blocks(tmp_path, monkeypatch):
    path = tmp_path / "log.csv"
    _write(path, 200)
    lines = path.read_text().splitlines()
    bad = 150
    cells = lines[bad - 1].split(",")
    cells[2] = "abc"
    lines[bad - 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    monkeypatch.setattr(log_module, "CSV_BLOCK", 97)
    monkeypatch.setattr(log_module, "CSV_ROWS", 8)
    with pytest.raises(ValueError, match=rf"line {bad}, column 'gyro_y_rad_s': 'abc' is not"):
        SensorLog.from_csv(path)
    lines[bad - 1] = lines[bad - 1] + ",1"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"rows have 8 values .* \(line {bad}\)"):
        SensorLog.from_csv(path)


def test_csv_not_utf8_is_refused_before_any_row(tmp_path, monkeypatch):
    path = tmp_path / "log.csv"
    _write(path, 100)
    data = path.read_bytes()
    cut = len(data) - 40
    path.write_bytes(data[:cut] + b"\xff" + data[cut:])
    monkeypatch.setattr(log_module, "CSV_BLOCK", 50)
    with pytest.raises(ValueError, match=rf"not UTF-8 text \(byte 0xff at offset {cut}"):
        SensorLog.from_csv(path)


@pytest.mark.parametrize("shape", [(1, 1000, 4), (3, 257, 3), (2, 100)])
@pytest.mark.parametrize("k", [1, 3, 50, 2000])
def test_load_every_kth_is_the_strided_load(tmp_path, shape, k):
    a = np.random.default_rng(1).standard_normal(shape).astype(
        np.float32 if len(shape) == 2 else np.float64)
    np.save(tmp_path / "a.npy", a)
    for block in (1, 7, 64, 1 << 20):
        got = load_every_kth(tmp_path / "a.npy", k, block=block)
        np.testing.assert_array_equal(got, a[:, ::k])
        assert got.dtype == a.dtype


def test_cli_chunked_path_writes_the_in_memory_numbers(tmp_path, monkeypatch, capsys):
    """``dualarc estimate`` on a CSV log with a reference, read 7 rows and 1000 bytes at a
    time and estimated in chunks of 333 samples (the long-log path, causal), writes every
    array of the in-memory causal run (``--causal``) to the last bit (``std`` and ``nis`` as
    float32 of its values, ``flags`` as uint32) and the same metrics."""
    import json

    from dualarc.cli import main
    from dualarc.commands import estimate as cmd
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.sensors.simulate import measure

    traj = run_scenario(get_scenario("phase1").with_options(duration=12.0))
    log = measure(traj, "thesis", np.random.default_rng(5), array=None)
    path = log.to_csv(tmp_path / "flight.csv")
    assert main(["estimate", str(path), "--out", str(tmp_path / "one"), "--json", "-q",
                 "--no-plot", "--causal"]) == 0
    one = json.loads(capsys.readouterr().out)
    monkeypatch.setattr(log_module, "CSV_BLOCK", 1000)
    monkeypatch.setattr(log_module, "CSV_ROWS", 7)
    monkeypatch.setattr(cmd, "LONG_LOG_SAMPLES", 100)
    monkeypatch.setattr(cmd, "LONG_LOG_CHUNK", 333)
    assert main(["estimate", str(path), "--out", str(tmp_path / "long"), "--json", "-q"]) == 0
    long = json.loads(capsys.readouterr().out)
    assert long["chunked"] and one["samples"] > 3 * 333
    assert one["inclination_rmse_deg"] is not None  # the reference is scored
    ref = np.load(one["estimate_file"])
    folder = Path(long["estimate_folder"])
    for name, dtype in (("quaternion", np.float64), ("euler", np.float64),
                        ("bias", np.float64), ("std", np.float32), ("nis", np.float32),
                        ("flags", np.uint32)):
        got = np.load(folder / f"{name}.npy")
        assert got.dtype == dtype
        np.testing.assert_array_equal(got, ref[name].astype(dtype), err_msg=name)
    for key in ("inclination_rmse_deg", "inclination_max_deg", "roll_rmse_deg",
                "pitch_rmse_deg", "heading_rmse_deg", "scored_samples", "sample_rate_hz"):
        assert long[key] == one[key], key
    assert long["health"]["verdict"] == one["health"]["verdict"]


def test_csv_log_is_held_once(tmp_path, monkeypatch):
    """A CSV log's values are held once: with the log alive, what the read allocated and
    kept is the log's own arrays (within 5 %), and its peak beyond that of building the same
    SensorLog from ready arrays (its checks) is at most 1.25 times the log plus 1 MiB (one
    block of text and one of parsed rows).  Before, the whole table stayed alive behind the
    time column: 1.86 times the log kept, and as much beyond the checks' peak."""
    import tracemalloc

    path = tmp_path / "log.csv"
    _write(path, 60_000)
    monkeypatch.setattr(log_module, "CSV_ROWS", 2048)
    monkeypatch.setattr(log_module, "CSV_BLOCK", 1 << 16)
    SensorLog.from_csv(path)  # imports and caches out of the count
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        log = SensorLog.from_csv(path)
        kept, peak = tracemalloc.get_traced_memory()
        arrays = (log.time.copy(), log.gyro.copy(), log.accel.copy())
        meta = {k: v for k, v in log.metadata.items() if k != "warnings"}
        start = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        SensorLog(time=arrays[0], gyro=arrays[1], accel=arrays[2], metadata=meta)
        checks = tracemalloc.get_traced_memory()[1] - start
    finally:
        tracemalloc.stop()
    size = sum(a.nbytes for a in arrays)
    assert kept - before <= 1.05 * size, (kept - before, size)
    assert peak - before - checks <= 1.25 * size + (1 << 20), (peak - before, checks, size)
