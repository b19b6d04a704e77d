"""An ``.npz`` sensor log that declares more than a log can hold is refused from its headers,
before anything is allocated or inflated (issue 21, items 1 and 2; ``docs/reliability.md``,
"Sizes in an .npz")."""

from __future__ import annotations

import io
import struct
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from dualarc.readers import read_log
from dualarc.sensors.log import NPZ_MAX_ELEMENTS, SensorLog
from dualarc.units import G0

N = 400


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def _header(shape: tuple[int, ...], descr: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False,
                                               "shape": shape})
    return buf.getvalue()


def _members(**override: bytes) -> dict[str, bytes]:
    rng = np.random.default_rng(0)
    out = {
        "format": _npy(np.array("dualarc.SensorLog/1")),
        "metadata": _npy(np.array("{}")),
        "time": _npy(np.arange(N) / 100.0),
        "gyro": _npy(0.002 * rng.standard_normal((1, N, 3))),
        "accel": _npy(np.tile([0.0, 0.0, -G0], (1, N, 1))),
    }
    out.update(override)
    return out


def _write(path: Path, members: dict[str, bytes], declare: dict[str, int] | None = None
           ) -> Path:
    """A zip of ``<name>.npy`` members (deflated); ``declare`` patches a member's declared
    uncompressed size (local header and central directory), as a crafted archive would."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name + ".npy", data)
    if declare:
        raw = bytearray(path.read_bytes())
        for name, size in declare.items():
            fname = (name + ".npy").encode()
            for sig, off in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
                start = 0
                while (k := raw.find(sig, start)) >= 0:
                    start = k + 4
                    flen_off = 26 if sig == b"PK\x03\x04" else 28
                    head = 30 if sig == b"PK\x03\x04" else 46
                    flen = struct.unpack_from("<H", raw, k + flen_off)[0]
                    if bytes(raw[k + head:k + head + flen]) == fname:
                        struct.pack_into("<I", raw, k + off, size)
        path.write_bytes(bytes(raw))
    return path


def _refused(path: Path, pattern: str) -> None:
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=pattern) as info:
            read_log(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert str(path) in str(info.value)
    assert peak < 64 * 2**20, f"{peak / 2**20:.0f} MiB allocated before the refusal"


def test_a_valid_archive_still_reads(tmp_path):
    log = SensorLog.load(_write(tmp_path / "ok.npz", _members()))
    assert log.n_samples == N and log.n_runs == 1


def test_entry_declaring_3e9_by_3_is_refused_from_its_header(tmp_path):
    """Was numpy's _ArrayMemoryError (67 GiB) from a file of a few hundred bytes."""
    p = _write(tmp_path / "huge.npz",
               _members(gyro=_header((3_000_000_000, 3)) + bytes(64)))
    _refused(p, r"huge\.npz: entry 'gyro' declares shape \(3000000000, 3\) "
                r"\(9,000,000,000 elements of float64, 72,000,000,000 bytes\): more than the "
                + f"{NPZ_MAX_ELEMENTS:,}" + r" \(2\*\*31\) elements")


def test_header_larger_than_its_member_is_refused(tmp_path):
    p = _write(tmp_path / "lie.npz", _members(gyro=_header((1, N, 3)) + bytes(64)))
    _refused(p, r"lie\.npz: entry 'gyro' declares shape \(1, 400, 3\) of float64 \(9,600 "
                r"bytes\) but the archive member holds 192 bytes")


def test_zip_bomb_inconsistent_with_the_log_is_refused_before_inflating(tmp_path):
    """A member of compressed zeros declaring 3 GB (its uncompressed size patched, as a
    crafted archive's would be) in a 400-sample log: was 3 GB allocated (2.4 GB resident for
    a real bomb), then refused."""
    shape = (1, 125_000_000, 3)
    body = _header(shape) + bytes(4 * 2**20)
    declared = len(_header(shape)) + 3_000_000_000
    p = _write(tmp_path / "bomb.npz", _members(gyro=body), declare={"gyro": declared})
    assert p.stat().st_size < 100_000
    _refused(p, r"bomb\.npz: entry 'gyro' declares shape \(1, 125000000, 3\) of float64 and "
                r"inflates to 3,000,000,128 bytes, more than a log of 400 sample\(s\) and 1 "
                r"run\(s\) \(as its 'time' and 'gyro' entries declare\) can hold")


def test_zip_bomb_consistent_with_itself_is_refused_by_its_ratio(tmp_path):
    """Every entry agrees on 125 million samples (so the log's length does not bound them):
    the compression ratio does."""
    m = 125_000_000
    members = _members(time=_header((m,)) + bytes(2**20))
    declared = len(_header((m,))) + 8 * m
    p = _write(tmp_path / "ratio.npz", members, declare={"time": declared})
    _refused(p, r"ratio\.npz: entry 'time' declares shape \(125000000,\) of float64 and "
                r"inflates to 1,000,000,128 bytes from [\d,]+ stored bytes, a compression "
                r"ratio of [\d,]+:1 \(at most 200:1")


def test_a_large_all_false_mask_is_not_a_bomb(tmp_path):
    """Boolean masks of constant value compress about 1000:1 and are legitimate: a 70 MB
    all-False ``saturated`` (over the 64 MiB below which no ratio is looked at) in a log whose
    ``time`` declares 70 million samples stored at under 200:1 passes the checks."""
    from dualarc.sensors.log import _check_npz_sizes

    n = 70_000_000
    noise = np.random.default_rng(1).bytes(3 * 2**20)  # incompressible: about 187:1 declared
    members = _members(time=_header((n,)) + noise,
                       saturated=_header((1, n, 1), "|b1") + bytes(64))
    p = _write(tmp_path / "mask.npz", members,
               declare={"time": len(_header((n,))) + 8 * n,
                        "saturated": len(_header((1, n, 1), "|b1")) + n})
    with zipfile.ZipFile(p) as zf:
        _check_npz_sizes(p, zf)  # no error
