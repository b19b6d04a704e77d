"""What the readers of recorded logs share: file and package checks, the construction of a
:class:`~dualarc.sensors.log.SensorLog` whose errors name the file, and the alignment of
streams recorded at their own rates onto one time grid.

The alignment rules (``docs/sensor-log.md``, "Time alignment"), applied by every reader of a
log with several streams (PX4 ULog, ArduPilot DataFlash, ROS 2 bags):

* the **IMU's samples are the time grid** (gyro and accelerometer come in one message);
* an **attitude reference** is interpolated onto it (:func:`interp_quaternion`: normalised
  linear interpolation, NaN outside its record and across its gaps);
* a **slowly sampled signal** that the filter reads at every sample (airspeed, the
  magnetometer) is held (:func:`hold_last`: the latest sample at or before each grid time, NaN
  before the first and once the latest is older than a maximum age);
* an **event** (a GNSS velocity fix) goes to the first grid sample at or after its time stamp
  (:func:`place_events`), NaN elsewhere: nothing is used before it was measured, and a fix
  counts once.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .sensors.log import SensorLog, add_warning

__all__ = [
    "QUAT_REFUSE_TOL",
    "QUAT_RENORM_TOL",
    "ROW_BLOCK",
    "build_log",
    "check_unit_quaternions",
    "hemisphere_columns",
    "hemisphere_components",
    "hold_last",
    "increasing_order",
    "interp_components",
    "interp_quaternion",
    "missing_extra",
    "normalise_rows",
    "place_events",
    "require_file",
    "unit_quaternions",
]

#: A reference quaternion whose norm differs from 1 by more than this is renormalised and
#: flagged (``metadata['reference_renormalised']`` and a warning); by more than
#: :data:`QUAT_REFUSE_TOL` the file is refused.
QUAT_RENORM_TOL = 1e-6
QUAT_REFUSE_TOL = 1e-2


def missing_extra(package: str, what: str, extra: str = "logs") -> ImportError:
    """The error for a missing optional package: which, what for, and how to install it."""
    return ImportError(
        f"reading {what} needs the optional package '{package}', which is not installed; "
        f"install it with `pip install {package}` (or `pip install dualarc[{extra}]`)"
    )


def source_metadata(source: str, path: Path, reference: str | None, rate: float
                    ) -> dict[str, Any]:
    """The metadata every reader opens with: the log's ``source`` (``"PX4 ULog x.ulg"``),
    its file, what its reference attitude is (``None``: none in the log), its sample rate
    and interval (``None`` for a rate of 0: fewer than two samples)."""
    return {"source": source, "file": str(path), "reference": reference,
            "sample_rate_hz": rate, "dt": 1.0 / rate if rate else None}


def require_file(path: str | Path) -> Path:
    """``path`` as a :class:`~pathlib.Path`, checked to be an existing file."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"sensor log file not found: {path}")
    if not path.is_file():
        raise ValueError(f"sensor log path is not a file: {path}")
    return path


def build_log(path: Path, log_class: type[SensorLog] = SensorLog, **kw: Any) -> SensorLog:
    """``log_class(**kw)`` (a :class:`SensorLog`, or a
    :class:`~dualarc.sensors.log.BlockSensorLog`), its errors naming the file."""
    try:
        return log_class(**kw)
    except (ValueError, TypeError) as exc:
        raise type(exc)(f"{path}: {exc}") from None


#: Rows of a long array taken at a time by the readers' row-wise passes (bounded
#: temporaries; the values as one pass over the whole array).
ROW_BLOCK = 1 << 16


def unit_quaternions(path: Path, q: np.ndarray, label: str, meta: dict[str, Any]
                     ) -> np.ndarray:
    """Finite rows of ``q`` (N, 4, float64, the reader's own: changed in place and returned)
    normalised, the others NaN.  Rows off unit length by more than :data:`QUAT_RENORM_TOL`
    are counted and flagged; beyond :data:`QUAT_REFUSE_TOL` the file is refused (they are not
    rotations).  :data:`ROW_BLOCK` rows at a time: no temporary of the whole array."""
    check_unit_quaternions(path, ((s0, q[s0 : s0 + ROW_BLOCK])
                                  for s0 in range(0, q.shape[0], ROW_BLOCK)), label, meta)
    for s0 in range(0, q.shape[0], ROW_BLOCK):
        normalise_rows(q[s0 : s0 + ROW_BLOCK])
    return q


def normalise_rows(blk: np.ndarray) -> np.ndarray:
    """The finite rows of the quaternions ``blk`` (n, 4) normalised, the others NaN, in place
    (row by row: a block gives the rows of the whole array); returned."""
    ok = np.all(np.isfinite(blk), axis=-1)
    norm = np.linalg.norm(blk, axis=-1)
    blk[ok] = blk[ok] / norm[ok, None]
    blk[~ok] = np.nan
    return blk


def check_unit_quaternions(path: Path, blocks: Iterable[tuple[int, np.ndarray]], label: str,
                           meta: dict[str, Any]) -> None:
    """The checks of :func:`unit_quaternions` over ``blocks`` (the first row's index and the
    rows, in order): refuse rows off unit length by more than :data:`QUAT_REFUSE_TOL`, count
    and flag those off by more than :data:`QUAT_RENORM_TOL` (``meta``, a warning)."""
    n_bad = n_off = 0
    first_bad, lo, hi, dev_max = -1, math.inf, -math.inf, 0.0
    for s0, blk in blocks:
        ok = np.all(np.isfinite(blk), axis=-1)
        norm = np.linalg.norm(blk, axis=-1)
        dev = np.where(ok, np.abs(norm - 1.0), 0.0)
        bad = dev > QUAT_REFUSE_TOL
        if np.any(bad):
            first_bad = first_bad if n_bad else s0 + int(np.flatnonzero(bad)[0])
            n_bad += int(bad.sum())
            lo, hi = min(lo, float(norm[bad].min())), max(hi, float(norm[bad].max()))
        n_off += int(np.count_nonzero(dev > QUAT_RENORM_TOL))
        dev_max = max(dev_max, float(dev.max(initial=0.0)))
    if n_bad:
        raise ValueError(
            f"{path}: {label} must hold unit quaternions; {n_bad} row(s) have |q| from "
            f"{lo:.6g} to {hi:.6g} (more than {QUAT_REFUSE_TOL:g} from 1; first at row "
            f"{first_bad}): not rotations, so the file is refused rather than renormalised"
        )
    if n_off:
        meta["reference_renormalised"] = {"samples": n_off, "max_norm_error": dev_max}
        add_warning(meta, (
            f"{label}: {n_off} row(s) not of unit length (|q| off by up to "
            f"{dev_max:.3g}, at most {QUAT_REFUSE_TOL:g} accepted); renormalised "
            "(metadata['reference_renormalised'])"), stacklevel=5)


def increasing_order(t: np.ndarray) -> tuple[np.ndarray, int]:
    """Indices of the samples to keep, in their logged order, so that the time stamps ``t``
    increase strictly: a sample stamped at or before one logged ahead of it (a repeated
    stamp, or a clock that went back) is dropped, never sorted into place; and how many
    samples were dropped (the readers warn with the count)."""
    t = np.asarray(t)
    if t.size == 0:
        return np.zeros(0, dtype=np.int64), 0
    ahead = np.fmax.accumulate(t)
    keep = np.concatenate([[bool(np.isfinite(t[0]))], t[1:] > ahead[:-1]])
    return np.flatnonzero(keep), int((~keep).sum())


def hemisphere_components(q_src: np.ndarray) -> list[np.ndarray]:
    """The four components (contiguous, float64) of unit quaternions ``q_src`` (M, 4), their
    signs flipped so that consecutive ones lie in the same hemisphere (q and -q are one
    attitude): what :func:`interp_components` interpolates.  ``q_src`` is not changed."""
    q_src = np.asarray(q_src, dtype=float)
    m = q_src.shape[0]
    flip = np.zeros(m, dtype=bool)
    for s0 in range(1, m, ROW_BLOCK):
        s1 = min(m, s0 + ROW_BLOCK)
        flip[s0:s1] = np.sum(q_src[s0:s1] * q_src[s0 - 1 : s1 - 1], axis=-1) < 0.0
    sign = np.where(np.logical_xor.accumulate(flip), -1.0, 1.0)
    del flip
    return [q_src[:, i] * sign for i in range(4)]


def hemisphere_columns(cols: np.ndarray) -> list[np.ndarray]:
    """:func:`hemisphere_components` of the unit quaternions whose components are the rows
    of ``cols`` (4, M, float64, the caller's own), made in place: ``cols``' rows become the
    components (returned as its rows), the same numbers without a second copy of the
    quaternions."""
    m = cols.shape[1]
    flip = np.zeros(m, dtype=bool)
    for s0 in range(1, m, ROW_BLOCK):
        s1 = min(m, s0 + ROW_BLOCK)
        a = np.ascontiguousarray(cols[:, s0:s1].T)  # rows (k, 4), as hemisphere_components
        b = np.ascontiguousarray(cols[:, s0 - 1 : s1 - 1].T)
        flip[s0:s1] = np.sum(a * b, axis=-1) < 0.0
    sign = np.where(np.logical_xor.accumulate(flip), -1.0, 1.0)
    del flip
    for i in range(4):
        cols[i] *= sign
    return [cols[i] for i in range(4)]


def interp_components(t_src: np.ndarray, comps: list[np.ndarray], t_dst: np.ndarray,
                      max_gap: float) -> np.ndarray:
    """:func:`interp_quaternion` of the components :func:`hemisphere_components` gives, made
    :data:`ROW_BLOCK` rows at a time (each row its own: no temporaries of the whole
    output)."""
    out = np.empty((t_dst.shape[0], 4))
    for s0 in range(0, t_dst.shape[0], ROW_BLOCK):
        td = t_dst[s0 : s0 + ROW_BLOCK]
        o = np.stack([np.interp(td, t_src, c) for c in comps], axis=-1)
        o /= np.linalg.norm(o, axis=-1, keepdims=True)
        o = np.where(o[:, :1] < 0.0, -o, o)
        j = np.clip(np.searchsorted(t_src, td), 1, t_src.size - 1)
        gap = t_src[j] - t_src[j - 1]
        o[(td < t_src[0]) | (td > t_src[-1]) | (gap > max_gap)] = np.nan
        out[s0 : s0 + ROW_BLOCK] = o
    return out


def interp_quaternion(t_src: np.ndarray, q_src: np.ndarray, t_dst: np.ndarray,
                      max_gap: float) -> np.ndarray:
    """Normalised linear interpolation (hemisphere-continuous) of unit quaternions; NaN rows
    outside ``t_src`` and inside gaps longer than ``max_gap`` (same unit as the times).
    ``q_src`` is not changed (:func:`hemisphere_components`, :func:`interp_components`: a
    caller that can drop its quaternions before the output is made calls the two)."""
    return interp_components(t_src, hemisphere_components(q_src), t_dst, max_gap)


def hold_last(t_src: np.ndarray, values: np.ndarray, t_dst: np.ndarray,
              max_age: float) -> np.ndarray:
    """Zero-order hold: at each ``t_dst`` the latest row of ``values`` whose time ``t_src``
    (increasing) is at or before it; NaN before the first and where that row is older than
    ``max_age`` (same unit as the times).  ``values`` (M,) or (M, k)."""
    v = np.asarray(values, dtype=float)
    out = np.full((t_dst.size, *v.shape[1:]), np.nan)
    if t_src.size == 0:
        return out
    j = np.searchsorted(t_src, t_dst, side="right") - 1
    ok = j >= 0
    ok[ok] &= (t_dst[ok] - t_src[j[ok]]) <= max_age
    out[ok] = v[j[ok]]
    return out


def place_events(t_src: np.ndarray, values: np.ndarray, t_dst: np.ndarray
                 ) -> tuple[np.ndarray, int]:
    """Each row of ``values`` (time ``t_src``, increasing) at the first ``t_dst`` sample at or
    after its time, NaN elsewhere; of rows that land on one sample the latest is kept.
    Returns the (N, ...) array and how many rows were not placed (after the last sample, or
    superseded on the same sample)."""
    v = np.asarray(values, dtype=float)
    out = np.full((t_dst.size, *v.shape[1:]), np.nan)
    k = np.searchsorted(t_dst, t_src, side="left")
    # the last row of each run of equal k (k does not decrease), and only inside the grid
    last = np.concatenate([k[1:] != k[:-1], [True]]) & (k < t_dst.size)
    out[k[last]] = v[last]
    return out, int(t_src.size - np.count_nonzero(last))
