"""The top-level API (issue 22): ``import dualarc as da``; ``da.estimate(gyr, acc, ...)``,
``da.read_log(path)`` and the streaming ``da.Filter(rate_hz=...)``, re-exported lazily by
``dualarc/__init__.py`` (``import dualarc`` itself stays light).

``estimate`` takes plain ``(N, 3)`` arrays (as ``vqf``, ``ahrs`` and ``imufusion`` do), a
:class:`~dualarc.sensors.log.SensorLog` or a ``pandas.DataFrame`` with the CSV column names of
``docs/sensor-log.md``; the sensor axes may be other than body FRD (``frame=``) and the
quaternion may be asked for in ENU and scalar last (``output_frame=``,
``quaternion_order=``).  Frames and the output rule: :mod:`dualarc.frames`.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import frames as F
from . import readers
from .attitude import quat_conjugate, quat_multiply, quat_to_rotvec
from .estimators import filter as filter_module
from .estimators.attitude_estimate import AttitudeEstimate
from .estimators.filter import default_models, estimate_mapped, is_long
from .estimators.filter import estimate as filter_estimate
from .estimators.mapped import MappedFolder, convert_blocks
from .estimators.smoother import causal_note, smooth, smooth_limit
from .estimators.streaming import StreamingFilter
from .sensors.blocks import BlockArray
from .sensors.log import CSV_COLUMNS, BlockSensorLog, SensorLog, SensorLogWarning
from .validation import as_array, choice, describe

__all__ = ["DATAFRAME_COLUMNS", "Estimate", "Filter", "estimate", "log_in_body",
           "quaternion_sentence", "read_log"]

#: The streaming filter, ``da.Filter(rate_hz=..., frame="FRD", models=None, config=None,
#: **metadata)``: ``update(gyr, acc, mag=None)`` per sample, ``update_batch`` per chunk, the
#: numbers of :func:`estimate` on the whole recording
#: (:class:`~dualarc.estimators.streaming.StreamingFilter`; its rules: a latency of 0.2 s for
#: the input screening's look-ahead, a buffered start, the lone-IMU models).
Filter = StreamingFilter

#: The ``pandas.DataFrame`` columns :func:`estimate` reads (``docs/sensor-log.md``), by
#: :class:`~dualarc.sensors.log.SensorLog` field.  Each group is all-or-nothing.
DATAFRAME_COLUMNS: dict[str, tuple[str, ...]] = {
    "time": ("time_s",),
    "gyro": ("gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"),
    "accel": ("accel_x_m_s2", "accel_y_m_s2", "accel_z_m_s2"),
    "airspeed": ("airspeed_m_s",),
    "alpha": ("alpha_rad",),
    "beta": ("beta_rad",),
    "gnss_velocity": ("gnss_vn_m_s", "gnss_ve_m_s", "gnss_vd_m_s"),
    "reference_quaternion": ("ref_q0", "ref_qx", "ref_qy", "ref_qz"),
    "magnetometer": ("mag_x", "mag_y", "mag_z"),
}


@dataclass(frozen=True)
class Estimate(AttitudeEstimate):
    """What :func:`estimate` returns: an :class:`AttitudeEstimate` whose ``quaternion``
    (B, N, 4) is in the requested frames and order: it rotates ``frame`` sensor vectors into
    ``output_frame``, components in ``quaternion_order`` (:mod:`dualarc.frames`; with the
    defaults, FRD / NED / wxyz, the filter's own numbers).  ``body_quaternion`` keeps the
    filter's body FRD -> NED scalar-first quaternion; :meth:`quaternion_in` converts it to any
    other frame or order.  ``euler``, ``bias`` (rad/s) and ``std`` stay body FRD in NED.
    ``metadata`` adds ``frame``, ``output_frame``, ``quaternion_order`` and ``quaternion`` (a
    sentence saying what the quaternion rotates)."""

    body_quaternion: np.ndarray | None = None
    frame: Any = "FRD"
    output_frame: str = "NED"
    quaternion_order: str = "wxyz"

    def quaternion_in(self, output_frame: str = "NED", quaternion_order: str = "wxyz",
                      frame: Any = None) -> np.ndarray:
        """The attitude (B, N, 4) as quaternions rotating ``frame`` sensor vectors (default:
        the frame the data were given in) into ``output_frame`` (``"NED"``, ``"ENU"``), in
        ``quaternion_order`` (``"wxyz"``, ``"xyzw"``)."""
        q = self.quaternion if self.body_quaternion is None else self.body_quaternion
        return F.quaternion_to_frames(q, self.frame if frame is None else frame,
                                      output_frame, quaternion_order)

    def to_dataframe(self, run: int = 0):
        """As :meth:`AttitudeEstimate.to_dataframe`, the quaternion columns those of
        ``quaternion`` (the requested frames): ``q0, qx, qy, qz`` for ``wxyz``, ``qx, qy, qz,
        qw`` for ``xyzw``; ``df.attrs['quaternion']`` says what they rotate."""
        df = super().to_dataframe(run)
        if self.quaternion_order == "xyzw":
            df = df.rename(columns={"q0": "qx", "qx": "qy", "qy": "qz", "qz": "qw"})
        df.attrs["quaternion"] = self.metadata.get("quaternion", "")
        return df

    def attitude_error(self, true_quaternion) -> np.ndarray:
        """The attitude error ``2 vec(q_hat^-1 (x) q_true)`` (rad), ``true_quaternion`` in the
        frames and order of ``quaternion``; the error is in the sensor axes ``frame``."""
        qt = as_array("true_quaternion", true_quaternion, trailing=(4,))
        qt = F.reorder_quaternion(qt, self.quaternion_order, "wxyz")
        qh = F.reorder_quaternion(self.quaternion, self.quaternion_order, "wxyz")
        return quat_to_rotvec(quat_multiply(quat_conjugate(qh), qt))


def read_log(path: str | Path, *, blocks: bool = True, **kwargs: Any) -> SensorLog:
    """Read a sensor log of any supported format (.csv, .npz, BROAD .hdf5/.h5, PX4 .ulg,
    ArduPilot .bin, a ROS 2 bag's folder or its .db3/.mcap): :func:`dualarc.readers.read_log`
    (``kwargs`` go to the CSV reader: ``allow_missing``, ``unknown_columns``, ``metadata``,
    ``geometry``; or to the bag reader: ``topic``, ``velocity_topic``,
    ``magnetometer_topic``).  A CSV sidecar's ``"frame"`` key (e.g. ``"FLU"``) is kept in
    ``log.metadata`` and honoured by :func:`estimate`; the readers of BROAD, PX4, ArduPilot
    and ROS logs return body FRD / NED themselves (``log.metadata['frames']``).

    A BROAD or PX4 log of more than
    :data:`~dualarc.estimators.filter.LONG_LOG_SAMPLES` samples is read block by block, as
    ``dualarc estimate`` reads it (``readers.read_log_in_blocks``): a
    :class:`~dualarc.sensors.log.BlockSensorLog` whose fields are read from the file as they
    are sliced, which :func:`estimate` estimates in chunks; a file that cannot be read so
    is read whole, with a :class:`~dualarc.sensors.log.SensorLogWarning` saying why.
    ``blocks=False`` reads every log whole."""
    if not isinstance(blocks, bool):
        raise TypeError(f"da.read_log: argument 'blocks' must be True or False; got "
                        f"{blocks!r}")
    p = Path(path)
    if blocks and p.suffix.lower() in readers.BLOCK_FORMATS and p.is_file():
        log, why = readers.read_log_in_blocks(
            p, more_than=filter_module.LONG_LOG_SAMPLES)
        if log is not None:
            return log
        if why:
            warnings.warn(why, SensorLogWarning, stacklevel=2)
    return readers.read_log(path, **kwargs)


def _is_dataframe(value: Any) -> bool:
    return hasattr(value, "columns") and hasattr(value, "to_numpy") and not isinstance(
        value, np.ndarray)


def _log_from_dataframe(df: Any, rate_hz: float | None, metadata: Any) -> SensorLog:
    """A SensorLog from a DataFrame with the documented CSV columns."""
    names = [str(c) for c in df.columns]
    known = {c for cols in DATAFRAME_COLUMNS.values() for c in cols}
    unknown = [c for c in names if c not in known]
    if unknown:
        hint = ""
        if any(c.endswith(("_m_s2", "_saturated")) for c in unknown):
            hint = ("; accelerometer-array columns need the array geometry: write the frame "
                    "with SensorLog.to_csv or read the CSV with "
                    "da.read_log(path, geometry=...)")
        raise ValueError(f"argument 'gyr' (a DataFrame) has columns the sensor-log format "
                         f"does not define (docs/sensor-log.md): {unknown}; expected some of "
                         f"{list(CSV_COLUMNS)}{hint}")
    fields: dict[str, Any] = {}
    for field, cols in DATAFRAME_COLUMNS.items():
        have = [c for c in cols if c in names]
        if not have:
            continue
        if len(have) != len(cols):
            missing = [c for c in cols if c not in names]
            raise ValueError(f"argument 'gyr' (a DataFrame): column group {list(cols)} is "
                             f"all-or-nothing; got {have}, missing {missing}")
        values = df[list(cols)].to_numpy(dtype=float)
        fields[field] = values[:, 0] if len(cols) == 1 else values
    for req in ("gyro", "accel"):
        if req not in fields:
            raise ValueError(f"argument 'gyr' (a DataFrame) must have the columns "
                             f"{list(DATAFRAME_COLUMNS[req])} (docs/sensor-log.md); got "
                             f"{names}")
    if "time" in fields and rate_hz is not None:
        raise ValueError("give either a 'time_s' column or 'rate_hz', not both; got both "
                         f"(rate_hz={rate_hz!r})")
    meta = dict(metadata or {})
    meta.setdefault("source", "pandas DataFrame (dualarc.estimate)")
    return SensorLog.from_arrays(fields.pop("gyro"), fields.pop("accel"), rate_hz=rate_hz,
                                 time=fields.pop("time", None), metadata=meta, **fields)


def log_in_body(log: SensorLog, frame: Any) -> SensorLog:
    """``log`` with its sensor-axis fields (gyro, accelerometer, magnetometer, the body axes
    of the reference quaternion) turned from ``frame`` into body FRD (``log`` itself for
    ``"FRD"``; a log read block by block turned block by block as it is read); the new
    log's metadata records ``input_frame``."""
    R = F.sensor_to_body(frame)
    meta = dict(log.metadata)
    label = F.frame_label(frame)
    if F.is_identity(R):
        return log
    if log.array is not None:
        raise ValueError(f"argument 'frame' must be 'FRD' for a log with an accelerometer "
                         f"array (its geometry is in body axes already); got {label!r}: turn "
                         "the triad's axes into body FRD first (dualarc.frames.vectors_to_body)")
    meta["input_frame"] = label
    meta["frame"] = "FRD"
    def turned(x: Any, fn: Any) -> Any:
        # a field read block by block is turned block by block, as it is read
        if isinstance(x, BlockArray):
            return x.map(lambda blk: np.asarray(fn(blk), dtype=float))
        return fn(x)

    changes: dict[str, Any] = {
        "gyro": turned(log.gyro, lambda v: F.vectors_to_body(v, frame, "gyro")),
        "accel": turned(log.accel, lambda v: F.vectors_to_body(v, frame, "accel")),
        "metadata": meta,
    }
    if log.magnetometer is not None:
        changes["magnetometer"] = turned(log.magnetometer,
                                         lambda v: F.vectors_to_body(v, frame, "mag"))
    if log.reference_quaternion is not None:
        changes["reference_quaternion"] = turned(
            log.reference_quaternion,
            lambda q: F.quaternion_from_frames(q, frame, "NED", "wxyz"))
    return dataclasses.replace(log, **changes)


def quaternion_sentence(label: Any, output_frame: str, order: str) -> str:
    """What an output quaternion rotates, in words (``metadata['quaternion']``)."""
    axes = label if isinstance(label, str) else "sensor (mounting matrix)"
    comp = "scalar first (w, x, y, z)" if order == "wxyz" else "scalar last (x, y, z, w)"
    return f"rotates {axes} sensor vectors into {output_frame}, {comp}"


def _estimated(log: SensorLog, models: tuple[Any, ...], config: Any, smoother: bool,
               out_dir: Any, frames: tuple[Any, str, str, str]) -> Estimate:
    """The smoothed estimate of ``log`` (in the sensor axes ``frames[0]``) in ``frames``
    (frame, its label, output frame, order), or the causal one: ``smoother=False``, a log
    too long to smooth in memory (noted), a long log or one given ``out_dir`` (in files:
    :func:`_in_files`)."""
    if not isinstance(smoother, bool):
        raise TypeError(f"da.estimate: argument 'smoother' must be True or False; got "
                        f"{smoother!r}")
    if out_dir is not None or is_long(log):
        return _in_files(log, models, config, smoother, out_dir, frames)
    log = log_in_body(log, frames[0])
    models = tuple(models) or default_models(log)
    total = log.n_runs * log.n_samples
    limit = smooth_limit(models)
    if smoother and total <= limit:
        est = smooth(log, *models, config=config)
    else:
        est = filter_estimate(log, *models, config=config)
        if smoother:
            est.metadata.setdefault("notes", []).append(causal_note(total, limit))
    return _in_frames(est, *frames)


def _read_in_blocks(log: SensorLog) -> SensorLog:
    """A long single-run log held in memory as a :class:`BlockSensorLog` whose sensor-axis
    fields read slices of its arrays, so that :func:`log_in_body` turns each block as the
    chunked filter reads it instead of copying the fields whole (``log`` itself for a log of
    several runs, with an accelerometer array, or read block by block already)."""
    if log.block_fields or log.n_runs != 1 or log.array is not None:
        return log

    def field(x: Any, what: str) -> BlockArray:
        run = np.asarray(x)[0]
        return BlockArray(run.shape[0], run.shape[1:], lambda s0, s1, k: np.array(
            run[s0:s1:k], dtype=float), what=what)

    fields = {f.name: getattr(log, f.name) for f in dataclasses.fields(SensorLog)}
    for name in ("gyro", "accel", "magnetometer", "reference_quaternion"):
        if fields[name] is not None:
            fields[name] = field(fields[name], name)
    return BlockSensorLog(**fields)


def _chunk_note(log: SensorLog, models: tuple[Any, ...], smoother: bool) -> str | None:
    """What the chunked (causal) estimate of ``log`` says of the smoother: the existing
    causal note for a log too long to smooth, else why it was not smoothed; None with
    ``smoother=False``."""
    if not smoother:
        return None
    total, limit = log.n_runs * log.n_samples, smooth_limit(models)
    if total > limit:
        return causal_note(total, limit)
    why = ("read block by block" if getattr(log, "block_fields", False) else
           f"more than LONG_LOG_SAMPLES = {filter_module.LONG_LOG_SAMPLES}")
    return (f"causal estimate: the log ({total} samples, {why}) is estimated in chunks, which "
            "the smoother does not do")


def _in_files(log: SensorLog, models: tuple[Any, ...], config: Any, smoother: bool,
              out_dir: Any, frames: tuple[Any, str, str, str]) -> Estimate:
    """:func:`estimate` of a long log (:func:`~dualarc.estimators.filter.is_long`: more
    than :data:`~dualarc.estimators.filter.LONG_LOG_SAMPLES` samples, or a
    :class:`~dualarc.sensors.log.BlockSensorLog` that :func:`read_log` read block by block),
    or of one given ``out_dir``: the causal estimate in chunks, in bounded memory
    (:func:`~dualarc.estimators.filter.estimate_mapped`; with ``smoother=True``
    ``metadata['notes']`` says it is causal), every array that of the causal estimate to the
    last bit, as read-only memory maps of files in a private temporary folder removed once
    they are mapped (:mod:`dualarc.estimators.mapped`), or in ``out_dir``, kept (a log that
    would be smoothed needs ``smoother=False`` there); the quaternion in the asked frames
    converted block by block into a file of its own (``output_quaternion.npy``) where they
    are not the filter's."""
    frame, label, output_frame, order = frames
    note_of = log
    if not F.is_identity(F.sensor_to_body(frame)) and is_long(log):
        log = _read_in_blocks(log)
    log = log_in_body(log, frame)
    models = tuple(models) or default_models(log)
    total = log.n_runs * log.n_samples
    if (out_dir is not None and smoother and total <= smooth_limit(models)
            and not is_long(log)):
        raise ValueError(f"argument 'out_dir': the smoothed estimate (the default for a log "
                         f"of up to {smooth_limit(models)} samples with these models; this "
                         f"one has {total}) is held in memory, not written to files; pass "
                         "smoother=False for the causal estimate written to out_dir")
    note = _chunk_note(note_of, models, smoother)
    with MappedFolder(out_dir) as folder:
        est = estimate_mapped(log, folder, *models, config=config)
        if note:
            est.metadata["notes"].append(note)
        q = est.quaternion
        if not (F.is_identity(F.sensor_to_body(frame)) and output_frame == "NED"
                and order == "wxyz"):
            convert_blocks(folder.path / "quaternion.npy", folder.path /
                           "output_quaternion.npy", lambda x: F.quaternion_to_frames(
                               x, frame, output_frame, order))
            q = folder.map("output_quaternion")
        return folder.own(_in_frames(est, frame, label, output_frame, order, q=q))


def estimate(gyr: Any, acc: Any = None, *, rate_hz: float | None = None, frame: Any = None,
             mag: Any = None, time: Any = None, output_frame: str = "NED",
             quaternion_order: str = "wxyz", models: tuple[Any, ...] = (),
             config: Any = None, smoother: bool = True, out_dir: Any = None,
             **log_fields: Any) -> Estimate:
    """Estimate attitude and gyro bias with the composable filter
    (:func:`dualarc.estimators.filter.estimate`).

    ``gyr`` is one of:

    * gyro ``(N, 3)`` rad/s, with ``acc`` ``(N, 3)`` m/s^2 (specific force: at rest the
      accelerometer reads +g *upwards*), ``mag`` ``(N, 3)`` (any unit, calibrated; optional)
      and ``rate_hz`` or ``time`` ``(N,)`` s; other :class:`~dualarc.sensors.log.SensorLog`
      fields (``gnss_velocity`` (N, 3) m/s NED, ``airspeed``, ``reference_quaternion``,
      ``metadata``, ...) as keywords;
    * a :class:`~dualarc.sensors.log.SensorLog` (e.g. from :func:`read_log`; ``acc``,
      ``mag``, ``time``, ``rate_hz`` and log fields must then be left out);
    * a ``pandas.DataFrame`` with the CSV column names of ``docs/sensor-log.md``
      (``time_s``, ``gyro_x_rad_s``, ..., ``accel_z_m_s2``, optional ``mag_x`` ...), ``time_s``
      or ``rate_hz``.

    ``frame``: the sensor axes, ``"FRD"`` (x forward, y right, z down: the project's),
    ``"FLU"`` (x forward, y left, z up: z-up data as prepared for vqf, ahrs or imufusion),
    ``"RFU"`` or a 3x3 rotation matrix ``R_sensor_to_body``.  Default: the log's
    ``metadata['frame']`` (a CSV sidecar may say ``"frame": "FLU"``), else ``"FRD"``.
    **Pass ``frame="FLU"`` for z-up data**: an accelerometer reading about +9.81 on z at rest
    given as FRD looks upside down, and the filter says so in
    ``est.metadata['health']['warnings']``.

    ``output_frame`` (``"NED"``, ``"ENU"``) and ``quaternion_order`` (``"wxyz"``,
    ``"xyzw"``): the returned ``est.quaternion`` rotates ``frame`` sensor vectors into
    ``output_frame`` (``vqf``'s convention with ``output_frame="ENU"``); the defaults give the
    filter's body FRD -> NED quaternion unchanged.  ``models`` and ``config``: as
    :func:`dualarc.estimators.filter.estimate` (default: every aiding source the log holds).

    ``smoother`` (default True): a recorded log is offline data, so the estimate is smoothed
    (:func:`dualarc.estimators.smoother.smooth`: the filter forward and backward, fused per
    sample, with the smoothed covariance; the health record is the forward pass's), for a log
    of up to :func:`~dualarc.estimators.smoother.smooth_limit` samples (300,000 for a 6-state
    filter, fewer for the INS: about 1 GB; a longer one is
    estimated causally, and ``est.metadata['notes']`` says so); ``smoother=False``: the
    forward (causal) filter alone.

    A long log is estimated causally in chunks, its arrays memory-mapped (:func:`_in_files`;
    ``out_dir``: a folder to keep their files in).

    Returns an :class:`Estimate` (batch first: ``est.quaternion[0]`` is (N, 4)), with
    ``est.to_dataframe()`` and ``est.quaternion_in(frame, order)``.

    >>> import dualarc as da                                           # doctest: +SKIP
    >>> est = da.estimate(gyr, acc, rate_hz=100, frame="FLU", output_frame="ENU")  # +SKIP
    """
    log = _input_log(gyr, acc, rate_hz, mag, time, log_fields)
    if frame is None:
        frame = log.metadata.get("frame", "FRD")
    label = F.frame_label(frame)
    output_frame = choice("output_frame", output_frame, tuple(F.NAV_FRAMES))
    order = choice("quaternion_order", quaternion_order, F.QUATERNION_ORDERS)
    return _estimated(log, models, config, smoother, out_dir,
                      (frame, label, output_frame, order))


def _input_log(gyr: Any, acc: Any, rate_hz: float | None, mag: Any, time: Any,
               log_fields: dict[str, Any]) -> SensorLog:
    """The log :func:`estimate` was given (a SensorLog, a DataFrame, or arrays and log
    fields), checked: with a log or a DataFrame the other data must be left out."""
    if isinstance(gyr, SensorLog) or _is_dataframe(gyr):
        what = "a SensorLog" if isinstance(gyr, SensorLog) else "a DataFrame"
        extra = {"acc": acc, "mag": mag, "time": time}
        if isinstance(gyr, SensorLog):
            extra["rate_hz"] = rate_hz
        given = [k for k, v in extra.items() if v is not None] + sorted(
            k for k in log_fields if not (k == "metadata" and _is_dataframe(gyr)))
        if given:
            raise TypeError(f"da.estimate: with 'gyr' {what}, the log holds the data: leave "
                            f"out {given} (got them)")
        return gyr if isinstance(gyr, SensorLog) else _log_from_dataframe(
            gyr, rate_hz, log_fields.get("metadata"))
    if acc is None:
        raise TypeError("da.estimate: argument 'acc' (accelerometer, (N, 3) m/s^2) is "
                        f"required with 'gyr' given as an array; got gyr={describe(gyr)} "
                        "and no acc")
    if mag is not None:
        log_fields["magnetometer"] = mag
    return SensorLog.from_arrays(gyr, acc, rate_hz=rate_hz, time=time, **log_fields)


def _in_frames(est: AttitudeEstimate, frame: Any, label: str, output_frame: str,
               order: str, q: np.ndarray | None = None) -> Estimate:
    """The body-frame estimate ``est`` as an :class:`Estimate` whose quaternion rotates
    ``frame`` sensor vectors into ``output_frame``, its components in ``order`` (``q``: that
    quaternion, converted already)."""
    if q is None:
        q = F.quaternion_to_frames(est.quaternion, frame, output_frame, order)
    meta = {**est.metadata, "frame": label, "output_frame": output_frame,
            "quaternion_order": order,
            "quaternion": quaternion_sentence(label, output_frame, order)}
    base = {f.name: getattr(est, f.name) for f in dataclasses.fields(AttitudeEstimate)}
    base.update(quaternion=q, metadata=meta)
    return Estimate(**base, body_quaternion=est.quaternion, frame=frame,
                    output_frame=output_frame, quaternion_order=order)
