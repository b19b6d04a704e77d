"""Readers for recorded sensor logs, and attitude metrics against a recorded reference.

Every reader returns a :class:`~dualarc.sensors.log.SensorLog` in the project's conventions
(``docs/conventions.md``): SI units, specific force, scalar-first Hamilton quaternions rotating
body vectors into NED.

* :func:`read_broad` - a trial of the BROAD benchmark (HDF5; needs ``h5py``).
* :func:`read_px4` - a PX4 flight log (ULog; needs ``pyulog``).
* :func:`~dualarc.readers_ardupilot.read_ardupilot` - an ArduPilot DataFlash log (``.bin``;
  needs ``pymavlink``).
* :func:`~dualarc.readers_ros.read_rosbag` - a ROS 2 bag (a folder with ``metadata.yaml``,
  or its ``.db3`` / ``.mcap`` file; needs ``rosbags``).
* :func:`read_log` - dispatch on the file extension (``.csv``, ``.npz``, ``.hdf5``/``.h5``,
  ``.ulg``, ``.bin``, ``.db3``, ``.mcap``) or a bag's folder (:func:`log_format`).
* :func:`inclination_error`, :func:`broad_rmse` - the BROAD benchmark's heading-free error
  (radians; :func:`broad_rmse_deg` in degrees, as the command line prints it).
* :func:`attitude_metrics` - a summary of an estimate against the log's reference (a dict, in
  degrees: this is a reporting edge).

Frames of BROAD
---------------
BROAD's IMU is not mounted in an aircraft: there is no "forward" axis, and its z axis points
up when it lies flat (its accelerometer then reads about ``(0, 0, +9.81)``).  The reader turns
it into the project's frames (``docs/conventions.md``), so that a level IMU is level (roll and
pitch near 0) and no frame warning fires:

* **body** = the IMU sensor frame turned half a turn about its x axis, ``v_body = C v_imu``
  with ``C = diag(1, -1, -1)`` (x kept, y and z negated: the FLU -> FRD change of
  :data:`dualarc.frames.SENSOR_FRAMES`), applied to gyro, accelerometer and magnetometer;
  lying flat the accelerometer then reads ``(0, 0, -9.81)``;
* **navigation** = NED from BROAD's ENU, ``x_NED = y_ENU, y_NED = x_ENU, z_NED = -z_ENU``, a
  proper rotation (180 deg about ``(1, 1, 0)/sqrt 2``), :data:`Q_ENU_TO_NED`;
* so the reference (body->NED, as every estimator in the project) is
  ``q_ref = Q_ENU_TO_NED (x) opt_quat (x) Q_BODY_TO_IMU``, with ``Q_BODY_TO_IMU = [0, 1, 0, 0]``
  the same half turn (``R = C``; ``C^-1 = C``).

Both halves are rotations of whole frames: a change of the body frame multiplies estimate and
reference by the same quaternion on the right, so the BROAD metric (inclination, heading:
``q_est (x) q_ref^-1``) is unchanged by it; only the Euler angles read differently (roll near
0 instead of near 180 deg at rest).  ``truth['position_enu']`` stays in BROAD's ENU.
"""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .attitude import quat_conjugate, quat_multiply, quat_normalize, quat_to_euler, tilt_angle
from .estimators.metrics import by_sample_blocks
from .readers_ardupilot import read_ardupilot
from .readers_base import (
    QUAT_REFUSE_TOL,
    QUAT_RENORM_TOL,
    ROW_BLOCK,
    build_log,
    check_unit_quaternions,
    hemisphere_columns,
    increasing_order,
    interp_components,
    missing_extra,
    normalise_rows,
    require_file,
    source_metadata,
    unit_quaternions,
)
from .readers_blocks import (
    H5Rows,
    UlogRecords,
    record_dtype,
    ulog_offsets,
    walk_ulog,
)
from .readers_ros import read_rosbag
from .readers_rows import check_missing_rows
from .sensors.blocks import BLOCK, BlockArray
from .sensors.log import UNITS, BlockSensorLog, SensorLog, add_warning
from .units import to_deg

__all__ = [
    "BLOCK_FORMATS",
    "BROAD_CITATION",
    "PX4_TOPICS",
    "Q_BODY_TO_IMU",
    "Q_ENU_TO_NED",
    "SUPPORTED_FORMATS",
    "attitude_metrics",
    "broad_rmse",
    "broad_rmse_deg",
    "heading_error",
    "heading_rmse",
    "heading_rmse_deg",
    "inclination_error",
    "log_format",
    "read_ardupilot",
    "read_broad",
    "read_broad_blocks",
    "read_log",
    "read_log_in_blocks",
    "read_px4",
    "read_px4_blocks",
    "read_rosbag",
]

#: Rotation taking ENU coordinates to NED coordinates (``v_ned = R(Q) v_enu``): 180 deg about
#: ``(1, 1, 0) / sqrt 2``, scalar first.
Q_ENU_TO_NED = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])
#: BROAD's body frame (FRD-like) -> its IMU sensor frame (z up at rest): half a turn about x,
#: ``v_imu = R(Q) v_body = diag(1, -1, -1) v_body`` (scalar first).
Q_BODY_TO_IMU = np.array([0.0, 1.0, 0.0, 0.0])

BROAD_CITATION = (
    "D. Laidig, M. Caruso, A. Cereatti, T. Seel, 'BROAD - A Benchmark for Robust Inertial "
    "Orientation Estimation', Data 6(7), 72, 2021, doi:10.3390/data6070072"
)
BROAD_REFERENCE = "optical motion capture (BROAD opt_quat)"
PX4_REFERENCE = "PX4 vehicle_attitude (PX4's own estimate, not ground truth)"

#: The key of :data:`SUPPORTED_FORMATS` for a folder (a ROS 2 bag).
BAG_FOLDER = "(folder with metadata.yaml)"
#: Extension (or :data:`BAG_FOLDER`) -> what reads it.
SUPPORTED_FORMATS: dict[str, str] = {
    ".csv": "CSV sensor log (SensorLog.from_csv, docs/sensor-log.md)",
    ".npz": "binary sensor log (SensorLog.load)",
    ".hdf5": "BROAD benchmark trial (read_broad, needs h5py)",
    ".h5": "BROAD benchmark trial (read_broad, needs h5py)",
    ".ulg": "PX4 ULog flight log (read_px4, needs pyulog)",
    ".bin": "ArduPilot DataFlash log (read_ardupilot, needs pymavlink)",
    ".db3": "ROS 2 bag, sqlite3 storage (read_rosbag, needs rosbags)",
    ".mcap": "ROS 2 bag, MCAP storage (read_rosbag, needs rosbags)",
    BAG_FOLDER: "ROS 2 bag: the folder holding its metadata.yaml (read_rosbag, needs rosbags)",
}
#: Options :func:`read_log` passes on, by format (CSV: all of them, to SensorLog.from_csv).
ROSBAG_OPTIONS = ("topic", "velocity_topic", "magnetometer_topic")

#: Shortest stretch of rest (s) from which the reader estimates the sensor noise.
_MIN_REST_S = 2.0
#: Fallback noise (per sample) when a BROAD file has no usable rest segment: rad/s and m/s^2
#: (the myon aktos-t of BROAD measures 0.08-0.13 deg/s and 0.04-0.07 m/s^2 at rest).
_BROAD_GYRO_NOISE = 0.1 * math.pi / 180.0
_BROAD_ACCEL_NOISE = 0.06
def _rest_noise(gyro: np.ndarray, accel: np.ndarray, rest: np.ndarray, rate: float):
    """Per-axis-mean white-noise std of gyro and accelerometer over the longest rest stretch
    (``rest`` mask), from first differences (``std(diff) / sqrt 2``: insensitive to a constant
    bias and to slow drift).  Returns ``(gyro_std, accel_std, (start, stop))`` or ``None`` when
    no stretch is long enough."""
    edge = np.zeros(rest.shape[0] + 1, dtype=bool)  # where the mask changes (no int copies)
    edge[0], edge[-1] = rest[0], rest[-1]
    np.not_equal(rest[1:], rest[:-1], out=edge[1:-1])
    idx = np.flatnonzero(edge)
    del edge
    if idx.size == 0:
        return None
    starts, stops = idx[0::2], idx[1::2]
    k = int(np.argmax(stops - starts))
    a, b = int(starts[k]), int(stops[k])
    # leave a margin of 0.5 s at both ends (the movement mask is generous, hands settle)
    m = int(0.5 * rate)
    a, b = a + m, b - m
    if b - a < _MIN_REST_S * rate:
        return None
    g = np.diff(gyro[a:b], axis=0)
    f = np.diff(accel[a:b], axis=0)
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(f))):
        return None
    sg = float(np.mean(np.std(g, axis=0)) / math.sqrt(2.0))
    sf = float(np.mean(np.std(f, axis=0)) / math.sqrt(2.0))
    return sg, sf, (a, b)


# ----------------------------------------------------------------------------------------
# BROAD
# ----------------------------------------------------------------------------------------
_BROAD_DATASETS = ("imu_gyr", "imu_acc", "opt_quat", "movement", "opt_pos", "imu_mag")


def _refuse_foreign_links(path: Path, fh: Any, h5py: Any) -> None:
    """Refuse, before any dataset is read, a BROAD file whose datasets would be read from
    elsewhere: an external link (another file), a soft link that does not lead to a dataset
    stored in this file, a virtual dataset or one with external raw storage."""
    for name in _BROAD_DATASETS:
        link = fh.get(name, getlink=True)
        if link is None:
            continue
        seen = [name]
        while isinstance(link, h5py.SoftLink):
            target = str(link.path)
            if target in seen or len(seen) > 8:
                raise ValueError(f"{path}: dataset '{name}' is a soft link in a loop "
                                 f"({' -> '.join([*seen, target])}); refused")
            seen.append(target)
            link = fh.get(target, getlink=True)
            if link is None:
                raise ValueError(f"{path}: dataset '{name}' is a soft link to '{target}', "
                                 "which is not in the file; refused")
        if isinstance(link, h5py.ExternalLink):
            raise ValueError(
                f"{path}: dataset '{' -> '.join(seen)}' is an external link to "
                f"'{link.path}' in the file '{link.filename}'; a BROAD trial holds its data "
                "itself, and links to other files are not followed (refused before reading)")
        obj = fh.get(seen[-1])
        if not isinstance(obj, h5py.Dataset):
            continue  # a group or other object: the shape checks name it
        if obj.is_virtual:
            raise ValueError(f"{path}: dataset '{name}' is a virtual dataset (its data come "
                             "from other files); refused before reading")
        if obj.id.get_create_plist().get_external_count() > 0:
            raise ValueError(f"{path}: dataset '{name}' stores its data in external files; "
                             "refused before reading")


def read_broad(path: str | Path) -> SensorLog:
    """Read one BROAD trial (HDF5) as a single-run :class:`SensorLog`.

    * ``gyro`` = ``C imu_gyr`` (rad/s), ``accel`` = ``C imu_acc`` (m/s^2, specific force;
      about ``(0, 0, -9.81)`` lying flat), ``C = diag(1, -1, -1)``: the IMU sensor frame
      (z up) turned half a turn about x into the project's z-down body frame (module
      docstring; ``metadata['frames']`` says so).
    * ``time`` = ``k / sampling_rate`` (285.714 Hz; the file has no time stamps; rows missing
      are looked for: :func:`~dualarc.readers_rows.check_missing_rows`).
    * ``reference_quaternion`` = ``Q_ENU_TO_NED (x) opt_quat (x) Q_BODY_TO_IMU`` (body->NED),
      renormalised, ``q0 >= 0``; rows where the markers were occluded stay NaN.
    * ``truth['movement']`` (1, N) bool: the benchmark's movement mask, the samples that count
      in its errors (:func:`broad_rmse`, :func:`attitude_metrics`).  ``truth['position_enu']``
      (1, N, 3) m: the optical position (``opt_pos``), unrotated.
    * ``metadata``: ``source``, ``file``, ``trial``, ``licence``, ``citation``, ``reference``,
      ``sample_rate_hz``, ``frames``, and ``gyro_noise_std`` / ``accel_noise_std`` (per sample,
      SI) estimated from the longest rest stretch outside the movement phase, from which the
      estimators take their default tuning.
    * ``magnetometer`` = ``C imu_mag`` (uT, body frame) when the file has it; the default models
      then include :class:`~dualarc.estimators.models.Magnetometer` (heading).

    :func:`read_broad_blocks` reads the same trial block by block (a long one).
    """
    path = require_file(path)
    arrays, rate_attr, info = _broad_arrays(path)
    _broad_shapes(path, arrays)
    rate = _broad_rate(path, rate_attr)
    # float64 datasets are taken as they are (no copy: a long trial's arrays are large); IMU
    # (z up) -> body (z down): y and z negated, in place (exact: sign changes only)
    gyro = _z_up_to_body(np.asarray(arrays["imu_gyr"], dtype=float))
    accel = _z_up_to_body(np.asarray(arrays["imu_acc"], dtype=float))
    movement = arrays["movement"].astype(bool)
    n = _broad_length(path, {k: arrays[k].shape[0] for k in _BROAD_PER_SAMPLE if k in arrays})
    meta: dict[str, Any] = {}
    q_opt = np.asarray(arrays.pop("opt_quat"), dtype=float)
    pos = np.asarray(arrays.pop("opt_pos"), dtype=float) if "opt_pos" in arrays else None
    if _broad_short(path, "opt_quat", q_opt.shape[0], n, rate, meta):
        q_opt = _padded(q_opt, n)
    if pos is not None and _broad_short(path, "opt_pos", pos.shape[0], n, rate, meta):
        pos = _padded(pos, n)
    # IMU->ENU to body->NED; occluded (NaN) rows stay NaN
    ok = np.all(np.isfinite(q_opt), axis=-1)
    q_ref = unit_quaternions(path, q_opt, "opt_quat", meta)
    del q_opt
    for s0 in range(0, n, ROW_BLOCK):  # row by row: block by block, in place
        _broad_reference(q_ref[s0 : s0 + ROW_BLOCK], ok[s0 : s0 + ROW_BLOCK])
    noise, allow_missing = _broad_noise(gyro, accel, movement, rate, ROW_BLOCK)
    check_missing_rows(q_ref, gyro, rate, meta)
    _broad_meta(path, meta, rate, noise, {
        "movement_samples": int(movement.sum()), "reference_missing_samples": int((~ok).sum()),
        "has_mag": "imu_mag" in arrays, "info": info, "allow_missing": allow_missing})
    truth: dict[str, np.ndarray] = {"movement": movement[None]}
    if pos is not None:
        truth["position_enu"] = pos[None]
    mag = (_z_up_to_body(np.array(arrays["imu_mag"], dtype=float))[None] if "imu_mag" in arrays
           else None)
    return build_log(path, time=np.arange(n, dtype=float) / rate, gyro=gyro[None],
                     accel=accel[None], reference_quaternion=q_ref[None], magnetometer=mag,
                     truth=truth, metadata=meta)


def _broad_arrays(path: Path) -> tuple[dict[str, np.ndarray], np.ndarray, Any]:
    """A BROAD trial's datasets read whole, its ``sampling_rate`` attribute and ``info``."""
    fh, h5py = _broad_open(path)
    try:
        with fh:
            rate_attr, info = _broad_layout(path, fh, h5py)
            arrays = {k: np.asarray(fh[k][()]) for k in _BROAD_DATASETS if k in fh}
    except (OSError, KeyError, RuntimeError) as exc:
        raise ValueError(f"{path}: the HDF5 file cannot be read, truncated or corrupted "
                         f"({type(exc).__name__}: {exc})") from None
    return arrays, rate_attr, info


def _broad_noise(gyro: Any, accel: Any, movement: np.ndarray, rate: float, block: int
                 ) -> tuple[Any, bool]:
    """:func:`_rest_noise` outside the movement phase where both sensors are finite, and
    whether a sample is missing (not finite); ``gyro``, ``accel`` (N, 3) arrays or a
    block-read run (:meth:`~dualarc.sensors.blocks.BlockArray.run`), ``block`` rows at a
    time."""
    rest = ~movement
    missing = False
    for s0 in range(0, rest.shape[0], block):
        s1 = min(rest.shape[0], s0 + block)
        fin = (np.all(np.isfinite(gyro[s0:s1]), axis=-1)
               & np.all(np.isfinite(accel[s0:s1]), axis=-1))
        rest[s0:s1] &= fin
        missing = missing or not bool(np.all(fin))
    return _rest_noise(gyro, accel, rest, rate), missing


#: The per-sample datasets of a BROAD trial whose lengths must agree.
_BROAD_PER_SAMPLE = ("imu_gyr", "imu_acc", "movement", "imu_mag")
#: Widths of the datasets (None: a vector).
_BROAD_WIDTHS = {"imu_gyr": 3, "imu_acc": 3, "opt_quat": 4, "movement": None, "opt_pos": 3,
                 "imu_mag": 3}


def _broad_open(path: Path) -> tuple[Any, Any]:
    """The HDF5 file (open) and the h5py module, or the errors of :func:`read_broad`."""
    try:
        import h5py
    except ImportError as exc:
        raise missing_extra("h5py", "BROAD HDF5 files") from exc
    try:
        return h5py.File(path, "r"), h5py
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read as an HDF5 file ({exc}); is it a BROAD "
                         "trial, complete and not corrupted?") from None


def _broad_layout(path: Path, fh: Any, h5py: Any) -> tuple[np.ndarray, Any]:
    """Refuse a file that is not a BROAD trial (foreign links, missing datasets or the
    sampling rate); its ``sampling_rate`` attribute and ``info``."""
    _refuse_foreign_links(path, fh, h5py)
    missing = [k for k in ("imu_gyr", "imu_acc", "opt_quat", "movement") if k not in fh]
    if missing or "sampling_rate" not in fh.attrs:
        raise ValueError(
            f"{path}: not a BROAD trial (missing {missing or ['attribute sampling_rate']})"
        )
    return np.asarray(fh.attrs["sampling_rate"]), fh.attrs.get("info", "")


def _broad_shapes(path: Path, data: Mapping[str, Any]) -> None:
    """Each dataset's shape and type (``data``: arrays or h5py datasets, by name)."""
    for key, width in _BROAD_WIDTHS.items():
        if key not in data:
            continue
        a = data[key]
        shape = a.shape if a.shape is not None else ()  # an empty dataspace: no shape
        want = (None,) if width is None else (None, width)
        if len(shape) != len(want) or (width is not None and shape[1] != width):
            text = "(N,)" if width is None else f"(N, {width})"
            raise ValueError(f"{path}: dataset '{key}' must have shape {text}; got {shape}")
        if key != "movement" and not np.issubdtype(a.dtype, np.number):
            raise ValueError(f"{path}: dataset '{key}' must be numeric; got dtype {a.dtype}")


def _broad_rate(path: Path, rate_attr: np.ndarray) -> float:
    try:
        rate = float(rate_attr.item()) if rate_attr.size == 1 else math.nan
    except (TypeError, ValueError):
        rate = math.nan
    if not (math.isfinite(rate) and rate > 0.0):
        raise ValueError(f"{path}: attribute 'sampling_rate' must be a finite positive rate in "
                         f"Hz (BROAD trials: 285.714); got {rate_attr.tolist()!r}")
    return rate


def _broad_length(path: Path, lengths: dict[str, int]) -> int:
    """The samples of a trial: its per-sample datasets' common length (at least 2)."""
    if len(set(lengths.values())) != 1:
        raise ValueError(f"{path}: datasets of unequal length {lengths}: the IMU samples and "
                         "the movement mask must have one row per sample")
    n = lengths["imu_gyr"]
    if n < 2:
        raise ValueError(f"{path}: {n} IMU sample(s); a trial needs at least 2")
    return n


def _broad_short(path: Path, key: str, rows: int, n: int, rate: float,
                 meta: dict[str, Any]) -> bool:
    """Whether the optical dataset ``key`` (``rows`` rows) is shorter than the ``n`` IMU
    samples (then flagged in ``meta``: its last samples have no reference); a longer one
    is refused."""
    if rows > n:
        raise ValueError(
            f"{path}: dataset '{key}' has {rows} rows, more than the {n} IMU samples; "
            "the optical reference cannot be aligned with the IMU")
    if rows == n:
        return False
    short = n - rows
    meta.setdefault("reference_short_by", {})[key] = short
    add_warning(meta, (
        f"{key} has {rows} rows for {n} IMU samples: the last {short} sample(s) "
        f"({short / rate:.3g} s) have no reference (NaN), "
        "metadata['reference_short_by']"), stacklevel=4)
    return True


def _padded(a: np.ndarray, n: int) -> np.ndarray:
    out = np.full((n, a.shape[1]), np.nan)
    out[: a.shape[0]] = a
    return out


def _broad_reference(blk: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Normalised ``opt_quat`` rows ``blk`` (IMU->ENU; ``ok``: the finite ones) as body->NED,
    in place: ``Q_ENU_TO_NED (x) q (x) Q_BODY_TO_IMU``, renormalised; returned."""
    if np.any(ok):
        blk[ok] = quat_normalize(quat_multiply(quat_multiply(Q_ENU_TO_NED, blk[ok]),
                                               Q_BODY_TO_IMU))
    return blk


def _broad_meta(path: Path, meta: dict[str, Any], rate: float, noise: Any,
                found: Mapping[str, Any]) -> None:
    """A trial's metadata into ``meta``: ``noise`` from :func:`_rest_noise`; ``found``: the
    movement and missing-reference counts, whether it has a magnetometer, its ``info``, and
    whether samples are missing (``allow_missing``)."""
    if noise is None:
        s_g, s_f = _BROAD_GYRO_NOISE, _BROAD_ACCEL_NOISE
        noise_note = "no rest stretch of 2 s: documented defaults for the myon aktos-t"
    else:
        s_g, s_f, (a, b) = noise
        noise_note = (f"estimated from the rest samples {a}..{b - 1} "
                      f"({(b - a) / rate:.1f} s, std of first differences / sqrt 2)")
    info = found["info"]
    if isinstance(info, bytes):
        info = info.decode("utf-8", "replace")
    meta.update({
        "source": f"BROAD benchmark trial {path.stem}",
        "file": str(path),
        "trial": path.stem,
        "licence": "CC BY 4.0 (Creative Commons Attribution 4.0 International)",
        "citation": BROAD_CITATION,
        "reference": BROAD_REFERENCE,
        "sample_rate_hz": rate,
        "dt": 1.0 / rate,
        "units": dict(UNITS, gyro="rad/s, body frame (C imu_gyr)",
                      accel="m/s^2, specific force, body frame (C imu_acc; lying flat: "
                            "(0, 0, -9.81))"),
        "frames": (
            "converted by the reader: body = BROAD's IMU sensor frame (z up at rest; not an "
            "aircraft frame) turned 180 deg about its x axis, v_body = diag(1, -1, -1) v_imu "
            "for gyro, accelerometer and magnetometer (z down, as FRD); navigation = NED from "
            "BROAD's ENU (x_NED = y_ENU, y_NED = x_ENU, z_NED = -z_ENU); "
            "reference_quaternion = Q_ENU_TO_NED (x) opt_quat (x) Q_BODY_TO_IMU, body->NED "
            "(Q_BODY_TO_IMU = [0, 1, 0, 0]); truth['position_enu'] stays ENU"
        ),
        "frame_conversion": {"body_from_imu": [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
                                               [0.0, 0.0, -1.0]],
                             "q_body_to_imu": Q_BODY_TO_IMU.tolist(),
                             "q_enu_to_ned": Q_ENU_TO_NED.tolist()},
        "gyro_noise_std": s_g,
        "accel_noise_std": s_f,
        "noise_estimate": noise_note,
        "movement_samples": found["movement_samples"],
        "reference_missing_samples": found["reference_missing_samples"],
        "magnetometer": ("C imu_mag, uT, body frame" if found["has_mag"]
                         else "none in the file"),
        "info": str(info),
    })
    if found["allow_missing"]:
        meta["allow_missing"] = True


def _z_up_to_body(blk: np.ndarray) -> np.ndarray:
    """Vectors of BROAD's IMU frame (z up) in the body frame (y and z negated), in place."""
    blk[:, 1:] *= -1.0
    return blk


def read_broad_blocks(path: str | Path, *, more_than: int = 0,
                      block: int = BLOCK) -> tuple[BlockSensorLog | None, str]:
    """:func:`read_broad` block by block, for a trial of more than ``more_than`` samples:
    ``(log, "")``, the log a :class:`~dualarc.sensors.log.BlockSensorLog` whose gyro,
    accelerometer, magnetometer, reference and optical position are read from the file
    ``block`` rows at a time (the time base and the movement mask are held: 9 bytes a
    sample), with the same values, metadata and checks as :func:`read_broad`'s (the
    reference's unit check, the rest noise, missing samples: block by block; the rest
    stretch the noise is measured on is read whole).  ``(None, "")`` for a shorter trial.
    Whatever the file's chunking: h5py reads the chunks a block's rows lie in, and a dataset
    whose chunks are larger than the file's chunk cache is read a chunk at a time, the last
    one kept (:class:`~dualarc.readers_blocks.H5Rows`: each chunk inflated once per pass in
    order, one chunk's memory per dataset; ``docs/reliability.md``)."""
    path = require_file(path)
    fh, h5py = _broad_open(path)
    try:
        rate_attr, info = _broad_layout(path, fh, h5py)
        ds = {k: fh[k] for k in _BROAD_DATASETS if k in fh}
        _broad_shapes(path, ds)
        n = int(ds["imu_gyr"].shape[0])
        if n <= more_than:
            fh.close()
            return None, ""
        return _broad_blocks(path, ds, rate_attr, info, block), ""  # the file stays open
    except (OSError, KeyError, RuntimeError) as exc:
        fh.close()
        raise ValueError(f"{path}: the HDF5 file cannot be read, truncated or corrupted "
                         f"({type(exc).__name__}: {exc})") from None
    except BaseException:
        fh.close()
        raise


def _broad_blocks(path: Path, ds: Mapping[str, Any], rate_attr: np.ndarray, info: Any,
                  block: int) -> BlockSensorLog:
    """The :class:`BlockSensorLog` of :func:`read_broad_blocks` (``ds``: its datasets)."""
    rate = _broad_rate(path, rate_attr)
    n = _broad_length(path, {k: int(ds[k].shape[0]) for k in _BROAD_PER_SAMPLE if k in ds})
    meta: dict[str, Any] = {}
    _broad_short(path, "opt_quat", int(ds["opt_quat"].shape[0]), n, rate, meta)
    if "opt_pos" in ds:
        _broad_short(path, "opt_pos", int(ds["opt_pos"].shape[0]), n, rate, meta)

    def field(key: str, width: int, what: str, fn: Any = None) -> BlockArray:
        rows = H5Rows(path, ds[key], width)
        read = rows.read if fn is None else (lambda s0, s1, k: fn(rows.read(s0, s1, k)))
        return BlockArray(n, (width,), read, what=f"{path.name}: {what}", block=block)

    gyro = field("imu_gyr", 3, "gyro", _z_up_to_body)
    accel = field("imu_acc", 3, "accel", _z_up_to_body)
    raw_q = H5Rows(path, ds["opt_quat"], 4)
    movement = np.empty(n, dtype=bool)
    missing = [0]

    def first_pass() -> Iterator[tuple[int, np.ndarray]]:  # the movement mask, the reference
        for s0 in range(0, n, block):
            s1 = min(n, s0 + block)
            movement[s0:s1] = np.asarray(ds["movement"][s0:s1]).astype(bool)
            q = raw_q.read(s0, s1)
            missing[0] += int(np.count_nonzero(~np.all(np.isfinite(q), axis=-1)))
            yield s0, q

    check_unit_quaternions(path, first_pass(), "opt_quat", meta)

    def reference(s0: int, s1: int, step: int) -> np.ndarray:
        q = raw_q.read(s0, s1, step)
        ok = np.all(np.isfinite(q), axis=-1)
        return _broad_reference(normalise_rows(q), ok)

    q_ref = BlockArray(n, (4,), reference, what=f"{path.name}: reference", block=block)
    noise, allow_missing = _broad_noise(gyro.run(), accel.run(), movement, rate, block)
    check_missing_rows(q_ref.run(), gyro.run(), rate, meta)
    _broad_meta(path, meta, rate, noise, {
        "movement_samples": int(movement.sum()), "reference_missing_samples": missing[0],
        "has_mag": "imu_mag" in ds, "info": info, "allow_missing": allow_missing})
    truth: dict[str, Any] = {"movement": movement[None]}
    if "opt_pos" in ds:
        truth["position_enu"] = field("opt_pos", 3, "truth['position_enu']")
    mag = field("imu_mag", 3, "magnetometer", _z_up_to_body) if "imu_mag" in ds else None
    return build_log(path, BlockSensorLog, time=np.arange(n, dtype=float) / rate, gyro=gyro,
                     accel=accel, reference_quaternion=q_ref, magnetometer=mag, truth=truth,
                     metadata=meta)


# ----------------------------------------------------------------------------------------
# PX4
# ----------------------------------------------------------------------------------------
def _first_instance(ulog: Any, topic: str, path: Path, required: bool = True):
    found = [d for d in ulog.data_list if d.name == topic]
    if not found:
        if not required:
            return None
        names = sorted({d.name for d in ulog.data_list})
        raise ValueError(f"{path}: no '{topic}' topic in the log (topics: {names})")
    return min(found, key=lambda d: d.multi_id)


def _columns(data: Mapping[str, np.ndarray], stem: str, n: int, topic: str, path: Path,
             keep: np.ndarray | slice = slice(None), by_rows: bool = True) -> np.ndarray:
    """The fields ``stem[0]`` .. ``stem[n-1]`` of a topic, rows ``keep``, as one (N, n)
    float64 array (``by_rows=False``: its transpose, (n, N), a field per row) filled field
    by field (no float64 copy of a field besides it)."""
    keys = [f"{stem}[{i}]" for i in range(n)]
    missing = [k for k in keys if k not in data]
    if missing:
        raise ValueError(f"{path}: topic '{topic}' lacks field(s) {missing}")
    first = np.asarray(data[keys[0]])[keep]
    out = np.empty((first.shape[0], n) if by_rows else (n, first.shape[0]))
    for i, k in enumerate(keys):
        column = first if i == 0 else np.asarray(data[k])[keep]
        if by_rows:
            out[:, i] = column
        else:
            out[i] = column
    return out


def _kept_rows(t: np.ndarray) -> tuple[np.ndarray | slice, int]:
    """:func:`~dualarc.readers_base.increasing_order`, or ``slice(None)`` when the time stamps
    already increase strictly (the usual case: the topic's fields are then taken without an
    index copy)."""
    if t.size < 2 or np.all(t[1:] > t[:-1]):
        return slice(None), 0
    return increasing_order(t)


#: MAVLink MAV_TYPE of a fixed-wing aircraft (PX4 parameter ``MAV_TYPE``).
MAV_TYPE_FIXED_WING = 1


def _px4_vehicle(ulog: Any) -> dict[str, Any]:
    """``vehicle`` from the log's ``MAV_TYPE`` parameter: ``"aircraft"`` for a fixed wing
    (MAV_TYPE 1), else ``"generic"`` (multicopters, VTOLs, rovers: no sustained flight on
    the wing to discount); nothing when the parameter is absent."""
    mav = (getattr(ulog, "initial_parameters", None) or {}).get("MAV_TYPE")
    if mav is None:
        return {}
    vehicle = "aircraft" if int(mav) == MAV_TYPE_FIXED_WING else "generic"
    return {"vehicle": vehicle, "vehicle_from": f"PX4 parameter MAV_TYPE = {int(mav)}"}


def read_px4(path: str | Path) -> SensorLog:
    """Read a PX4 ULog flight log as a single-run :class:`SensorLog`.

    * ``gyro`` = ``sensor_combined.gyro_rad`` (rad/s), ``accel`` =
      ``sensor_combined.accelerometer_m_s2`` (m/s^2, specific force; about -9.8 on z at rest):
      PX4's body frame is FRD, the project's body frame, so nothing is rotated.
    * ``metadata['vehicle']``: ``"aircraft"`` for a fixed wing (parameter ``MAV_TYPE`` = 1),
      else ``"generic"`` (``metadata['vehicle_from']`` says which value decided).
    * ``time`` (s) from 0 at the first sensor sample (``timestamp``, microseconds); repeated or
      out-of-order samples are dropped (``metadata['dropped_samples']``).
    * ``reference_quaternion``: ``vehicle_attitude.q`` (Hamilton, scalar first, rotation from
      FRD body to NED, the project's convention) interpolated onto the sensor times
      (normalised linear interpolation; NaN outside the attitude record and across gaps of more
      than 0.2 s), labelled ``PX4's own estimate, not ground truth``.  Uses
      ``timestamp_sample`` when the message has it.  A log without ``vehicle_attitude`` gives
      a log without reference.
    * ``magnetometer`` = ``sensor_combined.magnetometer_ga`` (gauss, FRD) when the log has it:
      PX4 holds the last magnetometer sample between its updates; all-zero rows (no sample
      yet) are NaN.
    * The first instance (lowest ``multi_id``) of each topic is used.
    * A damaged file is read as far as it goes, and says so: ``metadata['file_check']``
      (``truncated_bytes``: a last message cut short; ``corrupted``: pyulog met bytes it
      could not parse and skipped them; ``logger_dropouts``: what the logger itself recorded
      as lost, count and total ms; ``sensor_samples`` / ``reference_samples``: what was
      read; ``dropped_samples``: samples removed to keep time increasing;
      ``reference_left_out``: attitude samples not used; ``time_gaps``: steps over 5x the
      median; ``unread_from_byte``: where pyulog's read of the file stops, at a message it
      cannot parse or after the first record of a topic without a ``timestamp`` field,
      named in ``unread_after_topic``), and every such finding is a
      sentence in ``metadata['warnings']`` (also emitted as a ``SensorLogWarning``).  What
      pyulog prints about the file is kept there too, not printed.

    :func:`read_px4_blocks` reads the same log block by block (a long one).
    """
    path = require_file(path)
    ulog, sc, att, check_in = _px4_parse(path)
    meta: dict[str, Any] = {}
    check = _file_check(ulog, *check_in, meta)
    _untimed_stop(path, ulog, check, meta)
    t_us, dropped, gyro, accel, mag = _px4_sensor_arrays(path, sc)
    time, t0 = _px4_time(t_us)
    del t_us
    found = {"sensor": sc.multi_id, "attitude": None, "a_field": "timestamp", "t0": t0,
             "dropped": dropped, "dropped_att": 0}
    ref = None
    if att is not None:
        found["attitude"] = att.multi_id
        a_field = found["a_field"] = ("timestamp_sample" if "timestamp_sample" in att.data
                                      else "timestamp")
        ta_us = np.asarray(att.data[a_field], dtype=np.int64)
        ka, found["dropped_att"] = _kept_rows(ta_us)
        q_cols = _columns(att.data, "q", 4, "vehicle_attitude", path, ka, by_rows=False)
        att.data = {}
        ref = _px4_attitude(path, ta_us[ka], q_cols, t0, meta, check)
        del q_cols
    q_ref = None if ref is None or ref[1] is None else interp_components(
        ref[0], ref[1], time, max_gap=0.2)
    found.update(has_ref=q_ref is not None, has_mag=mag is not None,
                 gyro_ok=bool(np.all(np.isfinite(gyro)) and np.all(np.isfinite(accel))))
    _px4_meta(path, ulog, meta, check, time, np.zeros(0) if ref is None else ref[0], found)
    return build_log(path, time=time, gyro=gyro[None], accel=accel[None],
                  reference_quaternion=None if q_ref is None else q_ref[None],
                  magnetometer=None if mag is None else mag[None], metadata=meta)


def _px4_parse(path: Path) -> tuple[Any, Any, Any, tuple[dict[str, Any], str]]:
    """pyulog's parse of the two topics: the ``ULog``, the first instances of
    ``sensor_combined`` and ``vehicle_attitude`` (None), and the walk's findings with what
    pyulog printed (for :func:`_file_check`); the errors of :func:`read_px4`."""
    ULog = _pyulog()
    scan = walk_ulog(path)
    if scan.get("bad_header"):
        raise ValueError(
            f"{path}: not a PX4 ULog file (a ULog file starts with the bytes 'ULog' 01 12 35 "
            f"and a 16-byte header; this one has {scan['file_bytes']} bytes)")
    printed = io.StringIO()
    try:
        with contextlib.redirect_stdout(printed):
            ulog = ULog(str(path), list(PX4_TOPICS))
    except Exception as exc:  # pyulog raises bare Exceptions on bad files
        hint = (f"; the file is cut short ({scan['truncated_bytes']} bytes of a last message)"
                if scan["truncated_bytes"] else "")
        raise ValueError(
            f"{path}: cannot be read as a PX4 ULog file ({type(exc).__name__}: {exc}){hint}"
        ) from None
    try:
        sc = _first_instance(ulog, "sensor_combined", path)
    except ValueError as exc:
        if scan["truncated_bytes"] or ulog.file_corruption:
            raise ValueError(f"{exc}; the file is truncated or corrupted") from None
        raise
    att = _first_instance(ulog, "vehicle_attitude", path, required=False)
    return ulog, sc, att, (scan, printed.getvalue())


#: A ``sensor_combined`` format without the field ``timestamp`` (both readers).
_NO_SENSOR_TIME = ("{path}: topic 'sensor_combined' has no field 'timestamp' in its format, "
                   "so its samples have no time (and pyulog's read of the file ends after "
                   "its first record)")


def _px4_sensor_arrays(path: Path, sc: Any) -> tuple[np.ndarray, int, np.ndarray, np.ndarray,
                                                     np.ndarray | None]:
    """``sensor_combined``'s time stamps (us, int64, increasing) and how many samples were
    dropped to make them so, its gyro, accelerometer and magnetometer (None); pyulog's copy
    of the topic dropped once taken."""
    if "timestamp" not in sc.data:
        raise ValueError(_NO_SENSOR_TIME.format(path=path))
    if np.asarray(sc.data["timestamp"]).size == 0:
        raise ValueError(f"{path}: topic 'sensor_combined' holds no samples")
    t_us = np.array(sc.data["timestamp"], dtype=np.int64)  # a copy of our own
    keep, dropped = _kept_rows(t_us)
    t_us = t_us[keep]
    gyro = _columns(sc.data, "gyro_rad", 3, "sensor_combined", path, keep)
    accel = _columns(sc.data, "accelerometer_m_s2", 3, "sensor_combined", path, keep)
    mag = None
    if "magnetometer_ga[0]" in sc.data:
        mag = _no_field_as_nan(_columns(sc.data, "magnetometer_ga", 3, "sensor_combined", path,
                                        keep))
        if not np.any(np.isfinite(mag)):
            mag = None
    sc.data = {}  # pyulog's copy of the topic goes (a long log's largest buffer)
    return t_us, dropped, gyro, accel, mag


def _pyulog() -> Any:
    """pyulog's ``ULog``, or the error naming the optional package."""
    try:
        from pyulog import ULog
    except ImportError as exc:
        raise missing_extra("pyulog", "PX4 ULog files") from exc
    return ULog


def _no_field_as_nan(mag: np.ndarray) -> np.ndarray:
    """All-zero magnetometer rows (PX4: no sample yet) as NaN, in place."""
    mag[np.all(mag == 0.0, axis=-1)] = np.nan
    return mag


def _px4_time(t_us: np.ndarray) -> tuple[np.ndarray, int]:
    """The sensor time stamps (us, int64; shifted in place) as seconds from the first one,
    and that first one."""
    t0 = int(t_us[0])
    t_us -= t0
    time = t_us.astype(float)
    time *= 1e-6
    return time, t0


def _px4_attitude(path: Path, ta_us: np.ndarray, cols: np.ndarray, t0: int,
                  meta: dict[str, Any], check: dict[str, Any]
                  ) -> tuple[np.ndarray, list[np.ndarray] | None]:
    """The attitude record (``ta_us``, us, and the quaternions' components ``cols`` (4, M)
    float64, turned into the components in place): the times (s from ``t0``) of the
    samples used, and their hemisphere components
    (:func:`~dualarc.readers_base.hemisphere_columns`; None for fewer than 2); samples off
    unit length flagged in ``meta`` and left out, or renormalised."""
    m = cols.shape[1]
    norm_err = np.empty(m)  # row by row, a block at a time (no whole temporaries)
    finite = np.empty(m, dtype=bool)
    for s0 in range(0, m, ROW_BLOCK):
        q = np.ascontiguousarray(cols[:, s0 : s0 + ROW_BLOCK].T)  # rows (k, 4)
        norm_err[s0 : s0 + ROW_BLOCK] = np.abs(np.linalg.norm(q, axis=-1) - 1.0)
        finite[s0 : s0 + ROW_BLOCK] = np.all(np.isfinite(q), axis=-1)
    not_unit = finite & (norm_err > QUAT_REFUSE_TOL)
    if np.any(not_unit):
        add_warning(meta, (
            f"vehicle_attitude: {int(not_unit.sum())} sample(s) with |q| off unit length by "
            f"more than {QUAT_REFUSE_TOL:g} (corrupted) left out of the reference"),
            stacklevel=4)
    finite &= ~not_unit
    off = finite & (norm_err > QUAT_RENORM_TOL)
    if np.any(off):
        meta["reference_renormalised"] = {"samples": int(off.sum()),
                                          "max_norm_error": float(norm_err[off].max())}
        add_warning(meta, (
            f"vehicle_attitude: {int(off.sum())} sample(s) not of unit length (|q| off by "
            f"up to {float(norm_err[off].max()):.3g}); renormalised "
            "(metadata['reference_renormalised'])"), stacklevel=4)
    check["reference_left_out"] = int(np.count_nonzero(~finite))
    ta = (ta_us[finite] - t0).astype(float) * 1e-6
    del norm_err, not_unit, off
    if ta.size < 2:
        return ta, None
    return ta, hemisphere_columns(cols if np.all(finite) else cols[:, finite])


def _time_gaps(meta: dict[str, Any], check: dict[str, Any], time: np.ndarray) -> None:
    """The sensor steps over 5 times the median into ``check['time_gaps']``, and a warning
    when the longest is over 0.1 s."""
    if time.size <= 2:
        return
    steps = np.diff(time)
    med = float(np.median(steps))
    gaps = steps > 5.0 * med
    if np.any(gaps):
        k = int(np.argmax(steps))
        check["time_gaps"] = {"count": int(gaps.sum()), "longest_s": float(steps[k]),
                              "longest_at_s": float(time[k])}
        if float(steps[k]) > 0.1:
            add_warning(meta, (
                f"sensor_combined has {int(gaps.sum())} gap(s) in time longer than 5 "
                f"sample steps; the longest {float(steps[k]):.3g} s at t = "
                f"{float(time[k]):.6g} s (metadata['file_check']['time_gaps'])"),
                stacklevel=5)


def _px4_meta(path: Path, ulog: Any, meta: dict[str, Any], check: dict[str, Any],
              time: np.ndarray, ta: np.ndarray, found: Mapping[str, Any]) -> None:
    """A PX4 log's metadata into ``meta`` (``check``: its ``file_check``): the rates, the
    time gaps and dropped samples with their warnings; ``found``: the topics' instances
    (``sensor``, ``attitude``), the attitude's time field (``a_field``), the samples
    dropped to keep time increasing (``dropped``, ``dropped_att``), the first time stamp
    (``t0``), whether the log has a reference, a magnetometer and every gyro and
    accelerometer sample (``has_ref``, ``has_mag``, ``gyro_ok``)."""
    dropped, has_ref = found["dropped"], found["has_ref"]
    rate = 1.0 / float(np.median(np.diff(time))) if time.size > 1 else 0.0
    att_rate = 1.0 / float(np.median(np.diff(ta))) if ta.size > 1 else 0.0
    info = dict(getattr(ulog, "msg_info_dict", {}) or {})
    _time_gaps(meta, check, time)
    check["sensor_samples"] = int(time.size)
    check["reference_samples"] = int(ta.size)
    if dropped:
        check["dropped_samples"] = dropped
        add_warning(meta, (
            f"{dropped} sensor_combined sample(s) with a repeated or earlier time stamp "
            "dropped to keep time strictly increasing (metadata['dropped_samples'])"),
            stacklevel=4)
    meta.update({
        **source_metadata(f"PX4 ULog {path.name}", path,
                          PX4_REFERENCE if has_ref else None, rate),
        "reference_rate_hz": att_rate,
        "units": dict(UNITS),
        "frames": "body = PX4 FRD (as the project's body axes); navigation NED",
        "magnetometer": ("sensor_combined.magnetometer_ga, gauss, FRD (held between samples)"
                         if found["has_mag"] else "none in the log"),
        "topics": {"sensor": f"sensor_combined (multi_id {found['sensor']})",
                   "reference": None if not has_ref else
                   f"vehicle_attitude (multi_id {found['attitude']}, time from "
                   f"{found['a_field']}), normalised linear interpolation"},
        "start_timestamp_us": found["t0"],
        "dropped_samples": dropped,
        "dropped_reference_samples": found["dropped_att"],
        "system": {k: str(info[k]) for k in ("sys_name", "ver_hw", "ver_sw") if k in info},
        "file_check": check,
        **_px4_vehicle(ulog),
    })
    if dropped:
        meta["note"] = (f"{dropped} sensor_combined sample(s) with a repeated or earlier time "
                        "stamp dropped to keep time strictly increasing")
    if not found["gyro_ok"]:
        meta["allow_missing"] = True


#: The ULog topics read.
PX4_TOPICS = ("sensor_combined", "vehicle_attitude")
def read_px4_blocks(path: str | Path, *, more_than: int = 0,
                    block: int = BLOCK) -> tuple[BlockSensorLog | None, str]:
    """:func:`read_px4` block by block, for a log of more than ``more_than`` sensor samples:
    ``(log, "")``, the log a :class:`~dualarc.sensors.log.BlockSensorLog` with the values,
    metadata and checks of :func:`read_px4`'s.  pyulog parses the file as :func:`read_px4`
    has it parse it, every decision its own (the records it accepts, skips or stops at, the
    subscriptions, appended data), with each record it accepts kept as its file offset
    (:func:`~dualarc.readers_blocks.ulog_offsets`); the records of ``sensor_combined`` and
    ``vehicle_attitude`` are read back ``block`` samples at a time (gyro, accelerometer,
    magnetometer: 8 bytes a sample held for their offsets, 8 for the time base); the
    attitude record is held (40 bytes per attitude sample) and interpolated onto the sensor
    times block by block.  ``(None, "")`` for a shorter log or one pyulog would refuse
    (:func:`read_px4` says why), ``(None, why)`` where pyulog's parse cannot be followed
    (another pyulog than 1.3's: read it with :func:`read_px4`)."""
    path = require_file(path)
    ULog = _pyulog()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            head = ULog(str(path), [], parse_header_only=True)
        types = {t: record_dtype(head.message_formats, t) for t in PX4_TOPICS
                 if t in head.message_formats}
    except Exception:  # pyulog raises bare Exceptions; read_px4 names them
        return None, ""
    if "sensor_combined" not in types or path.stat().st_size // (
            types["sensor_combined"].itemsize + 5) <= more_than:
        return None, ""
    scan = walk_ulog(path)
    printed = io.StringIO()
    try:
        with contextlib.redirect_stdout(printed):
            ulog, topic_of = ulog_offsets(ULog, path, list(PX4_TOPICS))
            topics = {t: _first_instance(ulog, t, path, required=False) for t in PX4_TOPICS}
            topics = {t: None if d is None else topic_of(d) for t, d in topics.items()}
    except TypeError as exc:
        return None, f"{path.name}: pyulog's parse cannot be followed ({exc}): read whole"
    except Exception:
        return None, ""
    sc = topics["sensor_combined"]
    if sc is None or sc.count <= more_than:
        return None, ""
    meta: dict[str, Any] = {}
    check = _file_check(ulog, scan, printed.getvalue(), meta)
    _untimed_stop(path, ulog, check, meta, topic_of)
    log = _px4_blocks(path, ulog, (meta, check, more_than),
                      (sc, topics["vehicle_attitude"], types), block)
    return log, ""


def _topic_fields(path: Path, dtype: np.dtype, stem: str, n: int, topic: str) -> list[str]:
    keys = [f"{stem}[{i}]" for i in range(n)]
    missing = [k for k in keys if k not in (dtype.names or ())]
    if missing:
        raise ValueError(f"{path}: topic '{topic}' lacks field(s) {missing}")
    return keys


def _px4_blocks(path: Path, ulog: Any, into: tuple[dict[str, Any], dict[str, Any], int],
                found_topics: tuple[Any, Any, dict[str, np.dtype]], block: int
                ) -> BlockSensorLog | None:
    """The :class:`BlockSensorLog` of :func:`read_px4_blocks` (its topics found by the
    walk; ``into``: its metadata, its file check and ``more_than``), or None when fewer
    samples than that are left once those with a repeated time stamp are dropped."""
    (meta, check, more_than), (sc, att, types) = into, found_topics
    dtype = types["sensor_combined"]
    if "timestamp" not in (dtype.names or ()):
        raise ValueError(_NO_SENSOR_TIME.format(path=path))
    records = UlogRecords(path, sc.offsets, dtype)
    t_us = records.field("timestamp", np.int64, block)
    keep, dropped = _kept_rows(t_us)
    t_us = t_us[keep]
    if not isinstance(keep, slice):
        records = UlogRecords(path, records.offsets[keep], dtype)
    if len(records) <= more_than:
        return None
    gyro, accel, mag = _px4_sensor_fields(path, records, block)
    time, t0 = _px4_time(t_us)
    del t_us
    found = {"sensor": sc.multi_id, "attitude": None, "a_field": "timestamp", "t0": t0,
             "dropped": dropped, "dropped_att": 0}
    ref = None if att is None else _px4_attitude_blocks(
        path, UlogRecords(path, att.offsets, types["vehicle_attitude"]),
        att.multi_id, (meta, check, found), block)
    q_ref = None
    if ref is not None and ref[1] is not None:
        ta, comps = ref
        q_ref = BlockArray(len(records), (4,), lambda s0, s1, k: interp_components(
            ta, comps, time[s0:s1:k], max_gap=0.2), what=f"{path.name}: reference",
            block=block)
    found.update(has_ref=q_ref is not None, has_mag=mag is not None, gyro_ok=all(
        np.all(np.isfinite(x[0, s0 : s0 + block]))
        for x in (gyro, accel) for s0 in range(0, len(records), block)))
    _px4_meta(path, ulog, meta, check, time, np.zeros(0) if ref is None else ref[0], found)
    return build_log(path, BlockSensorLog, time=time, gyro=gyro, accel=accel,
                     reference_quaternion=q_ref, magnetometer=mag, metadata=meta)


def _px4_sensor_fields(path: Path, records: UlogRecords, block: int
                       ) -> tuple[BlockArray, BlockArray, BlockArray | None]:
    """The gyro, accelerometer and magnetometer (None: not in the topic, or never a sample)
    of ``sensor_combined``'s records, as :func:`read_px4` takes them, read block by block."""
    dtype, n = records.dtype, len(records)

    def field(stem: str, what: str, fn: Any = None) -> BlockArray:
        keys = _topic_fields(path, dtype, stem, 3, "sensor_combined")

        def read(s0: int, s1: int, step: int) -> np.ndarray:
            rec = records.read(s0, s1, step, fields=tuple(keys))
            out = np.empty((rec.shape[0], 3))
            for i, k in enumerate(keys):
                out[:, i] = rec[k]
            return out if fn is None else fn(out)
        return BlockArray(n, (3,), read, what=f"{path.name}: {what}", block=block)

    gyro, accel = field("gyro_rad", "gyro"), field("accelerometer_m_s2", "accel")
    mag = None
    if "magnetometer_ga[0]" in (dtype.names or ()):
        mag = field("magnetometer_ga", "magnetometer", _no_field_as_nan)
        if not any(np.any(np.isfinite(mag[0, s0 : s0 + block])) for s0 in range(0, n, block)):
            mag = None
    return gyro, accel, mag


def _px4_attitude_blocks(path: Path, arec: UlogRecords, multi_id: int,
                         into: tuple[dict[str, Any], dict[str, Any], dict[str, Any]],
                         block: int) -> tuple[np.ndarray, list[np.ndarray] | None]:
    """:func:`_px4_attitude` of ``vehicle_attitude``'s records, read block by block;
    ``into``: the log's metadata, its file check and what :func:`_px4_meta` is told of the
    topics."""
    meta, check, found = into
    found["attitude"] = multi_id
    a_field = found["a_field"] = ("timestamp_sample" if "timestamp_sample" in
                                  (arec.dtype.names or ()) else "timestamp")
    ta_us = arec.field(a_field, np.int64, block)
    ka, found["dropped_att"] = _kept_rows(ta_us)
    q_cols = _record_columns(UlogRecords(path, arec.offsets[ka], arec.dtype), path,
                             _topic_fields(path, arec.dtype, "q", 4, "vehicle_attitude"), block)
    return _px4_attitude(path, ta_us[ka], q_cols, found["t0"], meta, check)


def _record_columns(records: UlogRecords, path: Path, keys: list[str], block: int
                    ) -> np.ndarray:
    """The fields ``keys`` of every record as the rows of one (k, M) float64 array,
    ``block`` records at a time (as :func:`_columns` takes them from pyulog's arrays)."""
    out = np.empty((len(keys), len(records)))
    for s0 in range(0, len(records), block):
        s1 = min(len(records), s0 + block)
        rec = records.read(s0, s1, fields=tuple(keys))
        for i, k in enumerate(keys):
            out[i, s0:s1] = rec[k]
    return out


def _untimed_stop(path: Path, ulog: Any, check: dict[str, Any], meta: dict[str, Any],
                  topic_of: Callable[[Any], Any] | None = None) -> None:
    """Where pyulog's read stopped at a topic whose format has no field ``timestamp``: pyulog
    1.3 reads each accepted record's time stamp at that field's offset, past the end of such
    a record, a struct error it takes for the end of the file, so its read of the file (or
    of the section before an appended offset) ends, silently, after that topic's first
    record.  Each such topic instance is a warning (the topic, the byte where the read
    stops and the bytes not read from there) and ``check['unread_from_byte']`` /
    ``check['unread_after_topic']``.  The byte is the end of the topic's first record, from
    its file offset (``topic_of``: :func:`~dualarc.readers_blocks.ulog_offsets`'s; without
    it, pyulog's parse is followed again, for this rare file only; None where it cannot be)."""
    untimed = [i for i, d in enumerate(ulog.data_list) if "timestamp" not in d.data]
    if not untimed:
        return
    items = ulog.data_list
    if topic_of is None:
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                again, topic_of = ulog_offsets(type(ulog), path, list(PX4_TOPICS))
            items = again.data_list
        except Exception:  # another pyulog (TypeError): the byte is not known
            topic_of = None
    size, appended = int(check["file_bytes"]), sorted(
        int(a) for a in getattr(ulog, "_appended_offsets", []) or [])
    for i in untimed:
        d = ulog.data_list[i]
        at = None
        if topic_of is not None and i < len(items):
            first = topic_of(items[i]).offsets
            at = (int(first[0]) + record_dtype(ulog.message_formats, d.name).itemsize
                  if first.size else None)
        _untimed_warning(meta, check, (d.name, int(d.multi_id), at), size, appended)


def _untimed_warning(meta: dict[str, Any], check: dict[str, Any],
                     topic: tuple[str, int, int | None], size: int, appended: list[int]
                     ) -> None:
    """The warning of :func:`_untimed_stop` for one topic instance (name, multi_id, the byte
    where pyulog's read stops or None), in a file of ``size`` bytes with data appended at
    the offsets ``appended``."""
    name, multi_id, at = topic
    what = (f"topic '{name}' (multi_id {multi_id}) has no field 'timestamp', and pyulog's "
            "read of the file ends after its first record")
    if at is None:
        add_warning(meta, f"{what}: the data after that record is not read", stacklevel=5)
        check.setdefault("unread_after_topic", name)
        return
    resumes = next((a for a in appended if a > at), None)
    upto = f" up to the data appended at byte {resumes}, read from there" if resumes else ""
    add_warning(meta, (
        f"{what}, at byte {at}: the {(resumes or size) - at} bytes from there{upto} are not "
        "read"), stacklevel=5)
    if at < check.get("unread_from_byte", size + 1):
        check.update(unread_from_byte=at, unread_after_topic=name)


def _file_check(ulog: Any, scan: Mapping[str, Any], printed: str, meta: dict[str, Any]
                ) -> dict[str, Any]:
    """What is known about a ULog file's integrity (read_px4's docstring), with warnings."""
    drops = list(getattr(ulog, "dropouts", []) or [])
    check: dict[str, Any] = {
        "file_bytes": int(scan["file_bytes"]),
        "truncated_bytes": int(scan["truncated_bytes"]),
        "corrupted": bool(getattr(ulog, "file_corruption", False))
        or scan["unknown_type_at"] is not None,
        "logger_dropouts": {"count": len(drops),
                            "total_ms": int(sum(int(d.duration) for d in drops))},
        "dropped_samples": 0,
    }
    if scan["truncated_bytes"]:
        add_warning(meta, (
            f"the file is truncated: its last message is cut short ({scan['truncated_bytes']} "
            "bytes); read up to there"), stacklevel=4)
    if scan.get("unread_from") is not None:
        at = int(scan["unread_from"])
        check["unread_from_byte"] = at
        add_warning(meta, (
            f"pyulog stops reading the file at byte {at}, a message it cannot parse: the "
            f"{int(scan['file_bytes']) - at} bytes from there are not read"), stacklevel=4)
    if check["corrupted"]:
        where = (f" (first unknown message type at byte {scan['unknown_type_at']})"
                 if scan["unknown_type_at"] is not None else "")
        add_warning(meta, (
            f"the file is corrupted{where}: pyulog skipped what it could not parse, so "
            "samples may be missing or wrong"), stacklevel=4)
    lines = [ln.strip() for ln in printed.splitlines() if ln.strip()]
    if lines:
        check["reader_messages"] = lines[:20]
        if not check["corrupted"]:
            add_warning(meta, f"pyulog: {lines[0]}", stacklevel=4)
    return check


# ----------------------------------------------------------------------------------------
# dispatch
# ----------------------------------------------------------------------------------------
def log_format(path: str | Path) -> str:
    """The key of :data:`SUPPORTED_FORMATS` that reads ``path``: its extension (lower case),
    or :data:`BAG_FOLDER` for a folder holding ``metadata.yaml``; ``ValueError`` listing the
    formats for any other."""
    path = Path(path)
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            return BAG_FOLDER
        raise ValueError(f"sensor log path is a folder without metadata.yaml: {path}; a ROS 2 "
                         "bag's folder holds metadata.yaml beside its .db3 or .mcap file, and "
                         "every other format is a file")
    ext = path.suffix.lower()
    if ext not in SUPPORTED_FORMATS:
        listing = "; ".join(f"{k} ({v})" for k, v in SUPPORTED_FORMATS.items())
        raise ValueError(
            f"unknown sensor log format '{ext or path.name}' ({path}); supported: {listing}"
        )
    return ext


def _options(kwargs: dict[str, Any], allowed: tuple[str, ...], what: str) -> dict[str, Any]:
    """``kwargs`` checked against the options a format takes."""
    extra = sorted(set(kwargs) - set(allowed))
    if extra:
        takes = f"it takes {list(allowed)}" if allowed else "it takes none"
        raise TypeError(f"read_log: options {extra} do not apply to {what} ({takes}; the CSV "
                        "reader's apply to CSV files only)")
    return kwargs


def read_log(path: str | Path, **kwargs: Any) -> SensorLog:
    """Read a sensor log, choosing the reader by :func:`log_format` (:data:`SUPPORTED_FORMATS`):
    ``.csv`` -> :meth:`SensorLog.from_csv` (``kwargs`` passed on), ``.npz`` ->
    :meth:`SensorLog.load`, ``.hdf5`` / ``.h5`` -> :func:`read_broad`, ``.ulg`` ->
    :func:`read_px4`, ``.bin`` -> :func:`read_ardupilot`, a bag's folder, ``.db3`` or
    ``.mcap`` -> :func:`read_rosbag` (``kwargs``: :data:`ROSBAG_OPTIONS`, e.g. ``topic=``).
    Unknown extensions raise ``ValueError``; a missing file ``FileNotFoundError``; a missing
    optional package ``ImportError``."""
    path = Path(path)
    ext = log_format(path)
    if ext == BAG_FOLDER:
        return read_rosbag(path, **_options(kwargs, ROSBAG_OPTIONS, "ROS 2 bags"))
    require_file(path)
    if ext == ".csv":
        return SensorLog.from_csv(path, **kwargs)
    if ext in (".db3", ".mcap"):
        return read_rosbag(path, **_options(kwargs, ROSBAG_OPTIONS, "ROS 2 bags"))
    _options(kwargs, (), "this format")
    if ext == ".npz":
        return SensorLog.load(path)
    if ext in (".hdf5", ".h5"):
        return read_broad(path)
    if ext == ".bin":
        return read_ardupilot(path)
    return read_px4(path)


#: The formats :func:`read_log_in_blocks` reads block by block.
BLOCK_FORMATS = (".hdf5", ".h5", ".ulg")


def read_log_in_blocks(path: str | Path, *, more_than: int = 0, block: int = BLOCK
                       ) -> tuple[BlockSensorLog | None, str]:
    """A long BROAD trial (``.hdf5`` / ``.h5``) or PX4 log (``.ulg``) of more than
    ``more_than`` samples, read block by block (:func:`read_broad_blocks`,
    :func:`read_px4_blocks`): ``(log, "")``.  ``(None, "")`` for a shorter log or another
    format (read it with :func:`read_log`); ``(None, why)`` for a file that is not read
    block by block (read it with :func:`read_log`, whole, and say why)."""
    ext = Path(path).suffix.lower()
    if ext in (".hdf5", ".h5"):
        return read_broad_blocks(path, more_than=more_than, block=block)
    if ext == ".ulg":
        return read_px4_blocks(path, more_than=more_than, block=block)
    return None, ""


# ----------------------------------------------------------------------------------------
# metrics
# ----------------------------------------------------------------------------------------
def _quaternions(est: Any) -> np.ndarray:
    q = getattr(est, "quaternion", est)
    return np.asarray(q, dtype=float)


def _fill(q: np.ndarray) -> np.ndarray:
    """Non-finite quaternion rows replaced by the identity (for the NaN-refusing helpers)."""
    ok = np.all(np.isfinite(q), axis=-1, keepdims=True)
    return np.where(ok, q, np.array([1.0, 0.0, 0.0, 0.0]))


def inclination_error(q_est, q_ref) -> np.ndarray:
    """Inclination (heading-free) error of the BROAD benchmark, rad, shape ``q.shape[:-1]``.

    ``d = q_est (x) q_ref^-1`` is the error rotation in the navigation frame (both quaternions
    rotate sensor vectors into the same navigation frame, as body->NED does).  Splitting ``d``
    into a rotation about the vertical z (heading) and one about a horizontal axis, the latter's
    angle is ``2 acos(sqrt(d_w^2 + d_z^2))``, computed here as the equivalent, well-conditioned
    ``2 atan2(sqrt(d_x^2 + d_y^2), sqrt(d_w^2 + d_z^2))``.  The benchmark states it for ENU; NED
    has the vertical on z too (ENU->NED maps ``d_z`` to ``-d_z``), so the value is the same.  A
    heading rotation of either estimate (``q_yaw (x) q_est``) leaves it unchanged.  NaN where
    either quaternion is NaN.
    """
    return tilt_angle(_quaternions(q_est), _quaternions(q_ref))


def _score_mask(log: SensorLog, inc: np.ndarray) -> np.ndarray:
    mask = np.isfinite(inc)
    mv = (log.truth or {}).get("movement")
    if mv is not None:
        mask &= np.broadcast_to(np.asarray(mv, dtype=bool), mask.shape)
    return mask


def broad_rmse(estimate: Any, log: SensorLog):
    """RMSE in **radians** (:func:`broad_rmse_deg`: degrees) of :func:`inclination_error`
    over the movement samples (``log.truth['movement']``, all samples when absent) where the
    reference exists.
    ``estimate``: an :class:`~dualarc.estimators.attitude_estimate.AttitudeEstimate` or quaternions
    (B, N, 4).  A float for a single run, an array (B,) otherwise."""
    if log.reference_quaternion is None:
        raise ValueError("broad_rmse needs log.reference_quaternion; the log has no reference")
    inc = inclination_error(_quaternions(estimate), log.reference_quaternion)
    mask = _score_mask(log, inc)
    sq = np.where(mask, inc, 0.0) ** 2
    cnt = mask.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.sqrt(sq.sum(axis=-1) / cnt)
    out = np.where(cnt > 0, out, np.nan)
    return float(out[0]) if out.shape == (1,) else out


def broad_rmse_deg(estimate: Any, log: SensorLog):
    """:func:`broad_rmse` in **degrees** (the unit the command line and the BROAD papers
    print): a float for a single run, an array (B,) otherwise."""
    return to_deg(broad_rmse(estimate, log))


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def heading_error(q_est, q_ref) -> np.ndarray:
    """Heading part of the error rotation ``d = q_est (x) q_ref^-1`` (navigation frame), rad,
    in (-pi, pi]: ``2 atan2(d_z, d_w)``, the rotation about the vertical of the swing-twist
    split whose tilt part :func:`inclination_error` measures.  NaN where either is NaN."""
    qe = _quaternions(q_est)
    qr = _quaternions(q_ref)
    shape = np.broadcast_shapes(qe.shape, qr.shape)
    bad = ~(np.all(np.isfinite(qe), axis=-1) & np.all(np.isfinite(qr), axis=-1))
    d = quat_multiply(_fill(qe), quat_conjugate(_fill(qr)))
    psi = np.broadcast_to(_wrap(2.0 * np.arctan2(d[..., 3], d[..., 0])), shape[:-1]).copy()
    psi[np.broadcast_to(bad, shape[:-1])] = np.nan
    return psi


def _heading_residual(psi: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The heading errors ``psi`` (B, N) less their circular mean over the ``mask``-ed
    samples of each run, wrapped (0 outside the mask), and those means (B,)."""
    z = np.where(mask, np.exp(1j * np.nan_to_num(psi)), 0.0)
    offset = np.angle(z.sum(axis=-1))
    return np.where(mask, _wrap(psi - offset[..., None]), 0.0), offset


def heading_rmse(estimate: Any, log: SensorLog):
    """RMSE in **radians** (:func:`heading_rmse_deg`: degrees) of :func:`heading_error` over
    the samples :func:`broad_rmse` scores, after removing its circular mean per run: the
    constant angle between the reference's navigation frame and the estimate's (magnetic
    north against an optical system's axes, or an arbitrary 6-axis start) is not an error.
    Returns ``(rmse, offset)`` (rad), floats for a single run, arrays (B,) otherwise."""
    if log.reference_quaternion is None:
        raise ValueError("heading_rmse needs log.reference_quaternion; the log has no "
                         "reference")
    psi = heading_error(_quaternions(estimate), log.reference_quaternion)
    mask = _score_mask(log, psi)
    e, offset = _heading_residual(psi, mask)
    cnt = mask.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rmse = np.where(cnt > 0, np.sqrt((e * e).sum(axis=-1) / cnt), np.nan)
    offset = np.where(cnt > 0, offset, np.nan)
    if rmse.shape == (1,):
        return float(rmse[0]), float(offset[0])
    return rmse, offset


def heading_rmse_deg(estimate: Any, log: SensorLog):
    """:func:`heading_rmse` in **degrees**: ``(rmse_deg, offset_deg)``."""
    rmse, offset = heading_rmse(estimate, log)
    return to_deg(rmse), to_deg(offset)


def _roll_pitch_differences(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Roll (wrapped) and pitch of ``q`` less those of ``ref`` (..., 2), rad (3-2-1 Euler
    angles; non-finite rows as the identity)."""
    e_est = quat_to_euler(_fill(q))
    e_ref = quat_to_euler(_fill(ref))
    return np.stack([_wrap(e_est[..., 0] - e_ref[..., 0]), e_est[..., 1] - e_ref[..., 1]],
                    axis=-1)


def _scored_metrics(q: np.ndarray, ref: np.ndarray, inc: np.ndarray, mask: np.ndarray
                    ) -> dict[str, Any]:
    """The inclination, roll, pitch and heading errors (deg) of the quaternions ``q`` against
    ``ref`` over the scored samples ``mask`` (``inc``: the inclination error per sample);
    see :func:`attitude_metrics`."""
    d = by_sample_blocks(_roll_pitch_differences, q, ref)
    d_roll, d_pitch = d[..., 0][mask], d[..., 1][mask]
    del d
    i = inc[mask]
    e_head, offset = _heading_residual(by_sample_blocks(heading_error, q, ref), mask)
    d_head = e_head[mask]
    has_run = mask.any(axis=-1)
    offsets = [float(to_deg(o)) if ok else None for o, ok in zip(offset, has_run, strict=True)]
    return dict(
        inclination_rmse_deg=float(to_deg(np.sqrt(np.mean(i * i)))),
        inclination_max_deg=float(to_deg(np.max(i))),
        inclination_mean_deg=float(to_deg(np.mean(i))),
        roll_rmse_deg=float(to_deg(np.sqrt(np.mean(d_roll**2)))),
        pitch_rmse_deg=float(to_deg(np.sqrt(np.mean(d_pitch**2)))),
        heading_rmse_deg=float(to_deg(np.sqrt(np.mean(d_head**2)))),
        heading_offset_deg=offsets[0] if len(offsets) == 1 else offsets,
    )


def attitude_metrics(est: Any, log: SensorLog) -> dict[str, Any]:
    """Summary of an estimate against the log's reference, degrees (a reporting edge).

    Always: ``estimator`` (label), ``reference`` (``metadata['reference']`` or None),
    ``runs``, ``samples``, ``duration_s``, ``sample_rate_hz``.  With a reference, over the
    scored samples (the reference exists, the estimate is finite and, when the log has
    ``truth['movement']``, in the movement phase), pooled over the runs:
    ``inclination_rmse_deg``, ``inclination_max_deg``, ``inclination_mean_deg``,
    ``roll_rmse_deg``, ``pitch_rmse_deg`` (3-2-1 Euler angles, heading-free, differences
    wrapped; they degrade near pitch +/-90 deg, where inclination does not),
    ``heading_rmse_deg`` and ``heading_offset_deg`` (:func:`heading_rmse`: the heading error
    after removing its mean per run, which a 6-axis estimate or a magnetometer's north cannot
    know; the offsets a list for more than one run),
    ``scored_samples`` and ``scored_on``.  With the log's gyro as well (:func:`_clock_metrics`):
    ``reference_delay_samples`` (per run, :func:`~dualarc.sensors.timing.reference_delay`:
    negative where the reference's clock runs ahead of the IMU's, 0 where no offset is
    found) and ``inclination_rmse_aligned_deg``, the same estimate scored against the
    reference read at the gyro's times (None where no offset is found).
    """
    q = _quaternions(est)
    out: dict[str, Any] = {
        "estimator": str(getattr(est, "label", "quaternions")),
        "reference": (log.metadata or {}).get("reference") if log.reference_quaternion
        is not None else None,
        "runs": log.n_runs,
        "samples": log.n_samples,
        "duration_s": float(log.time[-1] - log.time[0]),
        "sample_rate_hz": log.sample_rate,
    }
    status = getattr(est, "status", None)
    if status is not None:
        out["failed_runs"] = [int(i) for i in np.flatnonzero(np.asarray(status) >= 0)]
    if log.reference_quaternion is None:
        return out
    ref = np.asarray(log.reference_quaternion, dtype=float)
    if q.ndim == ref.ndim - 1:  # one run's quaternions (N, 4)
        q = q[None]
    inc = by_sample_blocks(inclination_error, q, ref)
    mask = _score_mask(log, inc)
    has_mv = "movement" in (log.truth or {})
    out["scored_on"] = ("movement samples with a reference" if has_mv
                        else "samples with a reference")
    out["scored_samples"] = int(mask.sum())
    if not np.any(mask):
        out.update(inclination_rmse_deg=None, inclination_max_deg=None,
                   inclination_mean_deg=None, roll_rmse_deg=None, pitch_rmse_deg=None,
                   heading_rmse_deg=None, heading_offset_deg=None)
        return out
    out.update(_scored_metrics(q, ref, inc, mask))
    out.update(_clock_metrics(q, ref, log))
    return out


def _clock_metrics(q: np.ndarray, ref: np.ndarray, log: Any) -> dict[str, Any]:
    """The reference's clock against the gyro's, and the inclination RMSE (deg) against the
    reference so aligned (see :func:`attitude_metrics`); nothing for a log without a gyro."""
    from .sensors.timing import aligned_reference, reference_delay

    gyro = getattr(log, "gyro", None)
    if gyro is None or not hasattr(log, "dt"):
        return {}
    delays = [reference_delay(gyro[r], ref[r], log.dt)[0] for r in range(ref.shape[0])]
    out: dict[str, Any] = {"reference_delay_samples": delays[0] if len(delays) == 1 else delays,
                           "inclination_rmse_aligned_deg": None}
    if not any(delays):
        return out
    total, count = 0.0, 0
    mv = (log.truth or {}).get("movement")
    for r, delay in enumerate(delays):
        inc = inclination_error(q[r], aligned_reference(ref[r], delay))
        keep = np.isfinite(inc)
        if mv is not None:
            keep &= np.asarray(mv[r] if np.ndim(mv) > 1 else mv, dtype=bool)
        total += float(np.sum(inc[keep] ** 2))
        count += int(keep.sum())
    if count:
        out["inclination_rmse_aligned_deg"] = float(to_deg(np.sqrt(total / count)))
    return out
