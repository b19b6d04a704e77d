"""Fuzzing the CSV and NPZ readers (issue 21, item 6): whatever the bytes, the columns, the
shapes, the header or the values, reading gives a log or a ValueError / TypeError / OSError
whose message names the file, never another exception.  Inputs stay small; an entry whose
header declares a huge shape allocates nothing near it (``tracemalloc``: bounded memory)."""

from __future__ import annotations

import io
import math
import os
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from dualarc.readers import read_log  # noqa: E402
from dualarc.sensors.log import CSV_COLUMNS, SensorLog  # noqa: E402

# DUALARC_FUZZ_EXAMPLES=2000 for a longer hunt
FUZZ = settings(max_examples=int(os.environ.get("DUALARC_FUZZ_EXAMPLES", "120")),
                deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
CLEAN = (ValueError, TypeError, OSError)
pytestmark = pytest.mark.filterwarnings("ignore::dualarc.sensors.log.SensorLogWarning")


def _read(path: Path, reader) -> None:
    try:
        reader(path)
    except CLEAN as exc:
        assert str(path) in str(exc), f"{type(exc).__name__} without the file: {exc}"
    # anything else propagates and fails the example


_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", " ", "nan", "-inf", "1e309", "0x10", "1_000", '"0.5"', "abc", "\u00e9",
                     "1e", "--1", "#", '"', "\x00"]),
)
_column = st.one_of(st.sampled_from(CSV_COLUMNS), st.text(max_size=8),
                    st.sampled_from(["a_m_s2", "a_saturated", "gyro_x_deg_s", "accel_x_g"]))


@st.composite
def csv_text(draw) -> str:
    cols = draw(st.lists(_column, min_size=0, max_size=18))
    if draw(st.booleans()):
        cols = [*CSV_COLUMNS[:7], *cols]
    n = draw(st.integers(0, 12))
    rows = []
    for _ in range(n):
        width = len(cols) + draw(st.sampled_from([0, 0, 0, -1, 1]))
        rows.append(",".join(draw(_number) for _ in range(max(width, 0))))
    sep = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    return sep.join([",".join(cols), *rows])


@FUZZ
@given(data=st.binary(max_size=600))
def test_csv_random_bytes(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("c") / "f.csv"
    p.write_bytes(data)
    _read(p, SensorLog.from_csv)


@FUZZ
@given(text=csv_text(), sidecar=st.one_of(st.none(), st.binary(max_size=80),
                                           st.sampled_from(["{}", "[]", '{"gravity_m_s2": "x"}',
                                                            '{"unit_check": false}',
                                                            '{"allow_missing": 1}', "1e999"])))
def test_csv_random_columns_and_values(tmp_path_factory, text, sidecar):
    p = tmp_path_factory.mktemp("c") / "f.csv"
    p.write_text(text, encoding="utf-8", errors="surrogateescape")
    if sidecar is not None:
        side = Path(str(p) + ".metadata.json")
        side.write_bytes(sidecar if isinstance(sidecar, bytes) else sidecar.encode())
    _read(p, SensorLog.from_csv)


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


_shape = st.lists(st.integers(0, 5), min_size=0, max_size=4).map(tuple)
_dtype = st.sampled_from([np.dtype(d) for d in ("<f8", "<f4", "<i4", "|b1", "<U8", "|S4",
                                                "<c16", "<M8[s]")] + [np.dtype([("a", "<f8")])])
_names = st.sampled_from(["geometry", "time", "gyro", "accel", "array",
                          "airspeed", "saturated", "reference_quaternion", "magnetometer",
                          "truth__x", "other"])


@st.composite
def npz_bytes(draw) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", draw(st.sampled_from([zipfile.ZIP_STORED,
                                                          zipfile.ZIP_DEFLATED]))) as zf:
        if draw(st.booleans()):
            zf.writestr("format.npy", _npy(np.array("dualarc.SensorLog/1")))
        if draw(st.booleans()):
            meta = draw(st.sampled_from(["{}", "[]", "{", '{"unit_check": false}', "null"]))
            zf.writestr("metadata.npy", _npy(np.array(meta)))
        for name in draw(st.lists(_names, max_size=6, unique=True)):
            kind = draw(st.integers(0, 3))
            if kind == 0:  # random bytes under an .npy name
                zf.writestr(name + ".npy", draw(st.binary(max_size=200)))
                continue
            dtype = draw(_dtype)
            shape = draw(_shape)
            arr = np.zeros(shape, dtype=dtype)
            if arr.dtype.kind == "f" and arr.size:
                arr.flat[:] = draw(st.lists(st.floats(width=32), min_size=arr.size,
                                            max_size=arr.size))
            raw = _npy(arr)
            if kind == 2 and len(raw) > 10:  # a flipped byte in the header or data
                k = draw(st.integers(0, len(raw) - 1))
                raw = raw[:k] + bytes([raw[k] ^ draw(st.integers(1, 255))]) + raw[k + 1:]
            elif kind == 3:
                raw = raw[: draw(st.integers(0, len(raw)))]
            zf.writestr(name + ".npy", raw)
    return buf.getvalue()


@FUZZ
@given(data=npz_bytes(), cut=st.one_of(st.none(), st.integers(0, 4000)))
def test_npz_random_entries_shapes_and_damage(tmp_path_factory, data, cut):
    p = tmp_path_factory.mktemp("n") / "f.npz"
    p.write_bytes(data if cut is None else data[:cut])
    _read(p, read_log)


@FUZZ
@given(n=st.integers(1, 40), b=st.integers(1, 3),
       t_scale=st.sampled_from([1.0, 1e-3, 1e3, -1.0, math.nan]),
       g=st.sampled_from([0.0, 1.0, 9.81, 1e30]))
def test_npz_valid_layout_random_values(tmp_path_factory, n, b, t_scale, g):
    rng = np.random.default_rng(n * 7 + b)
    p = tmp_path_factory.mktemp("n") / "v.npz"
    np.savez_compressed(
        p, format=np.array("dualarc.SensorLog/1"), metadata=np.array("{}"),
        time=t_scale * np.arange(n) / 100.0, gyro=rng.standard_normal((b, n, 3)),
        accel=g * rng.standard_normal((b, n, 3)))
    _read(p, read_log)


_dim = st.one_of(st.integers(0, 5), st.integers(1_000, 10**10))


def _npy_header(shape: tuple[int, ...], dtype: np.dtype) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": np.lib.format.dtype_to_descr(dtype),
                                               "fortran_order": False, "shape": shape})
    return buf.getvalue()


@FUZZ
@given(name=_names, shape=st.lists(_dim, min_size=0, max_size=4).map(tuple), dtype=_dtype,
       data=st.integers(0, 64), stored=st.booleans())
def test_npz_declared_shapes_never_allocate_them(tmp_path_factory, name, shape, dtype, data,
                                                 stored):
    """An entry of an otherwise valid log whose ``.npy`` header declares any shape (up to
    10**40 elements) over at most 64 bytes of data: a log or a clean error naming the file,
    and under 64 MiB allocated while reading (tracemalloc; numpy's arrays are traced)."""
    rng = np.random.default_rng(len(shape) + data)
    n = 50
    members = {"format": _npy(np.array("dualarc.SensorLog/1")), "metadata": _npy(np.array("{}")),
               "time": _npy(np.arange(n) / 100.0),
               "gyro": _npy(0.002 * rng.standard_normal((1, n, 3))),
               "accel": _npy(np.tile([0.0, 0.0, -9.80665], (1, n, 1)))}
    members[name] = _npy_header(shape, dtype) + bytes(data)
    p = tmp_path_factory.mktemp("n") / "declared.npz"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_STORED if stored else zipfile.ZIP_DEFLATED) as zf:
        for key, raw in members.items():
            zf.writestr(key + ".npy", raw)
    tracemalloc.start()
    try:
        _read(p, read_log)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20, f"{peak / 2**20:.0f} MiB allocated for {name} {shape} {dtype}"


def test_npy_header_that_does_not_tokenize_is_a_damaged_header(tmp_path):
    """Found by the fuzzer: a flipped byte in a header's dtype made numpy raise
    tokenize.TokenError (not a ValueError)."""
    raw = _npy(np.zeros((), dtype=[("a", "<f8")]))
    raw = raw.replace(b"'<f8'", b"'<f8&")
    p = tmp_path / "tok.npz"
    with zipfile.ZipFile(p, "w") as zf:
        zf.writestr("geometry.npy", raw)
    with pytest.raises(ValueError, match=r"tok\.npz: entry 'geometry' has a damaged \.npy "
                                         r"header \(TokenError"):
        read_log(p)
