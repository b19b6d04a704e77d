"""The API on long logs (issue 21): ``filter.estimate`` and ``dualarc.estimate`` on a log of
more than ``filter.LONG_LOG_SAMPLES`` samples (lowered here to take that path on a short log)
run the chunked ``estimate_to_disk`` and return the in-memory result to the last bit, its
per-sample arrays read-only memory maps of files that are removed once mapped (or kept in
``out_dir``); ``dualarc.read_log`` reads a long BROAD / PX4 file block by block, as the CLI
does, and ``dualarc.estimate`` on that log gives the CLI's chunked estimate."""

from __future__ import annotations

import contextlib
import gc
import io
import json
import tempfile
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import dualarc as da
import dualarc.estimators.filter as one_filter
import dualarc.estimators.mapped as mapped
import dualarc.readers as readers
from dualarc import frames as F
from dualarc.cli import main
from dualarc.commands import estimate as cmd
from dualarc.estimators.attitude_estimate import AttitudeEstimate
from dualarc.estimators.filter import estimate, estimate_mapped, is_long
from dualarc.estimators.mapped import MappedFolder
from dualarc.estimators.models import CoordinatedTurn, Gravity, ZeroRate
from dualarc.sensors.log import BlockSensorLog, SensorLog, SensorLogWarning
from test_long_log import health_close, long_log  # noqa: F401  (the fixture)
from test_long_log_blocks import assert_same_log, write_broad, write_ulog

PER_SAMPLE = ("quaternion", "euler", "bias", "velocity", "std", "nis", "flags")
LONE_IMU = (Gravity(), ZeroRate(), CoordinatedTurn())


@pytest.fixture
def lowered(monkeypatch):
    """The API's long-log limit lowered to 1,000 samples (the CLI's own too)."""
    monkeypatch.setattr(one_filter, "LONG_LOG_SAMPLES", 1000)
    monkeypatch.setattr(cmd, "LONG_LOG_SAMPLES", 1000)


@pytest.fixture
def private_tmp(monkeypatch, tmp_path):
    """The folder ``tempfile`` makes its folders in, empty."""
    root = tmp_path / "tmp"
    root.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(root))
    return root


def _assert_mapped_equal(est: AttitudeEstimate, ref: AttitudeEstimate,
                         kept: tuple[str, ...] = ()) -> None:
    """``est`` (mapped) holds ``ref`` (in memory): every array to the last bit, read-only
    memory maps; the same metadata but one note more and the health record to 1e-12 (its
    NIS summed chunk by chunk).  ``kept``: the optional arrays asked for (``covariance``,
    ``innovations``), the others None."""
    for name in (*PER_SAMPLE, *kept):
        a, b = getattr(est, name), getattr(ref, name)
        assert (a is None) == (b is None), name
        if b is None:
            continue
        assert isinstance(a, np.memmap) and not a.flags.writeable, name
        assert a.dtype == b.dtype and a.shape == b.shape, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    np.testing.assert_array_equal(est.time, ref.time)
    np.testing.assert_array_equal(est.status, ref.status)
    for name in {"covariance", "innovations"} - set(kept):
        assert getattr(est, name) is None and getattr(ref, name) is None, name
    assert (est.label, est.truth_fed) == (ref.label, ref.truth_fed)
    assert set(est.metadata) == set(ref.metadata)
    for key, value in ref.metadata.items():
        if key == "health":
            health_close(est.metadata[key], value)
        elif key == "notes":
            assert est.metadata[key][:-1] == value
            assert "read-only memory maps" in est.metadata[key][-1]
        elif key == "accel_bias" and value is not None:
            np.testing.assert_array_equal(est.metadata[key], value)
        else:
            assert est.metadata[key] == value, key
    with pytest.raises(ValueError, match="read-only"):
        est.quaternion[0, 0, 0] = 2.0


@pytest.mark.parametrize("models", ["defaults (GNSS, 12 states)", "lone IMU"])
def test_a_long_log_gives_the_in_memory_estimate_memory_mapped(long_log, monkeypatch,  # noqa: F811
                                                                private_tmp, models):
    chosen = () if models.startswith("defaults") else LONE_IMU
    ref = estimate(long_log, *chosen)
    assert not is_long(long_log)
    monkeypatch.setattr(one_filter, "LONG_LOG_SAMPLES", 1000)
    assert is_long(long_log)
    est = estimate(long_log, *chosen)
    _assert_mapped_equal(est, ref)
    assert (est.velocity is not None) == models.startswith("defaults")
    assert "removed once mapped" in est.metadata["notes"][-1]
    assert list(private_tmp.iterdir()) == []  # removed once mapped
    # in chunks that split the log (333 samples): the same numbers
    with MappedFolder(private_tmp / "chunks") as folder:
        est333 = estimate_mapped(long_log, folder, *chosen, chunk=333)
    _assert_mapped_equal(est333, ref)


def test_a_batch_of_short_runs_stays_in_memory_whatever_its_total(lowered, private_tmp):
    # the limit is per run: a Monte Carlo batch of short runs (here 4 x 600 samples, 2,400 in
    # all against the lowered 1,000) keeps the in-memory, multi-core path and writable arrays
    rng = np.random.default_rng(5)
    n = 600
    gyro = rng.normal(0.0, 1e-3, (4, n, 3))
    accel = np.broadcast_to([0.0, 0.0, -9.80665], (4, n, 3)) + rng.normal(0.0, 0.02, (4, n, 3))
    log = SensorLog(time=np.arange(n) / 100.0, gyro=gyro, accel=accel)
    assert not is_long(log)
    est = estimate(log, *LONE_IMU)
    assert not isinstance(est.quaternion, np.memmap) and est.quaternion.flags.writeable
    assert est.quaternion.shape == (4, n, 4)
    assert list(private_tmp.iterdir()) == []
    one_run = SensorLog(time=np.arange(1001) / 100.0, gyro=gyro[0, :1, :].repeat(1001, 0),
                        accel=accel[0, :1, :].repeat(1001, 0))
    assert is_long(one_run)  # one run over the limit does take the chunked path


def _mappings(folder: Path) -> list[str]:
    return [ln for ln in Path("/proc/self/maps").read_text().splitlines() if str(folder) in ln]


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs Linux's /proc")
def test_the_files_go_with_the_last_array_of_them(long_log, lowered, private_tmp):  # noqa: F811
    est = estimate(long_log, *LONE_IMU)
    ref = np.array(est.quaternion[0])
    folder = Path(est.metadata["notes"][-1].split("temporary folder ")[1].split(",")[0])
    assert folder.parent == private_tmp and not folder.exists()
    assert _mappings(folder)  # removed, still mapped (Linux keeps the data alive)
    q = est.quaternion[0]
    del est
    gc.collect()
    assert any("quaternion.npy" in ln for ln in _mappings(folder))
    np.testing.assert_array_equal(q, ref)  # a view outlives its estimate
    del q
    gc.collect()
    assert _mappings(folder) == []  # no file left, not even unnamed
    assert list(private_tmp.iterdir()) == []


def test_where_mapped_files_cannot_be_removed_the_estimate_removes_them(
        long_log, lowered, private_tmp, monkeypatch):  # noqa: F811
    monkeypatch.setattr(mapped, "REMOVE_WHEN_MAPPED", False)
    est = estimate(long_log, *LONE_IMU)
    (folder,) = private_tmp.iterdir()
    assert {p.name for p in folder.iterdir()} == {f"{k}.npy" for k in (
        "quaternion", "euler", "bias", "std", "nis", "flags")}
    assert "removed when the estimate is collected" in est.metadata["notes"][-1]
    del est
    gc.collect()
    assert list(private_tmp.iterdir()) == []


def test_out_dir_keeps_the_files(long_log, tmp_path, private_tmp):  # noqa: F811
    ref = estimate(long_log, *LONE_IMU)
    out = tmp_path / "kept"
    est = estimate(long_log, *LONE_IMU, out_dir=out)  # any log, long or not
    _assert_mapped_equal(est, ref)
    assert f"files in {out}, kept" in est.metadata["notes"][-1]
    for name in ("quaternion", "euler", "bias", "std", "nis", "flags"):
        np.testing.assert_array_equal(np.load(out / f"{name}.npy"), getattr(ref, name))
    del est
    gc.collect()
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"{k}.npy" for k in ("quaternion", "euler", "bias", "std", "nis", "flags"))
    assert list(private_tmp.iterdir()) == []
    with pytest.raises(FileExistsError, match=r"argument 'out_dir': .* already holds estimate "
                                              "files"):
        estimate(long_log, *LONE_IMU, out_dir=out)
    with pytest.raises(NotADirectoryError, match="argument 'out_dir' must be a folder"):
        estimate(long_log, out_dir=out / "quaternion.npy")
    est = estimate(long_log, *LONE_IMU, covariance="full", out_dir=tmp_path / "full")
    assert est.covariance.shape == (1, long_log.n_samples, 6, 6)
    np.testing.assert_array_equal(np.load(tmp_path / "full" / "covariance.npy"),
                                  est.covariance)


@pytest.mark.parametrize("models", ["defaults (GNSS, 12 states)", "lone IMU"])
def test_full_covariance_and_innovations_of_a_long_log_are_mapped(
        long_log, monkeypatch, private_tmp, tmp_path, models):  # noqa: F811
    """``covariance="full"`` and ``innovations=True`` on a long log: written chunk by chunk
    beside the other files and mapped, the in-memory arrays to the last bit (before: the
    long log was estimated whole in memory for them)."""
    chosen = () if models.startswith("defaults") else LONE_IMU
    kept = ("covariance", "innovations")
    ref = estimate(long_log, *chosen, covariance="full", innovations=True)
    assert ref.covariance is not None and ref.innovations is not None
    monkeypatch.setattr(one_filter, "LONG_LOG_SAMPLES", 1000)
    est = estimate(long_log, *chosen, covariance="full", innovations=True)
    _assert_mapped_equal(est, ref, kept)
    assert list(private_tmp.iterdir()) == []  # removed once mapped
    # a chunk holds at most FULL_COVARIANCE_VALUES covariance values: here 50 samples
    n = ref.covariance.shape[-1]
    monkeypatch.setattr(one_filter, "FULL_COVARIANCE_VALUES", 50 * n * n)
    with MappedFolder(tmp_path / "capped") as folder:
        capped = estimate_mapped(long_log, folder, *chosen, chunk=333, covariance="full")
    _assert_mapped_equal(capped, replace(ref, innovations=None), ("covariance",))
    meta = one_filter.estimate_to_disk(long_log, tmp_path / "disk", *chosen,
                                       keep=("innovations",), chunk=333)
    assert meta["chunk"] == 333 and "innovations.npy" in meta["files"]
    assert "covariance.npy" not in meta["files"]
    np.testing.assert_array_equal(np.load(tmp_path / "disk" / "innovations.npy"),
                                  ref.innovations)
    with pytest.raises(ValueError, match=r"argument 'keep' must name files of \('covariance', "
                                         r"'innovations'\); got \('whole',\)"):
        one_filter.estimate_to_disk(long_log, tmp_path / "bad", keep=("whole",))


def _flu(n: int = 3000):
    """A level sensor at rest with z-up (FLU) axes, 30 s at 100 Hz, seeded."""
    rng = np.random.default_rng(7)
    gyr = np.array([0.002, -0.001, 0.003]) + 0.003 * rng.standard_normal((n, 3))
    acc = np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((n, 3))
    return F.vectors_from_body(gyr, "FLU"), F.vectors_from_body(acc, "FLU")


@pytest.mark.parametrize("frames", [{}, {"frame": "FLU", "output_frame": "ENU",
                                         "quaternion_order": "xyzw"}])
def test_dualarc_estimate_of_long_arrays_is_its_causal_estimate(monkeypatch, private_tmp,
                                                                frames):
    gyr, acc = _flu()
    if not frames:
        gyr, acc = F.vectors_to_body(gyr, "FLU"), F.vectors_to_body(acc, "FLU")
    ref = da.estimate(gyr, acc, rate_hz=100, smoother=False, **frames)
    monkeypatch.setattr(one_filter, "LONG_LOG_SAMPLES", 1000)
    est = da.estimate(gyr, acc, rate_hz=100, **frames)  # smoother=True: causal, noted
    assert isinstance(est, da.Estimate)
    for name in (*PER_SAMPLE, "body_quaternion"):
        a, b = getattr(est, name), getattr(ref, name)
        if b is not None:
            assert isinstance(a, np.memmap) and not a.flags.writeable, name
            np.testing.assert_array_equal(a, b, err_msg=name)
    assert (est.quaternion is est.body_quaternion) == (not frames)
    notes = est.metadata["notes"]
    assert "read-only memory maps" in notes[-2]
    assert notes[-1] == ("causal estimate: the log (3000 samples, more than LONG_LOG_SAMPLES = "
                         "1000) is estimated in chunks, which the smoother does not do")
    assert est.metadata["quaternion"] == ref.metadata["quaternion"]
    assert list(private_tmp.iterdir()) == []


def test_dualarc_estimate_out_dir(tmp_path):
    gyr, acc = _flu()
    with pytest.raises(ValueError, match=r"argument 'out_dir': the smoothed estimate .* pass "
                                         "smoother=False"):
        da.estimate(gyr, acc, rate_hz=100, frame="FLU", out_dir=tmp_path / "a")
    ref = da.estimate(gyr, acc, rate_hz=100, frame="FLU", output_frame="ENU", smoother=False)
    est = da.estimate(gyr, acc, rate_hz=100, frame="FLU", output_frame="ENU", smoother=False,
                      out_dir=tmp_path / "b")
    np.testing.assert_array_equal(est.quaternion, ref.quaternion)
    np.testing.assert_array_equal(np.load(tmp_path / "b" / "output_quaternion.npy"),
                                  ref.quaternion)
    np.testing.assert_array_equal(np.load(tmp_path / "b" / "quaternion.npy"),
                                  ref.body_quaternion)


def _cli(path: Path, out: Path, *extra: str) -> dict:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["estimate", str(path), "--out", str(out), "--json", "-q", *extra]) == 0
    return json.loads(buf.getvalue())


@pytest.mark.parametrize("fmt, frames", [("hdf5", {}), ("ulg", {}),
                                         ("hdf5", {"frame": "RFU", "output_frame": "ENU",
                                                   "quaternion_order": "xyzw"})])
def test_read_log_of_a_long_file_is_read_in_blocks_and_estimated_as_the_cli_does(
        tmp_path, lowered, private_tmp, fmt, frames):
    if fmt == "ulg":
        pytest.importorskip("pyulog")
        path, whole = write_ulog(tmp_path / "flight.ulg"), readers.read_px4
    else:
        path, whole = write_broad(tmp_path / "trial.hdf5", occluded=True), readers.read_broad
    log = da.read_log(path)
    assert isinstance(log, BlockSensorLog) and is_long(log)
    assert_same_log(whole(path), log)
    in_memory = da.read_log(path, blocks=False)
    assert type(in_memory) is SensorLog
    est = da.estimate(log, **frames)
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in frames.items()]
    cli = _cli(path, tmp_path / "out", *flags)
    assert cli["chunked"] and cli["log_read_in_blocks"]
    folder = Path(cli["estimate_folder"])
    for name, dtype in (("quaternion", np.float64), ("euler", np.float64),
                        ("bias", np.float64), ("std", np.float32), ("nis", np.float32),
                        ("flags", np.uint32)):
        assert isinstance(getattr(est, name), np.memmap), name
        np.testing.assert_array_equal(np.load(folder / f"{name}.npy"),
                                      getattr(est, name).astype(dtype), err_msg=name)
    assert json.loads(json.dumps(est.metadata["health"])) == cli["health"]
    assert est.metadata["models"] == cli["models"]
    assert est.metadata["notes"][-1].startswith("causal estimate: the log (")
    assert "read block by block) is estimated in chunks" in est.metadata["notes"][-1]
    # the log read whole takes the same chunked path: the same numbers
    again = da.estimate(in_memory, **frames)
    for name in (*PER_SAMPLE, "body_quaternion"):
        if getattr(est, name) is not None:
            np.testing.assert_array_equal(getattr(again, name), getattr(est, name))
    assert list(private_tmp.iterdir()) == []


def test_read_log_says_why_a_long_file_is_read_whole(tmp_path, lowered, monkeypatch):
    pyulog = pytest.importorskip("pyulog")
    import dualarc.readers_blocks as rb

    class Otherwise(pyulog.ULog):  # a pyulog whose parse the block reader cannot follow
        _MessageAddLogged = None

    monkeypatch.setattr(readers, "ulog_offsets",
                        lambda ULog, *a: rb.ulog_offsets(Otherwise, *a))
    path = write_ulog(tmp_path / "odd.ulg", appended=True)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always", SensorLogWarning)
        log = da.read_log(path)
    assert type(log) is SensorLog
    assert any(issubclass(w.category, SensorLogWarning) and "pyulog's parse cannot be "
               "followed" in str(w.message) and "read whole" in str(w.message) for w in said)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", SensorLogWarning)
        assert type(da.read_log(path, blocks=False)) is SensorLog
    assert not any("read whole" in str(w.message) for w in seen)
    with pytest.raises(TypeError, match="argument 'blocks' must be True or False; got 'no'"):
        da.read_log(path, blocks="no")
