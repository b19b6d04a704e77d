"""The sensor log: what the instruments deliver, in one validated format.

A :class:`SensorLog` holds ``B`` runs of ``N`` samples on one time grid, batch first, SI units,
body axes x forward / y right / z down, NED for navigation quantities, scalar-first quaternions
rotating body vectors into NED (``docs/conventions.md``).  It is the one input format of the
estimators, whether the data are simulated (:func:`dualarc.sensors.simulate.measure`) or
recorded (:meth:`SensorLog.from_csv`, columns in ``docs/sensor-log.md``).

=========================  ============  ===================================================
field                      shape         meaning
=========================  ============  ===================================================
``time``                   (N,)          s, strictly increasing
``gyro``                   (B, N, 3)     rad/s, body rates measured by the gyro triad
``accel``                  (B, N, 3)     m/s^2, specific force of the centre triad, body axes
                                         (level flight: ``(0, 0, -9.81)``)
``array``                  (B, N, M)     m/s^2, single-axis array readings (needs
                                         ``geometry``)
``geometry``               -             :class:`~dualarc.sensors.array.AccelerometerArray`
``airspeed``               (B, N)        m/s, true airspeed
``alpha``, ``beta``        (B, N)        rad, angle of attack and sideslip
``gnss_velocity``          (B, N, 3)     m/s, NED velocity; all-NaN rows where there is no fix
``reference_quaternion``   (B, N, 4)     body->NED reference attitude (``metadata
                                         ['reference']`` says what it is); NaN rows allowed
``saturated``              (B, N, M)     bool, array samples clipped at full scale
``magnetometer``           (B, N, 3)     magnetic field, body axes, any unit (calibrated; only
                                         its direction and relative norm are used); NaN rows
                                         where there is no sample
``truth``                  dict          simulation only, batch-first arrays for scoring
``metadata``               dict          units, source, spec, seeds, sample rate, ...
=========================  ============  ===================================================

Missing samples: NaN is accepted in ``gnss_velocity``, ``magnetometer`` and
``reference_quaternion`` (whole rows),
and in ``gyro``, ``accel``, ``array`` and the air data only when ``metadata['allow_missing']``
is true.  Infinite values are always rejected.  Unit checks catch the common mistakes
(accelerometers in g, gyros in deg/s, time in ms / us / ns: :mod:`dualarc.sensors.plausibility`)
and flag isolated outliers (``metadata['gyro_outliers']``, ``metadata['accel_outliers']`` and a
line in ``metadata['warnings']``); ``metadata['unit_check'] = False`` switches them off.
``metadata['gravity_m_s2']``, when given, must be 9.0-10.5 m/s^2 (local gravity on Earth).
Readers put what they had to change or could not read in ``metadata['warnings']`` (a list of
sentences) and emit a :class:`SensorLogWarning`.
"""

from __future__ import annotations

import codecs
import csv
import json
import math
import os
import sys
import warnings
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..units import DEG, G0
from ..validation import choice, describe, positive
from .array import AccelerometerArray
from .blocks import BlockArray
from .plausibility import (
    ACCEL_OUTLIER_LIMIT,
    CHUNK,
    GYRO_DEG_LIMIT,
    Peaks,
    gyro_unit_evidence,
    nanmedian_blocks,
    peaks,
    subsample,
    time_unit_problem,
)

__all__ = ["CSV_COLUMNS", "GRAVITY_RANGE", "UNITS", "BlockSensorLog", "SensorLog",
           "SensorLogWarning", "add_warning", "read_text"]

#: Units of every field, recorded in the metadata of the logs this module builds.
UNITS: dict[str, str] = {
    "time": "s",
    "gyro": "rad/s, body axes (x fwd, y right, z down)",
    "accel": "m/s^2, specific force f = a - g, body axes (level: (0, 0, -9.81))",
    "array": "m/s^2, single-axis readings u_i . f_i",
    "airspeed": "m/s, true airspeed",
    "alpha": "rad",
    "beta": "rad",
    "gnss_velocity": "m/s, NED",
    "magnetometer": "any unit (e.g. uT), body axes; direction and relative norm used",
    "reference_quaternion": "scalar first, rotates body vectors into NED",
}

_GYRO = ("gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s")
_ACCEL = ("accel_x_m_s2", "accel_y_m_s2", "accel_z_m_s2")
_AIR = {"airspeed": "airspeed_m_s", "alpha": "alpha_rad", "beta": "beta_rad"}
_GNSS = ("gnss_vn_m_s", "gnss_ve_m_s", "gnss_vd_m_s")
_REF = ("ref_q0", "ref_qx", "ref_qy", "ref_qz")
_MAG = ("mag_x", "mag_y", "mag_z")

def _column_unit(name: str) -> str:
    """The unit of a CSV column (``docs/sensor-log.md``)."""
    for suffix, unit in (("_rad_s", "rad/s"), ("_m_s2", "m/s^2"), ("_m_s", "m/s"),
                         ("_rad", "rad"), ("_s", "s"), ("_saturated", "1 = saturated")):
        if name.endswith(suffix):
            return unit
    if name.startswith("ref_q"):
        return "quaternion (scalar first, body -> NED)"
    if name.startswith("mag_"):
        return UNITS["magnetometer"]
    return ""


#: Fixed CSV columns (array columns ``<name>_m_s2`` and ``<name>_saturated`` come from the
#: geometry's sensor names).
CSV_COLUMNS: tuple[str, ...] = ("time_s", *_GYRO, *_ACCEL, *_AIR.values(), *_GNSS, *_REF,
                                 *_MAG)

#: |reference quaternion| must be 1 to this.
QUAT_NORM_TOL = 1e-5
#: Accepted ``metadata['gravity_m_s2']`` (m/s^2): local gravity on Earth is 9.76-9.84.
GRAVITY_RANGE = (9.0, 10.5)
#: The sentence every unit-check message ends with.
_OPT_OUT = ("if the values are right as they are, set metadata['unit_check'] = False to skip "
            "the unit checks")


#: Most elements one ``.npz`` entry may declare (2**31: 16 GiB of float64, about 70 times the
#: gyro of a 10-million-sample log).  Checked on the entry's ``.npy`` header, before reading.
NPZ_MAX_ELEMENTS = 2**31
#: An entry may inflate to at most this many bytes per sample and run of the log (``time``'s
#: declared length times ``gyro``'s declared runs; 8 KiB = 1024 float64 values per sample),
#: or to :data:`NPZ_FREE_BYTES`, whichever is more.
NPZ_BYTES_PER_SAMPLE = 8192
#: Bytes any entry may inflate to whatever the log's length (metadata, small logs).
NPZ_FREE_BYTES = 2**26
#: Compression ratio (inflated / stored) above which an entry larger than
#: :data:`NPZ_FREE_BYTES` is refused (boolean masks excepted): deflate reaches about 1030:1 on
#: constant data; recorded float data compress less than 10:1.
NPZ_MAX_RATIO = 200.0


def _available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux ``MemAvailable``; else the free
    physical pages), or ``None`` when not known."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def _npz_header(fp: Any) -> tuple[tuple[int, ...], np.dtype, int] | None:
    """``(shape, dtype, header bytes)`` of the ``.npy`` stream ``fp`` (at its start), or
    ``None`` when it does not start with the ``.npy`` magic.  Reads the header only."""
    head = fp.read(len(np.lib.format.MAGIC_PREFIX))
    if head != np.lib.format.MAGIC_PREFIX:
        return None
    major = fp.read(2)
    if len(major) != 2:
        raise ValueError("its .npy header is truncated")
    version = (major[0], major[1])
    if version == (1, 0):
        shape, _fortran, dtype = np.lib.format.read_array_header_1_0(fp)
        size_field = 2
    elif version in ((2, 0), (3, 0)):
        # 3.0 differs from 2.0 only in the header's text encoding (UTF-8, for field names)
        shape, _fortran, dtype = np.lib.format.read_array_header_2_0(fp)
        size_field = 4
    else:
        raise ValueError(f"unknown .npy format version {version[0]}.{version[1]} (1.0, 2.0 and "
                         "3.0 are read)")
    try:
        start = int(fp.tell())
    except (AttributeError, OSError, ValueError):
        start = 0
    return tuple(int(d) for d in shape), dtype, max(start, 8 + size_field)


def _check_npz_sizes(path: Path, zf: zipfile.ZipFile) -> None:
    """Refuse, before anything is inflated, an archive whose entries declare more than a log
    can hold (``docs/reliability.md``, "Sizes in an .npz"): each entry's ``.npy`` header is
    read first (a few hundred bytes), and its declared size and the member's uncompressed size
    (``ZipInfo.file_size``) are checked against :data:`NPZ_MAX_ELEMENTS`, the length the log's
    ``time`` and ``gyro`` entries declare (:data:`NPZ_BYTES_PER_SAMPLE`), the compression
    ratio (:data:`NPZ_MAX_RATIO`) and the memory available.  Memory used: one header."""
    infos = [i for i in zf.infolist() if not i.is_dir()]
    declared = {_entry_name(info): _declared_entry(path, zf, info) for info in infos}
    time_decl, gyro_decl = declared.get("time"), declared.get("gyro")
    n = time_decl[0][0] if time_decl is not None and len(time_decl[0]) == 1 else 1
    b = gyro_decl[0][0] if gyro_decl is not None and len(gyro_decl[0]) == 3 else 1
    n, b = max(n, 1), max(b, 1)
    allowed = max(NPZ_BYTES_PER_SAMPLE * n * b, NPZ_FREE_BYTES)
    total = 0
    for info in infos:
        total += int(info.file_size)
        _check_inflated(path, info, declared.get(_entry_name(info)), allowed, n, b)
    avail = _available_memory()
    if avail is not None and total > avail:
        raise ValueError(
            f"{path}: the archive's entries inflate to {total:,} bytes, more than the "
            f"{avail:,} bytes of memory available; refused before reading them")


def _entry_name(info: zipfile.ZipInfo) -> str:
    """An archive member's entry name (its file name less ``.npy``)."""
    return info.filename[:-4] if info.filename.endswith(".npy") else info.filename


def _declared_entry(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo
                    ) -> tuple[tuple[int, ...], np.dtype] | None:
    """``(shape, dtype)`` an archive member's ``.npy`` header declares (None for a member that
    is not ``.npy``), refused when damaged, over :data:`NPZ_MAX_ELEMENTS` or larger than the
    member holds."""
    damaged = (OSError, EOFError, zipfile.BadZipFile, zlib.error, NotImplementedError)
    name = _entry_name(info)
    with zf.open(info) as fp:
        try:
            head = _npz_header(fp)
        except damaged:
            raise
        except Exception as exc:  # numpy parses the header with ast and
            # tokenize: SyntaxError, tokenize.TokenError, RecursionError, ... all mean
            # a damaged header
            raise ValueError(f"{path}: entry '{name}' has a damaged .npy header "
                             f"({type(exc).__name__}: {exc})") from None
    if head is None:
        return None
    shape, dtype, header_bytes = head
    if any(d < 0 for d in shape):
        raise ValueError(f"{path}: entry '{name}' declares the negative shape {shape}; the "
                         ".npy header is damaged")
    elements = math.prod(shape)
    if elements > NPZ_MAX_ELEMENTS:
        raise ValueError(
            f"{path}: entry '{name}' declares shape {shape} ({elements:,} elements of "
            f"{dtype}, {elements * dtype.itemsize:,} bytes): more than the "
            f"{NPZ_MAX_ELEMENTS:,} (2**31) elements an entry of a sensor log may hold; "
            "refused before reading it (a damaged or crafted file?)")
    data_bytes = elements * dtype.itemsize
    if not dtype.hasobject and header_bytes + data_bytes > info.file_size:
        raise ValueError(
            f"{path}: entry '{name}' declares shape {shape} of {dtype} ({data_bytes:,} "
            f"bytes) but the archive member holds {info.file_size:,} bytes: its header is "
            "damaged or the member truncated")
    return shape, dtype


def _check_inflated(path: Path, info: zipfile.ZipInfo,
                    got: tuple[tuple[int, ...], np.dtype] | None, allowed: int, n: int,
                    b: int) -> None:
    """Refuse a member that inflates to more than ``allowed`` bytes (a log of ``n`` samples
    and ``b`` runs) or, over :data:`NPZ_FREE_BYTES`, by more than :data:`NPZ_MAX_RATIO`."""
    name = _entry_name(info)
    size = int(info.file_size)
    what = (f"declares shape {got[0]} of {got[1]} and inflates to {size:,} bytes"
            if got is not None else f"inflates to {size:,} bytes")
    if size > allowed:
        raise ValueError(
            f"{path}: entry '{name}' {what}, more than a log of {n:,} sample(s) and {b} "
            f"run(s) (as its 'time' and 'gyro' entries declare) can hold: at most "
            f"{allowed:,} bytes ({NPZ_BYTES_PER_SAMPLE} per sample and run, at least "
            f"{NPZ_FREE_BYTES:,}); refused before inflating it (a damaged or crafted file?)")
    ratio = size / max(int(info.compress_size), 1)
    boolean = got is not None and got[1] == np.dtype(bool)
    if size > NPZ_FREE_BYTES and ratio > NPZ_MAX_RATIO and not boolean:
        raise ValueError(
            f"{path}: entry '{name}' {what} from {info.compress_size:,} stored bytes, a "
            f"compression ratio of {ratio:,.0f}:1 (at most {NPZ_MAX_RATIO:g}:1 for an entry "
            f"over {NPZ_FREE_BYTES:,} bytes; recorded data compress less than 10:1): "
            "refused before inflating it (a zip bomb?)")


class SensorLogWarning(UserWarning):
    """Something in a sensor log was changed, dropped or looks wrong (also recorded in the
    log's ``metadata['warnings']``)."""


def add_warning(meta: dict[str, Any], text: str, *, emit: bool = True,
                stacklevel: int = 3) -> None:
    """Append ``text`` to ``meta['warnings']`` (a list; once) and emit it as a
    :class:`SensorLogWarning` the first time."""
    current = meta.get("warnings")
    if current is None:
        current = []
    elif isinstance(current, str):
        current = [current]
    else:
        current = [str(x) for x in current]
    if text in current:
        meta["warnings"] = current
        return
    current.append(text)
    meta["warnings"] = current
    if emit:
        warnings.warn(text, SensorLogWarning, stacklevel=stacklevel)


def read_text(path: Path, what: str = "file") -> str:
    """The UTF-8 text of ``path``; a decoding error names the file and where it failed."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{path}: the {what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start} cannot be decoded); is it the right file? Save it as UTF-8"
        ) from None


def _too_deep(where: str) -> ValueError:
    return ValueError(
        f"{where} is nested too deep (Python's recursion limit, "
        f"{sys.getrecursionlimit()}, was reached while reading it): expected "
        "plain JSON of a few levels; is it the right file?"
    )


def _read_json(path: Path, what: str) -> Any:
    try:
        return json.loads(read_text(path, what))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: the {what} is not valid JSON ({exc})") from None
    except RecursionError:
        raise _too_deep(f"{path}: the {what}") from None


def _check_gravity(meta: Mapping[str, Any]) -> None:
    lo, hi = GRAVITY_RANGE
    where = f" (from {meta['file']})" if meta.get("file") else ""
    for label, holder in (("metadata['gravity_m_s2']", meta),
                          ("metadata['trajectory']['gravity_m_s2']", meta.get("trajectory"))):
        if not isinstance(holder, Mapping) or holder.get("gravity_m_s2") is None:
            continue
        value = holder["gravity_m_s2"]
        try:
            g = float(value)
        except (TypeError, ValueError):
            g = math.nan
        if isinstance(value, bool) or not (math.isfinite(g) and lo <= g <= hi):
            raise ValueError(
                f"SensorLog {label}{where} must be the local gravity magnitude in m/s^2, "
                f"{lo:g} to {hi:g} (9.76-9.84 on Earth's surface); got {value!r}. Give the "
                "magnitude in m/s^2 (positive), or remove the entry to use 9.80665"
            )


#: Samples per block of the sensor log's checks over a whole field (bounded temporaries).
CHECK_BLOCK = 1 << 18


def _sample_blocks(arr: np.ndarray) -> Iterator[np.ndarray]:
    """Views of ``arr`` (N,) or (B, N, ...) of :data:`CHECK_BLOCK` samples each, along its
    sample axis (the first of a 1-D array, else the second)."""
    if arr.ndim < 2:
        n = arr.shape[0] if arr.ndim else 1
        for s0 in range(0, max(n, 1), CHECK_BLOCK):
            yield arr[s0 : s0 + CHECK_BLOCK] if arr.ndim else arr
        return
    for s0 in range(0, max(arr.shape[1], 1), CHECK_BLOCK):
        yield arr[:, s0 : s0 + CHECK_BLOCK]


def _field_array(name: str, value: Any, shape: tuple[int | None, ...], *, nan: bool,
                 blocks: bool = False, rows: bool = False, unit: bool = False) -> Any:
    """Float array of the given shape (None: free) with a message naming the SensorLog field,
    checked in one pass over its blocks: no infinite value, no NaN unless ``nan``, with
    ``rows`` no row partly NaN, with ``unit`` finite rows of unit length (quaternions).  With
    ``blocks`` a :class:`~dualarc.sensors.blocks.BlockArray` is taken as it is (read block by
    block for the checks)."""
    if isinstance(value, BlockArray):
        if not blocks:
            raise TypeError(f"SensorLog field '{name}' is {value!r}, a field read block by "
                            "block: a BlockSensorLog holds such fields (gyro, accel, "
                            "magnetometer, reference_quaternion, truth), a SensorLog arrays")
        arr = value
    else:
        if np.iscomplexobj(value):  # np.asarray(dtype=float) drops the imaginary part
            raise TypeError(f"SensorLog field '{name}' must be real numbers; got "
                            f"{np.asarray(value).dtype} values")
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError(
                f"SensorLog field '{name}' must be numeric; got {describe(value)}"
            ) from exc
    ok = arr.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, arr.shape,
                                                                             strict=False))
    if not ok:
        want = "(" + ", ".join("?" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"SensorLog field '{name}' must have shape {want}; got {arr.shape}")
    found = _scan(arr, rows=rows, unit=unit)
    if found["inf"]:
        raise ValueError(f"SensorLog field '{name}' must not hold infinite values")
    if not nan and found["nan"]:
        raise ValueError(
            f"SensorLog field '{name}' holds {found['nan']} NaN value(s); missing samples are "
            "accepted only with metadata['allow_missing'] = True"
        )
    if found["partly"]:
        raise ValueError(
            f"SensorLog field '{name}' has {found['partly']} row(s) partly NaN; a row is "
            "either complete or all NaN (no fix / no reference)"
        )
    if found["off_unit"]:
        raise ValueError(
            f"SensorLog field '{name}' must hold unit quaternions (scalar "
            f"first, |q| = 1 to {QUAT_NORM_TOL:g}); {found['off_unit']} row(s) have |q| "
            f"from {found['lo']:.6g} to {found['hi']:.6g}"
        )
    return arr


def _scan(arr: Any, *, rows: bool, unit: bool) -> dict[str, Any]:
    """One pass over the blocks of ``arr``: whether it holds an infinite value, its NaN
    values, (``rows``) its rows partly NaN, (``unit``) its finite rows off unit length by
    more than :data:`QUAT_NORM_TOL` and their least and largest norms."""
    out: dict[str, Any] = {"inf": False, "nan": 0, "partly": 0, "off_unit": 0,
                           "lo": math.inf, "hi": -math.inf}
    for blk in _sample_blocks(arr):
        out["inf"] = out["inf"] or bool(np.any(np.isinf(blk)))
        nan = np.isnan(blk)
        out["nan"] += int(np.count_nonzero(nan))
        if rows and out["nan"]:
            out["partly"] += int(np.count_nonzero(nan.any(axis=-1) & ~nan.all(axis=-1)))
        if unit:
            norm = np.linalg.norm(blk, axis=-1)
            bad = np.isfinite(norm) & (np.abs(norm - 1.0) > QUAT_NORM_TOL)
            if np.any(bad):
                out["off_unit"] += int(bad.sum())
                out["lo"] = min(out["lo"], float(norm[bad].min()))
                out["hi"] = max(out["hi"], float(norm[bad].max()))
    return out


#: Bytes of text decoded and split into lines at a time by the CSV reader.
CSV_BLOCK = 1 << 22
#: Data rows parsed into one float block at a time by the CSV reader.
CSV_ROWS = 1 << 16

#: The bytes that end a line for ``str.splitlines`` in UTF-8 text (U+0085, U+2028 and
#: U+2029 by their last byte), as a ``bytes.translate`` table that maps them to 1: their
#: count bounds the lines of a file before it is parsed.
_BREAKS = bytes(1 if i in (0x0A, 0x0D, 0x0B, 0x0C, 0x1C, 0x1D, 0x1E, 0x85, 0xA8, 0xA9) else 0
                for i in range(256))


def _utf8_lines_bound(path: Path, what: str) -> int:
    """Check that the whole file is UTF-8 (else :func:`read_text`'s error, naming the file
    and the offset) and return an upper bound of its lines, in one pass of
    :data:`CSV_BLOCK` bytes at a time (a ``\\r\\n`` counts twice: a bound, not the count)."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    breaks = 0
    with path.open("rb") as fh:
        try:
            while raw := fh.read(CSV_BLOCK):
                decoder.decode(raw)
                breaks += raw.translate(_BREAKS).count(1)
            decoder.decode(b"", final=True)
        except UnicodeDecodeError:
            read_text(path, what)  # raises the message naming the offset
            raise
    return breaks + 1


def _csv_lines(path: Path) -> Iterator[str]:
    """The lines of a UTF-8 text file as ``read_text(path).splitlines()`` gives them (a
    leading byte-order mark removed), read block by block (checked to be UTF-8 first:
    :func:`_utf8_lines_bound`)."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    rest = ""
    first = True
    with path.open("rb") as fh:
        while True:
            raw = fh.read(CSV_BLOCK)
            text = decoder.decode(raw, final=not raw)
            if first and text:
                first = False
                if text.startswith("\ufeff"):  # the byte-order mark of Excel's "CSV UTF-8"
                    text = text[1:]
            text = rest + text
            if not raw:
                yield from text.splitlines()
                return
            parts = text.splitlines(keepends=True)
            # the last line may be cut (no line break yet, or a \r whose \n follows): it
            # waits for the next block
            rest = parts.pop() if parts else ""
            if parts:
                yield from "".join(parts).splitlines()


def _parsed_row(path: Path, line_no: int, ln: str, header: list[str]) -> list[float] | None:
    """One line of a CSV sensor log as floats (None: blank or a comment)."""
    if "#" in ln:
        ln = ln.split("#", 1)[0]
    if not ln.strip():
        return None
    if '"' in ln or "\0" in ln:
        cells = next(csv.reader([ln]))
    else:  # what csv.reader makes of a line without quotes or NUL
        cells = ln.split(",")
    if len(cells) != len(header):
        raise ValueError(
            f"{path}: rows have {len(cells)} values but the header names {len(header)} "
            f"columns (line {line_no})"
        )
    nan = math.nan
    try:
        return [float(c) if c.strip() else nan for c in cells]
    except ValueError:
        for name, c in zip(header, cells, strict=True):
            try:
                float(c) if c.strip() else nan
            except ValueError:
                raise ValueError(
                    f"{path}: line {line_no}, column '{name}': {c.strip()!r} is not a "
                    "number (expected a decimal number, e.g. 0.01, or an empty cell for a "
                    "missing sample)"
                ) from None
        raise


def _csv_values(path: Path, lines: Iterator[str], header: list[str],
                bound: int) -> list[np.ndarray]:
    """The data rows of a CSV sensor log (``lines``: the lines after the header; ``bound``:
    at least their number) as one float array (N,) per column, parsed :data:`CSV_ROWS` rows
    at a time into arrays of ``bound`` rows made once (their pages untouched beyond the
    rows, so never resident) and cut to N in place: the file's values held once, not in
    blocks and then again whole.  Standard CSV quoting (``"0.01"``); ``#`` starts a comment;
    blank lines are skipped; an empty cell is a missing sample (NaN).  Text that is not a
    number, or a row whose length differs from the header's, raises ``ValueError`` naming
    the file, the line and (for a cell) the column and the text."""
    width = len(header)
    cols = [np.empty(max(bound, 1)) for _ in range(width)]
    n = 0
    values: list[list[float]] = []

    def flush() -> None:
        nonlocal n
        block = np.array(values, dtype=float).reshape(len(values), width)
        if n + block.shape[0] > cols[0].shape[0]:  # it grew after its lines were counted
            raise ValueError(f"{path}: the file changed while it was read; read it again")
        for j, c in enumerate(cols):
            c[n : n + block.shape[0]] = block[:, j]
        n += block.shape[0]
        values.clear()

    for line_no, ln in enumerate(lines, start=2):
        row = _parsed_row(path, line_no, ln, header)
        if row is None:
            continue
        values.append(row)
        if len(values) == CSV_ROWS:
            flush()
    if values:
        flush()
    if not n:
        raise ValueError(f"{path}: no data rows after the header")
    for c in cols:  # nothing else refers to them yet
        c.resize(n, refcheck=False)
    return cols


def _stacked(col: dict[str, np.ndarray],
             groups: dict[str, list[str] | None]) -> dict[str, np.ndarray | None]:
    """Each group's columns of ``col`` as one (1, N, k) array, filled column by column; a
    column leaves ``col`` after the last group that takes it, so a long file's values are
    held about once (plus one column), not twice."""
    left: dict[str, int] = {}
    for names in groups.values():
        for c in names or ():
            left[c] = left.get(c, 0) + 1
    out: dict[str, np.ndarray | None] = {}
    for key, names in groups.items():
        if not names:
            out[key] = None
            continue
        a = np.empty((1, col[names[0]].shape[0], len(names)))
        for j, c in enumerate(names):
            a[0, :, j] = col[c]
            left[c] -= 1
            if not left[c]:
                del col[c]
        out[key] = a
    return out


def _csv_columns(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    """The header of a CSV sensor log and its columns by name (refused: an empty file, a
    repeated column, a cell that is not a number)."""
    bound = _utf8_lines_bound(path, "CSV sensor log")
    lines = _csv_lines(path)
    first = next(lines, None)
    header = [] if first is None else [h.strip() for h in next(csv.reader([first]), [])]
    if not header:
        raise ValueError(f"{path}: empty file (expected a header row of column names)")
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise ValueError(f"{path}: repeated column(s) {dup}")
    return header, dict(zip(header, _csv_values(path, lines, header, bound - 1), strict=True))


def _csv_required(path: Path, header: list[str], col: dict[str, np.ndarray]) -> set[str]:
    """The required columns (time, gyro, accelerometer), refused when one is missing with a
    hint for gyro columns in degrees or accelerometer columns in g."""
    required = ["time_s", *_GYRO, *_ACCEL]
    missing = [c for c in required if c not in col]
    if missing:
        hint = ""
        if any("deg" in h for h in header if h.startswith("gyro")):
            hint = " (gyro columns must be in rad/s: gyro_x_rad_s, ...)"
        elif any(h.startswith("accel") and h.endswith("_g") for h in header):
            hint = " (accelerometer columns must be in m/s^2: accel_x_m_s2, ...)"
        raise ValueError(f"{path}: missing required column(s) {missing}{hint}")
    return set(required)


def _csv_geometry(path: Path, geometry: Any) -> AccelerometerArray | None:
    """``geometry``, or by default the sidecar ``<path>.geometry.json``'s when it exists."""
    side_geo = Path(str(path) + ".geometry.json")
    if geometry is None and side_geo.exists():
        try:
            side_data = _read_json(side_geo, "geometry sidecar")
            geometry = AccelerometerArray.from_dict(side_data)
        except (KeyError, TypeError, ValueError) as exc:
            if str(exc).startswith(str(side_geo)):
                raise
            raise ValueError(f"{side_geo}: not a valid array geometry ({exc})") from None
    if geometry is not None and not isinstance(geometry, AccelerometerArray):
        raise TypeError(
            f"argument 'geometry' must be an AccelerometerArray; got {describe(geometry)}"
        )
    return geometry


def _csv_groups(path: Path, col: dict[str, np.ndarray], geometry: AccelerometerArray | None,
                used: set[str]) -> tuple[dict[str, list[str] | None], dict[str, np.ndarray]]:
    """The optional column groups of a CSV sensor log (each present whole or absent; the
    array's when ``geometry`` is given) for :func:`_stacked`, and the air-data columns by
    field; every column taken is added to ``used``."""

    def group(names: tuple[str, ...] | list[str], label: str) -> list[str] | None:
        present = [c for c in names if c in col]
        if not present:
            return None
        if len(present) != len(names):
            absent = [c for c in names if c not in col]
            raise ValueError(f"{path}: {label} columns incomplete, missing {absent}")
        used.update(names)
        return list(names)

    array = saturated = None
    if geometry is not None:
        acols = [f"{nm}_m_s2" for nm in geometry.names]
        array = group(acols, "array")
        if array is None:
            raise ValueError(
                f"{path}: geometry given ({geometry.M} sensors) but no array columns "
                f"({acols[0]}, ...) in the file"
            )
        saturated = group([f"{nm}_saturated" for nm in geometry.names], "saturated")
    air = {}
    for fld, c in _AIR.items():
        if c in col:
            air[fld] = col[c][None]
            used.add(c)
    gnss = group(_GNSS, "GNSS velocity")
    ref = group(_REF, "reference quaternion")
    mag = group(_MAG, "magnetometer")
    return {"gyro": list(_GYRO), "accel": list(_ACCEL), "array": array,
            "saturated": saturated, "gnss": gnss, "ref": ref, "mag": mag}, air


def _csv_unknown(path: Path, header: list[str], col: dict[str, np.ndarray], used: set[str],
                 policy: str, geometry: AccelerometerArray | None) -> None:
    """Refuse the columns not in ``used`` (policy ``"error"``) or drop them from ``col``."""
    unknown = [h for h in header if h not in used]
    if unknown and policy == "error":
        hint = ""
        if geometry is None and any(h.endswith("_m_s2") for h in unknown):
            hint = (" - columns ending in _m_s2 look like array readings: pass "
                    "geometry= or put the geometry in "
                    + Path(str(path) + ".geometry.json").name)
        raise ValueError(
            f"{path}: unrecognised column(s) {unknown}{hint}; see docs/sensor-log.md "
            "(or pass unknown_columns='ignore')"
        )
    for h in unknown:  # ignored: not held
        del col[h]


def _csv_metadata(path: Path, has_reference: bool, metadata: Mapping[str, Any] | None,
                  allow_missing: bool) -> dict[str, Any]:
    """A CSV log's metadata: the sidecar ``<path>.metadata.json`` (a JSON object) or the
    defaults, the file, then ``metadata`` over them."""
    meta: dict[str, Any] = {}
    side_meta = Path(str(path) + ".metadata.json")
    if side_meta.exists():
        side = _read_json(side_meta, "metadata sidecar")
        if not isinstance(side, dict):
            raise ValueError(f"{side_meta}: the metadata sidecar must be a JSON object; got "
                             f"{type(side).__name__}")
        meta.update(side)
    else:
        meta.update({"source": f"csv file {path.name}", "units": dict(UNITS),
                     "reference": "from file" if has_reference else None})
    meta["file"] = str(path)
    if metadata:
        meta.update(metadata)
    if allow_missing:
        meta["allow_missing"] = True
    return meta


def _checked_time(value: Any, meta: Mapping[str, Any]) -> np.ndarray:
    """A log's time base: at least one sample, strictly increasing and (unless
    ``meta['unit_check']`` is False) in seconds."""
    t = _field_array("time", value, (None,), nan=False)
    if t.size < 1:
        raise ValueError("SensorLog field 'time' must hold at least one sample")
    back = t[1:] <= t[:-1]  # (not np.diff: no float copy of a long time base)
    if np.any(back):
        k = int(np.flatnonzero(back)[0]) + 1
        bad = int(np.count_nonzero(back))
        raise ValueError(
            "SensorLog field 'time' must be strictly increasing; sample "
            f"{k} (t = {float(t[k])!r} s) follows t = {float(t[k - 1])!r} s"
            + (f" ({bad} such steps in all)" if bad > 1 else "")
        )
    if meta.get("unit_check", True):
        problem = time_unit_problem(t)
        if problem is not None:
            raise ValueError(f"SensorLog field 'time': {problem}; {_OPT_OUT}")
    return t


#: What reading a damaged ``.npz`` archive raises.
_NPZ_DAMAGED = (OSError, EOFError, KeyError, zipfile.BadZipFile, zlib.error, NotImplementedError)


def _npz_entry(path: Path, data: Any, name: str) -> np.ndarray:
    """Entry ``name`` of the open archive ``data``: a fresh array of its own (no copy
    needed); refused: pickled objects, an entry that cannot be read, a damaged archive."""
    try:
        return data[name]
    except ValueError as exc:
        if "allow_pickle" in str(exc) or "pickled" in str(exc):
            raise ValueError(
                f"{path}: entry '{name}' holds Python objects (pickled); a sensor "
                "log holds numbers and strings only, and pickled data are never "
                "loaded (they can run code)") from None
        raise ValueError(f"{path}: entry '{name}' cannot be read ({exc})") from None
    except _NPZ_DAMAGED as exc:
        raise ValueError(
            f"{path}: damaged .npz archive, entry '{name}' cannot be read, "
            f"truncated or corrupted ({type(exc).__name__}: {exc})") from None


def _npz_metadata(path: Path, data: Any) -> dict[str, Any]:
    """The archive's ``metadata`` entry: a JSON object."""
    try:
        meta = json.loads(str(_npz_entry(path, data, "metadata")))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: entry 'metadata' is not valid JSON ({exc})") from None
    except RecursionError:
        raise _too_deep(f"{path}: entry 'metadata'") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: entry 'metadata' must be a JSON object; got "
                         f"{type(meta).__name__}")
    return meta


def _npz_geometry(path: Path, data: Any) -> AccelerometerArray:
    """The archive's ``geometry`` entry: an array geometry as JSON."""
    try:
        return AccelerometerArray.from_dict(json.loads(str(_npz_entry(path, data, "geometry"))))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: entry 'geometry' is not a valid array "
                         f"geometry ({type(exc).__name__}: {exc})") from None
    except RecursionError:
        raise _too_deep(f"{path}: entry 'geometry'") from None


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Mapping):
        return dict(obj)
    if isinstance(obj, tuple):
        return list(obj)
    return str(obj)


@dataclass(frozen=True, eq=False)
class SensorLog:
    """What sensors deliver (SI).  Batch first; ``B`` may be 1.  See the module docstring."""

    time: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray
    array: np.ndarray | None = None
    geometry: AccelerometerArray | None = None
    airspeed: np.ndarray | None = None
    alpha: np.ndarray | None = None
    beta: np.ndarray | None = None
    gnss_velocity: np.ndarray | None = None
    reference_quaternion: np.ndarray | None = None
    saturated: np.ndarray | None = None
    magnetometer: np.ndarray | None = None
    truth: Mapping[str, np.ndarray] = field(default_factory=dict)
    metadata: Mapping[str, Any] = field(default_factory=dict)
    #: Whether the fields may be read block by block (:class:`BlockSensorLog`).
    block_fields: ClassVar[bool] = False

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        if not isinstance(self.metadata, Mapping):
            raise TypeError(
                f"SensorLog field 'metadata' must be a mapping; got {describe(self.metadata)}"
            )
        meta = dict(self.metadata)
        missing_ok = bool(meta.get("allow_missing", False))
        set_ = object.__setattr__

        t = _checked_time(self.time, meta)
        n = t.size
        if np.ndim(self.gyro) == 2:
            # one recording given as (N, 3) arrays (as vqf, imufusion and ahrs take it): add
            # the batch axis to every per-sample field
            self._add_batch_axis(n)
        blocks = self.block_fields
        gyro = _field_array("gyro", self.gyro, (None, n, 3), nan=missing_ok, blocks=blocks)
        b = gyro.shape[0]
        if b < 1:
            raise ValueError("SensorLog field 'gyro' must hold at least one run (B >= 1)")
        accel = _field_array("accel", self.accel, (b, n, 3), nan=missing_ok, blocks=blocks)
        set_(self, "time", t)
        set_(self, "gyro", gyro)
        set_(self, "accel", accel)
        self._check_array(b, n, missing_ok)
        self._check_optional(b, n, missing_ok, blocks)
        self._check_saturated()
        self._check_truth(b, blocks)
        _check_gravity(meta)
        set_(self, "metadata", meta)
        if meta.get("unit_check", True):
            self._check_units(meta)

    def _check_array(self, b: int, n: int, missing_ok: bool) -> None:
        """The array readings (B, N, M) against their geometry, each needing the other."""
        if self.array is not None:
            if not isinstance(self.geometry, AccelerometerArray):
                raise ValueError(
                    "SensorLog field 'array' needs 'geometry' (an AccelerometerArray describing "
                    f"the sensors); got geometry={describe(self.geometry)}"
                )
            arr = _field_array("array", self.array, (b, n, self.geometry.M), nan=missing_ok)
            object.__setattr__(self, "array", arr)
        elif self.geometry is not None:
            raise ValueError("SensorLog field 'geometry' is given but 'array' (readings) is not")

    def _check_optional(self, b: int, n: int, missing_ok: bool, blocks: bool) -> None:
        """The optional per-sample fields: air data, GNSS velocity, magnetometer and the
        reference attitude."""
        set_ = object.__setattr__
        for name in ("airspeed", "alpha", "beta"):
            val = getattr(self, name)
            if val is not None:
                set_(self, name, _field_array(name, val, (b, n), nan=missing_ok))
        if self.gnss_velocity is not None:
            g = _field_array("gnss_velocity", self.gnss_velocity, (b, n, 3), nan=True,
                             rows=True)
            set_(self, "gnss_velocity", g)
        if self.magnetometer is not None:
            mag = _field_array("magnetometer", self.magnetometer, (b, n, 3), nan=True,
                               blocks=blocks, rows=True)
            set_(self, "magnetometer", mag)
        if self.reference_quaternion is not None:
            q = _field_array("reference_quaternion", self.reference_quaternion, (b, n, 4),
                             nan=True, blocks=blocks, rows=True, unit=True)
            set_(self, "reference_quaternion", q)

    def _check_saturated(self) -> None:
        """The array's saturation flags: booleans (or 0/1) of the array's shape."""
        if self.saturated is not None:
            if self.array is None:
                raise ValueError("SensorLog field 'saturated' is given but 'array' is not")
            sat = np.asarray(self.saturated)
            if sat.shape != self.array.shape:
                raise ValueError(
                    f"SensorLog field 'saturated' must have shape {self.array.shape} (as "
                    f"'array'); got {sat.shape}"
                )
            if sat.dtype != bool:
                if not np.all(np.isin(sat, (0, 1))):
                    raise ValueError("SensorLog field 'saturated' must hold booleans (or 0/1)")
                sat = sat.astype(bool)
            object.__setattr__(self, "saturated", sat)

    def _check_truth(self, b: int, blocks: bool) -> None:
        """``truth``: a mapping of batch-first arrays of ``b`` runs, held as a dict."""
        if not isinstance(self.truth, Mapping):
            raise TypeError(
                f"SensorLog field 'truth' must be a mapping; got {describe(self.truth)}"
            )
        truth: dict[str, np.ndarray] = {}
        for key, val in self.truth.items():
            arr = val if blocks and isinstance(val, BlockArray) else np.asarray(val)
            if not isinstance(key, str) or arr.ndim < 1 or arr.shape[0] != b:
                raise ValueError(
                    f"SensorLog field 'truth[{key!r}]' must be a batch-first array with B={b} "
                    f"runs; got shape {arr.shape}"
                )
            truth[key] = arr
        object.__setattr__(self, "truth", truth)

    def _add_batch_axis(self, n: int) -> None:
        """Single-run form: ``gyro`` (N, 3) etc. become (1, N, 3); truth arrays too."""
        set_ = object.__setattr__
        per_sample = {"gyro": 2, "accel": 2, "array": 2, "airspeed": 1, "alpha": 1, "beta": 1,
                      "gnss_velocity": 2, "reference_quaternion": 2, "saturated": 2,
                      "magnetometer": 2}
        for name, nd in per_sample.items():
            val = getattr(self, name)
            if val is None:
                continue
            arr = np.asarray(val)
            if arr.ndim != nd or arr.shape[0] != n:
                raise ValueError(
                    f"SensorLog field '{name}': with 'gyro' given as one run (N, 3) every "
                    f"per-sample field must be one run too, shape ({n}"
                    + (", ...)" if nd == 2 else ",)") + f"; got {arr.shape}")
            set_(self, name, arr[None])
        set_(self, "truth", {k: np.asarray(v)[None] for k, v in dict(self.truth).items()})

    @classmethod
    def from_arrays(cls, gyro, accel, *, rate_hz: float | None = None, time=None,
                    **fields: Any) -> SensorLog:
        """One recording from plain arrays: ``gyro`` (N, 3) rad/s, ``accel`` (N, 3) m/s^2
        (specific force), and ``time`` (N,) s or ``rate_hz`` (then ``time = k / rate_hz``).
        Other fields (``gnss_velocity`` (N, 3), ``airspeed`` (N,), ``metadata``, ...) as
        keywords."""
        g = np.asarray(gyro)
        if g.ndim != 2 or g.shape[-1] != 3:
            raise ValueError(f"argument 'gyro' must have shape (N, 3); got {g.shape}")
        if (time is None) == (rate_hz is None):
            raise ValueError("give exactly one of 'time' (N,) s and 'rate_hz' (Hz); got "
                             f"time={'None' if time is None else 'an array'}, "
                             f"rate_hz={rate_hz!r}")
        if time is None:
            rate = positive("rate_hz", rate_hz, unit="Hz")
            time = np.arange(g.shape[0], dtype=float) / rate
        meta = dict(fields.pop("metadata", None) or {})
        meta.setdefault("source", "arrays (SensorLog.from_arrays)")
        return cls(time=time, gyro=g, accel=accel, metadata=meta, **fields)

    def _check_units(self, meta: dict[str, Any]) -> None:
        """Unit plausibility (module docstring); flags go into ``meta`` (the log's metadata)."""
        sub = self.accel[:, subsample(self.n_samples)]
        norms = np.linalg.norm(sub, axis=-1)
        finite = norms[np.isfinite(norms)]
        if finite.size:
            med = float(np.median(finite))
            if abs(med - 1.0) <= 0.2:
                raise ValueError(
                    "SensorLog field 'accel': accel looks like it is in g "
                    f"(median |f| = {med:.2f}); convert to m/s^2 (multiply by {G0}); "
                    + _OPT_OUT
                )
        pk = peaks(self.accel, ACCEL_OUTLIER_LIMIT, norm=True)
        if pk.count:
            self._flag_outliers(meta, "accel", pk, ACCEL_OUTLIER_LIMIT, "m/s^2")
        gravity = meta.get("gravity_m_s2")
        spec = meta.get("gyro_noise_std")
        try:
            # the noise level of a simulated log's sensor spec (a reader's own estimate from
            # the same data says nothing about the unit)
            spec = float(spec) if spec is not None and meta.get("spec") else None
        except (TypeError, ValueError):
            spec = None
        ev = gyro_unit_evidence(self.time, self.gyro, self.accel,
                                reference=self.reference_quaternion,
                                gravity=float(gravity) if gravity else G0, noise_spec=spec)
        if ev.verdict == "deg/s":
            raise ValueError(
                "SensorLog field 'gyro': gyro looks like deg/s: " + "; ".join(ev.reasons)
                + f"; convert to rad/s (multiply by pi/180 = {DEG:.7f}); " + _OPT_OUT
            )
        if ev.big_samples:
            self._flag_outliers(meta, "gyro", peaks(self.gyro, GYRO_DEG_LIMIT), GYRO_DEG_LIMIT,
                                "rad/s", confirmed=ev.verdict == "rad/s")
        for name in ("alpha", "beta"):
            val = getattr(self, name)
            if val is not None and np.any(np.abs(val[np.isfinite(val)]) > math.pi):
                raise ValueError(
                    f"SensorLog field '{name}': {name} looks like degrees (values beyond pi); "
                    f"convert to rad (multiply by {DEG:.7f}); " + _OPT_OUT
                )
        if self.array is not None and self.geometry is not None:
            self._check_array_units()

    def _check_array_units(self) -> None:
        """The array's readings against those the centre triad predicts (rotation terms
        left out): their medians of |y|, exact (``np.nanmedian``'s) and taken in bounded
        passes over blocks of samples (:func:`~dualarc.sensors.plausibility.nanmedian_blocks`),
        about 1/9.8 of the prediction for an array in g."""
        arr, accel, axes = self.array, self.accel, self.geometry.axes
        step = max(1, CHUNK // max(1, arr.shape[0] * arr.shape[2]))
        n = arr.shape[1]

        def predicted():
            for s0 in range(0, n, step):
                yield np.abs(np.einsum("bnk,mk->bnm", accel[:, s0 : s0 + step], axes))

        def observed():
            for s0 in range(0, n, step):
                yield np.abs(arr[:, s0 : s0 + step])

        pm, p_finite = nanmedian_blocks(predicted)
        om, o_finite = nanmedian_blocks(observed)
        pm, om = (pm if p_finite else 0.0), (om if o_finite else 0.0)
        if pm > 1.0 and 0.06 < om / pm < 0.17:
            raise ValueError(
                "SensorLog field 'array': array looks like it is in g (median |y| = "
                f"{om:.3g}, about 1/{pm / max(om, 1e-300):.1f} of what 'accel' predicts); "
                f"convert to m/s^2 (multiply by {G0}); " + _OPT_OUT
            )

    def _flag_outliers(self, meta: dict[str, Any], name: str, pk: Peaks, limit: float,
                       unit: str, confirmed: bool = False) -> None:
        """Record isolated values beyond ``limit`` in ``meta[name + '_outliers']`` and warn."""
        b, k = pk.first
        info = {"count": pk.count, "limit": limit, "unit": unit, "max_abs": pk.max_abs,
                "first_run": b, "first_sample": k, "first_time_s": float(self.time[k]),
                "times_s": [float(self.time[j]) for _, j in pk.rows]}
        meta[f"{name}_outliers"] = info
        total = self.n_runs * self.n_samples
        why = ("the rest of the log is consistent with rad/s" if confirmed
               else f"{100 * pk.count / total:.2g} % of the samples")
        add_warning(meta, (
            f"{name}: {pk.count} sample(s) beyond {limit:g} {unit} (max {pk.max_abs:.3g}; the "
            f"first at t = {info['first_time_s']:.6g} s, sample {k}"
            + (f", run {b}" if self.n_runs > 1 else "")
            + f"): isolated outliers (corrupted or saturated samples), not a unit error ({why});"
            f" kept as they are and listed in metadata['{name}_outliers']"), stacklevel=6)

    # ------------------------------------------------------------------ basic properties
    @property
    def n_runs(self) -> int:
        """Number of runs ``B``."""
        return int(self.gyro.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of samples ``N``."""
        return int(self.time.size)

    @property
    def dt(self) -> float:
        """Median sample interval (s); 0 for a single sample."""
        if self.time.size < 2:
            return 0.0
        # the median sorts the differences in place (no second copy of a long time base)
        return float(np.median(np.diff(self.time), overwrite_input=True))

    @property
    def sample_rate(self) -> float:
        """``1 / dt`` (Hz); 0 for a single sample."""
        dt = self.dt
        return 1.0 / dt if dt > 0.0 else 0.0

    def __repr__(self) -> str:
        opt = [n for n in ("array", "airspeed", "alpha", "beta", "gnss_velocity",
                           "reference_quaternion", "saturated", "magnetometer")
               if getattr(self, n) is not None]
        return (f"{type(self).__name__}(B={self.n_runs}, N={self.n_samples}, dt={self.dt:g} s, "
                f"optional={opt}, truth={sorted(self.truth)})")

    def run(self, index: int) -> SensorLog:
        """The single run ``index`` as a SensorLog with ``B = 1``."""
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
            raise TypeError(f"argument 'index' must be an integer; got {describe(index)}")
        if not -self.n_runs <= index < self.n_runs:
            raise IndexError(f"run index {index} out of range for {self.n_runs} run(s)")
        i = int(index) % self.n_runs
        sl = slice(i, i + 1)

        def cut(x):
            return None if x is None else x[sl]

        meta = dict(self.metadata)
        meta["run_index"] = i
        return SensorLog(
            time=self.time,
            gyro=self.gyro[sl],
            accel=self.accel[sl],
            array=cut(self.array),
            geometry=self.geometry,
            airspeed=cut(self.airspeed),
            alpha=cut(self.alpha),
            beta=cut(self.beta),
            gnss_velocity=cut(self.gnss_velocity),
            reference_quaternion=cut(self.reference_quaternion),
            saturated=cut(self.saturated),
            magnetometer=cut(self.magnetometer),
            truth={k: v[sl] for k, v in self.truth.items()},
            metadata=meta,
        )

    # ------------------------------------------------------------------ CSV
    def _columns(self, b: int) -> tuple[list[str], list[np.ndarray]]:
        names: list[str] = ["time_s", *_GYRO, *_ACCEL]
        cols: list[np.ndarray] = [self.time, *self.gyro[b].T, *self.accel[b].T]
        if self.array is not None and self.geometry is not None:
            clash = {c[: -len("_m_s2")] for c in _ACCEL} & set(self.geometry.names)
            if clash:
                raise ValueError(f"array sensor names {sorted(clash)} clash with CSV columns")
            names += [f"{nm}_m_s2" for nm in self.geometry.names]
            cols += list(self.array[b].T)
        for fld, col in _AIR.items():
            val = getattr(self, fld)
            if val is not None:
                names.append(col)
                cols.append(val[b])
        if self.gnss_velocity is not None:
            names += list(_GNSS)
            cols += list(self.gnss_velocity[b].T)
        if self.reference_quaternion is not None:
            names += list(_REF)
            cols += list(self.reference_quaternion[b].T)
        if self.magnetometer is not None:
            names += list(_MAG)
            cols += list(self.magnetometer[b].T)
        if self.saturated is not None and self.geometry is not None:
            names += [f"{nm}_saturated" for nm in self.geometry.names]
            cols += [c.astype(float) for c in self.saturated[b].T]
        return names, cols

    def to_dataframe(self, run: int | None = None):
        """One run as one time-aligned ``pandas.DataFrame`` (needs pandas): ``time_s``, the
        gyro and accelerometer (and an array's accelerometers), then whichever of air data,
        GNSS velocity (NED), the reference quaternion and the magnetometer the log holds, under
        the CSV column names and units of ``docs/sensor-log.md`` (what :meth:`to_csv` writes
        and ``da.estimate(df)`` reads back).

        The alignment rule: the log's own time base.  Every field of a SensorLog is already
        per sample of ``time`` (a reader puts a slower source on the IMU's samples by the
        rule it states in ``metadata['time_alignment']``, ``docs/sensor-log.md``), so the
        rows are the samples and nothing is resampled or interpolated here; NaN marks a
        value absent at that sample.  ``run`` selects the run when
        ``B > 1``.  ``df.attrs`` holds ``metadata`` (the log's) and ``units`` (by column)."""
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("SensorLog.to_dataframe needs pandas, which is not installed "
                              "(pip install pandas); SensorLog.to_csv writes the same table "
                              "without it") from exc
        if run is None:
            if self.n_runs != 1:
                raise ValueError(f"argument 'run' is required: the log holds {self.n_runs} "
                                 "runs and a table holds one")
            run = 0
        if isinstance(run, bool) or not isinstance(run, (int, np.integer)):
            raise TypeError(f"argument 'run' must be an integer; got {describe(run)}")
        if not -self.n_runs <= run < self.n_runs:
            raise IndexError(f"argument 'run': index {run} out of range for {self.n_runs} "
                             "run(s)")
        names, cols = self._columns(int(run) % self.n_runs)
        df = pd.DataFrame({n: np.asarray(c) for n, c in zip(names, cols, strict=True)})
        df.attrs["metadata"] = dict(self.metadata)
        df.attrs["units"] = {n: _column_unit(n) for n in names}
        df.attrs["alignment"] = ("the log's own time base: every field per sample of time_s, "
                                 "NaN where a source has no value; nothing resampled")
        rule = self.metadata.get("time_alignment")
        if rule:
            df.attrs["alignment"] += f"; the reader put its streams on it so: {rule}"
        return df

    def to_csv(self, path: str | Path, *, run: int | None = None) -> Path:
        """Write one run to a CSV file (columns and units in ``docs/sensor-log.md``).

        ``run`` selects the run when ``B > 1``.  Values are written with 17 significant
        digits (exact float round trip); NaN as ``nan``.  Sidecars next to the file:
        ``<path>.geometry.json`` (when the log has an array; a stale one from an earlier write
        is removed otherwise) and ``<path>.metadata.json``.  Truth is not written (use
        :meth:`save`).  Returns the path written.
        """
        path = Path(path)
        if run is None:
            if self.n_runs != 1:
                raise ValueError(
                    f"argument 'run' is required: the log holds {self.n_runs} runs and a CSV "
                    "file holds one"
                )
            run = 0
        if isinstance(run, bool) or not isinstance(run, (int, np.integer)):
            raise TypeError(f"argument 'run' must be an integer; got {describe(run)}")
        if not -self.n_runs <= run < self.n_runs:
            raise IndexError(f"run index {run} out of range for {self.n_runs} run(s)")
        b = int(run) % self.n_runs
        names, cols = self._columns(b)
        data = np.column_stack(cols)
        with path.open("w", newline="") as fh:
            fh.write(",".join(names) + "\n")
            np.savetxt(fh, data, delimiter=",", fmt="%.17g")
        geo = Path(str(path) + ".geometry.json")
        if self.geometry is not None:
            geo.write_text(json.dumps(self.geometry.to_dict(), indent=1))
        elif geo.exists():
            geo.unlink()
        meta = dict(self.metadata)
        if self.n_runs > 1:
            meta["run_index"] = b
        Path(str(path) + ".metadata.json").write_text(
            json.dumps(meta, indent=1, default=_json_default)
        )
        return path

    @classmethod
    def from_csv(
        cls,
        path: str | Path,
        geometry: AccelerometerArray | None = None,
        *,
        allow_missing: bool = False,
        metadata: Mapping[str, Any] | None = None,
        unknown_columns: str = "error",
    ) -> SensorLog:
        """Read one run from a CSV file (columns in ``docs/sensor-log.md``).

        Parameters
        ----------
        path:
            The file.  Required columns: ``time_s``, ``gyro_{x,y,z}_rad_s``,
            ``accel_{x,y,z}_m_s2``; optional groups may be absent.  Empty cells and ``nan``
            read as NaN; other text in a cell is an error naming the line, the column and the
            text.  Standard CSV quoting (``"0.01"``) and a leading UTF-8 byte-order mark
            (Excel's "CSV UTF-8") are accepted.
        geometry:
            The array's geometry when the file has array columns ``<name>_m_s2``; by default
            read from the sidecar ``<path>.geometry.json`` when it exists.
        allow_missing:
            Accept NaN in gyro, accel, array and air-data columns (missing samples).
        metadata:
            Merged over the sidecar ``<path>.metadata.json`` (when it exists).
        unknown_columns:
            ``"error"`` (default: a misspelt or wrongly-unitted column is an error) or
            ``"ignore"``.
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"sensor log file not found: {path}")
        policy = choice("unknown_columns", unknown_columns, ("error", "ignore"))
        header, col = _csv_columns(path)
        used = _csv_required(path, header, col)
        geometry = _csv_geometry(path, geometry)
        groups, air = _csv_groups(path, col, geometry, used)
        _csv_unknown(path, header, col, used, policy, geometry)
        meta = _csv_metadata(path, groups["ref"] is not None, metadata, allow_missing)
        saturated = groups["saturated"]
        g = _stacked(col, groups)
        try:
            return cls(
                time=col["time_s"],
                gyro=g["gyro"],
                accel=g["accel"],
                array=g["array"],
                geometry=geometry,
                gnss_velocity=g["gnss"],
                reference_quaternion=g["ref"],
                saturated=None if saturated is None else g.pop("saturated") != 0.0,
                magnetometer=g["mag"],
                metadata=meta,
                **air,
            )
        except (ValueError, TypeError) as exc:
            raise type(exc)(f"{path}: {exc}") from None

    # ------------------------------------------------------------------ npz
    _ARRAYS = ("time", "gyro", "accel", "array", "airspeed", "alpha", "beta", "gnss_velocity",
               "reference_quaternion", "saturated", "magnetometer")

    def save(self, path: str | Path) -> Path:
        """Write every field to ``path`` (``.npz``, compressed; metadata and geometry as JSON
        strings, truth entries under ``truth__<name>``).  Returns the path written."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        out: dict[str, Any] = {
            n: getattr(self, n) for n in self._ARRAYS if getattr(self, n) is not None
        }
        out.update({f"truth__{k}": v for k, v in self.truth.items()})
        out["metadata"] = np.array(json.dumps(dict(self.metadata), default=_json_default))
        if self.geometry is not None:
            out["geometry"] = np.array(json.dumps(self.geometry.to_dict()))
        out["format"] = np.array("dualarc.SensorLog/1")
        np.savez_compressed(path, **out)
        return path

    @classmethod
    def load(cls, path: str | Path) -> SensorLog:
        """Read a log written by :meth:`save`.

        Never unpickles anything (``allow_pickle=False``).  A file that is empty, not a zip
        archive, truncated or corrupted, that lacks an entry (``format``, ``metadata``,
        ``time``, ``gyro``, ``accel``) or whose metadata is not JSON raises ``ValueError``
        naming the file."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"sensor log file not found: {path}")
        if not path.is_file():
            raise ValueError(f"sensor log path is not a file: {path}")
        size = path.stat().st_size
        if size == 0:
            raise ValueError(f"{path}: empty file (a dualarc .npz sensor log is a zip archive "
                             "written by SensorLog.save)")
        if not zipfile.is_zipfile(path):
            with open(path, "rb") as fh:
                head = fh.read(8)
            if head.startswith(b"PK"):
                raise ValueError(
                    f"{path}: damaged .npz archive: it starts as a zip archive but its "
                    f"directory (at the end) is missing or broken ({size} bytes): truncated or "
                    "corrupted; write it again (SensorLog.save)")
            raise ValueError(
                f"{path}: not a dualarc sensor log: an .npz file is a zip archive (written by "
                f"SensorLog.save), this one starts with {head!r} ({size} bytes); it may be "
                "truncated or another kind of file"
            )
        try:
            kw = cls._read_npz(path)
        except (ValueError, TypeError) as exc:
            if str(exc).startswith(str(path)):
                raise
            raise type(exc)(f"{path}: {exc}") from None
        try:
            return cls(**kw)
        except (ValueError, TypeError) as exc:
            raise type(exc)(f"{path}: {exc}") from None

    @classmethod
    def _read_npz(cls, path: Path) -> dict[str, Any]:
        try:
            with zipfile.ZipFile(path) as zf:
                _check_npz_sizes(path, zf)
            data = np.load(path, allow_pickle=False)
        except _NPZ_DAMAGED as exc:
            raise ValueError(f"{path}: damaged .npz archive, truncated or corrupted "
                             f"({type(exc).__name__}: {exc})") from None
        with data:
            files = set(data.files)
            fmt = str(_npz_entry(path, data, "format")) if "format" in files else ""
            if not fmt.startswith("dualarc.SensorLog"):
                raise ValueError(f"{path} is not a dualarc sensor log (no 'format' entry "
                                 "'dualarc.SensorLog/1'; entries: "
                                 f"{sorted(files)[:12]})")
            missing = [k for k in ("metadata", "time", "gyro", "accel") if k not in files]
            if missing:
                raise ValueError(
                    f"{path}: the archive lacks the entr{'y' if len(missing) == 1 else 'ies'} "
                    f"{missing} (a dualarc sensor log holds format, metadata, time, gyro, "
                    "accel and optional fields); it may be incomplete")
            kw: dict[str, Any] = {n: _npz_entry(path, data, n) for n in cls._ARRAYS
                                  if n in files}
            kw["truth"] = {k[len("truth__"):]: _npz_entry(path, data, k) for k in sorted(files)
                           if k.startswith("truth__")}
            kw["metadata"] = _npz_metadata(path, data)
            if "geometry" in files:
                kw["geometry"] = _npz_geometry(path, data)
        return kw


@dataclass(frozen=True, eq=False, repr=False)
class BlockSensorLog(SensorLog):
    """A :class:`SensorLog` of one run whose per-sample fields are read from their file block
    by block (:class:`~dualarc.sensors.blocks.BlockArray`: ``gyro``, ``accel``,
    ``magnetometer``, ``reference_quaternion`` and ``truth`` entries; ``time`` and the
    other fields are arrays), for a log too long to hold in memory
    (``dualarc.readers.read_log_in_blocks``).  It is checked as a SensorLog is (every check,
    block by block: infinite and NaN values, partly NaN rows, unit reference quaternions, the
    units and plausibility), and read by what reads a log slice by slice
    (``dualarc.estimators.filter.estimate_to_disk``, the metrics of a chunked estimate;
    ``filter.estimate`` and ``dualarc.estimate`` take that chunked path for it).  What needs
    its fields whole refuses it with a ``TypeError``: the filter's in-memory plan
    (``filter.prepare``) and the smoother (``np.asarray`` of a field), and :meth:`run`,
    :meth:`save`, :meth:`to_csv`, :meth:`to_dataframe` here."""

    block_fields: ClassVar[bool] = True

    def _whole(self, what: str) -> TypeError:
        return TypeError(f"BlockSensorLog.{what}: the log ({self.n_samples} samples) is read "
                         "from its file block by block and not held in memory; read it with "
                         "dualarc.read_log(path, blocks=False) for that")

    def run(self, index: int) -> SensorLog:
        raise self._whole("run")

    def save(self, path: str | Path) -> Path:
        raise self._whole("save")

    def to_csv(self, path: str | Path, *, run: int | None = None) -> Path:
        raise self._whole("to_csv")

    def to_dataframe(self, run: int | None = None):
        raise self._whole("to_dataframe")
